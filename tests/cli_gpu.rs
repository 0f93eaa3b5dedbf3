//! `render --gpu` through the real binary: against the CPU render (objects and sky), with no
//! GPU adapter at all, and with no stray errors on a headless machine.

mod common;

use common::{bad, bin, ok};

#[test]
fn no_gpu_adapter_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    // no Vulkan driver and no EGL vendor: wgpu finds no adapter at all
    let out = bin()
        .args(["render", "--gpu", "--size", "32x24", "-o", "x.png"])
        .env("VK_ICD_FILENAMES", "/nonexistent")
        .env("VK_DRIVER_FILES", "/nonexistent")
        .env("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("no GPU adapter"), "{err}");
    assert!(
        err.contains("lavapipe") && err.contains("leave out --gpu"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.path().join("x.png").exists());
}

#[test]
fn gpu_render_matches_the_cpu_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    if mirrorball_gpu::Gpu::new().is_err() && std::env::var_os("CI").is_none() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    for mapping in [
        ["--mapping", "cube", "", ""],
        ["--mapping", "sphere", "--per-vertex", ""],
    ] {
        let extra: Vec<&str> = mapping.iter().copied().filter(|s| !s.is_empty()).collect();
        let mut cpu = vec![
            "render", "-q", "--size", "96x72", "--spp", "1", "-o", "cpu.png",
        ];
        cpu.extend(&extra);
        ok(&cpu, d);
        let mut gpu = vec![
            "render", "-q", "--size", "96x72", "--gpu", "--msaa", "1", "-o", "gpu.png",
        ];
        gpu.extend(&extra);
        ok(&gpu, d);
        let out = ok(&["compare", "cpu.png", "gpu.png", "--json"], d);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let mean = v["stats"]["mean_abs"].as_f64().unwrap();
        assert!(
            mean <= 1.0 / 255.0,
            "{mapping:?}: GPU differs from CPU by {mean}"
        );
    }
    bad(
        &["render", "--gpu", "--mapping", "raytrace", "-o", "x.png"],
        d,
        "--gpu",
        "raytrace",
    );
    // two mirror spheres on a floor: the GPU's dynamic cube maps bring its picture towards the
    // CPU's ray-traced one
    std::fs::write(
        d.join("two.toml"),
        "[camera]\neye = [0, 0.5, 4.5]\nwidth = 160\nheight = 120\n\
         [[object]]\nmesh = \"sphere:48\"\ntranslate = [-1.1, 0, 0]\n\
         [[object]]\nmesh = \"sphere:48\"\ntranslate = [1.1, 0, 0]\n\
         [[object]]\nmesh = \"plane\"\ntranslate = [0, -1, 0]\nscale = 4\n\
         [object.material]\ncolor = [0.5, 0.5, 0.5]\nmirror = false\n",
    )
    .unwrap();
    let base = ["render", "-q", "--scene", "two.toml"];
    let mut rt = base.to_vec();
    rt.extend(["--mapping", "raytrace", "--spp", "1", "-o", "rt.png"]);
    ok(&rt, d);
    let error_of = |mapping: &str| {
        let out = format!("gpu_{mapping}.png");
        let mut g = base.to_vec();
        g.extend([
            "--gpu",
            "--msaa",
            "1",
            "--mapping",
            mapping,
            "-o",
            out.as_str(),
        ]);
        ok(&g, d);
        let o = ok(&["compare", "rt.png", out.as_str(), "--json"], d);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["stats"]["mean_abs"].as_f64().unwrap()
    };
    let (cube, dynamic) = (error_of("cube"), error_of("dynamic-cube"));
    println!("GPU against CPU ray tracing: cube {cube:.4}, dynamic cube {dynamic:.4}");
    assert!(
        dynamic < 0.5 * cube,
        "dynamic cube {dynamic} vs cube {cube}"
    );
}

#[test]
fn a_headless_gpu_run_prints_no_stray_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["render", "--gpu", "--size", "32x24", "-o", "g.png"])
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    if !out.status.success() && std::env::var_os("CI").is_none() {
        eprintln!("skipping: no GPU here ({err})");
        return;
    }
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("error"), "{err}");
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
}

#[test]
fn the_gpu_sky_is_the_cpu_sky() {
    // the default picture at one sample per pixel: the sky drawn from the lat-long source on
    // the GPU, looked up in it on the CPU
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    if mirrorball_gpu::Gpu::new().is_err() && std::env::var_os("CI").is_none() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    ok(&["render", "-q", "--spp", "1", "-o", "cpu.png"], d);
    ok(
        &["render", "-q", "--gpu", "--msaa", "1", "-o", "gpu.png"],
        d,
    );
    let out = ok(
        &[
            "compare",
            "cpu.png",
            "gpu.png",
            "--json",
            "--threshold",
            "0.004",
        ],
        d,
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v["stats"];
    let (mean, max, over) = (
        s["mean_abs"].as_f64().unwrap(),
        s["max"].as_f64().unwrap(),
        s["over_threshold"].as_f64().unwrap(),
    );
    println!(
        "sky and teapot: mean {mean:.2e}, max {max:.3}, over 1/255 {:.2}%",
        over * 100.0
    );
    assert!(mean < 3e-4 && max < 0.05 && over < 0.01, "{v}");
}
