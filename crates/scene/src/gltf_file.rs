//! glTF 2.0 files (`.gltf` with external or embedded buffers and images, and binary `.glb`),
//! through the `gltf` crate.
//!
//! What is read:
//! - the default scene (or the first; or, for a file without scenes, every root node), its
//!   node hierarchy depth first, each node's transform composed with its parents'
//!   (`model_from_node = parent * local`);
//! - each mesh primitive drawn as triangles (`TRIANGLES`, `TRIANGLE_STRIP`, `TRIANGLE_FAN`;
//!   points and lines are skipped): `POSITION`, `NORMAL` (smooth normals are computed when
//!   absent), `TEXCOORD_0` and the indices (sequential when absent), as one [`Part`] per
//!   primitive and node; a mesh used by several nodes is shared;
//! - the material's `baseColorFactor` (linear), `baseColorTexture`, `metallicFactor`,
//!   `roughnessFactor` (each from 0 to 1, else an error) and `metallicRoughnessTexture` (its
//!   stored values: the sRGB curve the image is read through is undone): an external image is
//!   read by [`crate::texture::load_texture`] (PNG, JPEG, HDR, EXR), an embedded one (a
//!   buffer view or a base64 `data:` URI, PNG or JPEG) decoded by
//!   [`crate::texture::decode_texture`]; the texture is sampled with `TEXCOORD_0` and
//!   mirrorball's repeat-bilinear sampler whatever the file's sampler and texture set say;
//! - the first node (depth first) holding a perspective camera: its position, view direction
//!   (-Z of the node) and up (+Y of the node), `yfov` and aspect ratio.
//!
//! Not read: sparse accessors (an error), skins, morph targets, animations, other material
//! properties and extensions.
//!
//! Hostile files: the document is checked before anything in it is followed (`gltf_check.rs`:
//! indices in range, views inside buffers and accessors inside views, component types, a
//! node hierarchy that is a tree: a node reached twice is an error), the triangles it makes
//! are counted from its accessors before any is read, and the `gltf` crate's calls run under
//! a guard that turns a panic into an error naming the file (`guard.rs`). Buffers and images in files must be
//! regular files inside the model's folder (unless the load allows outside paths); a buffer
//! file must hold at least its `byteLength`, and no more than that is read.
//!
//! Errors name the file and the part: a missing buffer or texture file, an accessor outside
//! its buffer view, a triangle index out of range
//! (`model.gltf: mesh 'Box' primitive 0: triangle 1 refers to vertex 9, but the mesh has 3
//! vertices`).

use crate::files::{folder_of, read_prefix, read_regular, record, reference, texture_reference};
use crate::gltf_check::{check_document, is_drawn, primitive_name, primitive_triangles, walk};
use crate::guard::guarded;
use crate::load::LoadContext;
use crate::model::{Model, Part};
use crate::{Camera, LoadOptions, Material, Mesh, SceneError};
use glam::{Mat4, Vec2, Vec3, Vec4};
use gltf::json::validation::Validate;
use gltf::mesh::Mode;
use mirrorball_core::Image;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Reads a `.gltf` or `.glb` file with its buffers and base colour textures, within the
/// default [`LoadOptions`].
pub fn load_gltf(path: &Path) -> Result<Model, SceneError> {
    load_gltf_with(path, &LoadOptions::default())
}

/// Reads a `.gltf` or `.glb` file within `opts`: more triangles than `opts.max_triangles`
/// (every node's instance counted) are refused before any buffer is read.
pub fn load_gltf_with(path: &Path, opts: &LoadOptions) -> Result<Model, SceneError> {
    let file = GltfFile::open(path, opts)?;
    crate::model::check_triangles(&path.display().to_string(), file.triangles, opts)?;
    file.read(&mut LoadContext::new(opts))
}

/// A glTF file parsed and checked, its node hierarchy walked and its triangles counted;
/// nothing outside the file itself read yet.
pub(crate) struct GltfFile {
    path: PathBuf,
    gltf: gltf::Gltf,
    /// The nodes drawn, depth first, with their transforms.
    nodes: Vec<(usize, Mat4)>,
    /// The triangles the file makes, every node's instance of a mesh counted.
    pub triangles: u64,
}

