//! Hostile scene files through the real binary: each broken or malicious glTF, OBJ, MTL or
//! TOML file (written by the test) makes `render` exit with code 2 and a message naming the
//! file, with no panic, no output file, no run longer than 15 s and no more than 4 GiB of
//! address space (`prlimit --as`, see `common::run_limited`). Unix only (devices, named
//! pipes).
#![cfg(unix)]

mod common;

use common::{run_limited, ADDRESS_SPACE};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `mirrorball render -q ARGS --size 16x16 --spp 1 -o o.png` in `dir` under the
/// address-space and time limits; returns the exit code and stderr.
fn render(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let small = ["--size", "16x16", "--spp", "1", "-o", "o.png"];
    run_limited(
        &[&["render", "-q"], args, &small[..]].concat(),
        dir,
        ADDRESS_SPACE,
    )
}

/// `args` must be refused: exit code 2, a message naming `name` and saying `what`, no panic,
/// no allocation failure, no output file.
fn refused(dir: &Path, args: &[&str], name: &str, what: &str) {
    let (code, err) = render(dir, args);
    assert_eq!(code, Some(2), "{args:?}: {err}");
    assert!(err.contains(name), "{args:?} should name {name}: {err}");
    assert!(err.contains(what), "{args:?} should say '{what}': {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(!err.contains("memory allocation"), "{args:?}: {err}");
    assert!(!dir.join("o.png").exists(), "{args:?} wrote an output");
}

fn write(dir: &Path, name: &str, data: impl AsRef<[u8]>) {
    std::fs::write(dir.join(name), data).unwrap();
}

/// One triangle: three float positions and three u16 indices (padded to 44 bytes).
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

/// A glTF document drawing one triangle from `tri.bin`; `nodes`, `meshes`, `accessors`,
/// `buffer_uri` and `extra` (further members) replace their defaults.
fn gltf(nodes: &str, meshes: &str, accessors: &str, buffer_uri: &str, extra: &str) -> String {
    let nodes = if nodes.is_empty() {
        r#"[{"mesh": 0}]"#
    } else {
        nodes
    };
    let meshes = if meshes.is_empty() {
        r#"[{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}]"#
    } else {
        meshes
    };
    let accessors = if accessors.is_empty() {
        r#"[{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]"#
    } else {
        accessors
    };
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
            "nodes": {nodes}, "meshes": {meshes}, "accessors": {accessors},
            "bufferViews": [{{"buffer": 0, "byteLength": 36}},
                            {{"buffer": 0, "byteOffset": 36, "byteLength": 6}}],
            "buffers": [{{"byteLength": 44, "uri": "{buffer_uri}"}}]{extra}}}"#
    )
}

const TRI_OBJ: &str =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n";

