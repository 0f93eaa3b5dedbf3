//! Hostile input through the real binary: absurd sizes, bounce counts and exposures, cube
//! sets that cannot be written whole. Every case runs under a 4 GiB address-space limit and a
//! 15 s time limit (an allocation bomb or a runaway recursion fails the test instead of taking
//! the machine) and must exit 2 with a message naming the problem, no panic, and no output.

mod common;
#[path = "../crates/io/tests/common/hostile.rs"]
mod hostile;

use common::{files_in, ok, run_limited, ADDRESS_SPACE};
use std::path::Path;

/// Runs `mirrorball ARGS` in `dir` under the 4 GiB address-space limit and the time limit.
fn limited(args: &[&str], dir: &Path) -> (Option<i32>, String) {
    run_limited(args, dir, ADDRESS_SPACE)
}

/// A case that must fail cleanly: exit 2 (not 124 for the time limit, not 101 for a panic,
/// not a signal for an abort), a message naming `name` and saying `what`, no file left.
fn refused(args: &[&str], name: &str, what: &str) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let before = files_in(d);
    let (code, err) = limited(args, d);
    assert_eq!(code, Some(2), "mirrorball {args:?}: {err}");
    assert!(
        err.contains(name),
        "{args:?}: the message should name {name}: {err}"
    );
    assert!(
        err.contains(what),
        "{args:?}: the message should say '{what}': {err}"
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(files_in(d), before, "{args:?} left a file");
}

#[test]
fn absurd_map_sizes_are_refused_before_anything_is_allocated() {
    let small = ["-q", "--size", "16x12", "--spp", "1", "-o", "o.png"];
    let cube = ["render", "--mapping", "cube", "--cube-size", "4294967295"];
    refused(
        &[&cube[..], &small[..]].concat(),
        "cube map",
        "over the limit",
    );
    let cube = ["render", "--mapping", "cube", "--cube-size", "100000"];
    refused(
        &[&cube[..], &small[..]].concat(),
        "cube map",
        "over the limit",
    );
    let sphere = ["render", "--mapping", "sphere", "--sphere-size", "100000"];
    refused(
        &[&sphere[..], &small[..]].concat(),
        "sphere map",
        "over the limit",
    );
    let zero = ["render", "--mapping", "cube", "--cube-size", "0"];
    refused(&[&zero[..], &small[..]].concat(), "cube map", "at least 1");
    let probe = [
        "probe",
        "-q",
        "--to",
        "cube",
        "--size",
        "16384",
        "-o",
        "p_{face}.exr",
    ];
    refused(&probe, "probe", "over the limit");
    for to in ["hcross", "cube"] {
        let out = if to == "cube" {
            "c_{face}.exr"
        } else {
            "c.exr"
        };
        let convert = [
            "convert",
            "-q",
            "builtin:sky",
            out,
            "--to",
            to,
            "--size",
            "32768",
        ];
        refused(&convert, "output", "over the limit");
    }
}

#[test]
fn bounce_counts_are_capped() {
    let deep = [
        "render",
        "--mapping",
        "raytrace",
        "--max-depth",
        "5000",
        "-o",
        "o.png",
    ];
    refused(&deep, "5000", "0..=256");
    // inside a closed mirror box every ray bounces the full 256 times: no stack overflow
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("box.toml"),
        "[camera]\neye = [0.2, 0.1, 0.3]\ntarget = [1, 0.3, -1]\nwidth = 8\nheight = 6\n\
         [[object]]\nmesh = \"cube\"\nscale = 3\n",
    )
    .unwrap();
    let args = [
        "render",
        "-q",
        "--scene",
        "box.toml",
        "--mapping",
        "raytrace",
        "--max-depth",
        "256",
        "--spp",
        "1",
        "-o",
        "box.png",
    ];
    let (code, err) = limited(&args, d);
    assert!(code == Some(0), "256 bounces inside a mirror box: {err}");
    assert!(d.join("box.png").is_file());
}

#[test]
fn outputs_that_would_hold_infinities_are_refused() {
    let render = [
        "render",
        "-q",
        "--size",
        "16x12",
        "--spp",
        "1",
        "--exposure",
        "130",
    ];
    refused(
        &[&render[..], &["-o", "o.exr"]].concat(),
        "o.exr",
        "not be finite",
    );
    refused(
        &[&render[..], &["-o", "o.hdr"]].concat(),
        "o.hdr",
        "--exposure",
    );
    let half = [
        "convert",
        "-q",
        "builtin:sky",
        "h.exr",
        "--to",
        "latlong",
        "--size",
        "32",
    ];
    refused(
        &[&half[..], &["--half", "--exposure", "20"]].concat(),
        "h.exr",
        "--half",
    );
    // the same picture at a sane exposure is written
    let dir = tempfile::tempdir().unwrap();
    ok(&[&half[..], &["--half"]].concat(), dir.path());
}

#[test]
fn a_cube_set_that_cannot_be_written_whole_leaves_the_old_set() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let convert = [
        "convert",
        "-q",
        "builtin:sky",
        "f_{face}.hdr",
        "--to",
        "cube",
    ];
    ok(&[&convert[..], &["--size", "8"]].concat(), d);
    let old: Vec<Vec<u8>> = ["posx", "negx", "posy", "negy", "posz"]
        .iter()
        .map(|f| std::fs::read(d.join(format!("f_{f}.hdr"))).unwrap())
        .collect();
    std::fs::remove_file(d.join("f_negz.hdr")).unwrap();
    std::fs::create_dir(d.join("f_negz.hdr")).unwrap();
    let (code, err) = limited(&[&convert[..], &["--size", "16"]].concat(), d);
    assert!(code != Some(0), "a folder in the set's place must fail it");
    assert!(
        err.contains("f_negz.hdr") && !err.contains("panicked"),
        "{err}"
    );
    for (f, bytes) in ["posx", "negx", "posy", "negy", "posz"].iter().zip(&old) {
        let now = std::fs::read(d.join(format!("f_{f}.hdr"))).unwrap();
        assert_eq!(
            &now, bytes,
            "f_{f}.hdr was replaced by a face of the failed set"
        );
    }
    let names: Vec<String> = files_in(d)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| !n.ends_with(".tmp") && !n.ends_with(".old")),
        "{names:?}"
    );
}

