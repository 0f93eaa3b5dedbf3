//! Errors of the CPU renderer.

use thiserror::Error;

/// Something that stops a render.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The scene has nothing to draw or a mesh is broken.
    #[error(transparent)]
    Scene(#[from] mirrorball_scene::SceneError),
    /// An option does not fit the scene or the environment.
    #[error("{0}")]
    Options(String),
}
