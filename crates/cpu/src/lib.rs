//! mirrorball-cpu: the CPU renderer.
//!
//! Reflective objects drawn as the lecture on environment mapping describes: a ray from the eye
//! finds the surface, the eye vector is reflected about the normal, `r = e - 2 n (n . e)`, and the
//! reflection is looked up in an environment map: a sphere map in eye space (GL_SPHERE_MAP's
//! formula), a cube map in world space, the source map directly, or a matcap by the eye-space
//! normal, per pixel or per vertex; or, as the reference, traced for real with inter-object and
//! self reflection. The reflection is mixed with the surface's colour as the lecture's shaders do
//! (`mirrorball_scene::Material::shade`).

#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod environment;
mod error;
mod geometry;
mod options;
mod render;
pub mod sampler;

pub use environment::Environment;
pub use error::RenderError;
pub use geometry::{Geometry, Object, SurfacePoint};
pub use options::{Background, Mapping, RenderOptions};
pub use render::{probe, render, ProbeSpec, Rendered};
