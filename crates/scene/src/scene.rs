//! Scenes: objects (a shared mesh, its placement and material), a camera and an optional
//! environment map.
//!
//! A scene comes from a TOML scene file ([`Scene::load`], format in `SCENE_FORMAT.md` and
//! [`crate::scene_file`]) or from a single mesh ([`Scene::from_mesh`]: a built-in name or a
//! model file, with the model's own materials and camera). [`Scene::resolve`] makes it ready
//! to render ([`crate::RenderScene`]).

use crate::files::read_regular;
use crate::model::check_triangles;
use crate::{
    builtin_mesh, builtin_triangles, load_model_with, Aabb, Camera, LoadOptions, Material, Mesh,
    Model, SceneError, MAX_TEXT_BYTES,
};
use glam::Mat4;
use mirrorball_io::Layout;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One object of a scene.
#[derive(Clone, Debug)]
pub struct Object {
    /// Its name, for messages (the scene file's `name`, or the mesh and its part).
    pub name: String,
    /// Its mesh, in object space (shared between objects that use the same mesh).
    pub mesh: Arc<Mesh>,
    /// `world_from_object`.
    pub transform: Mat4,
    /// How it is shaded.
    pub material: Material,
}

/// The environment map a scene names (read when the scene is resolved).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneEnvironment {
    /// The map's file: resolved against the scene file's folder (unless absolute), or a
    /// built-in environment as `builtin:NAME`, kept as written.
    pub path: String,
    /// Its layout, when the scene names one; else told from the file's shape.
    pub from: Option<Layout>,
    /// Rotation of the environment in degrees: yaw (about +Y), pitch (about +X), roll (about
    /// +Z).
    pub rotate: [f32; 3],
    /// The tool whose orientation the file has (lat-long centre, cube faces); `None`: what
    /// the file's header names, else mirrorball's.
    pub convention: Option<mirrorball_core::Convention>,
}

/// A scene: what to draw, from where, in what environment.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Where it came from, for messages: the scene or model file, or the built-in mesh.
    pub source: String,
    /// The objects.
    pub objects: Vec<Object>,
    /// The camera the files give; `None` frames the objects ([`Scene::resolve`]).
    pub camera: Option<Camera>,
    /// The image size the scene file gives (a TOML scene's `[camera]`, 1024 x 1024 by
    /// default); `None` for model files and built-in meshes.
    pub image_size: Option<(u32, u32)>,
    /// The environment map, if the scene names one.
    pub environment: Option<SceneEnvironment>,
    /// Every file read to make the scene, in the order read, each once: the scene file, the
    /// model files, their buffers, material libraries and images, and the textures the scene
    /// file names (as given, joined to the folder they are relative to). The environment is
    /// read by [`Scene::resolve`] and listed in [`crate::RenderScene::inputs`].
    pub inputs: Vec<PathBuf>,
    /// The local probes of a scene file's `[[probe]]` entries.
    pub probes: Vec<crate::LocalProbe>,
}

