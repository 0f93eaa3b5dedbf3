//! Models read from files: one or more meshes, each with its placement and material, and the
//! file's camera if it has one.
//!
//! [`load_model`] reads Wavefront OBJ (`.obj`, through `tobj`) and glTF 2.0 (`.gltf` with
//! its buffers and images, or binary `.glb`, through `gltf`); [`load_mesh`] takes a built-in
//! name or a file and gives one merged mesh. See [`crate::obj`] and [`crate::gltf_file`] for
//! what each reads.

use crate::{builtin_mesh, gltf_file, obj, Aabb, Camera, Material, Mesh, SceneError};
use glam::Mat4;
use std::path::Path;
use std::sync::Arc;

/// One mesh of a model, placed in the model's space.
#[derive(Clone, Debug)]
pub struct Part {
    /// Where it came from, for messages: `model.gltf: mesh 'Body' primitive 0`.
    pub name: String,
    /// The mesh, in its own space (shared between parts that instance it).
    pub mesh: Arc<Mesh>,
    /// `model_from_object`: the part's placement (a glTF node's world transform; identity for
    /// OBJ).
    pub transform: Mat4,
    /// The file's material for it, or `None` when the file names none (an OBJ without MTL).
    pub material: Option<Material>,
}

/// The contents of a model file.
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// The meshes, in the file's order (for glTF: the scene's nodes, depth first).
    pub parts: Vec<Part>,
    /// The file's first perspective camera, if any (glTF only; 1024 pixels wide, the height
    /// from the camera's aspect ratio when it gives one, else square).
    pub camera: Option<Camera>,
}

impl Model {
    /// All parts placed by their transforms and merged into one mesh.
    pub fn merged(&self) -> Mesh {
        let mut m = Mesh::default();
        for p in &self.parts {
            if p.transform == Mat4::IDENTITY {
                m.append(&p.mesh);
            } else {
                m.append(&p.mesh.transformed(&p.transform));
            }
        }
        m
    }

    /// The bounds of every part, placed.
    pub fn bounds(&self) -> Aabb {
        self.parts
            .iter()
            .map(|p| p.mesh.bounds().transformed(&p.transform))
            .fold(Aabb::EMPTY, |a, b| a.union(&b))
    }

    /// Number of triangles over all parts.
    pub fn triangle_count(&self) -> usize {
        self.parts.iter().map(|p| p.mesh.triangle_count()).sum()
    }
}

/// The formats [`load_model`] reads, by extension.
pub const MODEL_EXTENSIONS: &str = ".obj, .gltf, .glb";

/// Reads a model file, by its extension (`.obj`, `.gltf` or `.glb`, in any case). Every mesh
/// is validated ([`Mesh::validate`]); meshes without normals get smooth ones.
pub fn load_model(path: &Path) -> Result<Model, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let model = match ext.as_deref() {
        Some("obj") => obj::load_obj(path)?,
        Some("gltf") | Some("glb") => gltf_file::load_gltf(path)?,
        _ => {
            return Err(SceneError::format(
                path,
                format!("not a mesh file this reads (expected {MODEL_EXTENSIONS})"),
            ))
        }
    };
    if model.parts.is_empty() {
        return Err(SceneError::NoFaces {
            name: path.display().to_string(),
        });
    }
    Ok(model)
}

/// A built-in mesh (see [`builtin_mesh`]) or, when `spec` names none, the model file `spec`
/// (relative to `base`, unless absolute) merged into one mesh.
pub fn load_mesh(spec: &str, base: &Path) -> Result<Mesh, SceneError> {
    if let Some(m) = builtin_mesh(spec) {
        return m;
    }
    Ok(load_model(&base.join(spec))?.merged())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_extensions_and_missing_files_are_named() {
        let e = load_model(Path::new("scene/bunny.ply"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "scene/bunny.ply: not a mesh file this reads (expected .obj, .gltf, .glb)"
        );
        let e = load_model(Path::new("no/such/teapot.obj"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("no/such/teapot.obj: "), "{e}");
        let e = load_mesh("nothing.glb", Path::new("dir"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("dir/nothing.glb: "), "{e}");
        assert_eq!(
            load_mesh("cube", Path::new("x")).unwrap().triangle_count(),
            12
        );
    }
}
