//! OBJ and glTF loading from small files written to a temporary folder.

mod common;

use common::{base64, write};
use glam::{Mat4, Vec2, Vec3, Vec4};
use mirrorball_scene::{load_mesh, load_model, SceneError};

/// A 2 x 1 PNG: red and blue (sRGB 255 -> linear 1).
fn png() -> Vec<u8> {
    let mut out = Vec::new();
    image::RgbaImage::from_raw(2, 1, vec![255, 0, 0, 255, 0, 0, 255, 255])
        .unwrap()
        .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

const CUBE_OBJ: &str = "\
mtllib box.mtl
o tri
v 0 0 -1
v 1 0 -1
v 0 1 -1
f 1 2 3
o box
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl red
f 4/1 5/2 6/3 7/4
";

#[test]
fn obj_loads_objects_materials_and_textures() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "wood.png", png());
    write(
        dir.path(),
        "box.mtl",
        "newmtl red\nKd 0.8 0.1 0.1\nd 0.5\nmap_Kd wood.png\n",
    );
    let obj = write(dir.path(), "box.obj", CUBE_OBJ);
    let model = load_model(&obj).unwrap();
    assert_eq!(model.parts.len(), 2);
    let quad = &model.parts[1];
    assert_eq!(quad.mesh.triangle_count(), 2, "the quad is triangulated");
    assert!(quad.name.ends_with("object 'box'"), "{}", quad.name);
    // No normals in the file: smooth ones, facing +Z for the quad.
    for n in &quad.mesh.normals {
        assert!((*n - Vec3::Z).length() < 1e-6);
    }
    // v is flipped: OBJ's (0, 0) is the bottom-left of the image, mirrorball's (0, 1).
    let k = quad
        .mesh
        .positions
        .iter()
        .position(|p| *p == Vec3::new(-1.0, -1.0, 1.0))
        .unwrap();
    assert_eq!(quad.mesh.uvs[k], Vec2::new(0.0, 1.0));
    let mat = quad.material.as_ref().unwrap();
    assert_eq!(mat.base_color, Vec4::new(0.8, 0.1, 0.1, 0.5));
    let tex = mat.base_texture.as_ref().unwrap();
    assert_eq!((tex.width(), tex.height()), (2, 1));
    assert_eq!(tex.get(0, 0), Vec4::new(1.0, 0.0, 0.0, 1.0));
    // The first object has no material and no uvs.
    assert!(model.parts[0].material.is_none());
    assert!(model.parts[0].mesh.uvs.is_empty());
    // Merged: 3 + 4 vertices; the texture coordinates are filled in for the triangle.
    let merged = load_mesh("box.obj", dir.path()).unwrap();
    assert_eq!(merged.triangle_count(), 3);
    assert_eq!(merged.uvs.len(), merged.vertex_count());
    merged.validate("box.obj").unwrap();
}

#[test]
fn obj_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // A missing texture file is named.
    write(
        dir.path(),
        "box.mtl",
        "newmtl red\nKd 1 1 1\nmap_Kd missing.png\n",
    );
    let obj = write(dir.path(), "box.obj", CUBE_OBJ);
    let e = load_model(&obj).unwrap_err().to_string();
    assert!(
        e.starts_with("texture ") && e.contains("missing.png") && e.contains("does not exist"),
        "{e}"
    );
    // Broken face indices.
    let bad = write(
        dir.path(),
        "bad.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    );
    let e = load_model(&bad).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: ", bad.display())) && e.contains("out of bounds"),
        "{e}"
    );
    // No faces at all.
    let empty = write(dir.path(), "empty.obj", "v 0 0 0\n");
    let e = load_model(&empty).unwrap_err().to_string();
    assert_eq!(e, format!("{}: the mesh has no faces", empty.display()));
    // NaN positions name the vertex.
    let nan = write(
        dir.path(),
        "nan.obj",
        "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    match load_model(&nan) {
        Err(SceneError::NonFinite { vertex, .. }) => assert_eq!(vertex, 1),
        Err(e) => assert!(e.to_string().contains("nan.obj"), "{e}"),
        Ok(_) => panic!("a NaN position loaded"),
    }
    // A missing file.
    let e = load_model(&dir.path().join("teapot.obj"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("teapot.obj"), "{e}");
}

