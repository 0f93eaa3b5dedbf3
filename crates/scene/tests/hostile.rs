//! Hostile input: broken or malicious glTF, OBJ, MTL and TOML files, each written by the test,
//! give a clean `SceneError` that names the file (never a panic, an endless read or an
//! allocation the size of the machine), and every file a scene reads is listed in its
//! inputs.

use mirrorball_scene::{
    load_model, load_model_with, LoadOptions, Overrides, Scene, SceneError, DEFAULT_MAX_TRIANGLES,
};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, data: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, data).unwrap();
    p
}

fn base64(bytes: &[u8]) -> String {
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
fn triangle_bytes() -> Vec<u8> {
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
fn png() -> Vec<u8> {
    let mut out = Vec::new();
    image::RgbImage::from_pixel(4, 2, image::Rgb([200, 100, 50]))
        .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

/// The parts of a glTF document; the default draws one triangle from an embedded buffer.
struct Doc {
    scenes: String,
    nodes: String,
    meshes: String,
    accessors: String,
    views: String,
    buffers: String,
    /// Further top-level members (`"images": [...], ...`), with a leading comma.
    extra: String,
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
    fn json(&self) -> String {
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
    fn with_buffer_file(mut self, uri: &str, len: usize) -> Doc {
        self.buffers = format!(r#"[{{"byteLength": {len}, "uri": "{uri}"}}]"#);
        self
    }

    /// The same document with a base colour texture from the image JSON `image`.
    fn with_image(mut self, image: &str) -> Doc {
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
fn gltf_error(dir: &Path, name: &str, doc: &Doc) -> (SceneError, String) {
    let path = write(dir, name, doc.json());
    let e = load_model(&path).expect_err(name);
    let m = e.to_string();
    assert!(
        m.contains(&path.display().to_string()),
        "{name}: the message should name the file: {m}"
    );
    (e, m)
}

#[test]
fn the_default_document_loads() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "ok.gltf", Doc::default().json());
    let model = load_model(&path).unwrap();
    assert_eq!(model.triangle_count(), 1);
    assert_eq!(model.inputs, vec![path]);
}

#[test]
fn documents_the_gltf_crate_would_panic_on_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: Vec<(&str, Doc, &str)> = vec![
        (
            "position_missing.gltf",
            Doc {
                meshes: r#"[{"primitives": [{"attributes": {"POSITION": 5}}]}]"#.into(),
                ..Doc::default()
            },
            "mesh 0 primitive 0: POSITION names accessor 5, but the file has 2 accessors",
        ),
        (
            "no_accessors.gltf",
            Doc {
                accessors: "[]".into(),
                ..Doc::default()
            },
            "POSITION names accessor 0, but the file has 0 accessors",
        ),
        (
            "image_without_source.gltf",
            Doc::default().with_image("{}"),
            "image 0 has neither a uri nor a buffer view",
        ),
        (
            "signed_indices.gltf",
            Doc {
                accessors: Doc::default().accessors.replace("5123", "5120"),
                ..Doc::default()
            },
            "the indices (accessor 1) holds SCALAR of signed bytes, but must hold SCALAR of \
             unsigned bytes or unsigned shorts or unsigned ints",
        ),
        (
            "vec2_positions.gltf",
            Doc {
                accessors: Doc::default().accessors.replace("\"VEC3\"", "\"VEC2\""),
                ..Doc::default()
            },
            "POSITION (accessor 0) holds VEC2 of floats, but must hold VEC3 of floats",
        ),
        (
            "indices_elsewhere.gltf",
            Doc {
                meshes: r#"[{"primitives": [{"attributes": {"POSITION": 0}, "indices": 9}]}]"#
                    .into(),
                ..Doc::default()
            },
            "the indices names accessor 9",
        ),
        (
            "view_past_buffer.gltf",
            Doc {
                views: r#"[{"buffer": 0, "byteLength": 36},
                           {"buffer": 0, "byteOffset": 40, "byteLength": 6}]"#
                    .into(),
                ..Doc::default()
            },
            "buffer view 1 runs past the end of buffer 0 (44 bytes)",
        ),
        (
            "view_of_no_buffer.gltf",
            Doc {
                views: r#"[{"buffer": 3, "byteLength": 36}]"#.into(),
                ..Doc::default()
            },
            "buffer view 0 names buffer 3, but the file has 1 buffers",
        ),
        (
            "overlapping_stride.gltf",
            Doc {
                views: r#"[{"buffer": 0, "byteLength": 36, "byteStride": 4},
                           {"buffer": 0, "byteOffset": 36, "byteLength": 6}]"#
                    .into(),
                ..Doc::default()
            },
            "accessor 0: its 12-byte elements overlap in buffer view 0 (stride 4)",
        ),
        (
            "empty_accessor.gltf",
            Doc {
                accessors: Doc::default().accessors.replace("\"count\": 3,", "\"count\": 0,"),
                ..Doc::default()
            },
            "accessor 0 is empty (count 0)",
        ),
        (
            "node_of_no_mesh.gltf",
            Doc {
                nodes: r#"[{"mesh": 4}]"#.into(),
                ..Doc::default()
            },
            "node 0 names mesh 4, but the file has 1 meshs",
        ),
        (
            "camera_without_projection.gltf",
            Doc {
                nodes: r#"[{"mesh": 0, "camera": 0}]"#.into(),
                extra: r#", "cameras": [{"type": "perspective"}]"#.into(),
                ..Doc::default()
            },
            "not a valid glTF file: cameras[0]",
        ),
        (
            "texture_of_no_image.gltf",
            Doc {
                extra: r#", "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
                          "textures": [{"source": 2}]"#
                    .into(),
                ..Doc::default()
            },
            "texture 0 names image 2, but the file has 0 images",
        ),
    ];
    for (name, doc, what) in cases {
        let (e, m) = gltf_error(d, name, &doc);
        assert!(matches!(e, SceneError::Format { .. }), "{name}: {e:?}");
        assert!(m.contains(what), "{name}: expected '{what}' in: {m}");
    }
    // An image held in a buffer view without a MIME type is decoded by its content.
    let doc = Doc::default().with_image(r#"{"bufferView": 0}"#);
    let (_, m) = gltf_error(d, "image_view.gltf", &doc);
    assert!(
        m.contains("#image0: not an HDR, EXR, PNG or JPEG image"),
        "{m}"
    );
    // A GLB header that promises more than the file holds.
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&u32::MAX.to_le_bytes());
    glb.extend_from_slice(&[0xff; 12]);
    let path = write(d, "broken.glb", glb);
    let m = load_model(&path).unwrap_err().to_string();
    assert!(m.starts_with(&format!("{}: ", path.display())), "{m}");
}

/// A chain of `levels` nodes, each holding the next twice, the last drawing the mesh when
/// `mesh`: 2^levels instances if it were followed.
fn shared_levels(levels: usize, mesh: bool) -> Doc {
    let mut nodes: Vec<String> = (0..levels)
        .map(|i| format!(r#"{{"children": [{0}, {0}]}}"#, i + 1))
        .collect();
    nodes.push(if mesh { r#"{"mesh": 0}"# } else { "{}" }.into());
    Doc {
        nodes: format!("[{}]", nodes.join(", ")),
        ..Doc::default()
    }
}

#[test]
fn node_graphs_must_be_trees() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        ("shared_30.gltf", shared_levels(30, true), 30),
        ("shared_40_no_mesh.gltf", shared_levels(40, false), 40),
        (
            "cycle.gltf",
            Doc {
                nodes: r#"[{"children": [1]}, {"children": [2], "mesh": 0}, {"children": [0]}]"#
                    .into(),
                ..Doc::default()
            },
            0,
        ),
        (
            "root_is_a_child.gltf",
            Doc {
                scenes: r#"[{"nodes": [0, 1]}]"#.into(),
                nodes: r#"[{"children": [1]}, {"mesh": 0}]"#.into(),
                ..Doc::default()
            },
            1,
        ),
        (
            "two_parents.gltf",
            Doc {
                scenes: r#"[{"nodes": [0, 1]}]"#.into(),
                nodes: r#"[{"children": [2]}, {"children": [2]}, {"mesh": 0}]"#.into(),
                ..Doc::default()
            },
            2,
        ),
    ];
    for (name, doc, node) in cases {
        let (_, m) = gltf_error(d, name, &doc);
        assert!(
            m.contains(&format!(
                "node {node} is reached twice in the node hierarchy"
            )),
            "{name}: {m}"
        );
    }
    // A tree that uses one mesh in many nodes is fine, each instance counted.
    let nodes: Vec<String> = (0..10).map(|_| r#"{"mesh": 0}"#.to_string()).collect();
    let doc = Doc {
        scenes: format!(
            "[{{\"nodes\": [{}]}}]",
            (1..=10)
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        nodes: format!(r#"[{{}}, {}]"#, nodes.join(", ")),
        ..Doc::default()
    };
    let path = write(d, "ten.gltf", doc.json());
    assert_eq!(load_model(&path).unwrap().parts.len(), 10);
    let nine = LoadOptions {
        max_triangles: 9,
        ..LoadOptions::default()
    };
    let e = load_model_with(&path, &nine).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: the scene would have 10 triangles, more than the limit of 9",
            path.display()
        )
    );
}

#[test]
fn triangles_are_counted_before_anything_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 50 of the largest sphere: 838 million triangles, refused before the first is built.
    let text: String = (0..50)
        .map(|_| "[[object]]\nmesh = \"sphere:2048\"\n")
        .collect();
    let scene = write(d, "spheres.toml", text);
    match Scene::load(&scene).unwrap_err() {
        SceneError::TooManyTriangles {
            name,
            triangles,
            limit,
        } => {
            assert_eq!(name, scene.display().to_string());
            assert_eq!((triangles, limit), (50 * 16_769_024, DEFAULT_MAX_TRIANGLES));
        }
        e => panic!("{e}"),
    }
    // A glTF file declaring 100 million triangles in a buffer it does not have: refused on the
    // count, before the buffer is looked for.
    let doc = Doc {
        accessors: Doc::default()
            .accessors
            .replace(
                "\"count\": 3, \"type\": \"SCALAR\"",
                "\"count\": 300000000, \"type\": \"SCALAR\"",
            )
            .replace("5123", "5125"),
        views: r#"[{"buffer": 0, "byteLength": 36},
                   {"buffer": 0, "byteOffset": 36, "byteLength": 1200000000}]"#
            .into(),
        ..Doc::default()
    }
    .with_buffer_file("missing.bin", 1_200_000_036);
    let (e, m) = gltf_error(d, "huge.gltf", &doc);
    assert!(
        matches!(
            e,
            SceneError::TooManyTriangles {
                triangles: 100_000_000,
                ..
            }
        ),
        "{m}"
    );
    // An OBJ file is counted from its face lines (a quad makes two triangles).
    let obj = write(
        d,
        "quads.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf 1 2 3 4\n",
    );
    let three = LoadOptions {
        max_triangles: 3,
        ..LoadOptions::default()
    };
    let m = load_model_with(&obj, &three).unwrap_err().to_string();
    assert!(
        m.ends_with("the scene would have 4 triangles, more than the limit of 3"),
        "{m}"
    );
    // A TOML scene counts each use of a model.
    let twice = write(
        d,
        "twice.toml",
        "[[object]]\nmesh = \"quads.obj\"\n[[object]]\nmesh = \"quads.obj\"\nscale = 2\n",
    );
    let seven = LoadOptions {
        max_triangles: 7,
        ..LoadOptions::default()
    };
    let m = Scene::load_with(&twice, &seven).unwrap_err().to_string();
    assert!(
        m.ends_with("twice.toml: the scene would have 8 triangles, more than the limit of 7"),
        "{m}"
    );
    assert_eq!(Scene::load(&twice).unwrap().triangle_count(), 8);
    // Resolving checks the limit again.
    let scene = Scene::open("sphere:8").unwrap();
    let e = scene
        .resolve(&Overrides {
            max_triangles: 100,
            ..Overrides::default()
        })
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "sphere:8: the scene would have 224 triangles, more than the limit of 100"
    );
    let m = Scene::open_with(
        "sphere:8",
        &LoadOptions {
            max_triangles: 100,
            ..LoadOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        m,
        "sphere:8: the scene would have 224 triangles, more than the limit of 100"
    );
}

#[test]
fn external_references_must_be_regular_files_inside_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("models");
    std::fs::create_dir(&models).unwrap();
    let d = models.as_path();
    let b = triangle_bytes();
    write(dir.path(), "outside.bin", &b);
    write(dir.path(), "outside.png", png());
    write(d, "tri.bin", &b);
    let outside = dir.path().join("outside.bin").display().to_string();
    // Devices are refused whatever the options.
    let cases = [
        (
            "buffer_zero.gltf",
            Doc::default().with_buffer_file("/dev/zero", 44),
            "buffer 0: /dev/zero is not a regular file (a character device)",
        ),
        (
            "buffer_folder.gltf",
            Doc::default().with_buffer_file(".", 44),
            "is not a regular file (a folder)",
        ),
        (
            "image_zero.gltf",
            Doc::default().with_image(r#"{"uri": "/dev/zero"}"#),
            "image 0: /dev/zero is not a regular file (a character device)",
        ),
    ];
    for (name, doc, what) in cases {
        let path = write(d, name, doc.json());
        for allow in [false, true] {
            let opts = LoadOptions {
                allow_outside_paths: allow,
                ..LoadOptions::default()
            };
            let m = load_model_with(&path, &opts).unwrap_err().to_string();
            assert!(
                m.starts_with(&path.display().to_string()) && m.contains(what),
                "{name}: {m}"
            );
        }
    }
    // Outside the folder: refused unless allowed.
    let outside_cases = [
        (
            "dotdot.gltf",
            Doc::default().with_buffer_file("../outside.bin", 44),
            "buffer 0",
        ),
        (
            "absolute.gltf",
            Doc::default().with_buffer_file(&outside, 44),
            "buffer 0",
        ),
        (
            "image_out.gltf",
            Doc::default()
                .with_buffer_file("tri.bin", 44)
                .with_image(r#"{"uri": "..%2Foutside.png"}"#),
            "image 0",
        ),
    ];
    for (name, doc, what) in outside_cases {
        let path = write(d, name, doc.json());
        match load_model(&path).unwrap_err() {
            SceneError::OutsideFolder {
                path: p,
                what: w,
                folder,
                ..
            } => {
                assert_eq!((p, w.as_str()), (path.clone(), what));
                assert_eq!(folder, std::fs::canonicalize(d).unwrap());
            }
            e => panic!("{name}: {e}"),
        }
        let allowed = LoadOptions {
            allow_outside_paths: true,
            ..LoadOptions::default()
        };
        let model = load_model_with(&path, &allowed).unwrap();
        assert_eq!(model.triangle_count(), 1, "{name}");
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(dir.path().join("outside.bin"), d.join("link.bin")).unwrap();
        let path = write(
            d,
            "link.gltf",
            Doc::default().with_buffer_file("link.bin", 44).json(),
        );
        let e = load_model(&path).unwrap_err();
        assert!(matches!(e, SceneError::OutsideFolder { .. }), "{e}");
        // A named pipe as the model itself, and as a buffer.
        let fifo = d.join("pipe.gltf");
        assert!(std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let m = load_model(&fifo).unwrap_err().to_string();
        assert_eq!(
            m,
            format!("{}: not a regular file (a named pipe)", fifo.display())
        );
        let path = write(
            d,
            "pipe_buffer.gltf",
            Doc::default().with_buffer_file("pipe.gltf", 44).json(),
        );
        let m = load_model(&path).unwrap_err().to_string();
        assert!(m.contains("is not a regular file (a named pipe)"), "{m}");
    }
    // A buffer file shorter than its byteLength; a longer one is read up to it.
    let path = write(
        d,
        "short.gltf",
        Doc::default().with_buffer_file("tri.bin", 440).json(),
    );
    let m = load_model(&path).unwrap_err().to_string();
    assert!(
        m.contains("tri.bin holds 44 bytes, but the file says 440"),
        "{m}"
    );
    let mut long = b.clone();
    long.resize(1 << 20, 7);
    write(d, "long.bin", long);
    let path = write(
        d,
        "long.gltf",
        Doc::default().with_buffer_file("long.bin", 44).json(),
    );
    assert_eq!(load_model(&path).unwrap().triangle_count(), 1);
}

const TRI_OBJ: &str =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n";

#[test]
fn obj_references_follow_the_same_rules() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("models");
    std::fs::create_dir(&models).unwrap();
    let d = models.as_path();
    write(dir.path(), "up.mtl", "newmtl m\nKd 1 0 0\n");
    write(dir.path(), "up.png", png());
    write(d, "zero.mtl", "newmtl m\nKd 1 0 0\nmap_Kd /dev/zero\n");
    write(
        d,
        "up_texture.mtl",
        "newmtl m\nKd 1 0 0\nmap_Kd ../up.png\n",
    );
    let cases = [
        (
            "mtl_zero.obj",
            "mtllib /dev/zero\n",
            "material library: /dev/zero is not a regular file (a character device)",
            false,
        ),
        (
            "mtl_up.obj",
            "mtllib ../up.mtl\n",
            "material library ",
            true,
        ),
        (
            "kd_zero.obj",
            "mtllib zero.mtl\n",
            "material 'm' texture: /dev/zero is not a regular file (a character device)",
            false,
        ),
        (
            "kd_up.obj",
            "mtllib up_texture.mtl\n",
            "material 'm' texture ",
            true,
        ),
    ];
    for (name, head, what, outside) in cases {
        let path = write(d, name, format!("{head}{TRI_OBJ}"));
        let e = load_model(&path).unwrap_err();
        let m = e.to_string();
        assert!(
            m.starts_with(&path.display().to_string()) && m.contains(what),
            "{name}: {m}"
        );
        assert_eq!(
            matches!(e, SceneError::OutsideFolder { .. }),
            outside,
            "{name}: {m}"
        );
        let allowed = LoadOptions {
            allow_outside_paths: true,
            ..LoadOptions::default()
        };
        assert_eq!(load_model_with(&path, &allowed).is_ok(), outside, "{name}");
    }
    // A missing library is still no error: the object has no material.
    let path = write(d, "no_mtl.obj", format!("mtllib gone.mtl\n{TRI_OBJ}"));
    assert!(load_model(&path).unwrap().parts[0].material.is_none());
    // A line without end.
    let path = write(d, "long_line.obj", format!("v {}\n", "1".repeat(2 << 20)));
    let m = load_model(&path).unwrap_err().to_string();
    assert_eq!(
        m,
        format!("{}: line 1 is longer than 1048576 bytes", path.display())
    );
}

#[test]
fn toml_scenes_refuse_non_regular_files_and_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        ("env_zero.toml", "[environment]\nfile = \"/dev/zero\"\n\n[[object]]\nmesh = \"cube\"\n",
         "env_zero.toml: line 2: [environment] file: /dev/zero: not a regular file (a character device)"),
        ("tex_zero.toml", "[[object]]\nmesh = \"cube\"\n[object.material]\ntexture = \"/dev/zero\"\n",
         "tex_zero.toml: line 4: [[object]] 1 (cube) texture: texture /dev/zero: not a regular file (a character device)"),
        ("tex_missing.toml", "[[object]]\nmesh = \"cube\"\n\n[[object]]\nmesh = \"plane\"\n[object.material]\ntexture = \"nope.png\"\n",
         "tex_missing.toml: line 7: [[object]] 2 (plane) texture: texture "),
        ("mesh_folder.toml", "[[object]]\nmesh = \"sub.obj\"\n",
         "mesh_folder.toml: line 2: [[object]] 1 (sub.obj): "),
        ("builtin.toml", "\n[[object]]\nmesh = \"torus:99999999\"\n",
         "builtin.toml: line 3: [[object]] 1 (torus:99999999): built-in mesh 'torus:99999999': expected a whole number from 3 to 2048 after ':'"),
        ("from.toml", "[environment]\nfile = \"sky.hdr\"\nfrom = \"sideways\"\n",
         "from.toml: line 3: [environment] from: "),
        ("wide.toml", "[camera]\neye = [0, 0, 5]\nheight = 16384\nwidth = 40000\n",
         "wide.toml: line 4: [camera] width: 40000 pixels is outside 1 to 16384"),
        ("far.toml", "[[object]]\nmesh = \"cube\"\nscale = 1e30\n",
         "far.toml: line 2: [[object]] 1 (cube): placed, cube reaches from "),
    ];
    std::fs::create_dir(d.join("sub.obj")).unwrap();
    for (name, text, what) in cases {
        let path = write(d, name, text);
        let m = Scene::load(&path).unwrap_err().to_string();
        let want = format!("{}/{what}", d.display());
        assert!(
            m.starts_with(&want),
            "{name}: expected '{want}' at the start of: {m}"
        );
    }
    let m = Scene::load(&d.join("sub.obj")).unwrap_err().to_string();
    assert!(m.ends_with("not a regular file (a folder)"), "{m}");
    let m = Scene::load(Path::new("/dev/zero")).unwrap_err().to_string();
    assert_eq!(m, "/dev/zero: not a regular file (a character device)");
}

#[test]
fn far_coordinates_name_the_mesh_and_the_vertex() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "far.obj",
        "v 0 0 0\nv 0 0 0\nv 3e20 0 0\nf 1 2 3\n",
    );
    let m = Scene::open(&path.display().to_string())
        .unwrap_err()
        .to_string();
    assert_eq!(
        m,
        format!(
            "{}: object 0: vertex 2 has position [300000000000000000000, 0, 0], beyond the \
             limit of 1000000000000000000 in a coordinate",
            path.display()
        )
    );
}

