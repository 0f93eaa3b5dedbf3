//! `compare` through the real binary: its numbers, figure and JSON, and `--fail-above` for
//! scripts and CI.

mod common;

use common::{bad, ok, run};

#[test]
fn compare_measures_and_draws_the_difference() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sky = [
        "convert",
        "builtin:sky",
        "--to",
        "latlong",
        "--size",
        "32",
        "-q",
    ];
    ok(&[&sky[..], &["a.png"]].concat(), d);
    let out = ok(&["compare", "a.png", "a.png", "--json"], d);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stats"]["max"], 0.0);
    assert_eq!(v["flip"], 0.0);
    ok(&[&sky[..], &["b.png", "--rotate", "5,0,0"]].concat(), d);
    ok(&["compare", "a.png", "b.png", "-q", "-o", "c.png"], d);
    assert!(d.join("c.png").exists());
    ok(
        &[
            "convert",
            "builtin:sky",
            "small.png",
            "--to",
            "latlong",
            "--size",
            "16",
            "-q",
        ],
        d,
    );
    let err = run(&["compare", "a.png", "small.png"], d);
    assert_eq!(err.status.code(), Some(2), "sizes differ");
}

#[test]
fn compare_fails_above_the_limits_it_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "render", "-q", "--size", "24x18", "--spp", "1", "-o", "a.exr",
        ],
        d,
    );
    ok(
        &[
            "render", "-q", "--size", "24x18", "--spp", "1", "--blend", "mix:0.5", "-o", "b.exr",
        ],
        d,
    );
    ok(
        &[
            "compare",
            "a.exr",
            "a.exr",
            "--fail-above",
            "mae=0",
            "--fail-above",
            "max=0",
        ],
        d,
    );
    let out = run(
        &[
            "compare",
            "a.exr",
            "b.exr",
            "--fail-above",
            "mae=0.001",
            "-o",
            "f.png",
        ],
        d,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("b.exr against a.exr: mae") && err.contains("is above 0.001"),
        "{err}"
    );
    assert!(
        d.join("f.png").exists(),
        "the figure is written all the same"
    );
    ok(
        &[
            "compare",
            "a.exr",
            "b.exr",
            "--fail-above",
            "flip=1",
            "--fail-above",
            "over=1",
        ],
        d,
    );
    bad(
        &["compare", "a.exr", "b.exr", "--fail-above", "psnr=3"],
        d,
        "psnr",
        "unknown metric",
    );
    bad(
        &["compare", "a.exr", "b.exr", "--fail-above", "mae=-1"],
        d,
        "mae=-1",
        "at least 0",
    );
}
