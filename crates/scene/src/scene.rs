//! Scenes: objects (a shared mesh, its placement and material), a camera and an optional
//! environment map.
//!
//! A scene comes from a TOML scene file ([`Scene::load`], format in `SCENE_FORMAT.md` and
//! [`crate::scene_file`]) or from a single mesh ([`Scene::from_mesh`]: a built-in name or a
//! model file, with the model's own materials and camera). [`Scene::geometry`] places every
//! object in world space and builds the BVH over all their triangles for ray casting.

use crate::{
    builtin_mesh, load_model, Aabb, Camera, Material, Mesh, Model, SceneError, SceneGeometry,
};
use glam::Mat4;
use std::path::Path;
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

/// The environment map a scene names (read by the caller, through mirrorball-io).
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// The map's file: resolved against the scene file's folder (unless absolute), or a
    /// built-in environment as `builtin:NAME`, kept as written.
    pub path: String,
    /// Its projection or layout, when given (`latlong`, `cross`, ...; as the command line
    /// spells it), else told from the file.
    pub from: Option<String>,
    /// Rotation of the environment in degrees: yaw (about +Y), pitch (about +X), roll (about
    /// +Z).
    pub rotate: [f32; 3],
}

/// A scene: what to draw, from where, in what environment.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The objects.
    pub objects: Vec<Object>,
    /// The camera.
    pub camera: Camera,
    /// The environment map, if the scene names one.
    pub environment: Option<Environment>,
}

impl Scene {
    /// Reads a TOML scene file (see `SCENE_FORMAT.md`).
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::io(path, e))?;
        crate::scene_file::parse(&text, path)
    }

    /// A scene of one mesh: a built-in name (see [`builtin_mesh`]) or a model file (relative
    /// to `base` unless absolute) with its parts, materials and camera. Objects without a
    /// material in the file get `material`. The camera is the file's, else one framing the
    /// mesh ([`Camera::framing`], 40 degrees, 1024 x 1024).
    pub fn from_mesh(spec: &str, base: &Path, material: &Material) -> Result<Scene, SceneError> {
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
                }
            }
            None => load_model(&base.join(spec))?,
        };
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
        let mut scene = Scene {
            objects,
            camera: Camera::default(),
            environment: None,
        };
        scene.camera = match model.camera {
            Some(c) => c,
            None => Camera::framing(&scene.bounds(), 40.0, 1024, 1024),
        };
        Ok(scene)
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

    /// The objects in world space with a BVH over all their triangles (object `k` of a hit is
    /// `objects[k]`). Every mesh is validated first.
    pub fn geometry(&self) -> Result<SceneGeometry, SceneError> {
        for o in &self.objects {
            o.mesh.validate(&o.name)?;
        }
        Ok(SceneGeometry::new(self.world_meshes()))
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
        s.camera.validate("camera").unwrap();
        // The camera looks at the middle of the teapot.
        let to_centre = (s.bounds().center() - s.camera.eye).normalize();
        assert!((to_centre - s.camera.forward()).length() < 1e-5);
        let g = s.geometry().unwrap();
        let hit = g
            .bvh
            .intersect(&s.camera.primary_ray(512.0, 512.0), 0.0, f32::INFINITY);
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