impl GltfFile {
    /// Reads and checks the file (see the module docs).
    pub(crate) fn open(path: &Path, opts: &LoadOptions) -> Result<GltfFile, SceneError> {
        let limit = opts.max_model_bytes();
        let bytes = read_regular(path, limit, "a model may hold")?;
        let invalid = |e: String| SceneError::format(path, format!("not a valid glTF file: {e}"));
        let gltf = guarded(path, "glTF", || {
            gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| invalid(e.to_string()))
        })?;
        drop(bytes);
        let root = gltf.document.as_json();
        check_document(root).map_err(|m| SceneError::format(path, m))?;
        guarded(path, "glTF", || {
            let mut first = None;
            root.validate(root, gltf::json::Path::new, &mut |at, error| {
                first.get_or_insert_with(|| format!("{}: {error}", at()));
            });
            first.map_or(Ok(()), |e| Err(invalid(e)))
        })?;
        let declared = root
            .buffers
            .iter()
            .fold(0u64, |sum, b| sum.saturating_add(b.byte_length.0));
        if declared > limit {
            return Err(SceneError::format(
                path,
                format!("its buffers declare {declared} bytes, more than the {limit} bytes a model may hold"),
            ));
        }
        let nodes = guarded(path, "glTF", || {
            walk(&gltf.document).map_err(|m| SceneError::format(path, m))
        })?;
        let triangles = nodes
            .iter()
            .filter_map(|&(n, _)| root.nodes[n].mesh)
            .flat_map(|m| &root.meshes[m.value()].primitives)
            .fold(0u64, |sum, p| {
                sum.saturating_add(primitive_triangles(root, p))
            });
        Ok(GltfFile {
            path: path.to_path_buf(),
            gltf,
            nodes,
            triangles,
        })
    }

    /// Reads the buffers, meshes, materials and images.
    pub(crate) fn read(self, ctx: &mut LoadContext) -> Result<Model, SceneError> {
        let path = self.path.as_path();
        let folder = folder_of(path);
        let mut inputs = vec![path.to_path_buf()];
        let buffers = load_buffers(&self.gltf, path, &folder, ctx, &mut inputs)?;
        guarded(path, "glTF", || {
            let mut loader = Loader {
                path,
                folder,
                buffers,
                doc: &self.gltf.document,
                nodes: self.gltf.document.nodes().collect(),
                meshes: HashMap::new(),
                materials: HashMap::new(),
                images: HashMap::new(),
                model: Model::default(),
                ctx,
                inputs: &mut inputs,
            };
            for &(n, transform) in &self.nodes {
                loader.visit(n, transform)?;
            }
            Ok(loader.model)
        })
        .map(|mut model| {
            model.inputs = inputs;
            model
        })
    }
}

