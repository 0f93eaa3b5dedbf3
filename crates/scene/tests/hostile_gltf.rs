//! Hostile glTF documents, each written by the test: the ones the gltf crate would panic on,
//! node graphs that are not trees, and more triangles than a scene may hold give a clean
//! `SceneError` that names the file.

mod common;

use common::{gltf_error, write, Doc};
use mirrorball_scene::{
    load_model, load_model_with, LoadOptions, Overrides, Scene, SceneError, DEFAULT_MAX_TRIANGLES,
};

#[test]
fn the_default_document_loads() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "ok.gltf", Doc::default().json());
    let model = load_model(&path).unwrap();
    assert_eq!(model.triangle_count(), 1);
    assert_eq!(model.inputs, vec![path]);
}

#[test]
fn accessors_the_gltf_crate_would_panic_on_are_errors() {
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
    ];
    for (name, doc, what) in cases {
        let (e, m) = gltf_error(d, name, &doc);
        assert!(matches!(e, SceneError::Format { .. }), "{name}: {e:?}");
        assert!(m.contains(what), "{name}: expected '{what}' in: {m}");
    }
}

#[test]
fn views_nodes_and_textures_the_gltf_crate_would_panic_on_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: Vec<(&str, Doc, &str)> = vec![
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
}

#[test]
fn images_in_views_and_broken_glb_headers_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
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
    // counted before its buffer is looked for (with a byte limit that lets the declared
    // buffer through, so the count is what refuses it)
    let path = write(d, "huge.gltf", doc.json());
    let roomy = LoadOptions {
        max_triangles: 50_000_000,
        ..LoadOptions::default()
    };
    let e = load_model_with(&path, &roomy).unwrap_err();
    assert!(
        matches!(
            e,
            SceneError::TooManyTriangles {
                triangles: 100_000_000,
                ..
            }
        ),
        "{e}"
    );
    // with the default limit its declared bytes alone are too many for a model
    let (_, m) = gltf_error(d, "huge.gltf", &doc);
    assert!(m.contains("its buffers declare 1200000036 bytes"), "{m}");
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
