//! The rules for every file a load reads.
//!
//! - Only regular files are read (symbolic links followed): a folder, a device such as
//!   `/dev/zero`, a named pipe or a socket is refused before it is opened, so a load never
//!   reads without end or blocks.
//! - A file's size is checked against what may be read before reading it, and no more than
//!   that is read.
//! - A file a model refers to (a glTF buffer or image, an OBJ material library or texture)
//!   must lie inside the model's own folder once `..` and symbolic links are resolved (both
//!   paths canonicalised, then the prefix compared), unless the load allows outside paths.

use crate::SceneError;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Why a path cannot be read as a regular file.
pub(crate) enum Refusal {
    /// It cannot be looked at (it does not exist, or permission is denied).
    Io(std::io::Error),
    /// It is something else: `a folder`, `a character device`, ...
    NotRegular(&'static str),
}

impl Refusal {
    /// The refusal as an error about `path` itself.
    pub(crate) fn error(self, path: &Path) -> SceneError {
        match self {
            Refusal::Io(e) => SceneError::io(path, e),
            Refusal::NotRegular(kind) => {
                SceneError::format(path, format!("not a regular file ({kind})"))
            }
        }
    }
}

/// The length of the regular file at `path`, or why it is not one.
pub(crate) fn regular_len(path: &Path) -> Result<u64, Refusal> {
    let meta = std::fs::metadata(path).map_err(Refusal::Io)?;
    if meta.is_file() {
        return Ok(meta.len());
    }
    Err(Refusal::NotRegular(kind_of(&meta.file_type())))
}

#[cfg(unix)]
fn kind_of(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a folder"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a named pipe"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a plain file"
    }
}

#[cfg(not(unix))]
fn kind_of(t: &std::fs::FileType) -> &'static str {
    if t.is_dir() {
        "a folder"
    } else {
        "not a plain file"
    }
}

/// Reads the regular file `path` whole, refusing it when it holds more than `limit` bytes
/// (`what` says what the limit is for, in the message).
pub(crate) fn read_regular(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, SceneError> {
    let len = regular_len(path).map_err(|r| r.error(path))?;
    if len > limit {
        return Err(SceneError::format(
            path,
            format!("the file holds {len} bytes, more than the {limit} bytes {what}"),
        ));
    }
    read_prefix(path, len).map_err(|e| SceneError::io(path, e))
}

/// The first `len` bytes of `path` (fewer when the file is shorter).
pub(crate) fn read_prefix(path: &Path, len: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let mut out = Vec::with_capacity(usize::try_from(len).unwrap_or(0).min(1 << 30));
    file.take(len).read_to_end(&mut out)?;
    Ok(out)
}

/// A file that a model refers to, checked.
#[derive(Debug)]
pub(crate) struct Reference {
    /// The file, as the model names it joined to the model's folder.
    pub path: PathBuf,
    /// Its length in bytes.
    pub len: u64,
}

/// Finds the file `name` that `from` (a model file or its material library) refers to as
/// `what` (`buffer 0`, `image 2`, ...): `name` joined to `folder` (the model's folder) must be
/// a regular file and, unless `allow_outside`, lie inside `folder`.
pub(crate) fn reference(
    from: &Path,
    folder: &Path,
    what: &str,
    name: &str,
    allow_outside: bool,
) -> Result<Reference, SceneError> {
    let path = folder.join(name);
    let len = regular_len(&path).map_err(|r| match r {
        Refusal::Io(e) => {
            SceneError::format(from, format!("{what}: cannot read {}: {e}", path.display()))
        }
        Refusal::NotRegular(kind) => SceneError::format(
            from,
            format!("{what}: {} is not a regular file ({kind})", path.display()),
        ),
    })?;
    if !allow_outside {
        let dir = if folder.as_os_str().is_empty() {
            Path::new(".")
        } else {
            folder
        };
        let canonical = |p: &Path| {
            std::fs::canonicalize(p).map_err(|e| {
                SceneError::format(from, format!("{what}: cannot resolve {}: {e}", p.display()))
            })
        };
        let inside = canonical(dir)?;
        if !canonical(&path)?.starts_with(&inside) {
            return Err(SceneError::OutsideFolder {
                path: from.to_path_buf(),
                what: what.to_string(),
                reference: path,
                folder: inside,
            });
        }
    }
    Ok(Reference { path, len })
}

/// [`reference`] for a texture: a missing file is named as a missing texture
/// (`texture dir/wood.png: the file does not exist`).
pub(crate) fn texture_reference(
    from: &Path,
    folder: &Path,
    what: &str,
    name: &str,
    allow_outside: bool,
) -> Result<Reference, SceneError> {
    let path = folder.join(name);
    if let Err(Refusal::Io(e)) = regular_len(&path) {
        if e.kind() == std::io::ErrorKind::NotFound {
            return Err(SceneError::Texture {
                path,
                message: "the file does not exist".into(),
            });
        }
    }
    reference(from, folder, what, name, allow_outside)
}

/// The folder that the files `path` names are relative to (`""` for a bare file name).
pub(crate) fn folder_of(path: &Path) -> PathBuf {
    path.parent().unwrap_or(Path::new("")).to_path_buf()
}

/// Adds `path` to `inputs` unless it is there already.
pub(crate) fn record(inputs: &mut Vec<PathBuf>, path: &Path) {
    if !inputs.iter().any(|p| p == path) {
        inputs.push(path.to_path_buf());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_inside_the_folder_are_followed() {
        let dir = tempfile::tempdir().unwrap();
        let models = dir.path().join("models");
        std::fs::create_dir(&models).unwrap();
        std::fs::write(models.join("a.bin"), [1, 2, 3]).unwrap();
        std::fs::write(dir.path().join("secret.bin"), [4]).unwrap();
        let from = models.join("m.gltf");
        let r = reference(&from, &models, "buffer 0", "a.bin", false).unwrap();
        assert_eq!((r.path, r.len), (models.join("a.bin"), 3));
        let e = reference(&from, &models, "buffer 1", "../secret.bin", false).unwrap_err();
        assert!(matches!(e, SceneError::OutsideFolder { .. }), "{e}");
        assert!(e.to_string().contains("buffer 1"), "{e}");
        assert!(reference(&from, &models, "buffer 1", "../secret.bin", true).is_ok());
        let e = reference(&from, &models, "image 0", ".", true)
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("is not a regular file (a folder)"), "{e}");
        let e = reference(&from, &models, "buffer 2", "/dev/zero", true)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("buffer 2: /dev/zero is not a regular file (a character device)"),
            "{e}"
        );
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(dir.path().join("secret.bin"), models.join("link.bin"))
                .unwrap();
            let e = reference(&from, &models, "buffer 3", "link.bin", false).unwrap_err();
            assert!(matches!(e, SceneError::OutsideFolder { .. }), "{e}");
        }
    }

    #[test]
    fn sizes_are_checked_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.toml");
        std::fs::write(&p, "0123456789").unwrap();
        assert_eq!(
            read_regular(&p, 10, "a scene file may hold").unwrap().len(),
            10
        );
        let e = read_regular(&p, 9, "a scene file may hold")
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("the file holds 10 bytes, more than the 9 bytes a scene file may hold"),
            "{e}"
        );
        assert_eq!(read_prefix(&p, 4).unwrap(), b"0123");
        let e = read_regular(dir.path(), 9, "x").unwrap_err().to_string();
        assert!(e.ends_with("not a regular file (a folder)"), "{e}");
    }
}