impl Scene {
    /// Reads a TOML scene file (see `SCENE_FORMAT.md`) within the default [`LoadOptions`].
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Scene::load_with(path, &LoadOptions::default())
    }

    /// Reads a TOML scene file within `opts`: at most [`MAX_TEXT_BYTES`] of it, and a scene
    /// that would make more than `opts.max_triangles` triangles is refused before any object
    /// is built.
    pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
        let bytes = read_regular(path, MAX_TEXT_BYTES, "a scene file may hold")?;
        let text = String::from_utf8(bytes)
            .map_err(|_| SceneError::format(path, "the scene file is not UTF-8 text"))?;
        crate::scene_file::parse_with(&text, path, opts)
    }

    /// A scene from `spec`: a TOML scene file (`.toml`), a model file or a built-in mesh
    /// name (see [`Scene::from_mesh`], relative to the working folder), within the default
    /// [`LoadOptions`].
    pub fn open(spec: &str) -> Result<Scene, SceneError> {
        Scene::open_with(spec, &LoadOptions::default())
    }

    /// [`Scene::open`] within `opts`.
    pub fn open_with(spec: &str, opts: &LoadOptions) -> Result<Scene, SceneError> {
        if spec.to_ascii_lowercase().ends_with(".toml") {
            Scene::load_with(Path::new(spec), opts)
        } else {
            Scene::from_mesh_with(spec, Path::new("."), &Material::default(), opts)
        }
    }

    /// A scene of one mesh: a built-in name (see [`builtin_mesh`]) or a model file (relative
    /// to `base` unless absolute) with its parts, materials and camera. Objects without a
    /// material in the file get `material`. Within the default [`LoadOptions`].
    pub fn from_mesh(spec: &str, base: &Path, material: &Material) -> Result<Scene, SceneError> {
        Scene::from_mesh_with(spec, base, material, &LoadOptions::default())
    }

    /// [`Scene::from_mesh`] within `opts`.
    pub fn from_mesh_with(
        spec: &str,
        base: &Path,
        material: &Material,
        opts: &LoadOptions,
    ) -> Result<Scene, SceneError> {
        if let Some(triangles) = builtin_triangles(spec) {
            check_triangles(spec, triangles?, opts)?;
        }
        let model = match builtin_mesh(spec) {
            Some(mesh) => {
                let mesh = mesh?;
                mesh.validate(spec)?;
                Model {
                    parts: vec![crate::Part {
                        name: spec.to_string(),
                        mesh: Arc::new(mesh),
                        transform: Mat4::IDENTITY,
                        material: None,
                    }],
                    camera: None,
                    inputs: Vec::new(),
                }
            }
            None => load_model_with(&base.join(spec), opts)?,
        };
        let inputs = model.inputs;
        let objects: Vec<Object> = model
            .parts
            .into_iter()
            .map(|p| Object {
                name: p.name,
                mesh: p.mesh,
                transform: p.transform,
                material: p.material.unwrap_or_else(|| material.clone()),
            })
            .collect();
        Ok(Scene {
            source: spec.to_string(),
            objects,
            camera: model.camera,
            image_size: None,
            environment: None,
            inputs,
            probes: Vec::new(),
        })
    }

    /// The world-space bounds of every object.
    pub fn bounds(&self) -> Aabb {
        self.objects
            .iter()
            .map(|o| o.mesh.bounds().transformed(&o.transform))
            .fold(Aabb::EMPTY, |a, b| a.union(&b))
    }

    /// Number of triangles over all objects.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangle_count()).sum()
    }

    /// Every object's mesh in world space, in object order.
    pub fn world_meshes(&self) -> Vec<Mesh> {
        self.objects
            .iter()
            .map(|o| {
                if o.transform == Mat4::IDENTITY {
                    (*o.mesh).clone()
                } else {
                    o.mesh.transformed(&o.transform)
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_builtin_mesh_makes_a_framed_scene() {
        let s = Scene::from_mesh("teapot:4", Path::new("."), &Material::default()).unwrap();
        assert_eq!(s.objects.len(), 1);
        assert_eq!(s.triangle_count(), 32 * 2 * 16);
        assert!(
            s.camera.is_none(),
            "a built-in mesh has no camera of its own"
        );
        let r = s.resolve(&crate::Overrides::default()).unwrap();
        // The camera looks at the middle of the teapot, 1024 x 768 by default.
        assert_eq!((r.camera.width, r.camera.height), (1024, 768));
        let to_centre = (r.bounds().center() - r.camera.eye).normalize();
        assert!((to_centre - r.camera.forward()).length() < 1e-5);
        let hit = r.intersect(&r.camera.primary_ray(512.0, 384.0), 0.0);
        assert!(hit.is_some(), "the centre pixel sees the teapot");
        assert!(Scene::from_mesh("sphere:0", Path::new("."), &Material::default()).is_err());
    }

    #[test]
    fn world_meshes_apply_the_transforms() {
        let mut s = Scene::from_mesh("cube", Path::new("."), &Material::default()).unwrap();
        s.objects[0].transform = Mat4::from_translation(Vec3::new(0.0, 3.0, 0.0));
        let b = s.bounds();
        assert_eq!(b.min, Vec3::new(-1.0, 2.0, -1.0));
        assert_eq!(s.world_meshes()[0].bounds(), b);
    }
}
