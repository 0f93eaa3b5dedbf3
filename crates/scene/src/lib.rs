//! mirrorball-scene (work in progress)
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod aabb;
mod bvh;
mod bvh_build;
mod camera;
mod error;
mod geometry;
pub mod gltf_file;
mod material;
mod mesh;
mod model;
pub mod obj;
pub mod primitives;
pub mod ray;
mod scene;
pub mod scene_file;
pub mod teapot;
mod teapot_data;
pub mod texture;

pub use aabb::Aabb;
pub use bvh::{Bvh, Triangle, MAX_TRIANGLES};
pub use bvh_build::MAX_LEAF;
pub use camera::{Camera, PrimaryRays};
pub use error::SceneError;
pub use geometry::{SceneGeometry, Surface};
pub use material::{Blend, Material, ADD_DEFAULT, MIX_DEFAULT};
pub use mesh::Mesh;
pub use model::{load_mesh, load_model, Model, Part, MODEL_EXTENSIONS};
pub use primitives::builtin_mesh;
pub use ray::{Hit, Ray};
pub use scene::{Environment, Object, Scene};
