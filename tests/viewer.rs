//! `mirrorball view` in a real window: an X server of its own (Xvfb), the GPU renderer on
//! Mesa's lavapipe in CI, driven by scripts. Screenshots are compared with `render --gpu` of
//! the same camera.

mod common;

use common::xvfb::{xvfb, Xvfb};
use common::{bin, ok};
use std::path::Path;
use std::process::Output;

/// Runs `mirrorball view ARGS` on `x`'s display in `dir`.
fn view(x: &Xvfb, args: &[&str], dir: &Path) -> Output {
    let out = bin()
        .arg("view")
        .args(args)
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(dir)
        .output()
        .expect("run mirrorball view");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "panic: {err}");
    out
}

/// The camera flags the viewer prints with a screenshot.
fn camera_of(stderr: &str, shot: &str) -> Vec<String> {
    let line = stderr
        .lines()
        .find(|l| l.contains(&format!("wrote {shot} ")))
        .unwrap_or_else(|| panic!("no screenshot {shot} in: {stderr}"));
    let flags = line
        .split("camera: ")
        .nth(1)
        .expect("camera")
        .trim_end_matches(')');
    flags.split_whitespace().map(String::from).collect()
}

/// Renders `ref.png` with `render --gpu`, 160x120, the camera printed with `shot` in
/// `stderr` and `flags`, and returns its mean difference from `compare_with` (default: `shot`).
fn headless_difference(
    stderr: &str,
    shot: &str,
    flags: &[&str],
    compare_with: Option<&str>,
    dir: &Path,
) -> f64 {
    let camera = camera_of(stderr, shot);
    let mut args = vec![
        "render", "-q", "--gpu", "--size", "160x120", "-o", "ref.png",
    ];
    args.extend(camera.iter().map(String::as_str));
    args.extend(flags);
    ok(&args, dir);
    mean_difference("ref.png", compare_with.unwrap_or(shot), dir)
}

fn mean_difference(a: &str, b: &str, dir: &Path) -> f64 {
    let out = ok(&["compare", a, b, "--json"], dir);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["stats"]["mean_abs"].as_f64().unwrap()
}

#[test]
fn viewer_screenshots_match_the_headless_render() {
    let Some(x) = xvfb() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("tour.txt"),
        "# the camera turns, each mapping is shot\n\
         orbit 30 10\nzoom 0.9\n\
         set mapping cube\nwait 2\nscreenshot cube.png\n\
         key 1\nwait 2\nscreenshot sphere.png\n\
         key v\nwait 2\nscreenshot sphere-per-vertex.png\nkey v\n\
         set mapping direct\nwait 2\nscreenshot direct.png\n\
         pan 0.05 0\nset mapping dynamic-cube\nset blend mix:0.8\nwait 2\n\
         screenshot dynamic.png\n\
         set mapping cube\nset blend pbr\nset roughness 0.5\nset metallic 1\n\
         set background-blur 0.25\nwait 3\nscreenshot pbr.png\nset background-blur off\n\
         set mapping cube\nset blend env\nset panel off\nset exposure 1.5\nset tonemap aces\n\
         wait 2\ngrab window.png\nscreenshot aces.png\nset panel on\nwait 2\ngrab panel.png\n\
         quit\n",
    )
    .unwrap();
    let out = view(
        &x,
        &[
            "--size",
            "160x120",
            "--cube-size",
            "128",
            "--dynamic-size",
            "128",
            "--script",
            "tour.txt",
        ],
        d,
    );
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    // the window as shown (the GPU's tone mapping and sRGB curve, no panel) against the
    // headless render's PNG writer
    let aces = [
        "--cube-size",
        "128",
        "--exposure",
        "1.5",
        "--tonemap",
        "aces",
    ];
    let window = headless_difference(&err, "aces.png", &aces, Some("window.png"), d);
    let panel = mean_difference("ref.png", "panel.png", d);
    println!("window grab: {window:.2e} from render --gpu; with the panel shown {panel:.3}");
    assert!(window <= 2.0 / 255.0, "window grab {window}");
    assert!(panel > 0.02, "the panel should show: {panel}");
    for (shot, flags) in [
        ("cube.png", vec!["--mapping", "cube"]),
        ("sphere.png", vec!["--mapping", "sphere"]),
        (
            "sphere-per-vertex.png",
            vec!["--mapping", "sphere", "--per-vertex"],
        ),
        ("direct.png", vec!["--mapping", "direct"]),
        (
            "dynamic.png",
            vec!["--mapping", "dynamic-cube", "--blend", "mix:0.8"],
        ),
        (
            "pbr.png",
            vec![
                "--mapping",
                "cube",
                "--blend",
                "pbr",
                "--roughness",
                "0.5",
                "--metallic",
                "1",
                "--background",
                "blur:0.25",
            ],
        ),
    ] {
        let mut flags = flags;
        flags.extend(["--cube-size", "128"]);
        let m = headless_difference(&err, shot, &flags, None, d);
        println!("{shot}: mean difference from render --gpu {m:.2e}");
        assert!(m <= 2.0 / 255.0, "{shot}: {m}");
    }
}

