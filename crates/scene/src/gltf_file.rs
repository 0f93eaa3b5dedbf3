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
//! - the material's `baseColorFactor` (linear) and `baseColorTexture`: an external image is
//!   read by [`crate::texture::load_texture`] (PNG, JPEG, HDR, EXR), an embedded one (a
//!   buffer view or a base64 `data:` URI, PNG or JPEG) decoded by
//!   [`crate::texture::decode_texture`]; the texture is sampled with `TEXCOORD_0` and
//!   mirrorball's repeat-bilinear sampler whatever the file's sampler and texture set say;
//! - the first node (depth first) holding a perspective camera: its position, view direction
//!   (-Z of the node) and up (+Y of the node), `yfov` and aspect ratio.
//!
//! Not read: sparse accessors (an error), skins, morph targets, animations, other material
//! properties and extensions. Accessors are checked against their buffers before reading, so
//! a broken file gives an error, not a panic.
//!
//! Errors name the file and the part: a missing buffer or texture file, an accessor outside
//! its buffer, a triangle index out of range
//! (`model.gltf: mesh 'Box' primitive 0: triangle 1 refers to vertex 9, but the mesh has 3
//! vertices`).

use crate::model::{Model, Part};
use crate::texture::{decode_texture, load_texture};
use crate::{Camera, Material, Mesh, SceneError};
use glam::{Mat4, Vec2, Vec3, Vec4};
use gltf::mesh::Mode;
use mirrorball_core::Image;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Deepest node hierarchy accepted (a deeper one is almost surely a cycle).
const MAX_NODE_DEPTH: usize = 256;

/// Reads a `.gltf` or `.glb` file with its buffers and base colour textures.
pub fn load_gltf(path: &Path) -> Result<Model, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| SceneError::io(path, e))?;
    let gltf = gltf::Gltf::from_slice(&bytes)
        .map_err(|e| SceneError::format(path, format!("not a valid glTF file: {e}")))?;
    let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let buffers = load_buffers(&gltf, path, &base)?;
    let mut loader = Loader {
        path,
        base,
        buffers,
        meshes: HashMap::new(),
        materials: HashMap::new(),
        images: HashMap::new(),
        model: Model::default(),
    };
    let doc = &gltf.document;
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut is_child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            doc.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    for node in roots {
        loader.visit(&node, Mat4::IDENTITY, 0)?;
    }
    Ok(loader.model)
}

