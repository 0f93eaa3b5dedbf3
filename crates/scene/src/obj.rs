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
//!
//! Hostile files: before `tobj` parses the file, it is read once in a stream to count its
//! faces' triangles (each face of `n` corners makes `n - 2`) and its vertex lines, and to
//! refuse lines longer than [`MAX_LINE`]; too many triangles (or more corners or vertex lines
//! than three per triangle of the limit) are refused before anything is built. The material library and the textures must be regular
//! files inside the OBJ file's folder (unless the load allows outside paths), the library at
//! most [`crate::MAX_TEXT_BYTES`] long. `tobj` runs under a guard that turns a panic into an
//! error naming the file.

use crate::files::{folder_of, read_prefix, record, reference, regular_len, texture_reference};
use crate::guard::guarded;
use crate::load::{LoadContext, MAX_TEXT_BYTES};
use crate::model::{Model, Part};
use crate::{LoadOptions, Material, Mesh, SceneError};
use glam::{Vec2, Vec3, Vec4};
use std::cell::RefCell;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The longest line read, in bytes.
pub const MAX_LINE: usize = 1 << 20;

/// Reads an OBJ file (and its MTL library, when there is one) within the default
/// [`LoadOptions`].
pub fn load_obj(path: &Path) -> Result<Model, SceneError> {
    load_obj_with(path, &LoadOptions::default())
}

/// Reads an OBJ file within `opts`: more triangles than `opts.max_triangles` are refused
/// before the file is parsed.
pub fn load_obj_with(path: &Path, opts: &LoadOptions) -> Result<Model, SceneError> {
    let file = ObjFile::open(path, opts)?;
    crate::model::check_triangles(&path.display().to_string(), file.triangles, opts)?;
    file.read(&mut LoadContext::new(opts))
}

/// What [`count_obj`] finds in an OBJ file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct ObjCounts {
    /// Triangles its faces make.
    pub triangles: u64,
    /// Face corners.
    pub corners: u64,
    /// `v`, `vt` and `vn` lines.
    pub vertices: [u64; 3],
}

/// Counts the triangles, corners and vertex lines of the OBJ text `reader` gives, reading it
/// in a stream; a line longer than [`MAX_LINE`] bytes is an error (its number, from 1).
pub(crate) fn count_obj(reader: impl Read) -> Result<ObjCounts, String> {
    let mut reader = BufReader::new(reader);
    let mut counts = ObjCounts::default();
    let mut line = Vec::new();
    for number in 1u64.. {
        line.clear();
        let n = (&mut reader)
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut line)
            .map_err(|e| e.to_string())?;
        if n == 0 {
            break;
        }
        if line.len() > MAX_LINE {
            return Err(format!("line {number} is longer than {MAX_LINE} bytes"));
        }
        let mut words = line
            .split(|c| c.is_ascii_whitespace())
            .filter(|w| !w.is_empty());
        match words.next() {
            Some(b"v") => counts.vertices[0] += 1,
            Some(b"vt") => counts.vertices[1] += 1,
            Some(b"vn") => counts.vertices[2] += 1,
            Some(b"f") => {
                let corners = words.count() as u64;
                counts.corners += corners;
                counts.triangles += corners.saturating_sub(2);
            }
            _ => {}
        }
    }
    Ok(counts)
}

/// An OBJ file counted, not yet parsed.
pub(crate) struct ObjFile {
    path: PathBuf,
    /// The triangles its faces make.
    pub triangles: u64,
}

impl ObjFile {
    /// Checks that `path` is a regular file of at most twice [`LoadOptions::max_model_bytes`]
    /// (text is larger than glTF's binary data) and counts it: more
    /// corners or vertex lines than three per triangle of the limit are refused here.
    pub(crate) fn open(path: &Path, opts: &LoadOptions) -> Result<ObjFile, SceneError> {
        let len = regular_len(path).map_err(|r| r.error(path))?;
        let limit = opts.max_model_bytes().saturating_mul(2);
        if len > limit {
            return Err(SceneError::format(
                path,
                format!(
                    "the file holds {len} bytes, more than the {limit} bytes an OBJ file may hold"
                ),
            ));
        }
        let file = std::fs::File::open(path).map_err(|e| SceneError::io(path, e))?;
        let counts = count_obj(file.take(len)).map_err(|m| SceneError::format(path, m))?;
        let most = opts.max_triangles.saturating_mul(3);
        let too_many = |n: u64, what: &str| {
            SceneError::format(
                path,
                format!(
                    "the file has {n} {what}, more than three per triangle of the limit of {}",
                    opts.max_triangles
                ),
            )
        };
        if counts.corners > most {
            return Err(too_many(counts.corners, "face corners"));
        }
        for (n, what) in
            counts
                .vertices
                .into_iter()
                .zip(["vertex positions", "texture coordinates", "normals"])
        {
            if n > most {
                return Err(too_many(n, what));
            }
        }
        Ok(ObjFile {
            path: path.to_path_buf(),
            triangles: counts.triangles,
        })
    }

