//! `--from-convention` and `--to-convention` and the face name schemes, through the real
//! binary: every convention undone by reading back what it wrote; three.js (headless
//! Chromium) shows faces and lat-long maps written for it as mirrorball shows the
//! environment; cmgen makes mirrorball's faces from a lat-long written for it, and its faces
//! read back for cmgen give mirrorball's map.

mod common;

use common::engines::{
    mirrorball_render, needs, node, read_pfm, render_sphere, sphere_errors, succeed, validate_dir,
};
use common::{bad, ok};
use mirrorball_core::Image;
use std::path::Path;
use std::process::Command;

/// Every convention's name, as the command line spells it.
fn conventions() -> Vec<&'static str> {
    mirrorball_core::Convention::ALL.map(|c| c.name()).to_vec()
}

fn read(d: &Path, name: &str) -> Image {
    mirrorball_io::read_image(&d.join(name), u64::MAX).unwrap()
}

use mirrorball_testkit::rgb_mean_abs as mean_abs;

#[test]
fn every_convention_reads_back_what_it_wrote() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sky = ["convert", "-q", "builtin:sky"];
    ok(
        &[&sky[..], &["ref.exr", "--to", "latlong", "--size", "64"]].concat(),
        d,
    );
    ok(
        &[
            &sky[..],
            &["ref/{face}.exr", "--to", "cube", "--size", "32"],
        ]
        .concat(),
        d,
    );
    let reference = read(d, "ref.exr");
    for c in conventions() {
        let ll = format!("{c}.exr");
        ok(
            &[
                &sky[..],
                &[&ll, "--to", "latlong", "--size", "64", "--to-convention", c],
            ]
            .concat(),
            d,
        );
        // the lat-long turns are whole columns: reading back through the convention is exact
        // to rounding
        let back = format!("{c}_back.exr");
        ok(
            &[
                "convert",
                "-q",
                &ll,
                &back,
                "--to",
                "latlong",
                "--from-convention",
                c,
            ],
            d,
        );
        let err = mean_abs(&read(d, &back), &reference);
        assert!(err < 1e-5, "{c}: lat-long back {err}");
        let turned = mean_abs(&read(d, &ll), &reference);
        let moved = matches!(
            c,
            "three" | "blender" | "unity" | "cmgen" | "mitsuba" | "openexr"
        );
        assert_eq!(turned > 1e-2, moved, "{c}: lat-long turned by {turned}");
        // cube faces named right..back, read back through the convention
        let faces = format!("{c}/{{face:right}}.exr");
        ok(
            &[
                &sky[..],
                &[&faces, "--to", "cube", "--size", "32", "--to-convention", c],
            ]
            .concat(),
            d,
        );
        for name in ["right", "left", "top", "bottom", "front", "back"] {
            assert!(
                d.join(c).join(format!("{name}.exr")).is_file(),
                "{c}: {name}"
            );
        }
        let back = format!("{c}_back/{{face}}.exr");
        ok(
            &[
                "convert",
                "-q",
                &faces,
                &back,
                "--to",
                "cube",
                "--from-convention",
                c,
            ],
            d,
        );
        for face in ["posx", "negx", "posy", "negy", "posz", "negz"] {
            let a = read(d, &format!("{c}_back/{face}.exr"));
            let b = read(d, &format!("ref/{face}.exr"));
            let err = mean_abs(&a, &b);
            assert!(err < 1e-5, "{c}: face {face} back {err}");
        }
    }
    // three.js's faces are mirrorball's mirrored: its px holds mirrorball's -X face flipped
    ok(
        &[
            &sky[..],
            &[
                "t/{face:px}.exr",
                "--to",
                "cube",
                "--size",
                "32",
                "--to-convention",
                "three",
            ],
        ]
        .concat(),
        d,
    );
    let (px, negx) = (read(d, "t/px.exr"), read(d, "ref/negx.exr"));
    for j in 0..32 {
        for i in 0..32 {
            let diff = (px.get(i, j) - negx.get(31 - i, j)).abs().max_element();
            assert!(diff < 1e-4, "{i} {j}");
        }
    }
    bad(
        &[
            &sky[..],
            &["x.exr", "--to", "latlong", "--to-convention", "maya"],
        ]
        .concat(),
        d,
        "maya",
        "expected one of",
    );
    bad(
        &[
            &sky[..],
            &["x.exr", "--to", "latlong", "--from-convention", "three"],
        ]
        .concat(),
        d,
        "built-in",
        "--from-convention",
    );
    assert!(!d.join("x.exr").exists());
}

