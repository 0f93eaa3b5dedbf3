//! A scene file's `[[probe]]` entries through the binary: bad entries are refused with the
//! scene file, the line and the probe named (exit 2); a room's probe brings the walls'
//! reflection where ray tracing has it, and `--probe-proxy none` does not.

mod common;

use common::{bad, files_mean_abs, ok};
use std::path::Path;

/// A textured box room, a mirror sphere off its centre, a camera inside; `probe` is the
/// `[[probe]]` table's body.
fn room(probe: &str) -> String {
    format!(
        r#"[camera]
eye = [0.6, 1.2, 2.6]
target = [1.2, 0.9, -1.0]
width = 64
height = 48

[[object]]
name = "room"
mesh = "cube"
translate = [0, 1, 0]
scale = [3, 2, 4]
[object.material]
texture = "wall.png"
mirror = false

[[object]]
name = "ball"
mesh = "sphere:64"
translate = [1.2, 0.9, -1.0]
scale = 0.6

[[probe]]
{probe}
"#
    )
}

/// A second ball, of the material model, blue, with `material`'s lines after its colour.
fn blue_ball(material: &str) -> String {
    format!(
        "[[object]]\nname = \"blue\"\nmesh = \"sphere:64\"\ntranslate = [-0.4, 0.5, -1.4]\n\
         scale = 0.45\n[object.material]\nblend = \"pbr\"\ncolor = [0.2, 0.35, 0.8]\n{material}"
    )
}

/// The arguments of `render -q --scene SCENE --mapping cube`, then `extra`, writing `out`.
fn cube_render<'a>(scene: &'a str, extra: &[&'a str], out: &'a str) -> Vec<&'a str> {
    [
        &["render", "-q", "--scene", scene, "--mapping", "cube"][..],
        extra,
        &["-o", out],
    ]
    .concat()
}

fn setup(d: &Path) {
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
}

#[test]
fn bad_probes_name_the_file_and_the_line() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    setup(d);
    let cases = [
        (
            "position = [0, 9, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }",
            "outside the probe's proxy",
        ),
        (
            "position = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, -1, 4] }",
            "the box has zero size",
        ),
        (
            "position = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }\ninfluence = { min = [0, 0, 0], max = [0, 2, 2] }",
            "the influence volume has zero size",
        ),
        ("position = [0, 1, 0]", "needs a proxy"),
        (
            "position = [0, 1, 0]\nsphere = { centre = [0, 1, 0], radius = 0 }",
            "radius must be above 0",
        ),
        (
            "position = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }\nsphere = { centre = [0, 1, 0], radius = 2 }",
            "not both",
        ),
        (
            "position = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }\nblend_distance = -1",
            "blend_distance",
        ),
        (
            "position = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }\nreach = 2",
            "unknown field",
        ),
    ];
    for (k, (probe, what)) in cases.iter().enumerate() {
        let name = format!("bad{k}.toml");
        std::fs::write(d.join(&name), room(probe)).unwrap();
        let err = bad(
            &[
                "render",
                "-q",
                "--scene",
                &name,
                "--mapping",
                "cube",
                "-o",
                "x.png",
            ],
            d,
            &name,
            what,
        );
        // the [[probe]] table starts on line 24, its position on line 25
        assert!(err.contains("line 2"), "{err}");
        assert!(!d.join("x.png").exists());
    }
}

#[test]
fn a_room_probe_corrects_the_reflection() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    setup(d);
    let probe =
        "name = \"room\"\nposition = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }";
    std::fs::write(d.join("room.toml"), room(probe)).unwrap();
    let render = |out: &str, extra: &[&str]| {
        let mut args = vec!["render", "-q", "--scene", "room.toml", "-o", out];
        args.extend_from_slice(extra);
        ok(&args, d);
    };
    render("traced.exr", &["--mapping", "raytrace"]);
    render("fixed.exr", &["--mapping", "cube", "--probe-size", "128"]);
    render(
        "infinite.exr",
        &[
            "--mapping",
            "cube",
            "--probe-size",
            "128",
            "--probe-proxy",
            "none",
        ],
    );
    render(
        "boxed.exr",
        &[
            "--mapping",
            "cube",
            "--probe-size",
            "128",
            "--probe-proxy",
            "box",
        ],
    );
    let mean = |a: &str, b: &str| files_mean_abs(d, a, b);
    let (fixed, infinite) = (
        mean("fixed.exr", "traced.exr"),
        mean("infinite.exr", "traced.exr"),
    );
    eprintln!("whole image against ray tracing: corrected {fixed:.2e}, uncorrected {infinite:.2e}");
    assert!(infinite > 4.0 * fixed, "{fixed} {infinite}");
    assert_eq!(mean("fixed.exr", "boxed.exr"), 0.0);
    bad(
        &[
            "render",
            "-q",
            "--scene",
            "room.toml",
            "--mapping",
            "cube",
            "--probe-proxy",
            "sphere",
            "-o",
            "y.png",
        ],
        d,
        "room",
        "has a box",
    );
}