/// The data of every buffer: the GLB binary chunk, a base64 `data:` URI or a file in the
/// glTF file's folder (read up to the buffer's length).
fn load_buffers(
    gltf: &gltf::Gltf,
    path: &Path,
    folder: &Path,
    ctx: &LoadContext,
    inputs: &mut Vec<PathBuf>,
) -> Result<Vec<Vec<u8>>, SceneError> {
    let mut out = Vec::new();
    for (i, buffer) in gltf.document.as_json().buffers.iter().enumerate() {
        let length = buffer.byte_length.0;
        let short = |holds: u64| {
            SceneError::format(
                path,
                format!("buffer {i} holds {holds} bytes, but the file says {length}"),
            )
        };
        let data = match buffer.uri.as_deref() {
            // only the first buffer may be the binary chunk (glTF 2.0, 5.10): one copy of it
            None if i > 0 => {
                return Err(SceneError::format(
                    path,
                    format!("buffer {i} has no uri; only buffer 0 may be the GLB binary chunk"),
                ))
            }
            None => gltf.blob.clone().ok_or_else(|| {
                SceneError::format(
                    path,
                    format!("buffer {i} is the GLB binary chunk, but the file has none"),
                )
            })?,
            Some(uri) if uri.starts_with("data:") => decode_data_uri(uri)
                .map_err(|m| SceneError::format(path, format!("buffer {i}: {m}")))?,
            Some(uri) => {
                let what = format!("buffer {i}");
                let r = reference(
                    path,
                    folder,
                    &what,
                    &percent_decode(uri),
                    ctx.opts.allow_outside_paths,
                )?;
                if r.len < length {
                    return Err(SceneError::format(
                        path,
                        format!(
                            "buffer {i}: {} holds {} bytes, but the file says {length}",
                            r.path.display(),
                            r.len
                        ),
                    ));
                }
                let data = read_prefix(&r.path, length).map_err(|e| {
                    SceneError::format(
                        path,
                        format!("buffer {i}: cannot read {}: {e}", r.path.display()),
                    )
                })?;
                record(inputs, &r.path);
                data
            }
        };
        if (data.len() as u64) < length {
            return Err(short(data.len() as u64));
        }
        out.push(data);
    }
    Ok(out)
}

/// The state of one load: caches of converted meshes, materials and images.
struct Loader<'a> {
    path: &'a Path,
    folder: PathBuf,
    buffers: Vec<Vec<u8>>,
    doc: &'a gltf::Document,
    nodes: Vec<gltf::Node<'a>>,
    /// (mesh, primitive) to the converted mesh.
    meshes: HashMap<(usize, usize), Arc<Mesh>>,
    materials: HashMap<Option<usize>, Material>,
    images: HashMap<usize, Arc<Image>>,
    model: Model,
    ctx: &'a mut LoadContext,
    inputs: &'a mut Vec<PathBuf>,
}