    /// Parses the file, its material library and textures.
    pub(crate) fn read(self, ctx: &mut LoadContext) -> Result<Model, SceneError> {
        let path = self.path.as_path();
        let folder = folder_of(path);
        let mut inputs = vec![path.to_path_buf()];
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
        };
        let refused: RefCell<Option<SceneError>> = RefCell::new(None);
        let libraries: RefCell<Vec<PathBuf>> = RefCell::new(Vec::new());
        let allow = ctx.opts.allow_outside_paths;
        let load_library = |name: &Path| -> tobj::MTLLoadResult {
            let fail = Err(tobj::LoadError::OpenFileFailed);
            let name = name.to_string_lossy();
            if let Err(crate::files::Refusal::Io(e)) = regular_len(&folder.join(&*name)) {
                if e.kind() == std::io::ErrorKind::NotFound {
                    return fail; // a missing library leaves the objects without materials
                }
            }
            let bytes = reference(path, &folder, "material library", &name, allow).and_then(|r| {
                if r.len > MAX_TEXT_BYTES {
                    return Err(SceneError::format(
                        path,
                        format!(
                            "material library {} holds {} bytes, more than the {MAX_TEXT_BYTES} \
                             bytes a material library may hold",
                            r.path.display(),
                            r.len
                        ),
                    ));
                }
                libraries.borrow_mut().push(r.path.clone());
                read_prefix(&r.path, r.len).map_err(|e| SceneError::io(&r.path, e))
            });
            match bytes {
                Ok(b) => tobj::load_mtl_buf(&mut b.as_slice()),
                Err(e) => {
                    refused.borrow_mut().get_or_insert(e);
                    fail
                }
            }
        };
        let len = regular_len(path).map_err(|r| r.error(path))?;
        let (models, materials) = guarded(path, "OBJ", || {
            let file = std::fs::File::open(path).map_err(|e| SceneError::io(path, e))?;
            tobj::load_obj_buf(&mut BufReader::new(file.take(len)), &options, load_library)
                .map_err(|e| SceneError::format(path, format!("cannot read the OBJ file: {e}")))
        })?;
        if let Some(e) = refused.into_inner() {
            return Err(e);
        }
        for l in libraries.into_inner() {
            record(&mut inputs, &l);
        }
        let materials = materials.unwrap_or_default();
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
                Some(mat) => Some(material_of(mat, path, &folder, ctx, &mut inputs)?),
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
            inputs,
        })
    }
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

/// An MTL material: `Kd`, `d`, `map_Kd`, and `Pm` and `Pr` of the PBR extension.
fn material_of(
    mat: &tobj::Material,
    path: &Path,
    folder: &Path,
    ctx: &mut LoadContext,
    inputs: &mut Vec<PathBuf>,
) -> Result<Material, SceneError> {
    let kd = mat.diffuse.unwrap_or([1.0; 3]);
    let alpha = mat.dissolve.unwrap_or(1.0);
    let base_texture = match mat.diffuse_texture.as_deref().map(str::trim) {
        Some(file) if !file.is_empty() => {
            let what = format!("material '{}' texture", mat.name);
            let allow = ctx.opts.allow_outside_paths;
            let r = texture_reference(path, folder, &what, file, allow)?;
            let t = ctx.texture(&r.path)?;
            record(inputs, &r.path);
            Some(t)
        }
        _ => None,
    };
    let mut out = Material {
        base_color: Vec4::new(kd[0], kd[1], kd[2], alpha),
        base_texture,
        ..Material::default()
    };
    // the PBR extension of MTL: Pm metallic, Pr roughness
    for (key, field) in [("Pm", &mut out.metallic), ("Pr", &mut out.roughness)] {
        if let Some(v) = mat.unknown_param.get(key) {
            *field = v.trim().parse::<f32>().unwrap_or(f32::NAN);
        }
    }
    out.check_factors().map_err(|message| SceneError::Invalid {
        context: format!("{}: material '{}'", path.display(), mat.name),
        message,
    })?;
    Ok(out)
}