#[test]
fn render_scenes_and_prefilter_take_conventions() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sky = ["convert", "-q", "builtin:sky"];
    ok(
        &[&sky[..], &["ref.exr", "--to", "latlong", "--size", "256"]].concat(),
        d,
    );
    ok(
        &[
            &sky[..],
            &[
                "three.exr",
                "--to",
                "latlong",
                "--size",
                "256",
                "--to-convention",
                "three",
            ],
        ]
        .concat(),
        d,
    );
    let render = ["render", "-q", "--mesh", "sphere", "--size", "64x48"];
    ok(
        &[&render[..], &["--env", "ref.exr", "-o", "a.exr"]].concat(),
        d,
    );
    ok(
        &[
            &render[..],
            &[
                "--env",
                "three.exr",
                "--from-convention",
                "three",
                "-o",
                "b.exr",
            ],
        ]
        .concat(),
        d,
    );
    // the file names its convention: no flag reads it as --from-convention does, and
    // --from-convention mirrorball reads it unturned
    ok(
        &[&render[..], &["--env", "three.exr", "-o", "n.exr"]].concat(),
        d,
    );
    ok(
        &[
            &render[..],
            &[
                "--env",
                "three.exr",
                "--from-convention",
                "mirrorball",
                "-o",
                "c.exr",
            ],
        ]
        .concat(),
        d,
    );
    let (a, b, c) = (read(d, "a.exr"), read(d, "b.exr"), read(d, "c.exr"));
    assert!(mean_abs(&a, &b) < 1e-4, "{}", mean_abs(&a, &b));
    assert!(mean_abs(&b, &read(d, "n.exr")) == 0.0);
    assert!(mean_abs(&a, &c) > 1e-2);
    bad(
        &["render", "-q", "--from-convention", "three", "-o", "y.png"],
        d,
        "builtin:sky",
        "built-in",
    );
    assert!(!d.join("y.png").exists());
    // the scene file's key
    let scene = "[environment]\nfile = \"three.exr\"\nconvention = \"three\"\n\n[[object]]\nmesh = \"sphere\"\n";
    std::fs::write(d.join("s.toml"), scene).unwrap();
    ok(
        &[
            "render", "-q", "--scene", "s.toml", "--size", "64x48", "-o", "s.exr",
        ],
        d,
    );
    std::fs::write(
        d.join("bad.toml"),
        scene.replace("\"three\"\n\n", "\"maya\"\n\n"),
    )
    .unwrap();
    bad(
        &["render", "-q", "--scene", "bad.toml", "-o", "x.exr"],
        d,
        "bad.toml",
        "line 3",
    );
    // prefilter: --to-convention bevy is what the bevy preset writes
    let pre = ["prefilter", "-q", "ref.exr", "--size", "16"];
    ok(&[&pre[..], &["--preset", "bevy", "-o", "bevy"]].concat(), d);
    ok(
        &[&pre[..], &["-o", "b.ktx2", "--to-convention", "bevy"]].concat(),
        d,
    );
    let ktx = |p: &str| {
        mirrorball_io::read_ktx2(&d.join(p), u64::MAX)
            .unwrap()
            .levels
    };
    assert_eq!(ktx("b.ktx2"), ktx("bevy/specular.ktx2"));
    bad(
        &[
            &pre[..],
            &["--preset", "three", "-o", "t", "--to-convention", "three"],
        ]
        .concat(),
        d,
        "--preset",
        "--to-convention",
    );
}