impl Loader<'_> {
    /// Adds node `n` (placed by `transform`): its camera, when it is the first, and its
    /// mesh's primitives.
    fn visit(&mut self, n: usize, transform: Mat4) -> Result<(), SceneError> {
        let node = self.nodes[n].clone();
        if self.model.camera.is_none() {
            if let Some(cam) = node.camera() {
                if let gltf::camera::Projection::Perspective(p) = cam.projection() {
                    let camera = camera_of(&transform, p.yfov(), p.aspect_ratio());
                    camera.validate(&format!("{}: node {n}'s camera", self.path.display()))?;
                    self.model.camera = Some(camera);
                }
            }
        }
        let Some(mesh) = node.mesh() else {
            return Ok(());
        };
        let root = self.doc.as_json();
        for prim in mesh.primitives() {
            if !is_drawn(&root.meshes[mesh.index()].primitives[prim.index()]) {
                continue;
            }
            let key = (mesh.index(), prim.index());
            let name = format!(
                "{}: {}",
                self.path.display(),
                primitive_name(root, mesh.index(), prim.index())
            );
            let converted = match self.meshes.get(&key) {
                Some(m) => m.clone(),
                None => {
                    let m = Arc::new(self.primitive(&prim, &name)?);
                    self.meshes.insert(key, m.clone());
                    m
                }
            };
            let material = self.material(&prim.material())?;
            self.model.parts.push(Part {
                name,
                mesh: converted,
                transform,
                material: Some(material),
            });
        }
        Ok(())
    }

    /// Converts one primitive (its accessors checked by [`check_document`]) to a validated
    /// mesh without unused vertices.
    fn primitive(&self, prim: &gltf::Primitive, name: &str) -> Result<Mesh, SceneError> {
        let unreadable = |what: &str| SceneError::Format {
            path: name.into(),
            message: format!("the {what} cannot be read (missing, or outside its buffer)"),
        };
        let reader = prim.reader(|b| self.buffers.get(b.index()).map(Vec::as_slice));
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| unreadable("positions"))?
            .map(Vec3::from)
            .collect();
        if positions.is_empty() {
            return Err(SceneError::NoFaces { name: name.into() });
        }
        let normals: Vec<Vec3> = match reader.read_normals() {
            Some(it) => it.map(|n| Vec3::from(n).normalize_or_zero()).collect(),
            None if prim.get(&gltf::Semantic::Normals).is_some() => {
                return Err(unreadable("normals"))
            }
            None => Vec::new(),
        };
        let uvs: Vec<Vec2> = match reader.read_tex_coords(0) {
            Some(it) => it.into_f32().map(Vec2::from).collect(),
            None if prim.get(&gltf::Semantic::TexCoords(0)).is_some() => {
                return Err(unreadable("texture coordinates"))
            }
            None => Vec::new(),
        };
        let flat: Vec<u32> = match prim.indices() {
            Some(_) => reader
                .read_indices()
                .ok_or_else(|| unreadable("indices"))?
                .into_u32()
                .collect(),
            None => (0..positions.len() as u32).collect(),
        };
        let indices = triangles(prim.mode(), &flat).map_err(|message| SceneError::Format {
            path: name.into(),
            message,
        })?;
        let mut mesh = Mesh {
            positions,
            normals,
            uvs,
            indices,
        };
        if mesh.normals.is_empty() || mesh.normals.contains(&Vec3::ZERO) {
            mesh.compute_smooth_normals();
        }
        mesh.validate(name)?;
        mesh.drop_unused_vertices();
        Ok(mesh)
    }

    /// The material of a primitive (glTF's default material when it names none).
    fn material(&mut self, m: &gltf::Material) -> Result<Material, SceneError> {
        if let Some(done) = self.materials.get(&m.index()) {
            return Ok(done.clone());
        }
        let pbr = m.pbr_metallic_roughness();
        let base_texture = match pbr.base_color_texture() {
            Some(info) => Some(self.image(info.texture().source().index())?),
            None => None,
        };
        let metallic_roughness_texture = match pbr.metallic_roughness_texture() {
            Some(info) => {
                let image = self.image(info.texture().source().index())?;
                // glTF's images are PNG or JPEG, read through the sRGB curve
                Some(Arc::new(crate::texture::as_data(&image, false)))
            }
            None => None,
        };
        let out = Material {
            base_color: Vec4::from(pbr.base_color_factor()),
            base_texture,
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            metallic_roughness_texture,
            ..Material::default()
        };
        out.check_factors().map_err(|message| SceneError::Invalid {
            context: format!(
                "{}: materials[{}].pbrMetallicRoughness",
                self.path.display(),
                m.index().map_or("default".to_string(), |i| i.to_string())
            ),
            message,
        })?;
        self.materials.insert(m.index(), out.clone());
        Ok(out)
    }

    /// Loads (once) image `index`: from a buffer view, a `data:` URI or a file in the model's
    /// folder.
    fn image(&mut self, index: usize) -> Result<Arc<Image>, SceneError> {
        if let Some(done) = self.images.get(&index) {
            return Ok(done.clone());
        }
        let json = &self.doc.as_json().images[index];
        let embedded = PathBuf::from(format!("{}#image{index}", self.path.display()));
        let decoded = match (json.buffer_view, json.uri.as_deref()) {
            (Some(v), _) => {
                let view = &self.doc.as_json().buffer_views[v.value()];
                let start = view.byte_offset.map_or(0, |o| o.0);
                let bytes = usize::try_from(start)
                    .ok()
                    .zip(usize::try_from(start + view.byte_length.0).ok())
                    .and_then(|(s, e)| self.buffers.get(view.buffer.value())?.get(s..e))
                    .ok_or_else(|| SceneError::Texture {
                        path: embedded.clone(),
                        message: format!("buffer view {} runs past its buffer", v.value()),
                    })?;
                self.ctx.decode_texture(bytes, &embedded)?
            }
            (None, Some(uri)) if uri.starts_with("data:") => {
                let bytes = decode_data_uri(uri).map_err(|message| SceneError::Texture {
                    path: embedded.clone(),
                    message,
                })?;
                self.ctx.decode_texture(&bytes, &embedded)?
            }
            (None, Some(uri)) => {
                let what = format!("image {index}");
                let allow = self.ctx.opts.allow_outside_paths;
                let r =
                    texture_reference(self.path, &self.folder, &what, &percent_decode(uri), allow)?;
                let t = self.ctx.texture(&r.path)?;
                record(self.inputs, &r.path);
                t
            }
            (None, None) => {
                return Err(SceneError::Texture {
                    path: embedded,
                    message: "the image has neither a uri nor a buffer view".into(),
                })
            }
        };
        self.images.insert(index, decoded.clone());
        Ok(decoded)
    }
}

