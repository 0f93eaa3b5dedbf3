//! `mirrorball prefilter` through the real binary: every output written, KTX2 levels equal to
//! the per-level files, the schedule in the metadata, and bad options refused with nothing
//! written.

mod common;

use common::{bad, files_in, ok};
use mirrorball_io::ReadOptions;

#[test]
fn writes_every_map_and_the_ktx2_chain_equals_the_level_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = [
        "prefilter",
        "-q",
        "builtin:sky",
        "--size",
        "16",
        "--format",
        "rgba32f",
    ];
    ok(
        &[
            &base[..],
            &[
                "-o",
                "spec.ktx2",
                "--diffuse",
                "irr/{face}.exr",
                "--diffuse-size",
                "8",
            ],
            &["--sh", "sh.json", "--lut", "lut.exr", "--lut-size", "8"],
        ]
        .concat(),
        d,
    );
    ok(&[&base[..], &["-o", "spec/{level}/{face}.exr"]].concat(), d);
    let tex = mirrorball_io::read_ktx2(&d.join("spec.ktx2"), u64::MAX).unwrap();
    assert_eq!(tex.levels.len(), 5);
    let meta = tex.text("mirrorball.prefilter").unwrap();
    let meta: serde_json::Value = serde_json::from_str(meta).unwrap();
    assert_eq!(meta["schedule"], "linear");
    assert_eq!(meta["levels"][2]["alpha"], 0.25);
    for (k, faces) in tex.levels.iter().enumerate() {
        for (f, img) in faces.iter().enumerate() {
            let name = mirrorball_core::cube::FACE_TOKENS[f];
            let p = d.join(format!("spec/{k}/{name}.exr"));
            let face = mirrorball_io::read_image(&p, u64::MAX).unwrap();
            // both 32-bit floats: the same numbers
            for (a, b) in face.texels().iter().zip(img.texels()) {
                assert_eq!(a.truncate(), b.truncate(), "level {k} face {name}");
            }
        }
    }
    let opts = ReadOptions {
        layout: None,
        max_texels: u64::MAX,
        disc: None,
    };
    let irr = mirrorball_io::read_env(&d.join("irr/{face}.exr").to_string_lossy(), &opts).unwrap();
    assert_eq!(irr.face_size(0), (8, 8));
    let sh: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sh.json")).unwrap()).unwrap();
    assert_eq!(sh["radiance"].as_array().unwrap().len(), 9);
    assert_eq!(sh["irradiance"].as_array().unwrap().len(), 9);
    let lut = mirrorball_io::read_image(&d.join("lut.exr"), u64::MAX).unwrap();
    assert_eq!((lut.width(), lut.height()), (8, 8));
    // the irradiance of the sky, up, from SH and from the cube, agree within a few percent
    let up = irr.face(0, 2).get(4, 4);
    let e = &sh["irradiance"];
    let y0 = 0.282095;
    let y1 = 0.488603;
    let green = e[0][1].as_f64().unwrap() * y0 + e[1][1].as_f64().unwrap() * y1;
    assert!(
        ((up.y as f64) - green).abs() < 0.1 * green,
        "{} {green}",
        up.y
    );
}

#[test]
fn reads_its_own_ktx2_back_as_an_environment() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "sky.ktx2",
            "--to",
            "cube",
            "--size",
            "16",
        ],
        d,
    );
    ok(
        &[
            "prefilter",
            "-q",
            "sky.ktx2",
            "-o",
            "spec.ktx2",
            "--size",
            "8",
            "--zstd",
        ],
        d,
    );
    let out = ok(&["info", "spec.ktx2"], d);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("8 x 48"), "{text}");
}

#[test]
fn bad_options_are_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |extra: &[&str], name: &str, what: &str| {
        let args = [&["prefilter", "-q", "builtin:sky"][..], extra].concat();
        bad(&args, d, name, what);
        assert!(files_in(d).is_empty(), "{extra:?} wrote {:?}", files_in(d));
    };
    run(&["-o", "s.ktx2", "--size", "100"], "--size", "power of two");
    run(
        &["-o", "s.ktx2", "--size", "16", "--levels", "9"],
        "--levels",
        "between 1 and 5",
    );
    run(&["-o", "s.exr"], "s.exr", "{level}");
    run(&["--diffuse", "irr.exr"], "irr.exr", "{face}");
    run(&[], "nothing to write", "");
    run(
        &["-o", "s.ktx2", "--format", "bc7"],
        "bc7",
        "unknown texel format",
    );
    run(
        &["-o", "s.ktx2", "--schedule", "cubic"],
        "cubic",
        "unknown schedule",
    );
    run(
        &["-o", "s/{level}/{face}.tga"],
        "tga",
        "unknown output format",
    );
    // one output that cannot be written: none of the others is left
    std::fs::create_dir(d.join("lut.exr")).unwrap();
    let args = [
        "prefilter",
        "-q",
        "builtin:sky",
        "-o",
        "s.ktx2",
        "--size",
        "8",
        "--lut",
        "lut.exr",
    ];
    let out = common::run(&args, d);
    assert!(!out.status.success());
    assert!(!d.join("s.ktx2").exists());
    // the input as an output
    std::fs::remove_dir(d.join("lut.exr")).unwrap();
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "in.exr",
            "--to",
            "latlong",
            "--size",
            "16",
        ],
        d,
    );
    bad(
        &[
            "prefilter",
            "-q",
            "in.exr",
            "-o",
            "s.ktx2",
            "--lut",
            "in.exr",
        ],
        d,
        "in.exr",
        "also an input",
    );
    assert!(!d.join("s.ktx2").exists());
}