#[test]
fn three_shows_what_mirrorball_shows() {
    let Some(scripts) = validate_dir() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sky = ["convert", "-q", "builtin:sky"];
    let cube = ["--to", "cube", "--size", "256"];
    let ll = ["--to", "latlong", "--size", "1024"];
    let three = ["--to-convention", "three"];
    ok(&[&sky[..], &["t/{face:px}.hdr"], &cube, &three].concat(), d);
    ok(&[&sky[..], &["m/{face:px}.hdr"], &cube].concat(), d);
    ok(&[&sky[..], &["t.hdr"], &ll, &three].concat(), d);
    ok(&[&sky[..], &["m.hdr"], &ll].concat(), d);
    let mirror = mirrorball_render("0", "mirror.exr", d);
    let render = |what: &[&str], out: &str| {
        let args = [what, &["--dir", ".", "--out", out]].concat();
        node(&scripts, "three_render.mjs", &args, d);
        let (mean, _, _) = sphere_errors(&read_pfm(&d.join(out)), &mirror);
        mean
    };
    let cube_three = render(&["--cube", "t/{face:px}.hdr"], "ct.pfm");
    let cube_plain = render(&["--cube", "m/{face:px}.hdr"], "cm.pfm");
    let ll_three = render(&["--latlong", "t.hdr", "--mirror", "1"], "lt.pfm");
    let ll_plain = render(&["--latlong", "m.hdr", "--mirror", "1"], "lm.pfm");
    eprintln!(
        "mirror sphere, three.js against mirrorball, mean relative: cube {cube_three:.4} \
         (unconverted {cube_plain:.4}), lat-long {ll_three:.4} (unconverted {ll_plain:.4})"
    );
    assert!(
        cube_three < 0.02 && ll_three < 0.02,
        "{cube_three} {ll_three}"
    );
    assert!(cube_plain > 10.0 * cube_three && ll_plain > 10.0 * ll_three);
}

#[test]
fn cmgen_makes_mirrorballs_faces_from_a_map_written_for_it() {
    let installed = Command::new("cmgen").arg("--help").output().is_ok();
    if needs("cmgen", (!installed).then_some("cmgen (libfilament-tools)")).is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sky = ["convert", "-q", "builtin:sky"];
    ok(
        &[
            &sky[..],
            &[
                "for_cmgen.hdr",
                "--to",
                "latlong",
                "--size",
                "1024",
                "--to-convention",
                "cmgen",
            ],
        ]
        .concat(),
        d,
    );
    ok(
        &[
            &sky[..],
            &["plain.hdr", "--to", "latlong", "--size", "1024"],
        ]
        .concat(),
        d,
    );
    ok(
        &[
            &sky[..],
            &["ours/{face:px}.hdr", "--to", "cube", "--size", "256"],
        ]
        .concat(),
        d,
    );
    for map in ["for_cmgen", "plain"] {
        let image = format!("{map}.hdr");
        let args = ["--format=hdr", "--size=256", "--extract=cm", &image];
        succeed(Command::new("cmgen").args(args), d);
    }
    let faces = |map: &str| -> f64 {
        let sum: f64 = ["px", "nx", "py", "ny", "pz", "nz"]
            .iter()
            .map(|f| {
                mean_abs(
                    &read(d, &format!("cm/{map}/{f}.hdr")),
                    &read(d, &format!("ours/{f}.hdr")),
                )
            })
            .sum();
        sum / 6.0
    };
    let (converted, plain) = (faces("for_cmgen"), faces("plain"));
    eprintln!(
        "cmgen's faces against mirrorball's, mean abs: {converted:.4} (unconverted map {plain:.4})"
    );
    assert!(
        converted < 0.01 && plain > 5.0 * converted,
        "{converted} {plain}"
    );
    // cmgen's faces, named px..nz, read for cmgen: mirrorball's lat-long
    ok(
        &[
            "convert",
            "-q",
            "cm/for_cmgen/{face:px}.hdr",
            "back.hdr",
            "--to",
            "latlong",
            "--size",
            "1024",
            "--from-convention",
            "cmgen",
        ],
        d,
    );
    let back = mean_abs(&read(d, "back.hdr"), &read(d, "plain.hdr"));
    assert!(back < 0.01, "{back}");
}

