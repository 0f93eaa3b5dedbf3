//! The engines' own readers and renderers against mirrorball's files: three.js, run in
//! headless Chromium, renders `prefilter --preset three` (loaded by the module it writes) with
//! its MeshStandardMaterial, held against mirrorball's render of the same rough metal sphere;
//! npm's ktx-parse and three.js's KTX2Loader read every KTX2; Filament's KtxBundle reads the
//! filament preset's KTX1 as it reads cmgen's.
//!
//! Needs node, a Chromium and `npm install` in scripts/validate, and g++ with libfilament-dev
//! (what .ci/run installs); outside CI the tests say what is missing and pass, under CI a
//! missing tool fails them.

mod common;

use common::engines::{
    has, mirrorball_render, needs, node, read_pfm, sphere_errors, succeed, validate_dir,
};
use common::ok;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `prefilter --preset NAME -o OUT` of the built-in sky, with `extra` options, in `d`.
fn preset(name: &str, out: &str, extra: &[&str], d: &Path) {
    let args = [
        "prefilter",
        "-q",
        "builtin:sky",
        "--preset",
        name,
        "-o",
        out,
    ];
    ok(&[&args[..], extra].concat(), d);
}

#[test]
fn three_renders_the_preset_as_mirrorball_does() {
    let Some(scripts) = validate_dir() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    preset("three", "three", &[], d);
    // the same chain without the preset's mirror: what a reader that skipped it would see
    preset("three", "plain", &["--mirror-x"], d);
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
    preset("three", "three", &[], d);
    preset("bevy", "bevy", &[], d);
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

/// Filament's KTX1 reader built from scripts/validate/filament_ktx.cpp, when g++ and
/// libfilament-dev are there.
fn filament_reader(build: &Path) -> Option<PathBuf> {
    let include = Path::new("/usr/include/filament-1.9");
    let missing = if !has("g++") {
        Some("g++")
    } else if !include.join("image/KtxBundle.h").exists() {
        Some("libfilament-dev")
    } else {
        None
    };
    needs("Filament", missing)?;
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/validate/filament_ktx.cpp");
    let exe = build.join("filament_ktx");
    let mut gxx = Command::new("g++");
    gxx.args(["-std=c++17", "-O1", "-I"])
        .arg(include)
        .arg(&source)
        .args(["-lfilament_image", "-lfilament_utils", "-o"])
        .arg(&exe);
    succeed(&mut gxx, build);
    Some(exe)
}

/// The first 32-bit word of each face of each level of a KTX2 file.
fn ktx2_first_words(bytes: &[u8]) -> Vec<[u32; 6]> {
    let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    let (width, levels) = (u32_at(20) as usize, u32_at(40) as usize);
    (0..levels)
        .map(|k| {
            let offset = u64::from_le_bytes(bytes[80 + 24 * k..88 + 24 * k].try_into().unwrap());
            let face = (width >> k).max(1).pow(2) * 4;
            std::array::from_fn(|f| u32_at(offset as usize + f * face))
        })
        .collect()
}

#[test]
fn filament_reads_the_filament_preset_as_it_reads_cmgen() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let Some(reader) = filament_reader(d) else {
        return;
    };
    preset("filament", "fil", &[], d);
    // the same chain as a KTX2, for the texels
    ok(
        &[
            "prefilter",
            "-q",
            "builtin:sky",
            "--schedule",
            "filament",
            "--levels",
            "5",
            "--rotate",
            "180,0,0",
            "--format",
            "b10g11r11",
            "-o",
            "same.ktx2",
        ],
        d,
    );
    let text = succeed(
        Command::new(&reader).args(["fil/fil_ibl.ktx", "fil/fil_skybox.ktx"]),
        d,
    );
    let lines: Vec<&str> = text.lines().collect();
    // a cube map of R11F_G11F_B10F (Filament's TextureFormat 29), UINT_10F_11F_11F_REV
    // texels (9), RGB data (4): what cmgen --deploy writes
    assert_eq!(
        lines[0],
        "fil/fil_ibl.ktx: cubemap, format 29, type 9, data format 4, 256x256, 5 levels"
    );
    let words = ktx2_first_words(&std::fs::read(d.join("same.ktx2")).unwrap());
    for (k, w) in words.iter().enumerate() {
        let expect: String = w.iter().map(|w| format!(" {w:08x}")).collect();
        let line = lines[1 + k];
        assert!(line.ends_with(", faces contiguous"), "{line}");
        assert!(
            line.contains(&format!("first texels{expect}")),
            "level {k}: {line}"
        );
    }
    // the sh key as Filament reads it: sh.txt's nine lines
    let sh: Vec<f64> = lines[6]
        .trim_start_matches("  sh ")
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    let txt = std::fs::read_to_string(d.join("fil/sh.txt")).unwrap();
    let want: Vec<f64> = txt
        .lines()
        .flat_map(|l| {
            let inner = &l[l.find('(').unwrap() + 1..l.find(')').unwrap()];
            inner
                .split(',')
                .map(|v| v.trim().parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(sh.len(), 27);
    for (a, b) in sh.iter().zip(&want) {
        assert!((a - b).abs() <= 1e-5 * b.abs().max(1e-3), "{a} {b}");
    }
    assert!(lines[7].starts_with("fil/fil_skybox.ktx: cubemap, format 29, type 9, data format 4"));
    // cmgen's own set reads the same way, where cmgen is installed
    if Command::new("cmgen").arg("--help").output().is_ok() {
        ok(
            &[
                "convert",
                "-q",
                "builtin:sky",
                "sky.hdr",
                "--to",
                "latlong",
                "--size",
                "256",
            ],
            d,
        );
        let deploy = ["--deploy=cm", "--format=ktx", "--size=256", "sky.hdr"];
        succeed(Command::new("cmgen").args(deploy), d);
        let text = succeed(Command::new(&reader).arg("cm/cm_ibl.ktx"), d);
        let first = text.lines().next().unwrap();
        assert_eq!(
            first,
            "cm/cm_ibl.ktx: cubemap, format 29, type 9, data format 4, 256x256, 5 levels"
        );
    }
}
