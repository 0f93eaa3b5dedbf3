//! Staged files: written to a temporary file beside the target (`.NAME.PID.N.tmp`), flushed,
//! then renamed over it, one file or a set all or none (see [`crate::write`]'s notes).

use crate::error::IoError;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A file written to a temporary path, renamed over its target on [`Staged::commit`] and
/// removed when dropped uncommitted.
pub(crate) struct Staged {
    temp: PathBuf,
    target: PathBuf,
    committed: bool,
    /// The sync of the temporary file to disk, under way on a thread of its own until it is
    /// waited for.
    unsynced: Option<std::thread::JoinHandle<io::Result<()>>>,
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.temp);
        }
    }
}

impl Staged {
    /// Creates a temporary file beside `target`, fills it with `fill` and syncs it to disk.
    pub(crate) fn new(
        target: &Path,
        fill: impl FnOnce(&mut BufWriter<File>) -> Result<(), IoError>,
    ) -> Result<Staged, IoError> {
        let mut staged = Staged::unsynced(target, fill)?;
        staged.sync()?;
        Ok(staged)
    }

    /// [`Staged::new`] without waiting for the sync, which [`Staged::commit`] or
    /// [`commit_all`] then does: the file is synced on a thread of its own from the moment it
    /// is written, so that the files of a set go to disk side by side while the others are
    /// still being encoded.
    pub(crate) fn unsynced(
        target: &Path,
        fill: impl FnOnce(&mut BufWriter<File>) -> Result<(), IoError>,
    ) -> Result<Staged, IoError> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let name = target
            .file_name()
            .ok_or_else(|| IoError::usage(target, "is not a file name"))?
            .to_string_lossy()
            .into_owned();
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        remove_stale_temporaries(&dir, &name);
        let (temp, file) = loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
            match OpenOptions::new().write(true).create_new(true).open(&temp) {
                Ok(f) => break (temp, f),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(IoError::write(target, e)),
            }
        };
        let mut staged = Staged {
            temp,
            target: target.to_path_buf(),
            committed: false,
            unsynced: None,
        };
        let mut out = BufWriter::with_capacity(1 << 20, file);
        fill(&mut out)?;
        let file = out
            .into_inner()
            .map_err(|e| IoError::write(target, e.into_error()))?;
        staged.unsynced = Some(std::thread::spawn(move || file.sync_all()));
        Ok(staged)
    }

    /// Waits for the temporary file's sync to disk (once).
    fn sync(&mut self) -> Result<(), IoError> {
        if let Some(sync) = self.unsynced.take() {
            sync.join()
                .expect("a sync thread does not panic")
                .map_err(|e| IoError::write(&self.target, e))?;
        }
        Ok(())
    }

    /// Renames the temporary file over the target.
    pub(crate) fn commit(mut self) -> Result<(), IoError> {
        self.sync()?;
        fs::rename(&self.temp, &self.target).map_err(|e| IoError::write(&self.target, e))?;
        self.committed = true;
        Ok(())
    }
}

/// How old a temporary file of a killed run must be before it is removed.
const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// Whether `file` is a temporary file of mirrorball's naming for output `name`:
/// `.NAME.PID.N.tmp`, PID and N decimal. (`.NAME.PID.N.old`, an old face set aside while a
/// cube set is committed, is never removed: after a crash it may be the only copy.)
fn is_temporary_of(file: &str, name: &str) -> bool {
    let Some(rest) = file
        .strip_prefix('.')
        .and_then(|f| f.strip_prefix(name))
        .and_then(|f| f.strip_prefix('.'))
    else {
        return false;
    };
    let Some(numbers) = rest.strip_suffix(".tmp") else {
        return false;
    };
    let parts: Vec<&str> = numbers.split('.').collect();
    parts.len() == 2
        && parts
            .iter()
            .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
}

/// Removes the temporary files for output `name` in `dir` older than [`STALE_AFTER`] (runs
/// that were killed before they could clean up). Failures are ignored: this only tidies.
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name();
        if !is_temporary_of(&file.to_string_lossy(), name) {
            continue;
        }
        let old = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_AFTER);
        if old && e.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// Renames every staged file over its target, all or none: a target that exists and is not a
/// regular file fails the set before anything moves; the files the targets hold are set
/// aside first, and if a rename fails the new files already in place are removed and the old
/// ones put back.
pub(crate) fn commit_all(mut staged: Vec<Staged>) -> Result<(), IoError> {
    // every file synced before any is renamed (their syncs run side by side)
    for s in &mut staged {
        s.sync()?;
    }
    for s in &staged {
        if let Ok(m) = fs::symlink_metadata(&s.target) {
            if !m.is_file() {
                return Err(IoError::write(
                    &s.target,
                    io::Error::other("the path exists and is not a regular file"),
                ));
            }
        }
    }
    // the old files, set aside beside their targets
    let mut aside: Vec<Option<PathBuf>> = Vec::with_capacity(staged.len());
    let restore = |aside: &[Option<PathBuf>], staged: &[Staged]| {
        for (a, s) in aside.iter().zip(staged) {
            if let Some(a) = a {
                let _ = fs::rename(a, &s.target);
            }
        }
    };
    for s in &staged {
        if !s.target.exists() {
            aside.push(None);
            continue;
        }
        let old = s.temp.with_extension("old");
        if let Err(e) = fs::rename(&s.target, &old) {
            restore(&aside, &staged);
            return Err(IoError::write(&s.target, e));
        }
        aside.push(Some(old));
    }
    for k in 0..staged.len() {
        if let Err(e) = fs::rename(&staged[k].temp, &staged[k].target) {
            for s in &staged[..k] {
                let _ = fs::remove_file(&s.target);
            }
            restore(&aside, &staged);
            return Err(IoError::write(&staged[k].target, e));
        }
    }
    for (a, mut s) in aside.into_iter().zip(staged) {
        // in place: nothing for the drop to remove
        s.committed = true;
        drop(s);
        if let Some(a) = a {
            let _ = fs::remove_file(a);
        }
    }
    Ok(())
}
