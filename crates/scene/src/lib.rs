//! mirrorball-scene (work in progress)
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod aabb;
mod error;
mod mesh;
pub mod primitives;
pub mod teapot;
mod teapot_data;

pub use aabb::Aabb;
pub use error::SceneError;
pub use mesh::Mesh;
pub use primitives::builtin_mesh;
