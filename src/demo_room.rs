//! The demo's room page: a tiled box room with a window to the sky, a mirror sphere and a
//! rough gold sphere off its centre and a matte table, lit by one local probe whose box is the
//! room. Four pictures beside ray tracing, with heat maps: the environment at infinity, the
//! probe read at infinite distance, the probe read with parallax correction, ray traced; the
//! errors on the mirror sphere, and on the rough sphere against a many-path truth.

use anyhow::Result;
use mirrorball_core::Image;
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_io::WriteOptions;
use mirrorball_scene::{Mapping, Overrides, RenderScene, Scene};
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

/// The files the page writes, for the check against the inputs.
pub const FILES: [&str; 10] = [
    "room.toml",
    "room_infinite.png",
    "room_probe_infinite.png",
    "room_probe.png",
    "room_raytraced.png",
    "diff_room_infinite.png",
    "diff_room_probe_infinite.png",
    "diff_room_probe.png",
    "room.json",
    "room.html",
];

/// The room's walls: planes, the one at +X in four pieces around a window (y 0.5 to 2, z
/// -1.5 to 0.5). The room is x -3 to 3, y -1 to 3, z -4 to 4.
/// A wall: its name, translation, rotation (degrees) and scale.
type Wall = (&'static str, [f32; 3], [f32; 3], [f32; 3]);

const WALLS: [Wall; 9] = [
    ("floor", [0.0, -1.0, 0.0], [0.0, 0.0, 0.0], [3.0, 1.0, 4.0]),
    (
        "ceiling",
        [0.0, 3.0, 0.0],
        [180.0, 0.0, 0.0],
        [3.0, 1.0, 4.0],
    ),
    (
        "back wall",
        [0.0, 1.0, -4.0],
        [90.0, 0.0, 0.0],
        [3.0, 1.0, 2.0],
    ),
    (
        "front wall",
        [0.0, 1.0, 4.0],
        [-90.0, 0.0, 0.0],
        [3.0, 1.0, 2.0],
    ),
    (
        "left wall",
        [-3.0, 1.0, 0.0],
        [0.0, 0.0, -90.0],
        [2.0, 1.0, 4.0],
    ),
    (
        "under the window",
        [3.0, -0.25, 0.0],
        [0.0, 0.0, 90.0],
        [0.75, 1.0, 4.0],
    ),
    (
        "over the window",
        [3.0, 2.5, 0.0],
        [0.0, 0.0, 90.0],
        [0.5, 1.0, 4.0],
    ),
    (
        "beside the window",
        [3.0, 1.25, -2.75],
        [0.0, 0.0, 90.0],
        [0.75, 1.0, 1.25],
    ),
    (
        "by the door",
        [3.0, 1.25, 2.25],
        [0.0, 0.0, 90.0],
        [0.75, 1.0, 1.75],
    ),
];

fn scene_text(width: u32, height: u32, env: &str) -> String {
    let mut s = format!(
        "# The room of `mirrorball demo`: a tiled box room with a window to the sky (at +X),\n\
         # a mirror sphere, a rough gold sphere and a matte table, and one local probe whose\n\
         # box is the room.\n[camera]\neye = [-1.6, 1.5, 3.4]\ntarget = [0.4, 0.1, -1.6]\n\
         fov = 62\nwidth = {width}\nheight = {height}\n\n[environment]\nfile = \"{env}\"\n"
    );
    for (name, t, r, sc) in WALLS {
        let _ = write!(
            s,
            "\n[[object]]\nname = \"{name}\"\nmesh = \"plane\"\ntranslate = {t:?}\n\
             rotate = {r:?}\nscale = {sc:?}\n[object.material]\ntexture = \"checker.png\"\n\
             mirror = false\n"
        );
    }
    s.push_str(
        r#"
[[object]]
name = "table"
mesh = "cube"
translate = [-0.6, -0.6, -2.7]
scale = [1.1, 0.4, 0.7]
[object.material]
color = [0.45, 0.28, 0.16]
mirror = false

[[object]]
name = "mirror sphere"
mesh = "sphere:96"
translate = [1.3, 0.1, -1.3]
scale = 0.8

[[object]]
name = "rough gold sphere"
mesh = "sphere:96"
translate = [-1.7, -0.35, -0.6]
scale = 0.65
[object.material]
color = [1.0, 0.78, 0.34]
blend = "pbr"
metallic = 1.0
roughness = 0.35

[[probe]]
name = "room"
position = [0.0, 1.0, 0.0]
box = { min = [-3, -1, -4], max = [3, 3, 4] }
"#,
    );
    s
}

/// The mean absolute difference (RGB, linear) of `a` from `b` over the pixels whose centre
/// sees object `k`.
fn on_object(scene: &RenderScene, k: u32, a: &Image, b: &Image) -> f64 {
    let cam = &scene.camera;
    let rays = cam.primary_rays();
    let (mut sum, mut n) = (0.0f64, 0u64);
    for j in 0..cam.height {
        for i in 0..cam.width {
            let ray = rays.ray(i as f32 + 0.5, j as f32 + 0.5);
            if scene.intersect(&ray, 0.0).is_some_and(|h| h.object == k) {
                let d = (a.get(i, j) - b.get(i, j)).truncate().abs();
                sum += (d.element_sum() / 3.0) as f64;
                n += 1;
            }
        }
    }
    sum / n.max(1) as f64
}

/// The rough gold sphere's error against a Monte Carlo truth of `spp` paths a pixel, each of
/// `shots` rendered at a quarter of the page's size (no fewer than 96 x 72): a path traced at
/// the demo's few samples is mostly noise on a rough surface. Returns the size and the errors.
fn rough_errors(
    scene: &RenderScene,
    shots: &[Shot],
    spp: u32,
    quiet: bool,
) -> Result<((u32, u32), Vec<f64>)> {
    let mut small = scene.clone();
    let c = &mut small.camera;
    (c.width, c.height) = ((c.width / 4).max(96), (c.height / 4).max(72));
    let size = (c.width, c.height);
    let mut no_probes = small.clone();
    no_probes.probes.clear();
    let rough = (0..small.len() as u32)
        .find(|&k| small.name(k) == "rough gold sphere")
        .unwrap_or(0);
    if !quiet {
        eprintln!(
            "room: the rough sphere's truth, {}x{} at {spp} paths a pixel",
            size.0, size.1
        );
    }
    let truth = RenderOptions {
        mapping: Mapping::Raytrace,
        spp,
        ..shots[0].opts.clone()
    };
    let truth = mirrorball_cpu::render(&no_probes, &truth, &|_| {})?.image;
    let mut errors = Vec::new();
    for s in &shots[1..] {
        let sc = if s.probes { &small } else { &no_probes };
        let img = mirrorball_cpu::render(sc, &s.opts, &|_| {})?.image;
        errors.push(on_object(&small, rough, &img, &truth));
    }
    Ok((size, errors))
}

struct Shot {
    file: &'static str,
    title: &'static str,
    what: &'static str,
    opts: RenderOptions,
    probes: bool,
}

/// Renders the room page into `dir` (which holds the demo's checker.png); the rough sphere's
/// truth takes `rough_spp` paths a pixel.
pub fn run(
    dir: &Path,
    size: (u32, u32),
    env: Option<&str>,
    (spp, rough_spp): (u32, u32),
    quiet: bool,
) -> Result<()> {
    let path = dir.join("room.toml");
    super::demo::write_text(
        &path,
        &scene_text(size.0, size.1, env.unwrap_or("builtin:sky")),
    )?;
    let overrides = Overrides {
        env: env.map(String::from),
        ..Overrides::default()
    };
    let scene = Scene::load(&path)?.resolve(&overrides)?;
    let mut no_probes = scene.clone();
    no_probes.probes.clear();
    let base = RenderOptions {
        spp,
        background: Background::Env,
        mapping: Mapping::Cube,
        probe_size: 256,
        ..RenderOptions::default()
    };
    let shots = [
        Shot {
            file: "room_raytraced.png",
            title: "RAY TRACED",
            what: "Reflection rays, up to 8 bounces: the walls, the window, the table and the other sphere where they are.",
            opts: RenderOptions { mapping: Mapping::Raytrace, ..base.clone() },
            probes: false,
        },
        Shot {
            file: "room_infinite.png",
            title: "ENVIRONMENT AT INFINITY",
            what: "The environment's own cube map: no room at all, only the sky in every direction.",
            opts: base.clone(),
            probes: false,
        },
        Shot {
            file: "room_probe_infinite.png",
            title: "PROBE, NO PARALLAX",
            what: "The room's probe (a cube map ray traced at the room's centre) read in the reflection's direction, as if the walls were infinitely far: the room is there, but slides the wrong way.",
            opts: RenderOptions { parallax: false, ..base.clone() },
            probes: true,
        },
        Shot {
            file: "room_probe.png",
            title: "PARALLAX-CORRECTED PROBE",
            what: "The same probe read in the direction of the reflection ray's hit on the probe's box, the room's walls: the walls land where ray tracing has them; the table and the other sphere, which the box does not stand for, are still slightly off.",
            opts: base.clone(),
            probes: true,
        },
    ];
    let mut images = Vec::new();
    for s in &shots {
        if !quiet {
            eprintln!("room: rendering {}", s.file);
        }
        let sc = if s.probes { &scene } else { &no_probes };
        let img = mirrorball_cpu::render(sc, &s.opts, &|_| {})?.image;
        mirrorball_io::write_image(&img, &dir.join(s.file), &WriteOptions::default())?;
        images.push(img);
    }
    let mirror = (0..scene.len() as u32)
        .find(|&k| scene.name(k) == "mirror sphere")
        .unwrap_or(0);
    let reference = &images[0];
    let (mut rows, mut results) = (Vec::new(), Vec::new());
    for (s, img) in shots.iter().zip(&images).skip(1) {
        let (diff, c) = super::demo::against_traced(reference, img, s.title, s.file, dir)?;
        let on_mirror = on_object(&scene, mirror, img, reference);
        results.push(json!({
            "image": s.file, "compare": diff, "title": s.title,
            "mirror_mean_abs_linear": on_mirror,
            "image_mean_abs_srgb": c.stats.mean_abs, "flip": c.flip,
        }));
        rows.push((s, diff, on_mirror, c.stats.mean_abs, c.flip));
    }
    let (small, rough) = rough_errors(&scene, &shots, rough_spp, quiet)?;
    for (r, e) in results.iter_mut().zip(&rough) {
        r["rough_sphere_mean_abs_linear"] = json!(e);
    }
    let gain = rows[1].2 / rows[2].2.max(1e-12);
    let rough_gain = rough[1] / rough[2].max(1e-12);
    super::demo::write_text(
        &dir.join("room.json"),
        &serde_json::to_string_pretty(&json!({
            "against": "room_raytraced.png", "results": results,
            "mirror_error_uncorrected_over_corrected": gain,
            "rough_sphere_truth": {"size": [small.0, small.1], "spp": rough_spp},
            "rough_error_uncorrected_over_corrected": rough_gain,
        }))?,
    )?;
    let mut html = String::new();
    let _ = write!(html, "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mirrorball: a local probe in a room</title>\n<style>body{{font-family:sans-serif;background:#1e1e1e;color:#ddd;max-width:1400px;margin:2em auto;padding:0 1em}}img{{max-width:100%}}table{{border-collapse:collapse}}td,th{{padding:4px 10px;border-bottom:1px solid #444;text-align:right}}td:first-child,th:first-child{{text-align:left}}figure{{margin:2em 0}}</style></head><body>\n<h1>Reflections that know where the walls are</h1>\n<p>A room with a window to the sky, {}x{}, {} samples per pixel, lit by one local probe (256 a face) whose box is the room's walls. The mirror sphere's error against ray tracing falls {gain:.1} times from the probe read at infinite distance to the parallax-corrected one. The rough gold sphere is lit by the probe's own prefiltered chain, read in the corrected direction: its error against a path tracer falls {rough_gain:.1} times (measured at {}x{} against {rough_spp} paths a pixel, as a few paths are mostly noise on a rough surface).</p>\n", size.0, size.1, spp, small.0, small.1);
    html.push_str("<table><tr><th>method</th><th>mirror sphere: mean abs (linear)</th><th>rough gold sphere: mean abs (linear)</th><th>picture: mean abs (sRGB)</th><th>FLIP</th></tr>\n");
    for ((s, _, m, st, flip), r) in rows.iter().zip(&rough) {
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{m:.4}</td><td>{r:.4}</td><td>{st:.4}</td><td>{flip:.4}</td></tr>",
            s.title.to_lowercase()
        );
    }
    html.push_str("</table>\n");
    let _ = writeln!(html, "<figure><img src=\"room_raytraced.png\" alt=\"ray traced\"><figcaption>{}</figcaption></figure>", shots[0].what);
    for (s, diff, ..) in &rows {
        let _ = writeln!(html, "<figure><img src=\"{diff}\" alt=\"{}\"><figcaption><b>{}</b>: {}</figcaption></figure>", s.title.to_lowercase(), s.title.to_lowercase(), s.what);
    }
    html.push_str("<p>Made by <code>mirrorball demo</code>; the scene is <a href=\"room.toml\">room.toml</a>; back to <a href=\"index.html\">the demo</a>.</p></body></html>\n");
    super::demo::write_text(&dir.join("room.html"), &html)?;
    if !quiet {
        eprintln!(
            "room: mirror sphere {:.4} uncorrected, {:.4} corrected ({gain:.1}x); rough sphere {:.4} uncorrected, {:.4} corrected ({rough_gain:.1}x)",
            rows[1].2, rows[2].2, rough[1], rough[2]
        );
    }
    Ok(())
}