/// The largest difference of face `a` from face `b` mirrored left to right, in any channel,
/// relative to the larger of 1 and `b`'s texel.
fn mirrored_gap(a: &mirrorball_core::Image, b: &mirrorball_core::Image) -> f32 {
    let n = a.width();
    let mut gap = 0.0f32;
    for j in 0..n {
        for i in 0..n {
            let want = b.get(n - 1 - i, j);
            let d = (a.get(i, j) - want).abs().max_element();
            gap = gap.max(d / want.max_element().max(1.0));
        }
    }
    gap
}

#[test]
fn presets_write_each_engines_files_with_its_orientation() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = [
        "prefilter",
        "-q",
        "builtin:sky",
        "--size",
        "16",
        "--diffuse-size",
        "8",
    ];
    ok(
        &[&base[..], &["--preset", "bevy", "-o", "bevy"]].concat(),
        d,
    );
    ok(
        &[
            &base[..],
            &["--preset", "gltf", "-o", "gltf", "--lut-size", "16"],
        ]
        .concat(),
        d,
    );
    ok(
        &[&base[..], &["--preset", "filament", "-o", "fil"]].concat(),
        d,
    );
    ok(
        &[
            &base[..],
            &["-o", "plain.ktx2", "--diffuse", "plain_irr.ktx2"],
        ]
        .concat(),
        d,
    );
    let names = |sub: &str| -> Vec<String> {
        files_in(&d.join(sub))
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    };
    assert_eq!(names("bevy"), ["diffuse.ktx2", "specular.ktx2"]);
    assert_eq!(
        names("gltf"),
        ["lambertian.ktx2", "lut_ggx.png", "specular.ktx2"]
    );
    assert_eq!(names("fil"), ["fil_ibl.ktx", "fil_skybox.ktx", "sh.txt"]);
    let read = |p: &str| mirrorball_io::read_ktx2(&d.join(p), u64::MAX).unwrap();
    let (plain, bevy) = (read("plain.ktx2"), read("bevy/specular.ktx2"));
    // Bevy samples at (x, y, -z): its +Z face holds mirrorball's -Z face, mirrored left-right,
    // on every level (level 0 resampled, the others integrated)
    for k in 0..3 {
        let gap = mirrored_gap(&bevy.levels[k][4], &plain.levels[k][5]);
        assert!(gap < 2e-3, "level {k}: {gap}");
    }
    assert_eq!(read("gltf/specular.ktx2").levels, plain.levels);
    // Filament's ibl: 16 down to... a 16 face chain of cmgen's length, with the sh key
    let ibl = std::fs::read(d.join("fil/fil_ibl.ktx")).unwrap();
    assert_eq!(&ibl[..12], &mirrorball_io::ktx1::MAGIC);
    let levels = u32::from_le_bytes(ibl[56..60].try_into().unwrap());
    assert_eq!(levels, 1);
    let text = String::from_utf8_lossy(&ibl);
    assert!(text.contains("sh\0"));
    let sh = std::fs::read_to_string(d.join("fil/sh.txt")).unwrap();
    assert_eq!(sh.lines().count(), 9);
    assert!(sh
        .lines()
        .next()
        .unwrap()
        .ends_with("// L00, irradiance, pre-scaled base"));
    // three.js: its own PMREM's chain (16 down to 8 here), x mirrored, and the loader
    ok(
        &[&base[..], &["--preset", "three", "-o", "three"]].concat(),
        d,
    );
    assert_eq!(names("three"), ["mirrorball_pmrem.js", "specular.ktx2"]);
    let three = read("three/specular.ktx2");
    assert_eq!(three.levels.len(), 2);
    // every face mirrored left-right, +X and -X swapped (three.js reads them at (-x, y, z))
    for f in 0..6 {
        let gap = mirrored_gap(&three.levels[0][f], &plain.levels[0][[1, 0, 2, 3, 4, 5][f]]);
        assert!(gap < 2e-3, "face {f}: {gap}");
    }
    bad(
        &[
            "prefilter",
            "builtin:sky",
            "--size",
            "8",
            "--preset",
            "three",
            "-o",
            "t",
        ],
        d,
        "three",
        "16 or more",
    );
    bad(
        &[&base[..], &["--preset", "three", "-o", "t", "--zstd"]].concat(),
        d,
        "three",
        "--zstd",
    );
    bad(
        &[&base[..], &["--preset", "bevy"]].concat(),
        d,
        "-o DIR",
        "folder",
    );
    bad(
        &[
            &base[..],
            &["--preset", "bevy", "-o", "b2", "--sh", "x.json"],
        ]
        .concat(),
        d,
        "--preset",
        "leave out",
    );
    assert!(!d.join("t").exists() && !d.join("b2").exists());
}

#[test]
fn the_same_bytes_for_any_number_of_threads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut outs = Vec::new();
    for threads in ["1", "2", "3"] {
        let name = format!("s{threads}.ktx2");
        let irr = format!("i{threads}.ktx2");
        let sh = format!("h{threads}.json");
        let status = common::bin()
            .args([
                "prefilter",
                "-q",
                "builtin:sky",
                "--size",
                "16",
                "-o",
                &name,
            ])
            .args(["--diffuse", &irr, "--sh", &sh, "--format", "rgba32f"])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(d)
            .status()
            .unwrap();
        assert!(status.success());
        let read = |p: &str| std::fs::read(d.join(p)).unwrap();
        outs.push((read(&name), read(&irr), read(&sh)));
    }
    assert!(outs.windows(2).all(|w| w[0] == w[1]));
}
