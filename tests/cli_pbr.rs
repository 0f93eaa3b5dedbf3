//! `render --blend pbr` through the real binary: the options' checks, the lighting cache, and
//! the same picture whatever the thread count.

mod common;

use common::{bad, bin, files_in, ok};
use std::path::Path;

/// Runs `mirrorball ARGS` in `dir` with `cache` as XDG_CACHE_HOME and `threads` threads.
fn render(args: &[&str], dir: &Path, cache: &Path, threads: &str) {
    let out = bin()
        .args(args)
        .env("XDG_CACHE_HOME", cache)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn bad_material_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    bad(&["render", "--roughness", "1.5"], d, "1.5", "from 0 to 1");
    bad(&["render", "--metallic", "nan"], d, "nan", "from 0 to 1");
    bad(
        &["render", "--background", "blur:2"],
        d,
        "blur:2",
        "from 0 to 1",
    );
    bad(&["render", "--diffuse", "fur"], d, "fur", "cube or sh");
    bad(
        &["render", "--lighting-size", "100"],
        d,
        "100",
        "power of two",
    );
    assert!(files_in(d).is_empty());
}

#[test]
fn baked_lighting_is_cached_and_a_damaged_cache_is_baked_over() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cache = d.join("cache");
    let args = |out: &'static str| {
        [
            "render",
            "-q",
            "--blend",
            "pbr",
            "--roughness",
            "0.3",
            "--mesh",
            "sphere:24",
            "--size",
            "48x36",
            "--spp",
            "1",
            "--lighting-size",
            "32",
            "-o",
            out,
        ]
    };
    render(&args("a.exr"), d, &cache, "2");
    let kept = files_in(&cache.join("mirrorball"));
    assert_eq!(kept.len(), 1, "{kept:?}");
    assert!(kept[0]
        .file_name()
        .unwrap()
        .to_str()
        .unwrap()
        .starts_with("lighting-"));
    // read back: the same picture, bit for bit
    render(&args("b.exr"), d, &cache, "2");
    assert_eq!(
        std::fs::read(d.join("a.exr")).unwrap(),
        std::fs::read(d.join("b.exr")).unwrap()
    );
    // damaged: baked again, the same picture, the file made sound again
    let mut bytes = std::fs::read(&kept[0]).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0x55;
    std::fs::write(&kept[0], &bytes[..n - 3]).unwrap();
    render(&args("c.exr"), d, &cache, "2");
    assert_eq!(
        std::fs::read(d.join("a.exr")).unwrap(),
        std::fs::read(d.join("c.exr")).unwrap()
    );
    assert_eq!(std::fs::metadata(&kept[0]).unwrap().len() as usize, n);
    // --no-cache writes none
    let other = d.join("other");
    let mut no = args("d.exr").to_vec();
    no.push("--no-cache");
    render(&no, d, &other, "2");
    assert!(!other.exists());
}

#[test]
fn pbr_pictures_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cache = d.join("cache");
    for mapping in ["cube", "direct", "raytrace"] {
        let mut outs = Vec::new();
        for threads in ["1", "2"] {
            let out = format!("{mapping}-{threads}.exr");
            let args = [
                "render",
                "-q",
                "--blend",
                "pbr",
                "--roughness",
                "0.4",
                "--metallic",
                "0.5",
                "--size",
                "40x30",
                "--spp",
                "4",
                "--mapping",
                mapping,
                "--lighting-size",
                "32",
                "--no-cache",
                "-o",
                &out,
            ];
            render(&args, d, &cache, threads);
            outs.push(std::fs::read(d.join(&out)).unwrap());
        }
        assert_eq!(outs[0], outs[1], "{mapping}");
    }
}

#[test]
fn a_chain_from_prefilter_lights_pbr_objects() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cache = d.join("cache");
    let run = |args: &[&str]| render(args, d, &cache, "2");
    run(&[
        "prefilter",
        "-q",
        "builtin:sky",
        "-o",
        "chain.ktx2",
        "--size",
        "64",
    ]);
    run(&[
        "prefilter",
        "-q",
        "builtin:sky",
        "-o",
        "filament.ktx2",
        "--size",
        "64",
        "--schedule",
        "filament",
    ]);
    run(&[
        "convert",
        "-q",
        "builtin:sky",
        "plain.ktx2",
        "--to",
        "cube",
        "--size",
        "16",
    ]);
    // 0.5 is a level of both seven-level chains: the file's (8 texels a face) and the baked
    // one's (16)
    let common = [
        "render",
        "-q",
        "--blend",
        "pbr",
        "--roughness",
        "0.5",
        "--mesh",
        "sphere:32",
        "--size",
        "64x48",
        "--spp",
        "1",
        "--lighting-size",
        "64",
        "--no-cache",
    ];
    run(&[&common[..], &["--lighting", "chain.ktx2", "-o", "file.exr"]].concat());
    run(&[&common[..], &["-o", "baked.exr"]].concat());
    let out = bin()
        .args(["compare", "baked.exr", "file.exr", "--json"])
        .current_dir(d)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mean = v["stats"]["mean_abs"].as_f64().unwrap();
    assert!(mean > 0.0 && mean < 0.01, "{mean}");
    for (file, what) in [
        ("filament.ktx2", "another schedule"),
        ("plain.ktx2", "no mirrorball.prefilter key"),
        ("missing.ktx2", "missing.ktx2"),
    ] {
        bad(
            &[&common[..], &["--lighting", file, "-o", "x.png"]].concat(),
            d,
            file,
            what,
        );
    }
    bad(
        &[
            &common[..],
            &["--lighting", "chain.ktx2", "-o", "chain.ktx2"],
        ]
        .concat(),
        d,
        "chain.ktx2",
        "",
    );
    assert!(!d.join("x.png").exists());
}

/// A chain read from a file (faces halving to 1 x 1, past the baked chain's 16) on the GPU: its
/// levels at their own mips, so a rough sphere lit by it matches the CPU's.
#[test]
fn the_gpu_reads_a_chain_file_as_the_cpu_does() {
    if common::gpu().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let run = |args: &[&str]| {
        ok(args, d);
    };
    run(&[
        "prefilter",
        "-q",
        "builtin:sky",
        "-o",
        "chain.ktx2",
        "--size",
        "64",
    ]);
    let base = [
        "render",
        "-q",
        "--blend",
        "pbr",
        "--metallic",
        "1",
        "--mesh",
        "sphere:64",
        "--size",
        "96x96",
        "--lighting",
        "chain.ktx2",
        "--no-cache",
    ];
    // 0.9 reads levels 5 and 6 of seven, 2 x 2 and 1 x 1 faces
    for roughness in ["0.5", "0.9"] {
        let with = |extra: &[&str], out: &str| {
            run(&[&base[..], &["--roughness", roughness, "-o", out], extra].concat());
        };
        with(&[], "cpu.exr");
        with(&["--gpu", "--msaa", "1"], "gpu.exr");
        let mean = common::files_mean_abs(d, "cpu.exr", "gpu.exr");
        eprintln!("roughness {roughness}: GPU against CPU {mean:.2e}");
        assert!(mean < 4e-3, "roughness {roughness}: {mean}");
    }
}