/// The camera at a node with transform `m`: eye at the node's origin, looking down its -Z
/// with its +Y up.
fn camera_of(m: &Mat4, yfov: f32, aspect: Option<f32>) -> Camera {
    let eye = m.transform_point3(Vec3::ZERO);
    let forward = m.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let up = m.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    let width = 1024;
    let height = match aspect {
        Some(a) if a.is_finite() && a > 0.0 => ((width as f32 / a).round() as u32).clamp(1, 16384),
        _ => width,
    };
    Camera {
        eye,
        target: eye + forward,
        up,
        fov_y_deg: yfov.to_degrees(),
        width,
        height,
    }
}

/// Triangles from a primitive's index list.
fn triangles(mode: Mode, idx: &[u32]) -> Result<Vec<[u32; 3]>, String> {
    match mode {
        Mode::Triangles => {
            if !idx.len().is_multiple_of(3) {
                return Err(format!(
                    "{} indices is not a whole number of triangles",
                    idx.len()
                ));
            }
            Ok(idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect())
        }
        // Every other strip triangle is flipped to keep the winding.
        Mode::TriangleStrip => Ok((2..idx.len())
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect()),
        Mode::TriangleFan => Ok((2..idx.len())
            .map(|i| [idx[0], idx[i - 1], idx[i]])
            .collect()),
        _ => Ok(Vec::new()),
    }
}

/// `%XX` escapes of a relative URI decoded (an invalid escape is kept as it is).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The bytes of a `data:[<media type>];base64,<data>` URI.
fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let rest = uri.strip_prefix("data:").ok_or("not a data URI")?;
    let (head, data) = rest
        .split_once(',')
        .ok_or("a data URI without ',' before its data")?;
    if !head.ends_with(";base64") {
        return Err("only base64 data URIs are supported".into());
    }
    base64_decode(data).ok_or_else(|| "the data URI is not valid base64".into())
}

/// Standard base64 (RFC 4648, `+` and `/`, `=` padding optional; ASCII whitespace ignored).
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    let mut ended = false;
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' => {
                ended = true;
                continue;
            }
            b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => return None,
        };
        if ended {
            return None;
        }
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_known_values() {
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode("TQ==").unwrap(), b"M");
        assert_eq!(base64_decode("").unwrap(), b"");
        assert!(base64_decode("TW!u").is_none());
        assert!(base64_decode("TQ==TQ").is_none());
        assert_eq!(
            decode_data_uri("data:application/octet-stream;base64,AAEC").unwrap(),
            vec![0, 1, 2]
        );
        assert!(decode_data_uri("data:text/plain,hello").is_err());
    }

    #[test]
    fn uris_are_percent_decoded() {
        assert_eq!(percent_decode("my%20tex.png"), "my tex.png");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("a%zzb"), "a%zzb");
    }

    #[test]
    fn strips_and_fans_keep_the_winding() {
        let s = triangles(Mode::TriangleStrip, &[0, 1, 2, 3]).unwrap();
        assert_eq!(s, vec![[0, 1, 2], [2, 1, 3]]);
        let f = triangles(Mode::TriangleFan, &[0, 1, 2, 3]).unwrap();
        assert_eq!(f, vec![[0, 1, 2], [0, 2, 3]]);
        assert!(triangles(Mode::Triangles, &[0, 1]).is_err());
    }
}
