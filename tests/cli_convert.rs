//! The `convert` and `info` commands through the real binary, in temporary folders.

mod common;

use common::{bad, files_in, ok};
use std::path::Path;

const LAYOUTS: [(&str, &str); 9] = [
    ("latlong", "latlong.exr"),
    ("cube", "cube_{face}.exr"),
    ("hcross", "hcross.exr"),
    ("vcross", "vcross.exr"),
    ("hstrip", "hstrip.exr"),
    ("vstrip", "vstrip.exr"),
    ("sphere", "sphere.exr"),
    ("angular", "angular.exr"),
    ("octahedral", "octahedral.exr"),
];

fn mean_abs_diff(a: &Path, b: &Path) -> f64 {
    let img = |p: &Path| mirrorball_io::read_image(p, 1 << 28).unwrap();
    let (x, y) = (img(a), img(b));
    assert_eq!((x.width(), x.height()), (y.width(), y.height()));
    let mut s = 0.0;
    for (p, q) in x.texels().iter().zip(y.texels()) {
        s += (*p - *q).truncate().abs().max_element() as f64;
    }
    s / x.len() as f64
}

#[test]
fn every_pair_of_layouts_converts() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, file) in LAYOUTS {
        ok(
            &[
                "convert",
                "builtin:smooth",
                file,
                "--to",
                name,
                "--size",
                "32",
                "-q",
            ],
            d,
        );
    }
    for (from, src) in LAYOUTS {
        for (to, _) in LAYOUTS {
            let out = if to == "cube" {
                format!("{from}_to_{to}_{{face}}.exr")
            } else {
                format!("{from}_to_{to}.exr")
            };
            ok(
                &[
                    "convert", src, &out, "--from", from, "--to", to, "--size", "32", "-q",
                ],
                d,
            );
            // converting the built-in directly gives (nearly) the same map
            if to != "cube" {
                let direct = LAYOUTS.iter().find(|l| l.0 == to).unwrap().1;
                let e = mean_abs_diff(&d.join(&out), &d.join(direct));
                // a sphere map squeezes the whole back hemisphere into a thin ring at its rim,
                // so at 32 texels it carries less of the environment than the others
                let tol = if from == "sphere" { 0.03 } else { 0.01 };
                assert!(e < tol, "{from} -> {to}: mean difference {e}");
            }
        }
    }
}

#[test]
fn layout_is_detected_from_the_aspect_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, file) in [
        ("latlong", "a.hdr"),
        ("hcross", "b.hdr"),
        ("vcross", "c.hdr"),
        ("hstrip", "d.hdr"),
        ("vstrip", "e.hdr"),
    ] {
        ok(
            &[
                "convert",
                "builtin:sky",
                file,
                "--to",
                name,
                "--size",
                "16",
                "-q",
            ],
            d,
        );
        let out = ok(&["info", file, "--json"], d);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["layout"], name, "{file}");
        ok(
            &[
                "convert", file, "back.hdr", "--to", "latlong", "--size", "16", "-q",
            ],
            d,
        );
    }
    ok(
        &[
            "convert",
            "builtin:sky",
            "s.hdr",
            "--to",
            "sphere",
            "--size",
            "16",
            "-q",
        ],
        d,
    );
    // mirrorball names the layout in the file (tests/metadata.rs); the same texels written
    // without the name need --from
    ok(&["convert", "s.hdr", "x.hdr", "--to", "latlong", "-q"], d);
    let img = mirrorball_io::read_image(&d.join("s.hdr"), 1 << 20).unwrap();
    mirrorball_io::write_image(&img, &d.join("t.hdr"), &Default::default()).unwrap();
    bad(
        &["convert", "t.hdr", "y.hdr", "--to", "latlong"],
        d,
        "t.hdr",
        "--from",
    );
}

#[test]
fn info_reports_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "builtin:smooth",
            "m.exr",
            "--to",
            "latlong",
            "--size",
            "32",
            "-q",
        ],
        d,
    );
    let out = ok(&["info", "m.exr", "--json"], d);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["width"], 64);
    assert_eq!(v["height"], 32);
    assert_eq!(v["stats"]["nan"], 0);
    let mean = v["stats"]["mean"][0].as_f64().unwrap();
    assert!((mean - 0.5).abs() < 0.1, "mean {mean}");
    let text = ok(&["info", "m.exr"], d);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("64 x 32") && text.contains("latlong"),
        "{text}"
    );
}

