//! Models read from files: one or more meshes, each with its placement and material, and the
//! file's camera if it has one.
//!
//! [`load_model`] reads Wavefront OBJ (`.obj`, through `tobj`) and glTF 2.0 (`.gltf` with
//! its buffers and images, or binary `.glb`, through `gltf`); [`load_mesh`] takes a built-in
//! name or a file and gives one merged mesh. See [`crate::obj`] and [`crate::gltf_file`] for
//! what each reads.

use crate::gltf_file::GltfFile;
use crate::load::LoadContext;
use crate::obj::ObjFile;
use crate::{
    builtin_mesh, builtin_triangles, Aabb, Camera, LoadOptions, Material, Mesh, SceneError,
};
use glam::Mat4;
use std::path::{Path, PathBuf};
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
    /// Every file read for it, in the order read: the model file, then its buffers, material
    /// libraries and textures.
    pub inputs: Vec<PathBuf>,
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

/// A model file checked and counted, not yet read (see [`open_model`]).
pub(crate) enum OpenModel {
    Gltf(Box<GltfFile>),
    Obj(ObjFile),
}

/// Checks the model file `path` (by its extension) and counts its triangles, reading
/// nothing it refers to.
pub(crate) fn open_model(path: &Path, opts: &LoadOptions) -> Result<OpenModel, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("obj") => ObjFile::open(path, opts).map(OpenModel::Obj),
        Some("gltf") | Some("glb") => {
            GltfFile::open(path, opts).map(|g| OpenModel::Gltf(Box::new(g)))
        }
        _ => Err(SceneError::format(
            path,
            format!("not a mesh file this reads (expected {MODEL_EXTENSIONS})"),
        )),
    }
}

impl OpenModel {
    /// The triangles the model makes, every instance counted.
    pub(crate) fn triangles(&self) -> u64 {
        match self {
            OpenModel::Gltf(g) => g.triangles,
            OpenModel::Obj(o) => o.triangles,
        }
    }

    /// Reads the model; a model without a single part is an error.
    pub(crate) fn read(self, path: &Path, ctx: &mut LoadContext) -> Result<Model, SceneError> {
        let model = match self {
            OpenModel::Gltf(g) => g.read(ctx)?,
            OpenModel::Obj(o) => o.read(ctx)?,
        };
        if model.parts.is_empty() {
            return Err(SceneError::NoFaces {
                name: path.display().to_string(),
            });
        }
        Ok(model)
    }
}

/// Reads a model file, by its extension (`.obj`, `.gltf` or `.glb`, in any case), within the
/// default [`LoadOptions`]. Every mesh is validated ([`Mesh::validate`]); meshes without
/// normals get smooth ones.
pub fn load_model(path: &Path) -> Result<Model, SceneError> {
    load_model_with(path, &LoadOptions::default())
}

/// [`load_model`] within `opts`: a model that would make more than `opts.max_triangles`
/// triangles is refused before its data is read, and the files it refers to must lie in its
/// folder unless `opts.allow_outside_paths`.
pub fn load_model_with(path: &Path, opts: &LoadOptions) -> Result<Model, SceneError> {
    let open = open_model(path, opts)?;
    check_triangles(&path.display().to_string(), open.triangles(), opts)?;
    open.read(path, &mut LoadContext::new(opts))
}

/// The most bytes one triangle takes while a scene is built and rendered: the loaded mesh and
/// its world-space copy (vertices and indices), the BVH's nodes, leaf triangles and ids, and
/// the builder's bounds and centroids. Measured at 248 for a sphere (half a vertex a
/// triangle); a mesh with three vertices of its own a triangle holds 160 more.
pub(crate) const BUILD_BYTES_PER_TRIANGLE: u64 = 416;

/// Refuses more than `limit` triangles for `name`, and triangles whose meshes and BVH would not
/// fit in the process's memory budget.
pub(crate) fn check_triangle_limit(
    name: &str,
    triangles: u64,
    limit: u64,
) -> Result<(), SceneError> {
    if triangles > limit {
        return Err(SceneError::TooManyTriangles {
            name: name.to_string(),
            triangles,
            limit,
        });
    }
    let what = format!("building its {triangles} triangles");
    let bytes = mirrorball_core::memory::texel_bytes(triangles, BUILD_BYTES_PER_TRIANGLE);
    mirrorball_core::memory::reserve(&what, bytes).map_err(|source| SceneError::Memory {
        name: name.to_string(),
        source,
    })
}

/// Refuses more than `opts.max_triangles` triangles for `name` (see [`check_triangle_limit`]).
pub(crate) fn check_triangles(
    name: &str,
    triangles: u64,
    opts: &LoadOptions,
) -> Result<(), SceneError> {
    check_triangle_limit(name, triangles, opts.max_triangles)
}

/// A built-in mesh (see [`builtin_mesh`]) or, when `spec` names none, the model file `spec`
/// (relative to `base`, unless absolute) merged into one mesh, within the default
/// [`LoadOptions`].
pub fn load_mesh(spec: &str, base: &Path) -> Result<Mesh, SceneError> {
    let opts = LoadOptions::default();
    if let Some(n) = builtin_triangles(spec) {
        check_triangles(spec, n?, &opts)?;
    }
    if let Some(m) = builtin_mesh(spec) {
        return m;
    }
    Ok(load_model_with(&base.join(spec), &opts)?.merged())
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
