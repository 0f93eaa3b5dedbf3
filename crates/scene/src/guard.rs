//! A guard around the parsing crates (`gltf`, `tobj`): a panic inside them becomes a
//! [`SceneError::Format`] naming the file instead of ending the process.
//!
//! The checks before each call (see [`crate::gltf_check`]) are meant to leave nothing for these
//! crates to panic on; the guard is the second line. While a guarded call runs on a thread,
//! the panic hook stays silent for that thread (the message goes into the error instead);
//! every other panic goes to the hook that was installed before.

use crate::SceneError;
use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::path::Path;
use std::sync::Once;

thread_local! {
    /// How many guarded calls are running on this thread.
    static GUARDED: Cell<u32> = const { Cell::new(0) };
}

static QUIET_HOOK: Once = Once::new();

/// Installs (once) a panic hook that says nothing for panics inside [`guarded`] and passes
/// every other panic to the hook it replaces.
fn install_quiet_hook() {
    QUIET_HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if GUARDED.with(Cell::get) == 0 {
                previous(info);
            }
        }));
    });
}

/// Runs `f`; a panic inside it gives `path: the <reader> reader failed on this file (...)`.
pub(crate) fn guarded<T>(
    path: &Path,
    reader: &str,
    f: impl FnOnce() -> Result<T, SceneError>,
) -> Result<T, SceneError> {
    install_quiet_hook();
    GUARDED.with(|g| g.set(g.get() + 1));
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(g.get() - 1));
    result.unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        Err(SceneError::format(
            path,
            format!("the {reader} reader failed on this file ({what})"),
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_error_naming_the_file() {
        let e = guarded::<()>(Path::new("m.gltf"), "glTF", || {
            panic!("index 7 out of range")
        })
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "m.gltf: the glTF reader failed on this file (index 7 out of range)"
        );
        let v: Vec<u8> = Vec::new();
        let e = guarded(Path::new("m.obj"), "OBJ", || Ok(v[3]))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.obj: the OBJ reader failed on this file (index out of bounds"),
            "{e}"
        );
        assert_eq!(guarded(Path::new("m"), "x", || Ok(5)).unwrap(), 5);
        assert_eq!(GUARDED.with(Cell::get), 0);
    }
}