/// Writes the files `bad_inputs_fail_cleanly` feeds to `convert`: good HDR and EXR maps, both
/// truncated, an EXR magic number followed by garbage, an HDR header declaring 100000 x
/// 100000 texels, a DWAA EXR with its blocks scrambled, and a 1000 x 700 image to pass as a
/// cross.
fn write_bad_inputs(d: &Path) {
    for out in ["good.hdr", "good.exr"] {
        ok(
            &[
                "convert",
                "builtin:sky",
                out,
                "--to",
                "latlong",
                "--size",
                "64",
                "-q",
            ],
            d,
        );
    }
    let hdr = std::fs::read(d.join("good.hdr")).unwrap();
    std::fs::write(d.join("truncated.hdr"), &hdr[..hdr.len() / 2]).unwrap();
    let exr = std::fs::read(d.join("good.exr")).unwrap();
    std::fs::write(d.join("truncated.exr"), &exr[..exr.len() / 2]).unwrap();
    let mut garbage = vec![0x76, 0x2f, 0x31, 0x01];
    garbage.extend((0..1000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8));
    std::fs::write(d.join("garbage.exr"), &garbage).unwrap();
    std::fs::write(
        d.join("huge.hdr"),
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 100000\n",
    )
    .unwrap();
    let dwaa = concat!(env!("CARGO_MANIFEST_DIR"), "/crates/io/tests/data/dwaa.exr");
    let mut dwaa = std::fs::read(dwaa).unwrap();
    let half = dwaa.len() / 2;
    for (k, b) in dwaa[half..].iter_mut().enumerate() {
        *b ^= (k as u8).wrapping_mul(151).wrapping_add(7);
    }
    std::fs::write(d.join("dwaa.exr"), &dwaa).unwrap();
    ok(
        &[
            "convert",
            "builtin:sky",
            "wide.png",
            "--to",
            "latlong",
            "--size",
            "350",
            "-q",
        ],
        d,
    );
    let img = mirrorball_io::read_image(&d.join("wide.png"), 1 << 28).unwrap();
    let cropped = img.crop(0, 0, 700, 350);
    let mut big = mirrorball_core::Image::new(1000, 700, glam::Vec4::ONE);
    big.paste(&cropped, 0, 0);
    let opts = mirrorball_io::WriteOptions::default();
    mirrorball_io::write_image(&big, &d.join("cross.png"), &opts).unwrap();
}

#[test]
fn bad_inputs_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_bad_inputs(d);
    let before = files_in(d);
    // (arguments of convert, what the message names, what it says)
    let cases = [
        (
            "truncated.hdr o1.exr --to hcross",
            "truncated.hdr",
            "truncated",
        ),
        ("truncated.exr o2.exr --to hcross", "truncated.exr", ""),
        ("garbage.exr o3.exr --to hcross", "garbage.exr", ""),
        ("huge.hdr o4.exr --to hcross", "huge.hdr", "limit"),
        ("dwaa.exr o5.exr --to hcross", "dwaa.exr", ""),
        (
            "cross.png o6.exr --from hcross --to latlong",
            "cross.png",
            "1000x700",
        ),
        ("good.hdr good.hdr --to latlong", "good.hdr", "input"),
        ("good.hdr ./good.hdr --to latlong", "good.hdr", "input"),
        ("missing.hdr o7.exr --to latlong", "missing.hdr", ""),
        ("good.hdr o8.exr --to cube", "o8.exr", "{face}"),
        ("good.hdr o9.txt --to latlong", "o9.txt", ""),
        ("builtin:nope o10.exr --to latlong", "builtin:nope", ""),
    ];
    for (args, name, what) in cases {
        let args: Vec<&str> = ["convert"].into_iter().chain(args.split(' ')).collect();
        bad(&args, d, name, what);
    }
    // nothing was written by any failing command
    assert_eq!(files_in(d), before, "a failed command left a file behind");
}

#[test]
fn non_finite_texels_are_reported_not_spread() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut img = mirrorball_core::Image::new(16, 8, glam::Vec4::ONE);
    img.set(3, 2, glam::Vec4::new(f32::NAN, 0.0, 0.0, 1.0));
    img.set(4, 2, glam::Vec4::new(f32::INFINITY, 0.0, 0.0, 1.0));
    let raw = mirrorball_io::WriteOptions {
        allow_non_finite: true,
        ..mirrorball_io::WriteOptions::default()
    };
    mirrorball_io::write_image(&img, &d.join("nan.exr"), &raw).unwrap();
    let out = ok(&["info", "nan.exr", "--json"], d);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (v["stats"]["nan"].as_u64(), v["stats"]["inf"].as_u64()),
        (Some(1), Some(1))
    );
    bad(
        &["convert", "nan.exr", "o.exr", "--to", "hcross"],
        d,
        "nan.exr",
        "NaN",
    );
    assert!(!d.join("o.exr").exists());
    ok(
        &[
            "convert",
            "nan.exr",
            "fixed.exr",
            "--to",
            "latlong",
            "--replace-non-finite",
            "-q",
        ],
        d,
    );
    let out = ok(&["info", "fixed.exr", "--json"], d);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stats"]["nan"], 0);
    assert_eq!(v["stats"]["inf"], 0);
}