/// The bytes of a two-triangle quad (positions, normals, uvs, u16 indices) and the JSON
/// accessors describing them; `index_bias` corrupts the indices.
fn quad_buffer(index_bias: u16) -> Vec<u8> {
    let mut b = Vec::new();
    for p in [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ] {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for _ in 0..4 {
        for c in [0.0f32, 0.0, 1.0] {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for uv in [[0.0f32, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]] {
        for c in uv {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0, 2, 3 + index_bias] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b.extend_from_slice(&[0, 0, 0, 0]); // pad to a multiple of 4 bytes
    b
}

fn quad_gltf(buffer_uri: &str, len: usize, image: &str) -> String {
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 2]}}],
  "nodes": [
    {{"name": "parent", "translation": [10, 0, 0], "children": [1]}},
    {{"name": "child", "mesh": 0, "rotation": [0, 0.7071068, 0, 0.7071068], "scale": [2, 2, 2]}},
    {{"name": "cam", "camera": 0, "translation": [0, 0, 5]}}
  ],
  "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.5, "aspectRatio": 2.0, "znear": 0.1}}}}],
  "meshes": [{{"name": "Quad", "primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.5, 0.25, 1.0, 1.0], "baseColorTexture": {{"index": 0}}, "metallicFactor": 0.5, "roughnessFactor": 0.25, "metallicRoughnessTexture": {{"index": 0}}}}}}],
  "textures": [{{"source": 0}}],
  "images": [{image}],
  "buffers": [{{"byteLength": {len}, "uri": "{buffer_uri}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 128, "byteLength": 12}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ]
}}"#
    )
}

#[test]
fn gltf_with_embedded_buffer_and_image_loads() {
    let dir = tempfile::tempdir().unwrap();
    let buf = quad_buffer(0);
    let uri = format!("data:application/octet-stream;base64,{}", base64(&buf));
    let image = format!(r#"{{"uri": "data:image/png;base64,{}"}}"#, base64(&png()));
    let path = write(dir.path(), "quad.gltf", quad_gltf(&uri, buf.len(), &image));
    let model = load_model(&path).unwrap();
    assert_eq!(model.parts.len(), 1);
    let part = &model.parts[0];
    assert!(
        part.name.ends_with("mesh 'Quad' primitive 0"),
        "{}",
        part.name
    );
    assert_eq!(part.mesh.triangle_count(), 2);
    assert_eq!(part.mesh.uvs[2], Vec2::new(1.0, 0.0));
    // The child's transform: parent translation, then rotation by 90 degrees about Y, scale 2.
    let expect = Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0))
        * Mat4::from_rotation_y(std::f32::consts::FRAC_PI_2)
        * Mat4::from_scale(Vec3::splat(2.0));
    assert!(
        part.transform.abs_diff_eq(expect, 1e-5),
        "{}",
        part.transform
    );
    let merged = model.merged();
    // (1, 0, 0) -> rotated to (0, 0, -1), scaled by 2, moved by 10 in x.
    assert!(
        (merged.positions[1] - Vec3::new(10.0, 0.0, -2.0)).length() < 1e-5,
        "{}",
        merged.positions[1]
    );
    // The +Z normal turns to +X.
    assert!(
        (merged.normals[0] - Vec3::X).length() < 1e-5,
        "{}",
        merged.normals[0]
    );
    let mat = part.material.as_ref().unwrap();
    assert_eq!(mat.base_color, Vec4::new(0.5, 0.25, 1.0, 1.0));
    let tex = mat.base_texture.as_ref().unwrap();
    assert_eq!(tex.get(1, 0), Vec4::new(0.0, 0.0, 1.0, 1.0));
    // the material model's factors and texture (the same image read as data: its stored values)
    assert_eq!((mat.metallic, mat.roughness), (0.5, 0.25));
    let mr = mat.metallic_roughness_texture.as_ref().unwrap();
    assert!(
        (mr.get(1, 0) - Vec4::new(0.0, 0.0, 1.0, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );
    // The camera: at (0, 0, 5) looking down -Z, 0.5 rad, 2:1.
    let cam = model.camera.unwrap();
    assert!((cam.eye - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-6);
    assert!((cam.forward() - Vec3::NEG_Z).length() < 1e-6);
    assert!((cam.fov_y_deg - 0.5f32.to_degrees()).abs() < 1e-4);
    assert_eq!((cam.width, cam.height), (1024, 512));
}

#[test]
fn glb_with_external_texture_loads() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "red blue.png", png());
    let buf = quad_buffer(0);
    let json =
        quad_gltf("", buf.len(), r#"{"uri": "red%20blue.png"}"#).replace(r#", "uri": """#, "");
    let mut json = json.into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + buf.len();
    let mut glb = Vec::new();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(json.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json);
    glb.extend_from_slice(&(buf.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&buf);
    let path = write(dir.path(), "quad.glb", glb);
    let model = load_model(&path).unwrap();
    assert_eq!(model.triangle_count(), 2);
    let tex = model.parts[0]
        .material
        .as_ref()
        .unwrap()
        .base_texture
        .clone()
        .unwrap();
    assert_eq!(tex.get(0, 0), Vec4::new(1.0, 0.0, 0.0, 1.0));
}

#[test]
fn gltf_errors_name_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let buf = quad_buffer(0);
    // A missing texture file.
    let uri = format!("data:application/octet-stream;base64,{}", base64(&buf));
    let path = write(
        dir.path(),
        "a.gltf",
        quad_gltf(&uri, buf.len(), r#"{"uri": "wood.png"}"#),
    );
    let e = load_model(&path).unwrap_err().to_string();
    assert!(
        e.starts_with("texture ") && e.ends_with("wood.png: the file does not exist"),
        "{e}"
    );
    // A missing buffer file.
    let path = write(
        dir.path(),
        "b.gltf",
        quad_gltf("quad.bin", buf.len(), r#"{"uri": "wood.png"}"#),
    );
    let e = load_model(&path).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: buffer 0: cannot read", path.display()))
            && e.contains("quad.bin"),
        "{e}"
    );
    // Broken indices.
    let bad = quad_buffer(100);
    let uri = format!("data:application/octet-stream;base64,{}", base64(&bad));
    let image = format!(r#"{{"uri": "data:image/png;base64,{}"}}"#, base64(&png()));
    let path = write(dir.path(), "c.gltf", quad_gltf(&uri, bad.len(), &image));
    let e = load_model(&path).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: mesh 'Quad' primitive 0: triangle 1 refers to vertex 103, but the mesh has 4 vertices",
            path.display()
        )
    );
    // A buffer shorter than declared.
    let path = write(dir.path(), "d.gltf", quad_gltf(&uri, 4000, &image));
    let e = load_model(&path).unwrap_err().to_string();
    assert!(
        e.contains("buffer 0 holds 144 bytes, but the file says 4000"),
        "{e}"
    );
    // An accessor longer than its buffer view.
    let text = quad_gltf(&uri, bad.len(), &image).replace(
        r#""componentType": 5126, "count": 4, "type": "VEC3", "min""#,
        r#""componentType": 5126, "count": 40, "type": "VEC3", "min""#,
    );
    let path = write(dir.path(), "f.gltf", text);
    let e = load_model(&path).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: accessor 0: 40 elements run past the end of buffer view 0",
            path.display()
        )
    );
    // Not glTF at all.
    let path = write(dir.path(), "e.gltf", "{ not json");
    let e = load_model(&path).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: not a valid glTF file", path.display())),
        "{e}"
    );
}