#[test]
fn no_file_a_scene_reads_is_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "env.hdr",
            "--to",
            "latlong",
            "--size",
            "16",
        ],
        d,
    );
    ok(
        &[
            "convert",
            "-q",
            "builtin:grid",
            "tex.png",
            "--to",
            "latlong",
            "--size",
            "8",
        ],
        d,
    );
    ok(
        &[
            "convert",
            "-q",
            "builtin:smooth",
            "kd.png",
            "--to",
            "latlong",
            "--size",
            "8",
        ],
        d,
    );
    std::fs::write(
        d.join("s.toml"),
        "[environment]\nfile = \"env.hdr\"\n[[object]]\nmesh = \"sphere:8\"\n\
         [object.material]\ntexture = \"tex.png\"\n",
    )
    .unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl red\nKd 1 0 0\nmap_Kd kd.png\n").unwrap();
    std::fs::write(
        d.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl red\n\
         f 1/1 2/2 3/3\n",
    )
    .unwrap();
    let snapshot = |d: &Path| {
        ["env.hdr", "tex.png", "kd.png", "s.toml", "m.mtl", "m.obj"]
            .map(|f| std::fs::read(d.join(f)).unwrap())
    };
    let before = snapshot(d);
    let small = ["-q", "--spp", "1"];
    for (args, victim) in [
        (
            vec!["render", "--texture", "tex.png", "-o", "tex.png"],
            "tex.png",
        ),
        (
            vec!["render", "--scene", "s.toml", "-o", "env.hdr"],
            "env.hdr",
        ),
        (
            vec!["render", "--scene", "s.toml", "-o", "./tex.png"],
            "tex.png",
        ),
        (
            vec![
                "probe", "--scene", "s.toml", "--to", "latlong", "-o", "env.hdr",
            ],
            "env.hdr",
        ),
        (vec!["render", "--mesh", "m.obj", "-o", "kd.png"], "kd.png"),
    ] {
        let args: Vec<&str> = args.into_iter().chain(small).collect();
        let (code, err) = limited(&args, d);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(
            err.contains(victim) && err.contains("input"),
            "{args:?}: {err}"
        );
    }
    assert!(snapshot(d) == before, "an input was changed");
}

#[test]
fn meshes_over_the_triangle_limit_are_refused_before_they_are_built() {
    // sphere:2048 (16.8 million triangles, about 4.4 GB to render) under the default limit
    let big = [
        "render",
        "--mesh",
        "sphere:2048",
        "--size",
        "8x6",
        "--spp",
        "1",
        "-o",
        "o.png",
    ];
    refused(&big, "sphere:2048", "--max-triangles");
    let small = [
        "render",
        "--mesh",
        "sphere:8",
        "--max-triangles",
        "100",
        "-o",
        "o.png",
    ];
    refused(
        &small,
        "224 triangles, more than the limit of 100",
        "--max-triangles",
    );
}

#[test]
fn one_memory_budget_refuses_decoding_resampling_rendering_and_meshes_past_it() {
    // a valid 16384 x 16384 image (17 MB on disk, 4 GiB of texels): over the default 4 GiB
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("big.hdr"), hostile::hdr_flat(16384, 16384)).unwrap();
    let (code, err) = limited(&["info", "big.hdr"], d);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("big.hdr: decoding its 16384x16384 texels needs"),
        "{err}"
    );
    assert!(err.contains("over the memory limit of 4.00 GiB"), "{err}");
    assert!(err.contains("--max-memory"), "{err}");
    // within a budget it is read
    std::fs::write(d.join("small.hdr"), hostile::hdr_flat(512, 256)).unwrap();
    ok(&["info", "small.hdr", "--max-memory", "64M"], d);

    let convert = [
        "convert",
        "-q",
        "builtin:sky",
        "c/{face}.exr",
        "--to",
        "cube",
    ];
    let big = ["--size", "4096", "--max-memory", "1G"];
    refused(
        &[&convert[..], &big[..]].concat(),
        "the output needs",
        "over the memory limit",
    );
    let render = [
        "render",
        "-q",
        "--spp",
        "1",
        "-o",
        "o.png",
        "--max-memory",
        "500M",
    ];
    let frame = ["--size", "8000x8000"];
    refused(
        &[&render[..], &frame[..]].concat(),
        "the rendered image",
        "over the memory limit",
    );
    let sphere = [
        "--mapping",
        "sphere",
        "--sphere-size",
        "8192",
        "--size",
        "16x16",
    ];
    refused(
        &[&render[..], &sphere[..]].concat(),
        "the sphere map",
        "over the memory limit",
    );

    let scene = "[[object]]\nmesh = \"sphere:1024\"\n";
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let args = [
        "render", "-q", "--scene", "s.toml", "--size", "16x16", "-o", "o.png",
    ];
    let (code, err) = limited(&[&args[..], &["--max-memory", "1G"]].concat(), d);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("s.toml: building its 4190208 triangles needs"),
        "{err}"
    );
    assert!(!d.join("o.png").exists());

    let (code, err) = limited(&["info", "small.hdr", "--max-memory", "4X"], d);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("not a unit of size"), "{err}");
}
