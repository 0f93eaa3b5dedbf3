//! Wavefront OBJ files, through `tobj`.
//!
//! Faces are triangulated (as fans) and every vertex gets a single index (positions, normals
//! and texture coordinates duplicated where a face corner combines them differently); points
//! and lines are skipped. Each OBJ object or group becomes one [`Part`] with the identity
//! transform. Texture coordinates are flipped to glTF's convention (`v = 1 - v_obj`: OBJ's
//! `v = 0` is the bottom of the image, mirrorball's the top). Objects without normals get smooth
//! area-weighted ones.
//!
//! Materials: when the file's MTL library loads, an object's material takes `Kd` as its
//! linear base colour, `d` as alpha and `map_Kd` (relative to the OBJ file's folder) as its
//! base texture; a missing texture file is an error that names it. A missing or broken MTL
//! library is not an error: the objects then have no material (the scene's or the default
//! applies).

use crate::model::{Model, Part};
use crate::texture::load_texture;
use crate::{Material, Mesh, SceneError};
use glam::{Vec2, Vec3, Vec4};
use mirrorball_core::Image;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Reads an OBJ file (and its MTL library, when there is one).
pub fn load_obj(path: &Path) -> Result<Model, SceneError> {
    std::fs::metadata(path).map_err(|e| SceneError::io(path, e))?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, materials) = tobj::load_obj(path, &options)
        .map_err(|e| SceneError::format(path, format!("cannot read the OBJ file: {e}")))?;
    let materials = materials.unwrap_or_default();
    let base = path.parent().unwrap_or(Path::new(""));
    let mut textures: HashMap<PathBuf, Arc<Image>> = HashMap::new();
    let mut parts = Vec::with_capacity(models.len());
    for (k, model) in models.iter().enumerate() {
        let m = &model.mesh;
        if m.indices.is_empty() {
            continue;
        }
        let name = if model.name.is_empty() || model.name == "unnamed_object" {
            format!("{}: object {k}", path.display())
        } else {
            format!("{}: object '{}'", path.display(), model.name)
        };
        let mesh = mesh_of(m, &name)?;
        let material = match m.material_id.and_then(|i| materials.get(i)) {
            Some(mat) => Some(material_of(mat, base, &mut textures)?),
            None => None,
        };
        parts.push(Part {
            name,
            mesh: Arc::new(mesh),
            transform: glam::Mat4::IDENTITY,
            material,
        });
    }
    Ok(Model {
        parts,
        camera: None,
    })
}

/// Converts one of tobj's single-index meshes, validating it.
fn mesh_of(m: &tobj::Mesh, name: &str) -> Result<Mesh, SceneError> {
    let positions: Vec<Vec3> = m
        .positions
        .chunks_exact(3)
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect();
    let n = positions.len();
    if !m.indices.len().is_multiple_of(3) {
        return Err(SceneError::Format {
            path: name.into(),
            message: format!(
                "{} indices is not a whole number of triangles",
                m.indices.len()
            ),
        });
    }
    let indices: Vec<[u32; 3]> = m
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    let uvs: Vec<Vec2> = if m.texcoords.len() == 2 * n {
        m.texcoords
            .chunks_exact(2)
            .map(|t| Vec2::new(t[0], 1.0 - t[1]))
            .collect()
    } else {
        Vec::new()
    };
    let mut mesh = Mesh {
        positions,
        normals: Vec::new(),
        uvs,
        indices,
    };
    if m.normals.len() == 3 * n {
        mesh.normals = m
            .normals
            .chunks_exact(3)
            .map(|v| Vec3::new(v[0], v[1], v[2]).normalize_or_zero())
            .collect();
        if mesh.normals.contains(&Vec3::ZERO) {
            mesh.compute_smooth_normals();
        }
    } else {
        mesh.compute_smooth_normals();
    }
    mesh.validate(name)?;
    Ok(mesh)
}

/// An MTL material: `Kd`, `d` and `map_Kd`.
fn material_of(
    mat: &tobj::Material,
    base: &Path,
    textures: &mut HashMap<PathBuf, Arc<Image>>,
) -> Result<Material, SceneError> {
    let kd = mat.diffuse.unwrap_or([1.0; 3]);
    let alpha = mat.dissolve.unwrap_or(1.0);
    let base_texture = match mat.diffuse_texture.as_deref().map(str::trim) {
        Some(file) if !file.is_empty() => {
            let p = base.join(file);
            match textures.get(&p) {
                Some(t) => Some(t.clone()),
                None => {
                    let t = Arc::new(load_texture(&p)?);
                    textures.insert(p, t.clone());
                    Some(t)
                }
            }
        }
        _ => None,
    };
    Ok(Material {
        base_color: Vec4::new(kd[0], kd[1], kd[2], alpha),
        base_texture,
        ..Material::default()
    })
}
