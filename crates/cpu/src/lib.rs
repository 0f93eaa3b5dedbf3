//! mirrorball-cpu: the CPU renderer.
//!
//! Reflective objects drawn as the lecture on environment mapping describes: a ray from the eye
//! finds the surface, the eye vector is reflected about the normal, `r = e - 2 n (n . e)`, and the
//! reflection is looked up in an environment map: a sphere map in eye space (GL_SPHERE_MAP's
//! formula), a cube map in world space, the source map directly, or a matcap by the eye-space
//! normal, per pixel or per vertex; or, as the reference, traced for real with inter-object and
//! self reflection. The reflection is mixed with the surface's colour as the lecture's shaders do
//! (`mirrorball_scene::Material::shade`).
//!
//! Every render reads a [`mirrorball_scene::RenderScene`] (world-space meshes, materials, the
//! camera and the placed environment), as the GPU renderer does:
//!
//! ```
//! use mirrorball_cpu::{render, RenderOptions};
//! use mirrorball_scene::{Mapping, Overrides, Scene};
//! let scene = Scene::open("sphere:16")?.resolve(&Overrides {
//!     size: Some((32, 24)),
//!     env: Some("builtin:smooth".into()),
//!     ..Overrides::default()
//! })?;
//! let opts = RenderOptions { mapping: Mapping::Cube, cube_size: 32, ..RenderOptions::default() };
//! let done = render(&scene, &opts, &|_| {})?;
//! assert_eq!((done.image.width(), done.image.height()), (32, 24));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod error;
mod options;
mod render;
pub mod sampler;
mod surface;

pub use error::RenderError;
pub use options::{Background, RenderOptions, MAX_DEPTH};
pub use render::{local_probe_maps, probe, render, LocalProbeMaps, ProbeSpec, Rendered};