#[test]
fn dropped_files_and_cycling_keys_load_what_they_name() {
    let Some(x) = xvfb() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:grid",
            "grid.hdr",
            "--to",
            "latlong",
            "--size",
            "256",
        ],
        d,
    );
    std::fs::write(
        d.join("drop.txt"),
        "drop grid.hdr\ndrop sphere:24\nwait 2\nscreenshot dropped.png\n\
         key m\nkey e\nwait 2\nscreenshot cycled.png\nquit\n",
    )
    .unwrap();
    let out = view(&x, &["--size", "160x120", "--script", "drop.txt"], d);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    assert!(err.contains("loaded the environment grid.hdr"), "{err}");
    // the dropped environment and mesh against the same scene rendered headless
    let dropped = ["--env", "grid.hdr", "--mesh", "sphere:24"];
    let m = headless_difference(&err, "dropped.png", &dropped, None, d);
    println!("dropped files: {m:.2e} from render --gpu");
    assert!(m <= 2.0 / 255.0, "dropped: {m}");
    // M after a sphere goes to the torus, E after a file to the first built-in (the sky)
    assert!(err.contains("loaded the mesh torus"), "{err}");
    assert!(err.contains("loaded the environment builtin:sky"), "{err}");
    let cycled = ["--env", "builtin:sky", "--mesh", "torus"];
    let m = headless_difference(&err, "cycled.png", &cycled, None, d);
    assert!(m <= 2.0 / 255.0, "cycled: {m}");
}

#[test]
fn each_object_keeps_its_material_until_the_blend_is_changed() {
    let Some(x) = xvfb() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("two.toml"),
        "[camera]\neye = [0, 0.5, 4.5]\n\
         [[object]]\nmesh = \"sphere:32\"\ntranslate = [-1.1, 0, 0]\n\
         [[object]]\nmesh = \"sphere:32\"\ntranslate = [1.1, 0, 0]\n\
         [object.material]\ncolor = [0.95, 0.45, 0.25]\nblend = \"multiply\"\n",
    )
    .unwrap();
    std::fs::write(
        d.join("blend.txt"),
        "wait 2\nscreenshot own.png\nkey b\nwait 2\nscreenshot add.png\nquit\n",
    )
    .unwrap();
    let out = view(
        &x,
        &[
            "--scene",
            "two.toml",
            "--size",
            "160x120",
            "--cube-size",
            "128",
            "--script",
            "blend.txt",
        ],
        d,
    );
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    for (shot, extra) in [
        ("own.png", &[][..]),
        ("add.png", &["--blend", "add:0.4"][..]),
    ] {
        let mut flags = vec!["--scene", "two.toml", "--cube-size", "128"];
        flags.extend(extra);
        let m = headless_difference(&err, shot, &flags, None, d);
        assert!(m <= 2.0 / 255.0, "{shot}: {m}");
    }
    // the copper sphere really changed
    assert!(mean_difference("own.png", "add.png", d) > 0.01);
}

#[test]
fn a_frozen_sphere_map_goes_stale_when_the_camera_turns() {
    let Some(x) = xvfb() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("stale.txt"),
        "set mapping sphere\nset freeze on\nzoom 0.45\nwait 2\norbit 20 50\nwait 2\n\
         screenshot frozen.png\nset freeze off\nwait 2\nscreenshot fresh.png\nquit\n",
    )
    .unwrap();
    // a mirror sphere close up: it fills most of the frame
    let out = view(
        &x,
        &[
            "--mesh",
            "sphere:64",
            "--size",
            "160x120",
            "--script",
            "stale.txt",
        ],
        d,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stale = mean_difference("frozen.png", "fresh.png", d);
    println!("frozen against regenerated sphere map: mean difference {stale:.4}");
    assert!(
        stale > 0.05,
        "the frozen sphere map should be wrong: {stale}"
    );
}