#[test]
fn mitsuba_shows_a_map_written_for_it_as_mirrorball_does() {
    let importable = Command::new("python3")
        .args(["-c", "import mitsuba"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !importable {
        // Mitsuba is a large download; CI runs this check only where it is installed
        eprintln!("skipping the Mitsuba test: python3 cannot import mitsuba");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let grid = ["convert", "-q", "builtin:grid"];
    let ll = ["--to", "latlong", "--size", "1024"];
    ok(
        &[
            &grid[..],
            &["for_mitsuba.exr"],
            &ll,
            &["--to-convention", "mitsuba"],
        ]
        .concat(),
        d,
    );
    ok(&[&grid[..], &["plain.exr"], &ll].concat(), d);
    let ours = render_sphere(&["--env", "builtin:grid"], "ours.exr", d);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/validate/mitsuba_render.py");
    let mut errors = Vec::new();
    for map in ["for_mitsuba", "plain"] {
        let (input, output) = (format!("{map}.exr"), format!("{map}_mitsuba.exr"));
        succeed(
            Command::new("python3").arg(&script).args([input, output]),
            d,
        );
        let theirs = read(d, &format!("{map}_mitsuba.exr"));
        // over the sphere, less its antialiased rim
        let (mut sum, mut n) = (0.0, 0);
        for j in 1..255 {
            for i in 1..255 {
                let inside = [(1, 1), (0, 1), (2, 1), (1, 0), (1, 2)]
                    .iter()
                    .all(|&(a, b)| ours.get(i + a - 1, j + b - 1).truncate().max_element() > 0.0);
                if inside {
                    sum += ((theirs.get(i, j) - ours.get(i, j))
                        .truncate()
                        .abs()
                        .element_sum()
                        / 3.0) as f64;
                    n += 1;
                }
            }
        }
        errors.push(sum / n as f64);
    }
    eprintln!(
        "Mitsuba's mirror sphere against mirrorball's, mean abs: {:.4} (unconverted {:.4})",
        errors[0], errors[1]
    );
    assert!(
        errors[0] < 0.05 && errors[1] > 4.0 * errors[0],
        "{errors:?}"
    );
}

/// Blender 3.4's Cycles (Debian `blender`) renders its world from a lat-long written
/// `--to-convention blender` through a camera at the origin: in three view directions it
/// shows what mirrorball's render of its own lat-long shows, and the map mirrorball reads
/// itself, given to Blender as it is, does not.
#[test]
fn blender_shows_a_map_written_for_it_as_mirrorball_does() {
    let missing = (!common::engines::has("blender")).then_some("blender");
    if needs("Blender", missing).is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let grid = ["convert", "-q", "builtin:grid"];
    let ll = ["--to", "latlong", "--size", "512"];
    ok(
        &[
            &grid[..],
            &["for_blender.exr"],
            &ll,
            &["--to-convention", "blender"],
        ]
        .concat(),
        d,
    );
    ok(&[&grid[..], &["plain.exr"], &ll].concat(), d);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/validate/blender_world.py");
    for dir in [
        [1.0, 0.0, 0.0],
        [0.0, 0.0, -1.0],
        [0.3, 0.8, -0.5],
        [-1.0, 0.2, 0.4],
    ] {
        let [x, y, z] = dir.map(|v: f32| v.to_string());
        let scene = format!(
            "[camera]\neye = [0, 0, 0]\ntarget = [{x}, {y}, {z}]\nfov = 60\nwidth = 128\n\
             height = 96\n\n[environment]\nfile = \"plain.exr\"\n\n[[object]]\n\
             name = \"out of sight\"\nmesh = \"sphere:8\"\ntranslate = [{}, {}, {}]\n\
             scale = 0.01\n",
            -50.0 * dir[0],
            -50.0 * dir[1],
            -50.0 * dir[2]
        );
        std::fs::write(d.join("view.toml"), scene).unwrap();
        ok(
            &["render", "-q", "--scene", "view.toml", "-o", "ours.exr"],
            d,
        );
        let ours = read(d, "ours.exr");
        let mut errors = Vec::new();
        for map in ["for_blender", "plain"] {
            let out = format!("{map}_blender.exr");
            succeed(
                Command::new("blender")
                    .args(["-b", "--factory-startup", "-P"])
                    .arg(&script)
                    .args(["--", &format!("{map}.exr"), &out, &x, &y, &z]),
                d,
            );
            errors.push(mean_abs(&ours, &read(d, &out)));
        }
        eprintln!(
            "looking at ({x}, {y}, {z}): Blender against mirrorball {:.2e}; the map not written \
             for Blender {:.2e}",
            errors[0], errors[1]
        );
        assert!(errors[0] < 0.015, "{dir:?}: {errors:?}");
        assert!(errors[1] > 8.0 * errors[0], "{dir:?}: {errors:?}");
    }
}
