//! mirrorball-scene: what the renderers draw.
//!
//! - [`Mesh`]: indexed triangles with unit vertex normals and optional texture coordinates;
//!   validation with messages that name the mesh and the bad triangle or vertex, smooth
//!   area-weighted normals, transforms (normals by the inverse transpose), bounds ([`Aabb`]).
//! - Built-in meshes ([`builtin_mesh`]): `sphere[:N]`, `torus[:N]`, `cube`, `plane` and
//!   `teapot[:N]`, the Utah teapot tessellated from Newell's 32 Bezier patches with analytic
//!   normals ([`teapot`]).
//! - Model files ([`load_model`], [`load_mesh`]): Wavefront OBJ with MTL colours and textures
//!   ([`obj`]) and glTF 2.0 / GLB with node transforms, base colour factors and textures,
//!   and cameras ([`gltf_file`]).
//! - [`Camera`]: a pinhole camera with a vertical field of view, its view
//!   (`eye_from_world`) and projection matrices and its primary rays ([`PrimaryRays`]).
//! - [`Material`] and [`Blend`]: the lecture notes' ways to combine a base colour with the
//!   environment's reflection (`env`, `add:K`, `mix:K`, `multiply`), with a bilinear,
//!   repeating base colour texture ([`texture`]).
//! - [`Scene`]: objects, a camera and an environment, from a TOML scene file
//!   (`SCENE_FORMAT.md`, [`scene_file`]) or from one mesh; [`Scene::resolve`] applies
//!   [`Overrides`] and makes the [`RenderScene`] every renderer draws: world-space meshes and
//!   their BVH, materials, the camera and the placed environment. Loading is bounded
//!   ([`LoadOptions`]: a triangle limit counted before anything is built, regular files only,
//!   a model's references inside its folder) and lists every file it reads
//!   ([`Scene::inputs`], [`RenderScene::inputs`]).
//! - [`Mapping`]: how a renderer looks reflections up (the lecture's mappings and ray tracing).
//! - [`Bvh`]: a binned-SAH bounding volume hierarchy, 4 wide, for closest-hit and occlusion
//!   rays ([`Hit`], [`Ray`]); [`SceneGeometry`] holds a scene in world space with its BVH and
//!   interpolates normals and texture coordinates at a hit ([`Surface`]).
//!
//! A built-in mesh resolved into the scene every renderer takes, its camera framing it:
//!
//! ```
//! use mirrorball_scene::{Overrides, Scene};
//! let scene = Scene::open("teapot")?.resolve(&Overrides {
//!     size: Some((64, 48)),
//!     env: Some("builtin:grid".into()),
//!     ..Overrides::default()
//! })?;
//! assert_eq!((scene.len(), scene.camera.width), (1, 64));
//! let centre = scene.camera.primary_ray(32.0, 24.0);
//! assert!(scene.intersect(&centre, 0.0).is_some(), "the teapot fills the middle");
//! # Ok::<(), mirrorball_scene::SceneError>(())
//! ```
//!
//! Conventions: world space is right-handed with +Y up; a camera with no rotation looks down
//! -Z with +X to its right. Triangles wind counter-clockwise seen from the front. Texture
//! coordinates have `v = 0` at the top row of the image (as glTF). Colours are linear light.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod aabb;
mod bvh;
mod bvh_build;
mod camera;
mod closure;
mod error;
mod files;
mod geometry;
mod gltf_check;
pub mod gltf_file;
mod guard;
mod lighting;
mod load;
pub mod local_probe;
mod mapping;
mod material;
mod mesh;
mod model;
pub mod obj;
pub mod primitives;
mod probe_file;
mod probe_maps;
pub mod ray;
mod render_scene;
mod scene;
pub mod scene_file;
pub mod teapot;
mod teapot_data;
pub mod texture;

pub use aabb::Aabb;
pub use bvh::{Bvh, Triangle, MAX_TRIANGLES};
pub use bvh_build::MAX_LEAF;
pub use camera::{Camera, PrimaryRays};
pub use closure::Closure;
pub use error::SceneError;
pub use geometry::{SceneGeometry, Surface};
pub use load::{
    LoadOptions, DEFAULT_MAX_TRIANGLES, MAX_IMAGE_SIDE, MAX_TEXTURE_TEXELS_TOTAL, MAX_TEXT_BYTES,
    MODEL_BYTES_PER_TRIANGLE,
};
pub use local_probe::{LocalProbe, Proxy};
pub use mapping::Mapping;
pub use material::{Blend, Material, ADD_DEFAULT, MIX_DEFAULT};
pub use mesh::{Mesh, MAX_COORDINATE};
pub use model::{load_mesh, load_model, load_model_with, Model, Part, MODEL_EXTENSIONS};
pub use primitives::{builtin_mesh, builtin_triangles};
pub use probe_maps::ProbeFile;
pub use ray::{Hit, Ray};
pub use render_scene::{
    builtin_map, load_environment, Overrides, RenderObject, RenderScene, DEFAULT_ENVIRONMENT,
    DEFAULT_IMAGE_SIZE, FRAMING_FOV,
};
pub use scene::{Object, Scene, SceneEnvironment};
