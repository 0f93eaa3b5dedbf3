//! `render`, `probe` and `demo` through the real binary: scenes, models, bad input, output
//! folders (the golden images are in `golden.rs`; `--gpu` in `cli_gpu.rs`, `compare` in
//! `cli_compare.rs`).

mod common;

use common::{bad, bin, ok, run};

#[test]
fn default_render_needs_no_arguments() {
    let dir = tempfile::tempdir().unwrap();
    ok(&["render", "-q"], dir.path());
    let img = mirrorball_io::read_image(&dir.path().join("render.png"), 1 << 24).unwrap();
    assert_eq!((img.width(), img.height()), (1024, 768));
    // a mirror teapot in the middle: the centre differs from the sky behind it
    let s = img.stats();
    assert!(s.max[0] > 0.5 && s.min[0] < 0.2, "{s:?}");
}

#[test]
fn renders_are_the_same_whatever_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (threads, out) in [("1", "one.png"), ("2", "two.png")] {
        let st = bin()
            .args([
                "render",
                "-q",
                "--size",
                "64x48",
                "--spp",
                "4",
                "--mapping",
                "raytrace",
                "-o",
                out,
            ])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(d)
            .status()
            .unwrap();
        assert!(st.success());
    }
    assert_eq!(
        std::fs::read(d.join("one.png")).unwrap(),
        std::fs::read(d.join("two.png")).unwrap()
    );
}

#[test]
fn scenes_load_from_toml_obj_and_gltf() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("tri.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n",
    )
    .unwrap();
    std::fs::write(
        d.join("scene.toml"),
        "[camera]\neye = [0, 0, 4]\nwidth = 32\nheight = 24\n[[object]]\nmesh = \"tri.obj\"\n[object.material]\ncolor = [1, 0, 0]\nmirror = false\n",
    )
    .unwrap();
    ok(
        &[
            "render",
            "-q",
            "--scene",
            "scene.toml",
            "--spp",
            "1",
            "--background",
            "0,0,1",
            "-o",
            "s.png",
        ],
        d,
    );
    let img = mirrorball_io::read_image(&d.join("s.png"), 1 << 20).unwrap();
    assert_eq!((img.width(), img.height()), (32, 24));
    let centre = img.get(16, 12);
    assert!(
        centre.x > 0.9 && centre.z < 0.1,
        "the red triangle is in the middle: {centre}"
    );
    assert!(
        img.get(1, 1).z > 0.9,
        "the corner shows the blue background"
    );
    ok(
        &[
            "render", "-q", "--mesh", "tri.obj", "--size", "16x16", "--spp", "1", "-o", "o.png",
        ],
        d,
    );
    // a minimal glTF: one triangle in an embedded buffer
    let bytes: Vec<u8> = [-1f32, -1.0, 0.0, 1.0, -1.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let b64 = base64(&bytes);
    let gltf = format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"scene":0,"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]}}],
"bufferViews":[{{"buffer":0,"byteLength":36}}],
"buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#
    );
    std::fs::write(d.join("tri.gltf"), gltf).unwrap();
    ok(
        &[
            "render", "-q", "--scene", "tri.gltf", "--size", "16x16", "--spp", "1", "-o", "g.png",
        ],
        d,
    );
}

fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[test]
fn bad_scenes_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("empty.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
    std::fs::write(d.join("nan.obj"), "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(d.join("range.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    std::fs::write(
        d.join("tex.toml"),
        "[[object]]\nmesh = \"sphere:8\"\n[object.material]\ntexture = \"missing.png\"\n",
    )
    .unwrap();
    std::fs::write(
        d.join("key.toml"),
        "[[object]]\nmesh = \"teapot\"\ncolour = [1, 0, 0]\n",
    )
    .unwrap();
    let before: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    bad(
        &["render", "--mesh", "empty.obj", "-o", "a.png"],
        d,
        "empty.obj",
        "no faces",
    );
    bad(
        &["render", "--mesh", "nan.obj", "-o", "a.png"],
        d,
        "nan.obj",
        "",
    );
    bad(
        &["render", "--mesh", "range.obj", "-o", "a.png"],
        d,
        "range.obj",
        "",
    );
    bad(
        &["render", "--scene", "tex.toml", "-o", "a.png"],
        d,
        "missing.png",
        "",
    );
    bad(
        &["render", "--scene", "key.toml", "-o", "a.png"],
        d,
        "colour",
        "",
    );
    bad(
        &["render", "--mesh", "nothing.obj", "-o", "a.png"],
        d,
        "nothing.obj",
        "",
    );
    bad(
        &[
            "render", "--mesh", "sphere:8", "--eye", "0,0,0", "--target", "0,0,0", "-o", "a.png",
        ],
        d,
        "camera",
        "",
    );
    bad(
        &["render", "--mapping", "matcap", "-o", "a.png"],
        d,
        "matcap",
        "square",
    );
    bad(
        &[
            "render",
            "--mapping",
            "raytrace",
            "--per-vertex",
            "-o",
            "a.png",
        ],
        d,
        "per-vertex",
        "",
    );
    bad(&["render", "--spp", "0", "-o", "a.png"], d, "spp", "");
    let after: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(
        before.len(),
        after.len(),
        "a failed render left a file behind"
    );
}

#[test]
fn probe_writes_cube_faces_and_sphere_maps() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let probe = ["probe", "-q", "--mesh", "teapot", "--at", "0,0,3"];
    ok(
        &[
            &probe[..],
            &["--to", "cube", "--size", "16", "-o", "p_{face}.hdr"],
        ]
        .concat(),
        d,
    );
    assert!(d.join("p_posx.hdr").exists() && d.join("p_negz.hdr").exists());
    ok(
        &[
            &probe[..],
            &["--to", "sphere", "--size", "32", "-o", "p.png"],
        ]
        .concat(),
        d,
    );
    let p = mirrorball_io::read_image(&d.join("p.png"), 1 << 20).unwrap();
    assert_eq!((p.width(), p.height()), (32, 32));
}

