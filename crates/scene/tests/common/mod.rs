//! Builders of the hostile files the scene tests write: a small glTF document to break in
//! every way, its buffer and image bytes, and a check that an error names the file.
#![allow(dead_code)]

use mirrorball_scene::{load_model, SceneError};
use std::path::{Path, PathBuf};

pub fn write(dir: &Path, name: &str, data: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, data).unwrap();
    p
}

pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            s.push(if k <= c.len() {
                A[(n >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    s
}

/// One triangle: three float positions (36 bytes), three u16 indices and two bytes of
/// padding (44 bytes in all).
pub fn triangle_bytes() -> Vec<u8> {
    let mut b = Vec::new();
    for c in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        b.extend_from_slice(&c.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b
}

/// A 4 x 2 PNG (a lat-long environment or a texture).
pub fn png() -> Vec<u8> {
    let mut out = Vec::new();
    image::RgbImage::from_pixel(4, 2, image::Rgb([200, 100, 50]))
        .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

/// The parts of a glTF document; the default draws one triangle from an embedded buffer.
pub struct Doc {
    pub scenes: String,
    pub nodes: String,
    pub meshes: String,
    pub accessors: String,
    pub views: String,
    pub buffers: String,
    /// Further top-level members (`"images": [...], ...`), with a leading comma.
    pub extra: String,
}

impl Default for Doc {
    fn default() -> Self {
        let b = triangle_bytes();
        Doc {
            scenes: r#"[{"nodes": [0]}]"#.into(),
            nodes: r#"[{"mesh": 0}]"#.into(),
            meshes: r#"[{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}]"#.into(),
            accessors: r#"[
                {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]},
                {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]"#
                .into(),
            views: r#"[{"buffer": 0, "byteLength": 36},
                       {"buffer": 0, "byteOffset": 36, "byteLength": 6}]"#
                .into(),
            buffers: format!(
                r#"[{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}]"#,
                b.len(),
                base64(&b)
            ),
            extra: String::new(),
        }
    }
}

impl Doc {
    pub fn json(&self) -> String {
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": {}, "nodes": {},
                "meshes": {}, "accessors": {}, "bufferViews": {}, "buffers": {}{}}}"#,
            self.scenes,
            self.nodes,
            self.meshes,
            self.accessors,
            self.views,
            self.buffers,
            self.extra
        )
    }

    /// The same document with its buffer in the file `uri` (relative to the model).
    pub fn with_buffer_file(mut self, uri: &str, len: usize) -> Doc {
        self.buffers = format!(r#"[{{"byteLength": {len}, "uri": "{uri}"}}]"#);
        self
    }

    /// The same document with a base colour texture from the image JSON `image`.
    pub fn with_image(mut self, image: &str) -> Doc {
        self.meshes = r#"[{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1,
                                           "material": 0}]}]"#
            .into();
        self.extra = format!(
            r#", "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
                "textures": [{{"source": 0}}], "images": [{image}]"#
        );
        self
    }
}

/// Loads `doc` as `name` in `dir` and returns the error's message, which must name the file.
pub fn gltf_error(dir: &Path, name: &str, doc: &Doc) -> (SceneError, String) {
    let path = write(dir, name, doc.json());
    let e = load_model(&path).expect_err(name);
    let m = e.to_string();
    assert!(
        m.contains(&path.display().to_string()),
        "{name}: the message should name the file: {m}"
    );
    (e, m)
}
