//! What a load may read and make, and what it has read.
//!
//! A load (a scene file with its models, or one model file) is bounded before anything large
//! is made:
//! - the triangles: every built-in mesh is counted from its parameters and every model from
//!   its accessors or face lines before it is built or read, each instance of a shared mesh
//!   counted, against [`LoadOptions::max_triangles`] ([`DEFAULT_MAX_TRIANGLES`] by default);
//! - the bytes of model files and of their buffers (64 bytes per triangle of the limit, so
//!   512 MiB by default, and never less than 64 MiB), and of scene files and material
//!   libraries ([`MAX_TEXT_BYTES`]);
//! - the texels of base colour textures: at most [`crate::texture::MAX_TEXTURE_TEXELS`]
//!   each and [`MAX_TEXTURE_TEXELS_TOTAL`] together;
//! - files a model refers to must lie in the model's folder unless
//!   [`LoadOptions::allow_outside_paths`] (see [`crate::files`]).
//!
//! Every file read is recorded, in the order read, for [`crate::Scene::inputs`].

use crate::files::record;
use crate::texture::{self, MAX_TEXTURE_TEXELS};
use crate::SceneError;
use mirrorball_core::Image;
use mirrorball_io::IoError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The default limit on the triangles a scene may make: 2^23, 8.4 million (a render of that
/// many takes about 2.2 GB, most of it the BVH and the world-space meshes).
pub const DEFAULT_MAX_TRIANGLES: u64 = 1 << 23;
/// The bytes a model file (or its buffers together) may hold per triangle of the limit.
pub const MODEL_BYTES_PER_TRIANGLE: u64 = 64;
/// The bytes a model file may hold however low the triangle limit.
const MIN_MODEL_BYTES: u64 = 64 << 20;
/// The largest scene file or OBJ material library read (16 MiB).
pub const MAX_TEXT_BYTES: u64 = 16 << 20;
/// The most texels the base colour textures of one load may hold together (2^28, four
/// textures of the largest size).
pub const MAX_TEXTURE_TEXELS_TOTAL: u64 = 1 << 28;
/// The largest image side a scene may ask for, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// What loading a scene or model may do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadOptions {
    /// The most triangles the scene may make, over every object and every instance.
    pub max_triangles: u64,
    /// Read the files a model refers to even when they lie outside the model's folder.
    pub allow_outside_paths: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            max_triangles: DEFAULT_MAX_TRIANGLES,
            allow_outside_paths: false,
        }
    }
}

impl LoadOptions {
    /// The most bytes a model file, or its buffers together, may hold: 64 per triangle of
    /// the limit, and at least 64 MiB.
    pub fn max_model_bytes(&self) -> u64 {
        self.max_triangles
            .saturating_mul(MODEL_BYTES_PER_TRIANGLE)
            .max(MIN_MODEL_BYTES)
    }
}

/// The state of one load: its options, the files read so far and the textures (read once
/// each).
pub(crate) struct LoadContext {
    pub opts: LoadOptions,
    pub inputs: Vec<PathBuf>,
    textures: HashMap<PathBuf, Arc<Image>>,
    /// Texels read so far, and the most allowed together.
    texels: u64,
    texel_total: u64,
}

impl LoadContext {
    pub fn new(opts: &LoadOptions) -> Self {
        LoadContext {
            opts: *opts,
            inputs: Vec::new(),
            textures: HashMap::new(),
            texels: 0,
            texel_total: MAX_TEXTURE_TEXELS_TOTAL,
        }
    }

    /// Records that `path` is read.
    pub fn record(&mut self, path: &Path) {
        record(&mut self.inputs, path);
    }

    /// The texture file `path`, read once per load and counted against the texel limits.
    pub fn texture(&mut self, path: &Path) -> Result<Arc<Image>, SceneError> {
        if let Some(t) = self.textures.get(path) {
            return Ok(t.clone());
        }
        let limit = self.texel_limit();
        let image = texture::load_texture_within(path, limit).map_err(|e| self.too_many(e))?;
        self.record(path);
        let image = self.count(image);
        self.textures.insert(path.to_path_buf(), image.clone());
        Ok(image)
    }

    /// Decodes an image held in a model, counted against the texel limits.
    pub fn decode_texture(&mut self, bytes: &[u8], name: &Path) -> Result<Arc<Image>, SceneError> {
        let limit = self.texel_limit();
        let image =
            texture::decode_texture_within(bytes, name, limit).map_err(|e| self.too_many(e))?;
        Ok(self.count(image))
    }

    fn texel_limit(&self) -> u64 {
        MAX_TEXTURE_TEXELS.min(self.texel_total.saturating_sub(self.texels))
    }

    fn count(&mut self, image: Image) -> Arc<Image> {
        self.texels += image.width() as u64 * image.height() as u64;
        Arc::new(image)
    }

    /// A texture refused for the total limit says so (the per-texture limit speaks for
    /// itself).
    fn too_many(&self, e: SceneError) -> SceneError {
        let total_bound = self.texel_limit() < MAX_TEXTURE_TEXELS;
        match e {
            SceneError::Image(IoError::TooLarge {
                path,
                width,
                height,
                ..
            }) if total_bound => SceneError::Texture {
                path,
                message: format!(
                    "its {width}x{height} texels would take the textures read with it past \
                     {} texels together ({} read before it)",
                    self.texel_total, self.texels
                ),
            },
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_share_a_texel_budget() {
        let dir = tempfile::tempdir().unwrap();
        let png = |name: &str| {
            let p = dir.path().join(name);
            image::RgbImage::from_pixel(4, 2, image::Rgb([1, 2, 3]))
                .save(&p)
                .unwrap();
            p
        };
        let (a, b) = (png("a.png"), png("b.png"));
        let mut ctx = LoadContext::new(&LoadOptions::default());
        ctx.texel_total = 12;
        let first = ctx.texture(&a).unwrap();
        assert!(Arc::ptr_eq(&first, &ctx.texture(&a).unwrap()), "read once");
        let e = ctx.texture(&b).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "texture {}: its 4x2 texels would take the textures read with it past 12 \
                 texels together (8 read before it)",
                b.display()
            )
        );
    }
}
