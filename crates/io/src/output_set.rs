//! Many output files written as one: each to a temporary file first, then all renamed into
//! place, or none (a failure removes the new files and leaves the old ones).

use crate::ktx2;
use crate::write::{checked_texture_bytes, commit_all, stage_image, Staged};
use crate::{IoError, WriteOptions};
use mirrorball_core::Image;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Files staged beside their targets, committed together by [`OutputSet::commit`]; dropped
/// uncommitted, they are removed.
#[derive(Default)]
pub struct OutputSet {
    staged: Vec<Staged>,
    paths: Vec<PathBuf>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Refuses a path already in the set (two outputs of one command naming the same file).
    fn claim(&mut self, path: &Path) -> Result<(), IoError> {
        if self.paths.iter().any(|p| p == path) {
            return Err(IoError::usage(
                path,
                "is named by two outputs of the same command",
            ));
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| IoError::write(path, e))?;
        }
        self.paths.push(path.to_path_buf());
        Ok(())
    }

    /// Stages `img` in the format `path`'s extension names (creating its folder).
    pub fn image(&mut self, img: &Image, path: &Path, opts: &WriteOptions) -> Result<(), IoError> {
        self.claim(path)?;
        self.staged
            .push(stage_image(img.view(), path, opts, &|_| {})?);
        Ok(())
    }

    /// Stages `bytes` as the file `path` (creating its folder).
    pub fn bytes(&mut self, bytes: &[u8], path: &Path) -> Result<(), IoError> {
        self.claim(path)?;
        let staged = Staged::new(path, |out| {
            out.write_all(bytes).map_err(|e| IoError::write(path, e))
        })?;
        self.staged.push(staged);
        Ok(())
    }

    /// Stages `tex` in the texture container `path`'s extension names (.ktx2, .ktx, .dds);
    /// refused when a value is not finite or over what its texel format holds.
    pub fn texture(&mut self, tex: &ktx2::Texture, path: &Path) -> Result<(), IoError> {
        let format = crate::format_from_path(path)?;
        if !format.is_texture() {
            return Err(IoError::usage(
                path,
                "a texture with every level is written to .ktx2, .ktx or .dds",
            ));
        }
        self.bytes(&checked_texture_bytes(tex, format, false, path)?, path)
    }

    /// An environment map in `layout`: six faces for [`crate::Layout::Faces`] and a `{face}`
    /// pattern, else one image at `path` (named with its layout, as `write_env` names it).
    pub fn env(
        &mut self,
        map: &mirrorball_core::EnvMap,
        path: &str,
        layout: crate::Layout,
        opts: &WriteOptions,
    ) -> Result<(), IoError> {
        if layout == crate::Layout::Faces {
            let faces = crate::read::expand_faces(path).ok_or_else(|| {
                IoError::usage(Path::new(path), "six cube faces need a {face} pattern")
            })?;
            for (k, p) in faces.iter().enumerate() {
                self.image(&map.face(0, k as u8), p, opts)?;
            }
            return Ok(());
        }
        let named = WriteOptions {
            layout: Some(layout),
            ..*opts
        };
        self.image(&crate::env_to_image(map, layout), Path::new(path), &named)
    }

    /// The paths staged so far, in order.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }

    /// Renames every staged file into place, all or none; returns the paths written.
    pub fn commit(self) -> Result<Vec<PathBuf>, IoError> {
        commit_all(self.staged)?;
        Ok(self.paths)
    }
}
