//! Errors of the CPU renderer.

use mirrorball_core::NotAMatcap;
use mirrorball_scene::Mapping;
use thiserror::Error;

/// Something that stops a render.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The scene has nothing to draw, a mesh is broken or the camera is degenerate.
    #[error(transparent)]
    Scene(#[from] mirrorball_scene::SceneError),
    /// No samples per pixel were asked for.
    #[error("a render takes at least one sample per pixel")]
    ZeroSpp,
    /// Per-vertex interpolation was asked of ray tracing.
    #[error("per-vertex reflections interpolate environment lookups; ray tracing has none")]
    PerVertexRaytrace,
    /// Probes from the objects' centres with a mapping that reads no cube map.
    #[error("probes from the objects' centres are cube maps; {mapping} mapping reads none")]
    ProbesNeedCube {
        /// The mapping asked for.
        mapping: Mapping,
    },
    /// A map the render makes would be empty or over the texel limit.
    #[error("{0}")]
    Size(#[from] mirrorball_core::SizeError),
    /// More reflection bounces than [`crate::MAX_DEPTH`].
    #[error(
        "{depth} reflection bounces asked for; at most {} are traced",
        crate::MAX_DEPTH
    )]
    TooDeep {
        /// The bounces asked for.
        depth: u32,
    },
    /// Matcap mapping with an environment that is not a matcap image.
    #[error("{0}")]
    NotAMatcap(#[from] NotAMatcap),
}