#[test]
fn bad_files_resizes_and_missing_displays_do_not_panic() {
    let Some(x) = xvfb() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("broken.hdr"),
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 9",
    )
    .unwrap();
    std::fs::write(d.join("broken.obj"), b"v 0 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        d.join("bad.txt"),
        "drop broken.hdr\ndrop broken.obj\nresize 0 0\nwait 3\nresize 120 90\nwait 3\n\
         set mapping matcap\nwait 1\nscreenshot after.png\nquit\n",
    )
    .unwrap();
    let out = view(&x, &["--size", "160x120", "--script", "bad.txt"], d);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    assert!(err.contains("broken.hdr"), "{err}");
    assert!(err.contains("broken.obj"), "{err}");
    assert!(d.join("after.png").exists(), "{err}");
    // --frames with --screenshot writes after the last frame and exits
    let out = view(
        &x,
        &[
            "--size",
            "96x64",
            "--frames",
            "3",
            "--screenshot",
            "last.png",
        ],
        d,
    );
    assert!(out.status.success());
    assert!(d.join("last.png").exists());
    // a script with a mistake is refused before the window opens, with the line named
    std::fs::write(d.join("typo.txt"), "orbit 10 0\nspin 3\n").unwrap();
    let out = view(&x, &["--script", "typo.txt"], d);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("typo.txt:2"), "{err}");
    // a display but no driver that can draw into it: the surface fails, clearly
    let out = bin()
        .args(["view", "--frames", "1"])
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .env("VK_ICD_FILENAMES", "/nonexistent")
        .env("VK_DRIVER_FILES", "/nonexistent")
        .env("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent")
        .current_dir(d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("surface") || err.contains("no GPU adapter"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // no display at all
    let out = bin()
        .args(["view", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success());
    assert!(err.contains("display"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn local_probes_follow_the_parallax_key() {
    let Some(x) = xvfb() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:smooth",
            "wall.png",
            "--to",
            "latlong",
            "--size",
            "64",
        ],
        d,
    );
    std::fs::write(
        d.join("room.toml"),
        "[camera]\neye = [0.6, 1.2, 2.6]\ntarget = [1.2, 0.9, -1.0]\n\n\
         [[object]]\nmesh = \"cube\"\ntranslate = [0, 1, 0]\nscale = [3, 2, 4]\n\
         [object.material]\ntexture = \"wall.png\"\nmirror = false\n\n\
         [[object]]\nmesh = \"sphere:64\"\ntranslate = [1.2, 0.9, -1.0]\nscale = 0.6\n\n\
         [[probe]]\nposition = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("tour.txt"),
        "set mapping cube\nwait 2\nscreenshot fixed.png\n\
         key p\nwait 2\nscreenshot infinite.png\n\
         set panel off\nkey w\nwait 2\ngrab wires.png\nscreenshot shot_wires.png\n\
         set wireframes off\nwait 2\ngrab plain.png\nquit\n",
    )
    .unwrap();
    let args = [
        "--scene",
        "room.toml",
        "--size",
        "160x120",
        "--script",
        "tour.txt",
    ];
    let out = view(&x, &args, d);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    let scene = ["--scene", "room.toml", "--mapping", "cube"];
    let fixed = headless_difference(&err, "fixed.png", &scene, None, d);
    let none = [&scene[..], &["--probe-proxy", "none"]].concat();
    let infinite = headless_difference(&err, "infinite.png", &none, None, d);
    let apart = mean_difference("fixed.png", "infinite.png", d);
    println!("viewer against render --gpu: corrected {fixed:.2e}, uncorrected {infinite:.2e}; P changes {apart:.2e}");
    assert!(
        fixed <= 2.0 / 255.0 && infinite <= 2.0 / 255.0,
        "{fixed} {infinite}"
    );
    // the sphere covers a tenth of the picture: P moves its reflection, nothing else
    assert!(apart > 1.0 / 255.0, "P should change the mirror: {apart}");
    // W draws the proxy over the window (a grab shows it), not into screenshots
    let wires = mean_difference("wires.png", "plain.png", d);
    let shot = mean_difference("shot_wires.png", "infinite.png", d);
    println!("wireframes: {wires:.2e} on the window, {shot:.2e} in the screenshot");
    assert!(wires > 1e-3, "W should draw the proxy: {wires}");
    assert_eq!(shot, 0.0);
}