#[test]
fn probe_all_writes_every_probe_of_the_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    setup(d);
    let probes = "name = \"room\"\nposition = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }\n\n[[probe]]\nname = \"the alcove\"\nposition = [2, 1, -3]\nsphere = { centre = [2, 1, -3], radius = 1 }";
    std::fs::write(d.join("two.toml"), room(probes)).unwrap();
    ok(
        &[
            "probe",
            "-q",
            "--scene",
            "two.toml",
            "--all",
            "--size",
            "8",
            "-o",
            "probes/{name}/{face}.exr",
        ],
        d,
    );
    for name in ["room", "the_alcove"] {
        for face in ["posx", "negx", "posy", "negy", "posz", "negz"] {
            let p = d.join(format!("probes/{name}/{face}.exr"));
            assert!(p.is_file(), "no {}", p.display());
        }
    }
    bad(
        &[
            "probe",
            "-q",
            "--scene",
            "two.toml",
            "--all",
            "-o",
            "p/{face}.exr",
        ],
        d,
        "p/{face}.exr",
        "{name}",
    );
    std::fs::write(d.join("none.toml"), room("").replace("[[probe]]\n", "")).unwrap();
    bad(
        &[
            "probe",
            "-q",
            "--scene",
            "none.toml",
            "--all",
            "-o",
            "p/{name}/{face}.exr",
        ],
        d,
        "--all",
        "no [[probe]]",
    );
}

#[test]
fn the_gpu_reads_the_probes_as_the_cpu_does() {
    if common::gpu().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    setup(d);
    let probe = "position = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }";
    std::fs::write(d.join("room.toml"), room(probe)).unwrap();
    // at 64 x 48 the silhouette's pixels, where the two rasterize differently, are most of
    // the difference
    let base = ["--probe-size", "128", "--size", "128x96"];
    let render = |out: &str, extra: &[&str]| {
        ok(
            &cube_render("room.toml", &[&base[..], extra].concat(), out),
            d,
        );
    };
    render("cpu.exr", &[]);
    render("gpu.exr", &["--gpu", "--msaa", "1"]);
    render("cpu_none.exr", &["--probe-proxy", "none"]);
    render(
        "gpu_none.exr",
        &["--gpu", "--msaa", "1", "--probe-proxy", "none"],
    );
    let mean = |a: &str, b: &str| files_mean_abs(d, a, b);
    let (fixed, none, apart) = (
        mean("gpu.exr", "cpu.exr"),
        mean("gpu_none.exr", "cpu_none.exr"),
        mean("gpu.exr", "gpu_none.exr"),
    );
    eprintln!("GPU against CPU: corrected {fixed:.2e}, uncorrected {none:.2e}; corrected against uncorrected on the GPU {apart:.2e}");
    assert!(fixed <= 1.0 / 255.0, "{fixed}");
    assert!(none <= 1.0 / 255.0, "{none}");
    assert!(apart > 3.0 * fixed, "{apart} {fixed}");
}

/// The room with a rough metal ball and a rough blue dielectric one (the material model), lit
/// by the probe's baked lighting on both renderers, with the irradiance cube and with SH9.
#[test]
fn the_gpu_lights_rough_objects_from_the_probes_as_the_cpu_does() {
    if common::gpu().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    setup(d);
    let probe = "position = [0, 1, 0]\nbox = { min = [-3, -1, -4], max = [3, 3, 4] }";
    let scene = room(probe).replace(
        "scale = 0.6\n",
        &format!(
            "scale = 0.6\n[object.material]\nblend = \"pbr\"\nmetallic = 1.0\nroughness = 0.3\n\n{}",
            blue_ball("roughness = 0.5\n")
        ),
    );
    std::fs::write(d.join("room.toml"), scene).unwrap();
    let base = ["--probe-size", "64", "--size", "128x96"];
    let render = |out: &str, extra: &[&str]| {
        ok(
            &cube_render("room.toml", &[&base[..], extra].concat(), out),
            d,
        );
    };
    let gpu = ["--gpu", "--msaa", "1"];
    render("cpu.exr", &[]);
    render("gpu.exr", &gpu);
    render("cpu_sh.exr", &["--diffuse", "sh"]);
    render("gpu_sh.exr", &[&gpu[..], &["--diffuse", "sh"]].concat());
    render(
        "gpu_none.exr",
        &[&gpu[..], &["--probe-proxy", "none"]].concat(),
    );
    let mean = |a: &str, b: &str| files_mean_abs(d, a, b);
    let (cube, sh, apart) = (
        mean("gpu.exr", "cpu.exr"),
        mean("gpu_sh.exr", "cpu_sh.exr"),
        mean("gpu.exr", "gpu_none.exr"),
    );
    eprintln!(
        "rough objects, GPU against CPU: irradiance cube {cube:.2e}, SH9 {sh:.2e}; \
         corrected against uncorrected on the GPU {apart:.2e}"
    );
    assert!(cube <= 1.0 / 255.0, "{cube}");
    assert!(sh <= 1.0 / 255.0, "{sh}");
    assert!(apart > 3.0 * cube, "{apart} {cube}");
}

