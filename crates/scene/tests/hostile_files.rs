//! Hostile references, each written by the test: devices, pipes, folders and files outside a
//! model's folder, OBJ and MTL references, TOML scenes and far coordinates give a clean
//! `SceneError` that names the file; every file a scene reads is listed in its inputs.

mod common;

use common::{png, triangle_bytes, write, Doc};
use mirrorball_scene::{load_model, load_model_with, LoadOptions, Overrides, Scene, SceneError};
use std::path::{Path, PathBuf};

/// A temporary folder holding `models/` (with `tri.bin`, a one-triangle buffer) and, beside
/// it, outside the models' folder, `outside.bin` and `outside.png`.
fn models() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("models");
    std::fs::create_dir(&models).unwrap();
    let b = triangle_bytes();
    write(dir.path(), "outside.bin", &b);
    write(dir.path(), "outside.png", png());
    write(&models, "tri.bin", &b);
    (dir, models)
}

#[test]
fn devices_and_folders_are_refused_whatever_the_options() {
    let (_dir, models) = models();
    let d = models.as_path();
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
}

#[test]
fn references_outside_the_folder_are_refused_unless_allowed() {
    let (dir, models) = models();
    let d = models.as_path();
    let outside = dir.path().join("outside.bin").display().to_string();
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
}

#[cfg(unix)]
#[test]
fn links_out_of_the_folder_and_named_pipes_are_refused() {
    let (dir, models) = models();
    let d = models.as_path();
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

#[test]
fn buffer_files_are_read_up_to_their_declared_length() {
    let (_dir, models) = models();
    let d = models.as_path();
    let b = triangle_bytes();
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