#[test]
fn demo_shows_probes_beating_the_plain_cube_map() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &["demo", "-q", "-o", "demo", "--size", "48x36", "--spp", "1"],
        d,
    );
    // the demo's scene, rendered with probes from each object's centre and with a sphere map
    // made for another view: both differ from the plain mappings
    let scene = d.join("demo/scene.toml").display().to_string();
    let base = [
        "render",
        "-q",
        "--scene",
        scene.as_str(),
        "--size",
        "48x36",
        "--spp",
        "1",
    ];
    let cube = ["--mapping", "cube"];
    let sphere = ["--mapping", "sphere"];
    for (out, extra) in [
        ("cube.png", &cube[..]),
        (
            "probe.png",
            &[&cube[..], &["--probe-at", "centre"]].concat(),
        ),
        ("sphere.png", &sphere[..]),
        (
            "stale.png",
            &[&sphere[..], &["--sphere-from-view", "5,1.6,0"]].concat(),
        ),
    ] {
        ok(&[&base[..], extra, &["-o", out]].concat(), d);
    }
    let differs = |a: &str, b: &str| {
        let out = ok(&["compare", a, b, "--json"], d);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["stats"]["mean_abs"].as_f64().unwrap()
    };
    assert!(differs("cube.png", "probe.png") > 0.001);
    assert!(differs("sphere.png", "stale.png") > 0.001);
    bad(&["render", "--probe-at", "middle"], d, "middle", "centre");
    let html = std::fs::read_to_string(d.join("demo/index.html")).unwrap();
    for f in [
        "raytraced.png",
        "diff_cube.png",
        "diff_sphere.png",
        "diff_probe.png",
    ] {
        assert!(html.contains(f), "index.html lacks {f}");
        assert!(d.join("demo").join(f).exists(), "{f} missing");
    }
    let results = std::fs::read_to_string(d.join("demo/results.json")).unwrap();
    let res: serde_json::Value = serde_json::from_str(&results).unwrap();
    let err_of = |name: &str| {
        let r = res["results"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["image"] == name);
        r.unwrap()["stats"]["mean_abs"].as_f64().unwrap()
    };
    assert!(
        err_of("probe.png") < err_of("cube.png"),
        "probes should beat the plain cube map"
    );
    // the material balls: at roughness 0 the split sum is exact, so the metal mirror ball
    // differs from Monte Carlo by no more than its noise; rough metal by the split sum's error
    assert!(
        html.contains("balls.html"),
        "index.html links the material balls"
    );
    let page = std::fs::read_to_string(d.join("demo/balls.html")).unwrap();
    assert!(page.contains("diff_balls_cube.png") && page.contains("metal 0.5"));
    let balls: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("demo/balls.json")).unwrap()).unwrap();
    let rows = balls["balls"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    let mirror = &rows[0];
    assert_eq!(mirror["ball"], "metal 0");
    let split = mirror["split_sum"].as_f64().unwrap();
    assert!(
        split <= mirror["monte_carlo_noise"].as_f64().unwrap() + 1e-4,
        "{mirror}"
    );
    for f in [
        "balls_cube.png",
        "balls_direct.png",
        "balls_raytraced.png",
        "diff_balls_baking.png",
    ] {
        assert!(d.join("demo").join(f).exists(), "{f} missing");
    }
    // the room: the parallax-corrected probe beats the probe read at infinite distance on
    // the mirror sphere (3x and more at the demo's default size; less at 48 x 36)
    assert!(html.contains("room.html"), "index.html links the room");
    let room: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("demo/room.json")).unwrap()).unwrap();
    let gain = room["mirror_error_uncorrected_over_corrected"]
        .as_f64()
        .unwrap();
    assert!(gain > 1.5, "{room}");
    for f in [
        "room_probe.png",
        "diff_room_probe.png",
        "diff_room_infinite.png",
    ] {
        assert!(d.join("demo").join(f).exists(), "{f} missing");
    }
}

#[test]
fn output_folders_are_made_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "faces/{face}.hdr",
            "--to",
            "cube",
            "--size",
            "8",
        ],
        d,
    );
    assert!(d.join("faces/negz.hdr").exists());
    ok(
        &[
            "render",
            "-q",
            "--size",
            "16x12",
            "--spp",
            "1",
            "-o",
            "out/a/r.png",
        ],
        d,
    );
    assert!(d.join("out/a/r.png").exists());
    // a folder that cannot be made stops the command before it renders
    std::fs::write(d.join("file"), b"x").unwrap();
    let out = run(&["render", "--size", "16x12", "-o", "file/r.png"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("file/r.png: cannot write"), "{err}");
    assert!(
        !err.contains("rendering"),
        "it stopped before rendering: {err}"
    );
    // a command refused after its folders were made leaves none behind
    let refused = [
        "convert",
        "builtin:sky",
        "gone/deeper/{face}.exr",
        "--to",
        "cube",
    ];
    let over = ["--size", "4096", "--max-memory", "1G"];
    bad(&[&refused[..], &over].concat(), d, "", "memory limit");
    assert!(!d.join("gone").exists());
}