/// `probe --all` to a .ktx2 writes each probe's prefiltered chain with its placing; a scene
/// whose `[[probe]]` names that file renders from it what the traced probe gives (mirror and
/// rough ball), a file captured elsewhere gives another picture, and bad files are refused.
#[test]
fn probe_files_hold_the_chain_and_are_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    setup(d);
    let probe = |at: &str, file: &str| {
        format!("name = \"room\"\nposition = {at}\n{file}box = {{ min = [-3, -1, -4], max = [3, 3, 4] }}")
    };
    let rough = format!(
        "{}\n[[probe]]",
        blue_ball("metallic = 1.0\nroughness = 0.4\n")
    );
    let scene = |probe: String| room(&probe).replace("[[probe]]", &rough);
    let write = |name: &str, text: String| std::fs::write(d.join(name), text).unwrap();
    write("traced.toml", scene(probe("[0, 1, 0]", "")));
    write("moved.toml", scene(probe("[2, 1, 2]", "")));
    write(
        "file.toml",
        scene(probe("[0, 1, 0]", "file = \"p/room.ktx2\"\n")),
    );
    write(
        "file2.toml",
        scene(probe("[0, 1, 0]", "file = \"p2/room.ktx2\"\n")),
    );
    let capture = |scene: &str, out: &str| {
        let args = [
            "probe", "-q", "--scene", scene, "--all", "--size", "64", "-o", out,
        ];
        ok(&args, d);
    };
    capture("traced.toml", "p/{name}.ktx2");
    capture("moved.toml", "p2/{name}.ktx2");
    let tex = mirrorball_io::read_ktx2(&d.join("p/room.ktx2"), 1 << 24).unwrap();
    let cube = tex.to_cube().expect("a cube map");
    // 64 halving to 1 x 1: the chain on the linear schedule
    assert_eq!(cube.levels().len(), 7);
    assert!(tex
        .text("mirrorball.prefilter")
        .unwrap()
        .contains("\"linear\""));
    let placing = tex.text("mirrorball.probe").expect("the probe's placing");
    assert!(
        placing.contains("\"box\"") && placing.contains("\"room\""),
        "{placing}"
    );
    let render = |scene: &str, out: &str| {
        ok(&cube_render(scene, &["--probe-size", "64"], out), d);
    };
    render("traced.toml", "traced.exr");
    render("file.toml", "file.exr");
    render("file2.toml", "file2.exr");
    let (same, other) = (
        files_mean_abs(d, "traced.exr", "file.exr"),
        files_mean_abs(d, "file.exr", "file2.exr"),
    );
    eprintln!("read back from the file: {same:.2e} off the traced probe; a probe captured elsewhere: {other:.2e}");
    assert!(same < 2e-4, "{same}");
    assert!(other > 30.0 * same.max(1e-5), "{other} {same}");
    if common::gpu().is_some() {
        // the file's chain halves to 1 x 1, past the baked chain's 16 texels; at 64 x 48 the
        // silhouettes' pixels, where the two rasterize differently, are most of the difference
        let on = |extra: &[&str], out: &str| {
            let options = [&["--probe-size", "64", "--size", "128x96"][..], extra].concat();
            ok(&cube_render("file.toml", &options, out), d);
        };
        on(&[], "cpu.exr");
        on(&["--gpu", "--msaa", "1"], "gpu.exr");
        let gpu = files_mean_abs(d, "cpu.exr", "gpu.exr");
        eprintln!("the file's probe on the GPU: {gpu:.2e} off the CPU");
        assert!(gpu <= 1.0 / 255.0, "{gpu}");
    }
    // the probe's file is an input: never overwritten
    bad(
        &cube_render("file.toml", &[], "p/room.ktx2"),
        d,
        "p/room.ktx2",
        "input",
    );
    std::fs::write(
        d.join("p/cut.ktx2"),
        &std::fs::read(d.join("p/room.ktx2")).unwrap()[..900],
    )
    .unwrap();
    for (file, what) in [
        ("p/missing.ktx2", "cannot read"),
        ("wall.png", "a probe is a cube map"),
        ("p/cut.ktx2", "truncated"),
    ] {
        let text = scene(probe("[0, 1, 0]", &format!("file = \"{file}\"\n")));
        write("bad.toml", text);
        bad(&cube_render("bad.toml", &[], "x.png"), d, file, what);
        assert!(!d.join("x.png").exists());
    }
}