/// The glTF files of the hostile cases: (file name, text, what its message says).
fn gltf_cases() -> Vec<(&'static str, String, &'static str)> {
    let image = r#", "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
                   "textures": [{"source": 0}], "images": [IMAGE]"#;
    let textured =
        r#"[{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}]"#;
    let signed = r#"[{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                      "min": [0, 0, 0], "max": [1, 1, 0]},
                     {"bufferView": 1, "componentType": 5120, "count": 3, "type": "SCALAR"}]"#;
    let shared = |levels: usize, mesh: bool| {
        let mut nodes: Vec<String> = (0..levels)
            .map(|i| format!(r#"{{"children": [{0}, {0}]}}"#, i + 1))
            .collect();
        nodes.push(if mesh { r#"{"mesh": 0}"# } else { "{}" }.into());
        format!("[{}]", nodes.join(", "))
    };
    // the files, each with the scene argument, the name its message gives and what it says
    vec![
        // panics inside the gltf crate
        (
            "position.gltf",
            gltf(
                "",
                r#"[{"primitives": [{"attributes": {"POSITION": 7}}]}]"#,
                "",
                "tri.bin",
                "",
            ),
            "POSITION names accessor 7",
        ),
        (
            "no_accessors.gltf",
            gltf("", "", "[]", "tri.bin", ""),
            "POSITION names accessor 0, but the file has 0 accessors",
        ),
        (
            "no_image_source.gltf",
            gltf("", textured, "", "tri.bin", &image.replace("IMAGE", "{}")),
            "image 0 has neither a uri nor a buffer view",
        ),
        (
            "signed_indices.gltf",
            gltf("", "", signed, "tri.bin", ""),
            "signed bytes",
        ),
        // node graphs
        (
            "shared.gltf",
            gltf(&shared(30, true), "", "", "tri.bin", ""),
            "node 30 is reached twice",
        ),
        (
            "shared_no_mesh.gltf",
            gltf(&shared(40, false), "", "", "tri.bin", ""),
            "node 40 is reached twice",
        ),
        (
            "cycle.gltf",
            gltf(
                r#"[{"children": [1], "mesh": 0}, {"children": [0]}]"#,
                "",
                "",
                "tri.bin",
                "",
            ),
            "node 0 is reached twice",
        ),
        // external references
        (
            "buffer_zero.gltf",
            gltf("", "", "", "/dev/zero", ""),
            "/dev/zero is not a regular file",
        ),
        (
            "image_zero.gltf",
            gltf(
                "",
                textured,
                "",
                "tri.bin",
                &image.replace("IMAGE", r#"{"uri": "/dev/zero"}"#),
            ),
            "/dev/zero is not a regular file",
        ),
        (
            "buffer_up.gltf",
            gltf("", "", "", "../outside.bin", ""),
            "is outside the model's folder",
        ),
        // material factors out of range
        (
            "rough.gltf",
            gltf(
                "",
                textured,
                "",
                "tri.bin",
                r#", "materials": [{"pbrMetallicRoughness": {"roughnessFactor": 2}}]"#,
            ),
            "materials[0].pbrMetallicRoughness: roughness 2 is not a number from 0 to 1",
        ),
    ]
}

/// Writes every hostile file into `root/scene` (and one beside it, outside the folder) and
/// returns the folder and, per scene file, what its message must say.
fn hostile_files(root: &Path) -> (PathBuf, Vec<(String, String)>) {
    let d = root.join("scene");
    std::fs::create_dir(&d).unwrap();
    write(&d, "tri.bin", triangle_bytes());
    write(root, "outside.bin", triangle_bytes());
    let gltf = gltf_cases();
    for (name, text, _) in &gltf {
        write(&d, name, text);
    }
    let d_ref = d.as_path();
    other_files(d_ref);
    let mut cases: Vec<(String, String)> = gltf
        .iter()
        .map(|(name, _, what)| (name.to_string(), what.to_string()))
        .collect();
    for (name, what) in [
        (
            "mtl_zero.obj",
            "material library: /dev/zero is not a regular file",
        ),
        (
            "kd_zero.obj",
            "material 'm' texture: /dev/zero is not a regular file",
        ),
        (
            "far.obj",
            "vertex 1 has position [1000000000000000000000000000000, 0, 0], beyond the limit",
        ),
        ("far.toml", "far.obj: object 0: vertex 1 has position"),
        (
            "spheres.toml",
            "the scene would have 838451200 triangles, more than the limit of 8388608",
        ),
        (
            "env_zero.toml",
            "line 2: [environment] file: /dev/zero: not a regular file",
        ),
        (
            "texture_zero.toml",
            "line 4: [[object]] 1 (cube) texture: texture /dev/zero: not a regular file",
        ),
        (
            "builtin.toml",
            "line 4: [[object]] 2 (sphere:99999999): built-in mesh 'sphere:99999999'",
        ),
        (
            "wide.toml",
            "line 3: [camera] width: 40000 pixels is outside 1 to 16384",
        ),
        (
            "sparse.glb",
            "the file holds 107374182400 bytes, more than the 536870912 bytes a model may hold",
        ),
        ("pipe.toml", "pipe.obj: not a regular file (a named pipe)"),
        (
            "pr.obj",
            "pr.obj: material 'm': roughness 1.5 is not a number from 0 to 1",
        ),
        (
            "pm.obj",
            "pm.obj: material 'm': metallic NaN is not a number from 0 to 1",
        ),
        (
            "nan.toml",
            "line 2: [[object]] 1 (cube): metallic NaN is not a number from 0 to 1",
        ),
        (
            "no_mr.toml",
            "line 4: [[object]] 1 (cube) metallic_roughness: texture ",
        ),
    ] {
        cases.push((name.into(), what.into()));
    }
    (d, cases)
}

/// The OBJ, TOML, sparse and pipe files of the hostile cases, in `d`.
fn other_files(d: &Path) {
    write(d, "zero.mtl", "newmtl m\nmap_Kd /dev/zero\n");
    write(d, "mtl_zero.obj", format!("mtllib /dev/zero\n{TRI_OBJ}"));
    write(d, "kd_zero.obj", format!("mtllib zero.mtl\n{TRI_OBJ}"));
    write(d, "far.obj", "v 0 0 0\nv 1e30 0 0\nv 0 1 0\nf 1 2 3\n");
    let spheres: String = (0..50)
        .map(|_| "[[object]]\nmesh = \"sphere:2048\"\n")
        .collect();
    write(d, "spheres.toml", spheres);
    write(
        d,
        "env_zero.toml",
        "[environment]\nfile = \"/dev/zero\"\n[[object]]\nmesh = \"cube\"\n",
    );
    write(
        d,
        "texture_zero.toml",
        "[[object]]\nmesh = \"cube\"\n[object.material]\ntexture = \"/dev/zero\"\n",
    );
    write(
        d,
        "builtin.toml",
        "[[object]]\nmesh = \"cube\"\n[[object]]\nmesh = \"sphere:99999999\"\n",
    );
    write(
        d,
        "wide.toml",
        "[camera]\neye = [0, 0, 4]\nwidth = 40000\n[[object]]\nmesh = \"cube\"\n",
    );
    write(d, "far.toml", "[[object]]\nmesh = \"far.obj\"\n");
    std::fs::File::create(d.join("sparse.glb"))
        .unwrap()
        .set_len(100 << 30)
        .unwrap();
    assert!(Command::new("mkfifo")
        .arg(d.join("pipe.obj"))
        .status()
        .unwrap()
        .success());
    write(d, "pipe.toml", "[[object]]\nmesh = \"pipe.obj\"\n");
    write(d, "pr.mtl", "newmtl m\nKd 1 1 1\nPr 1.5\n");
    write(d, "pr.obj", format!("mtllib pr.mtl\n{TRI_OBJ}"));
    write(d, "pm.mtl", "newmtl m\nKd 1 1 1\nPm shiny\n");
    write(d, "pm.obj", format!("mtllib pm.mtl\n{TRI_OBJ}"));
    write(
        d,
        "nan.toml",
        "[[object]]\nmesh = \"cube\"\n[object.material]\nblend = \"pbr\"\nmetallic = nan\n",
    );
    write(
        d,
        "no_mr.toml",
        "[[object]]\nmesh = \"cube\"\n[object.material]\nmetallic_roughness = \"mr.png\"\n",
    );
}

#[test]
fn hostile_scene_files_are_refused_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let (d, cases) = hostile_files(dir.path());
    for (name, what) in &cases {
        refused(&d, &["--scene", name], name, what);
    }
}

#[test]
fn outside_paths_name_the_option_that_allows_them() {
    let dir = tempfile::tempdir().unwrap();
    let (d, _) = hostile_files(dir.path());
    let d = d.as_path();
    // The outside-folder error says which option reads it; with the option the model renders.
    let (_, err) = render(d, &["--scene", "buffer_up.gltf"]);
    assert!(
        err.contains("(pass --allow-outside-paths to read it)"),
        "{err}"
    );
    let args = ["--scene", "buffer_up.gltf", "--allow-outside-paths"];
    let (code, err) = render(d, &args);
    assert_eq!(code, Some(0), "{err}");
    assert!(d.join("o.png").exists());
}