#[test]
fn rotation_and_mirror_change_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "builtin:grid",
            "a.exr",
            "--to",
            "latlong",
            "--size",
            "32",
            "-q",
        ],
        d,
    );
    ok(
        &[
            "convert", "a.exr", "r.exr", "--to", "latlong", "--size", "32", "--rotate", "180,0,0",
            "-q",
        ],
        d,
    );
    ok(
        &[
            "convert", "r.exr", "rr.exr", "--to", "latlong", "--size", "32", "--rotate",
            "-180,0,0", "-q",
        ],
        d,
    );
    assert!(mean_abs_diff(&d.join("a.exr"), &d.join("r.exr")) > 0.05);
    assert!(mean_abs_diff(&d.join("a.exr"), &d.join("rr.exr")) < 1e-4);
    ok(
        &[
            "convert",
            "a.exr",
            "m.exr",
            "--to",
            "latlong",
            "--size",
            "32",
            "--mirror-x",
            "-q",
        ],
        d,
    );
    assert!(mean_abs_diff(&d.join("a.exr"), &d.join("m.exr")) > 0.05);
}

#[test]
fn ldr_output_takes_exposure_and_tonemap() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "builtin:sky",
            "a.png",
            "--to",
            "hcross",
            "--size",
            "16",
            "-q",
        ],
        d,
    );
    ok(
        &[
            "convert",
            "builtin:sky",
            "b.png",
            "--to",
            "hcross",
            "--size",
            "16",
            "--exposure",
            "-2",
            "-q",
        ],
        d,
    );
    ok(
        &[
            "convert",
            "builtin:sky",
            "c.jpg",
            "--to",
            "hcross",
            "--size",
            "16",
            "--tonemap",
            "aces",
            "-q",
        ],
        d,
    );
    ok(
        &[
            "convert",
            "builtin:sky",
            "d.png",
            "--to",
            "hcross",
            "--size",
            "16",
            "--png16",
            "-q",
        ],
        d,
    );
    let mean = |f: &str| {
        let v: serde_json::Value =
            serde_json::from_slice(&ok(&["info", f, "--json"], d).stdout).unwrap();
        v["stats"]["mean"][2].as_f64().unwrap()
    };
    let (a, b) = (mean("a.png"), mean("b.png"));
    assert!(b < a * 0.5, "exposure -2 should darken: {a} -> {b}");
}

#[test]
fn a_closed_pipe_ends_quietly() {
    // regression: `mirrorball compare a b | head -1` panicked in println! on the broken pipe
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "builtin:sky",
            "a.png",
            "--to",
            "latlong",
            "--size",
            "64",
            "-q",
        ],
        d,
    );
    for args in [vec!["compare", "a.png", "a.png"], vec!["info", "a.png"]] {
        let mut child = common::bin()
            .args(&args)
            .current_dir(d)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader goes away before anything is written
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
}

#[test]
fn a_mirror_ball_is_cut_out_of_a_photograph_with_disc() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "ball.png",
            "--to",
            "sphere",
            "--size",
            "64",
        ],
        d,
    );
    // the ball placed in a larger picture, at (20, 10), on a grey background
    let ball = mirrorball_io::read_image(&d.join("ball.png"), 1 << 20).unwrap();
    let photo = mirrorball_core::Image::from_fn(100, 80, |i, j| {
        if (20..84).contains(&i) && (10..74).contains(&j) {
            ball.get(i - 20, j - 10)
        } else {
            glam::Vec4::new(0.5, 0.5, 0.5, 1.0)
        }
    });
    let wopts = mirrorball_io::WriteOptions::default();
    mirrorball_io::write_image(&photo, &d.join("photo.png"), &wopts).unwrap();
    let to = ["--to", "latlong", "--size", "32", "-q"];
    ok(
        &[
            &["convert", "ball.png", "a.exr", "--from", "sphere"][..],
            &to,
        ]
        .concat(),
        d,
    );
    let cut = [
        "convert",
        "photo.png",
        "b.exr",
        "--from",
        "sphere",
        "--disc",
        "52,42,32",
    ];
    ok(&[&cut[..], &to].concat(), d);
    assert_eq!(
        std::fs::read(d.join("a.exr")).unwrap(),
        std::fs::read(d.join("b.exr")).unwrap()
    );
    // a photograph without --disc is told about it; a disc must fit and needs its layout
    let c = ["convert", "photo.png", "c.exr", "--to", "latlong"];
    let with = |extra: &[&'static str]| [&c[..], extra].concat();
    let msg = bad(&with(&["--from", "sphere"]), d, "photo.png", "square");
    assert!(msg.contains("--disc CX,CY,R"), "{msg}");
    let outside = with(&["--from", "sphere", "--disc", "90,42,32"]);
    bad(&outside, d, "photo.png", "reaches outside");
    bad(
        &with(&["--disc", "52,42,32"]),
        d,
        "photo.png",
        "sphere or angular",
    );
    bad(
        &with(&["--from", "sphere", "--disc", "1,2"]),
        d,
        "1,2",
        "CX,CY,R",
    );
    assert!(!d.join("c.exr").exists());
}
