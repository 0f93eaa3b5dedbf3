//! three.js, run in headless Chromium, against mirrorball: `prefilter --preset three` loaded
//! by the module it writes and rendered by three.js's own MeshStandardMaterial, held against
//! mirrorball's render of the same rough metal sphere; the KTX2 files read by npm's ktx-parse
//! and three.js's KTX2Loader.
//!
//! Needs node, a Chromium and `npm install` in scripts/validate (what .ci/run does); outside
//! CI the tests say what is missing and pass, under CI a missing tool fails them.

mod common;

use common::ok;
use mirrorball_core::Image;
use std::path::{Path, PathBuf};
use std::process::Command;

/// scripts/validate, when node, Chromium and the npm packages are all there.
fn validate_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/validate");
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let has = |cmd: &str| {
        Command::new(cmd)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let missing = if !has("node") {
        Some("node")
    } else if !has(&chromium) {
        Some("chromium")
    } else if !dir.join("node_modules/three/package.json").exists() {
        Some("three (npm install in scripts/validate)")
    } else {
        None
    };
    match missing {
        None => Some(dir),
        Some(what) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping the three.js test: {what} is missing");
            None
        }
        Some(what) => panic!("CI runs the three.js checks: {what} is missing"),
    }
}

/// Runs a node script of scripts/validate; panics with its output when it fails.
fn node(dir: &Path, script: &str, args: &[&str], cwd: &Path) -> String {
    let out = Command::new("node")
        .arg(dir.join(script))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run node");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "node {script} {args:?} failed:\n{text}"
    );
    text
}

/// A PFM of RGBA floats (rows bottom to top) as an image with its first row at the top.
fn read_pfm(path: &Path) -> Image {
    let bytes = std::fs::read(path).unwrap();
    let mut lines = bytes.splitn(4, |&b| b == b'\n');
    assert_eq!(lines.next().unwrap(), b"PF4");
    let dims = String::from_utf8(lines.next().unwrap().to_vec()).unwrap();
    let (w, h): (u32, u32) = {
        let mut it = dims.split(' ').map(|v| v.parse().unwrap());
        (it.next().unwrap(), it.next().unwrap())
    };
    lines.next().unwrap();
    let data = lines.next().unwrap();
    assert_eq!(data.len(), (w * h * 16) as usize);
    let f = |k: usize| f32::from_le_bytes(data[4 * k..4 * k + 4].try_into().unwrap());
    Image::from_fn(w, h, |i, j| {
        let k = 4 * ((h - 1 - j) * w + i) as usize;
        glam::Vec4::new(f(k), f(k + 1), f(k + 2), f(k + 3))
    })
}

/// Relative luminance errors of `b` against `a` over the sphere (three.js's covered pixels,
/// less a one-pixel rim): (mean, 99th percentile, bias of the summed luminance).
fn sphere_errors(three: &Image, reference: &Image) -> (f64, f64, f64) {
    let (w, h) = (three.width(), three.height());
    let covered = |i: u32, j: u32| three.get(i, j).w > 0.5;
    let lum = |v: glam::Vec4| (0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z) as f64;
    let (mut rel, mut sums) = (Vec::new(), (0.0, 0.0));
    for j in 1..h - 1 {
        for i in 1..w - 1 {
            let inside = covered(i, j)
                && covered(i - 1, j)
                && covered(i + 1, j)
                && covered(i, j - 1)
                && covered(i, j + 1);
            if !inside {
                continue;
            }
            let (t, r) = (lum(three.get(i, j)), lum(reference.get(i, j)));
            rel.push((t - r).abs() / r.max(1e-3));
            sums.0 += t;
            sums.1 += r;
        }
    }
    assert!(rel.len() > 40_000, "the sphere covers {} pixels", rel.len());
    rel.sort_by(f64::total_cmp);
    let mean = rel.iter().sum::<f64>() / rel.len() as f64;
    (mean, rel[rel.len() * 99 / 100], sums.0 / sums.1 - 1.0)
}

/// mirrorball's render of the sphere three.js draws: white metal of `roughness` from
/// builtin:sky, the source integrated at every pixel (direct), camera and size as in
/// three_render.mjs.
fn mirrorball_render(roughness: &str, out: &str, dir: &Path) -> Image {
    ok(
        &[
            "render",
            "-q",
            "--env",
            "builtin:sky",
            "--mesh",
            "sphere:512",
            "--blend",
            "pbr",
            "--metallic",
            "1",
            "--roughness",
            roughness,
            "--color",
            "1,1,1",
            "--mapping",
            "direct",
            "--multiscatter",
            "--eye",
            "0,0,3",
            "--target",
            "0,0,0",
            "--up",
            "0,1,0",
            "--fov",
            "40",
            "--size",
            "256x256",
            "--background",
            "0,0,0",
            "-o",
            out,
        ],
        dir,
    );
    mirrorball_io::read_image(&dir.join(out), u64::MAX).unwrap()
}