#[test]
fn inputs_list_every_file_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // OBJ with its material library and texture.
    write(d, "wood.png", png());
    write(d, "tri.mtl", "newmtl m\nKd 1 1 1\nmap_Kd wood.png\n");
    let obj = write(d, "tri.obj", format!("mtllib tri.mtl\n{TRI_OBJ}"));
    let model = load_model(&obj).unwrap();
    assert_eq!(
        model.inputs,
        vec![obj.clone(), d.join("tri.mtl"), d.join("wood.png")]
    );
    // glTF with a buffer file and an image file.
    write(d, "tri.bin", triangle_bytes());
    write(d, "skin.png", png());
    let doc = Doc::default()
        .with_buffer_file("tri.bin", 44)
        .with_image(r#"{"uri": "skin.png"}"#);
    let gltf = write(d, "tri.gltf", doc.json());
    // A TOML scene using both, an environment and a texture of its own.
    write(d, "sky.png", png());
    write(d, "paint.png", png());
    let toml = write(
        d,
        "scene.toml",
        "[environment]\nfile = \"sky.png\"\n\n[[object]]\nmesh = \"tri.gltf\"\n\n\
         [[object]]\nmesh = \"tri.obj\"\n[object.material]\ntexture = \"paint.png\"\n\n\
         [[object]]\nmesh = \"tri.gltf\"\ntranslate = [2, 0, 0]\n",
    );
    let scene = Scene::load(&toml).unwrap();
    let expect_scene = vec![
        toml.clone(),
        gltf.clone(),
        d.join("tri.bin"),
        d.join("skin.png"),
        obj.clone(),
        d.join("tri.mtl"),
        d.join("wood.png"),
        d.join("paint.png"),
    ];
    assert_eq!(scene.inputs, expect_scene);
    let resolved = scene
        .resolve(&Overrides {
            size: Some((8, 8)),
            ..Overrides::default()
        })
        .unwrap();
    let mut expect = expect_scene.clone();
    expect.push(d.join("sky.png"));
    assert_eq!(resolved.inputs, expect);
    // The overrides' texture and environment replace the scene's, six faces listed.
    for face in ["posx", "negx", "posy", "negy", "posz", "negz"] {
        let mut f = Vec::new();
        image::RgbImage::from_pixel(2, 2, image::Rgb([9, 9, 9]))
            .write_to(&mut std::io::Cursor::new(&mut f), image::ImageFormat::Png)
            .unwrap();
        write(d, &format!("cube_{face}.png"), f);
    }
    let pattern = d.join("cube_{face}.png").display().to_string();
    let resolved = scene
        .resolve(&Overrides {
            size: Some((8, 8)),
            texture: Some(d.join("wood.png")),
            env: Some(pattern),
            ..Overrides::default()
        })
        .unwrap();
    let mut expect = expect_scene;
    for face in ["posx", "negx", "posy", "negy", "posz", "negz"] {
        expect.push(d.join(format!("cube_{face}.png")));
    }
    assert_eq!(resolved.inputs, expect, "wood.png is listed once");
    // A built-in mesh reads nothing but its environment.
    let builtin = Scene::open("cube").unwrap();
    assert!(builtin.inputs.is_empty());
    let r = builtin.resolve(&Overrides::default()).unwrap();
    assert!(r.inputs.is_empty(), "{:?}", r.inputs);
}