/// The data of every buffer: the GLB binary chunk, a base64 `data:` URI or a file beside the
/// glTF file.
fn load_buffers(gltf: &gltf::Gltf, path: &Path, base: &Path) -> Result<Vec<Vec<u8>>, SceneError> {
    let mut out = Vec::new();
    for buffer in gltf.document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                SceneError::format(
                    path,
                    format!(
                        "buffer {} is the GLB binary chunk, but the file has none",
                        buffer.index()
                    ),
                )
            })?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => decode_data_uri(uri)
                .map_err(|m| SceneError::format(path, format!("buffer {}: {m}", buffer.index())))?,
            gltf::buffer::Source::Uri(uri) => {
                let file = base.join(percent_decode(uri));
                std::fs::read(&file).map_err(|e| {
                    SceneError::format(
                        path,
                        format!(
                            "buffer {}: cannot read {}: {e}",
                            buffer.index(),
                            file.display()
                        ),
                    )
                })?
            }
        };
        if data.len() < buffer.length() {
            return Err(SceneError::format(
                path,
                format!(
                    "buffer {} holds {} bytes, but the file says {}",
                    buffer.index(),
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// The state of one load: caches of converted meshes, materials and images.
struct Loader<'p> {
    path: &'p Path,
    base: PathBuf,
    buffers: Vec<Vec<u8>>,
    /// (mesh, primitive) to the converted mesh.
    meshes: HashMap<(usize, usize), Arc<Mesh>>,
    materials: HashMap<Option<usize>, Material>,
    images: HashMap<usize, Arc<Image>>,
    model: Model,
}

impl Loader<'_> {
    fn err(&self, message: String) -> SceneError {
        SceneError::format(self.path, message)
    }

    /// Visits `node` and its children, depth first.
    fn visit(&mut self, node: &gltf::Node, parent: Mat4, depth: usize) -> Result<(), SceneError> {
        if depth >= MAX_NODE_DEPTH {
            return Err(self.err(format!(
                "the node hierarchy is deeper than {MAX_NODE_DEPTH} (a cycle through node {}?)",
                node.index()
            )));
        }
        let transform = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if self.model.camera.is_none() {
            if let Some(cam) = node.camera() {
                if let gltf::camera::Projection::Perspective(p) = cam.projection() {
                    self.model.camera = Some(camera_of(&transform, p.yfov(), p.aspect_ratio()));
                }
            }
        }
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                if !matches!(
                    prim.mode(),
                    Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
                ) {
                    continue;
                }
                let key = (mesh.index(), prim.index());
                let name = match mesh.name() {
                    Some(n) => format!(
                        "{}: mesh '{n}' primitive {}",
                        self.path.display(),
                        prim.index()
                    ),
                    None => format!(
                        "{}: mesh {} primitive {}",
                        self.path.display(),
                        mesh.index(),
                        prim.index()
                    ),
                };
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
        }
        for child in node.children() {
            self.visit(&child, transform, depth + 1)?;
        }
        Ok(())
    }

    /// Checks that an accessor lies inside its buffer view and the view inside its buffer
    /// (before the `gltf` reader does arithmetic on them), that it is not sparse and, when
    /// `float_vec` is given, that it holds `f32` vectors of that many components.
    fn check_accessor(
        &self,
        acc: &gltf::Accessor,
        float_vec: Option<usize>,
        name: &str,
    ) -> Result<(), SceneError> {
        let fail = |message: String| SceneError::Format {
            path: name.into(),
            message: format!("accessor {}: {message}", acc.index()),
        };
        if acc.sparse().is_some() {
            return Err(fail("sparse accessors are not supported".into()));
        }
        if let Some(n) = float_vec {
            if acc.data_type() != gltf::accessor::DataType::F32
                || acc.dimensions().multiplicity() != n
            {
                return Err(fail(format!("expected {n} floats per vertex")));
            }
        }
        let view = acc.view().ok_or_else(|| fail("no buffer view".into()))?;
        let buffer_len = self.buffers.get(view.buffer().index()).map_or(0, Vec::len);
        if view
            .offset()
            .checked_add(view.length())
            .is_none_or(|end| end > buffer_len)
        {
            return Err(fail(format!(
                "buffer view {} runs past the end of buffer {}",
                view.index(),
                view.buffer().index()
            )));
        }
        if acc.count() == 0 {
            return Err(fail("it is empty".into()));
        }
        let size = acc.size();
        let stride = view.stride().unwrap_or(size);
        let end = stride
            .checked_mul(acc.count() - 1)
            .and_then(|s| s.checked_add(acc.offset()))
            .and_then(|s| s.checked_add(size));
        if end.is_none_or(|e| e > view.length()) {
            return Err(fail(format!(
                "{} elements run past the end of buffer view {}",
                acc.count(),
                view.index()
            )));
        }
        Ok(())
    }

    /// Converts one primitive to a validated mesh.
    fn primitive(&self, prim: &gltf::Primitive, name: &str) -> Result<Mesh, SceneError> {
        use gltf::Semantic;
        for (semantic, acc) in prim.attributes() {
            let float_vec = match semantic {
                Semantic::Positions | Semantic::Normals => Some(3),
                _ => None,
            };
            if matches!(
                semantic,
                Semantic::Positions | Semantic::Normals | Semantic::TexCoords(0)
            ) {
                self.check_accessor(&acc, float_vec, name)?;
            }
        }
        if let Some(acc) = prim.indices() {
            self.check_accessor(&acc, None, name)?;
        }
        let unreadable = |what: &str| SceneError::Format {
            path: name.into(),
            message: format!("the {what} cannot be read (missing, or outside its buffer)"),
        };
        let count = prim
            .get(&gltf::Semantic::Positions)
            .map_or(0, |a| a.count());
        if count == 0 {
            return Err(SceneError::NoFaces { name: name.into() });
        }
        let reader = prim.reader(|b| self.buffers.get(b.index()).map(Vec::as_slice));
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| unreadable("positions"))?
            .map(Vec3::from)
            .collect();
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
        Ok(mesh)
    }

    /// The material of a primitive (glTF's default material when it names none).
    fn material(&mut self, m: &gltf::Material) -> Result<Material, SceneError> {
        if let Some(done) = self.materials.get(&m.index()) {
            return Ok(done.clone());
        }
        let pbr = m.pbr_metallic_roughness();
        let base_texture = match pbr.base_color_texture() {
            Some(info) => Some(self.image(&info.texture().source())?),
            None => None,
        };
        let out = Material {
            base_color: Vec4::from(pbr.base_color_factor()),
            base_texture,
            ..Material::default()
        };
        self.materials.insert(m.index(), out.clone());
        Ok(out)
    }

    /// Loads (once) the image behind a texture.
    fn image(&mut self, img: &gltf::Image) -> Result<Arc<Image>, SceneError> {
        if let Some(done) = self.images.get(&img.index()) {
            return Ok(done.clone());
        }
        let embedded = PathBuf::from(format!("{}#image{}", self.path.display(), img.index()));
        let decoded = match img.source() {
            gltf::image::Source::View { view, .. } => {
                let bytes = self
                    .buffers
                    .get(view.buffer().index())
                    .and_then(|b| {
                        let end = view.offset().checked_add(view.length())?;
                        b.get(view.offset()..end)
                    })
                    .ok_or_else(|| SceneError::Texture {
                        path: embedded.clone(),
                        message: format!("buffer view {} runs past its buffer", view.index()),
                    })?;
                decode_texture(bytes, &embedded)?
            }
            gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
                let bytes = decode_data_uri(uri).map_err(|message| SceneError::Texture {
                    path: embedded.clone(),
                    message,
                })?;
                decode_texture(&bytes, &embedded)?
            }
            gltf::image::Source::Uri { uri, .. } => {
                load_texture(&self.base.join(percent_decode(uri)))?
            }
        };
        let decoded = Arc::new(decoded);
        self.images.insert(img.index(), decoded.clone());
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