#[test]
fn three_renders_the_preset_as_mirrorball_does() {
    let Some(scripts) = validate_dir() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(
        &[
            "prefilter",
            "-q",
            "builtin:sky",
            "--preset",
            "three",
            "-o",
            "three",
        ],
        d,
    );
    // the same chain without the preset's mirror: what a reader that skipped it would see
    ok(
        &[
            "prefilter",
            "-q",
            "builtin:sky",
            "--preset",
            "three",
            "-o",
            "plain",
            "--mirror-x",
        ],
        d,
    );
    let render = |folder: &str, roughness: &str, out: &str| {
        node(
            &scripts,
            "three_render.mjs",
            &[
                "--dir",
                folder,
                "--pmrem",
                "specular.ktx2",
                "--roughness",
                roughness,
                "--out",
                out,
            ],
            d,
        );
        read_pfm(&d.join(out))
    };
    // a mirror: level 0, and the faces' orientation
    let mirror = mirrorball_render("0", "mirror.exr", d);
    let (mean, p99, bias) = sphere_errors(&render("three", "0", "t0.pfm"), &mirror);
    eprintln!("mirror: mean {mean:.4}, p99 {p99:.4}, bias {bias:+.4}");
    assert!(
        mean < 0.04 && p99 < 0.35 && bias.abs() < 0.01,
        "{mean} {p99} {bias}"
    );
    let (wrong, _, _) = sphere_errors(&render("plain", "0", "p0.pfm"), &mirror);
    assert!(wrong > 5.0 * mean, "unmirrored {wrong} against {mean}");
    // rough: three.js's lookup between two levels, its DFG table and its multiscattering
    // against mirrorball's split sum from the source itself
    let rough = mirrorball_render("0.5", "rough.exr", d);
    let (mean, p99, bias) = sphere_errors(&render("three", "0.5", "t5.pfm"), &rough);
    eprintln!("roughness 0.5: mean {mean:.4}, p99 {p99:.4}, bias {bias:+.4}");
    assert!(
        mean < 0.06 && p99 < 0.2 && bias.abs() < 0.005,
        "{mean} {p99} {bias}"
    );
}

#[test]
fn ktx_parse_and_three_read_every_ktx2() {
    let Some(scripts) = validate_dir() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let base = [
        "prefilter",
        "-q",
        "builtin:sky",
        "--size",
        "16",
        "--diffuse-size",
        "8",
    ];
    let mut files = Vec::new();
    for format in ["rgba16f", "rgba32f", "b10g11r11", "rgb9e5"] {
        let (spec, irr) = (format!("{format}.ktx2"), format!("{format}_irr.ktx2"));
        ok(
            &[
                &base[..],
                &["-o", &spec, "--diffuse", &irr, "--format", format],
            ]
            .concat(),
            d,
        );
        files.extend([spec, irr]);
    }
    ok(&[&base[..], &["-o", "zstd.ktx2", "--zstd"]].concat(), d);
    ok(
        &[
            "prefilter",
            "-q",
            "builtin:sky",
            "--preset",
            "three",
            "-o",
            "three",
        ],
        d,
    );
    ok(
        &[
            "prefilter",
            "-q",
            "builtin:sky",
            "--preset",
            "bevy",
            "-o",
            "bevy",
        ],
        d,
    );
    ok(
        &[
            "convert",
            "-q",
            "builtin:grid",
            "cube.ktx2",
            "--to",
            "cube",
            "--size",
            "8",
        ],
        d,
    );
    files.extend(
        [
            "zstd.ktx2",
            "three/specular.ktx2",
            "bevy/specular.ktx2",
            "bevy/diffuse.ktx2",
            "cube.ktx2",
        ]
        .map(String::from),
    );
    let files: Vec<&str> = files.iter().map(String::as_str).collect();
    let parsed = node(&scripts, "ktx2_check.mjs", &files, d);
    assert_eq!(
        parsed.lines().filter(|l| l.contains(": ok")).count(),
        files.len(),
        "{parsed}"
    );
    node(
        &scripts,
        "ktx2_check.mjs",
        &["--same", "zstd.ktx2", "rgba16f.ktx2"],
        d,
    );
    let loaded = node(&scripts, "three_load.mjs", &files, d);
    assert!(
        !loaded.contains("FAIL") && !loaded.contains("refused"),
        "{loaded}"
    );
}
