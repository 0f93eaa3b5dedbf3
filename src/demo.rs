//! `mirrorball demo`: the lecture's comparison, environment mapped against ray traced, as
//! pictures and numbers in one folder with an index.html.

use crate::compare::{compare_images, stats_json, Space};
use crate::scene_input;
use anyhow::{Context, Result};
use glam::{Vec3, Vec4};
use mirrorball_core::Image;
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_io::WriteOptions;
use mirrorball_scene::{Mapping, Overrides, Scene};
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `mirrorball demo`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Renders a built-in scene (two spheres and a teapot on a checkered floor, in builtin:sky) sphere
mapped, cube mapped, cube mapped with a probe from each object's centre, and ray traced; writes
each environment-mapped picture's comparison with the ray-traced one and an index.html that
shows them with their numbers. The scene is written too (scene.toml) for editing and re-use
with --scene. A second page, balls.html, shows metal and dielectric spheres from roughness 0 to
1 with the prefiltered lighting (CPU and GPU) beside Monte Carlo, with heat maps and the error
of each ball. A third, room.html, shows a room with a window lit by a local probe: the
environment at infinity, the probe read at infinite distance and with parallax correction,
beside ray tracing.")]
pub struct Args {
    /// Output folder (created if missing).
    #[arg(short, long, default_value = "demo")]
    pub output: String,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, value_parser = scene_input::parse_size, default_value = "640x480")]
    pub size: (u32, u32),
    /// Samples per pixel.
    #[arg(long, default_value_t = 4)]
    pub spp: u32,
    /// Environment (default builtin:sky).
    #[arg(long)]
    pub env: Option<String>,
    /// Monte Carlo paths a pixel of the material-ball page (balls.html).
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(2..))]
    pub balls_spp: u32,
}

const SCENE: &str = r#"# The demo scene of `mirrorball demo`: two spheres and a teapot on a floor.
[camera]
eye = [0.0, 1.6, 5.2]
target = [0.0, 0.1, 0.0]
fov = 40
width = 640
height = 480

[environment]
file = "builtin:sky"

[[object]]
name = "mirror sphere"
mesh = "sphere:96"
translate = [-1.15, 0.0, -0.4]

[[object]]
name = "copper sphere"
mesh = "sphere:96"
translate = [1.15, 0.0, -0.4]
[object.material]
color = [0.95, 0.45, 0.25]
blend = "multiply"

[[object]]
name = "teapot"
mesh = "teapot"
translate = [0.0, -0.62, 1.1]
scale = 0.55
[object.material]
color = [0.1, 0.1, 0.12]
blend = "add:0.9"
fresnel = true

[[object]]
name = "floor"
mesh = "plane"
translate = [0.0, -1.0, 0.0]
scale = 6.0
[object.material]
texture = "checker.png"
mirror = false
"#;

/// A 512 x 512 checker of 4 x 4 soft-contrast squares, the floor's texture.
fn checker() -> Image {
    let (a, b) = (
        Vec4::new(0.42, 0.42, 0.40, 1.0),
        Vec4::new(0.28, 0.29, 0.33, 1.0),
    );
    Image::from_fn(512, 512, |i, j| {
        if ((i / 128) + (j / 128)) % 2 == 0 {
            a
        } else {
            b
        }
    })
}

struct Shot {
    file: &'static str,
    title: &'static str,
    what: &'static str,
    opts: RenderOptions,
}

/// Runs the demo.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    let dir = PathBuf::from(&a.output);
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    let wopts = WriteOptions::default();
    check_outputs(&dir, a.env.as_deref())?;
    mirrorball_io::write_image(&checker(), &dir.join("checker.png"), &wopts)?;
    let scene_path = dir.join("scene.toml");
    write_text(&scene_path, SCENE)?;
    let overrides = Overrides {
        size: Some(a.size),
        env: a.env.clone(),
        ..Overrides::default()
    };
    let scene = Scene::load(&scene_path)?.resolve(&overrides)?;
    let base = RenderOptions {
        spp: a.spp,
        background: Background::Env,
        ..RenderOptions::default()
    };
    let mut stale_view = scene.camera;
    stale_view.eye = Vec3::new(5.2, 1.6, 0.0);
    let shots = [
        Shot {
            file: "raytraced.png",
            title: "RAY TRACED",
            what: "Reflection rays, up to 8 bounces: the floor, the other objects and the teapot's spout and handle in its own body appear.",
            opts: RenderOptions { mapping: Mapping::Raytrace, ..base.clone() },
        },
        Shot {
            file: "cube.png",
            title: "CUBE MAP",
            what: "World-space reflection into a 512-texel cube map of the sky: no inter-object reflection, no self-reflection, the environment at infinity (the sky's ground instead of the floor).",
            opts: RenderOptions { mapping: Mapping::Cube, ..base.clone() },
        },
        Shot {
            file: "sphere.png",
            title: "SPHERE MAP",
            what: "Eye-space reflection through GL_SPHERE_MAP into a 512-texel sphere map made for this camera: the same shortcomings as the cube map, and coarser where the map's rim squeezes what is behind the objects.",
            opts: RenderOptions { mapping: Mapping::Sphere, ..base.clone() },
        },
        Shot {
            file: "probe.png",
            title: "PROBE CUBE MAPS",
            what: "A cube map ray traced from each object's centre, the object left out: inter-object reflections come back at environment-mapping cost; what is left is parallax (the probe sees from the centre, not from the surface) and the missing self-reflection.",
            opts: RenderOptions { mapping: Mapping::Cube, probe_at_centre: true, ..base.clone() },
        },
        Shot {
            file: "sphere_stale.png",
            title: "STALE SPHERE MAP",
            what: "The sphere map made for a camera turned 90 degrees to the right and reused here: a sphere map is view dependent and must be remade when the camera turns.",
            opts: RenderOptions { mapping: Mapping::Sphere, sphere_from_view: Some(stale_view), ..base.clone() },
        },
    ];
    let mut images = Vec::new();
    for s in &shots {
        if !quiet {
            eprintln!("rendering {}", s.file);
        }
        let img = mirrorball_cpu::render(&scene, &s.opts, &|_| {})?.image;
        mirrorball_io::write_image(&img, &dir.join(s.file), &wopts)?;
        images.push(img);
    }
    // comparisons against the ray-traced reference, in display space, one heat scale for all
    let reference = &images[0];
    let mut rows = Vec::new();
    let mut results = Vec::new();
    for (s, img) in shots.iter().zip(&images).skip(1) {
        let (diff, c) = against_traced(reference, img, s.title, s.file, &dir)?;
        results.push(json!({
            "image": s.file, "compare": diff, "title": s.title,
            "stats": stats_json(&c.stats), "flip": c.flip,
        }));
        rows.push((s, diff, c.stats, c.flip));
    }
    write_text(
        &dir.join("results.json"),
        &serde_json::to_string_pretty(
            &json!({ "against": "raytraced.png", "space": "srgb", "threshold": 0.05, "results": results }),
        )?,
    )?;
    let mut html = String::new();
    let _ = write!(html, "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mirrorball: environment mapped vs ray traced</title>\n<style>body{{font-family:sans-serif;background:#1e1e1e;color:#ddd;max-width:1400px;margin:2em auto;padding:0 1em}}img{{max-width:100%}}table{{border-collapse:collapse}}td,th{{padding:4px 10px;border-bottom:1px solid #444;text-align:right}}td:first-child,th:first-child{{text-align:left}}figure{{margin:2em 0}}</style></head><body>\n<h1>Environment mapped vs ray traced</h1>\n<p>The same scene and camera ({}x{}, {} samples per pixel) rendered with each method. Errors are measured against the ray-traced picture on display values (sRGB, 0 to 1); the heat maps share one scale (0 to 0.5).</p>\n", a.size.0, a.size.1, a.spp);
    html.push_str("<table><tr><th>method</th><th>mean abs</th><th>RMSE</th><th>PSNR (dB)</th><th>max</th><th>pixels over 0.05</th><th>FLIP</th></tr>\n");
    for (s, _, st, flip) in &rows {
        let _ = writeln!(html, "<tr><td>{}</td><td>{:.4}</td><td>{:.4}</td><td>{:.1}</td><td>{:.3}</td><td>{:.1}%</td><td>{:.4}</td></tr>", s.title.to_lowercase(), st.mean_abs, st.rmse, st.psnr, st.max, st.over_threshold * 100.0, flip);
    }
    html.push_str("</table>\n");
    let _ = writeln!(html, "<figure><img src=\"raytraced.png\" alt=\"ray traced\"><figcaption>{}</figcaption></figure>", shots[0].what);
    for (s, diff, _, _) in &rows {
        let _ = writeln!(html, "<figure><img src=\"{diff}\" alt=\"{}\"><figcaption><b>{}</b>: {}</figcaption></figure>", s.title.to_lowercase(), s.title.to_lowercase(), s.what);
    }
    html.push_str("<p>Rough and diffuse surfaces, prefiltered against Monte Carlo: <a href=\"balls.html\">the material balls</a>. A local probe with parallax correction in a room: <a href=\"room.html\">the room</a>.</p>\n");
    html.push_str("<p>Made by <code>mirrorball demo</code>; the scene is <a href=\"scene.toml\">scene.toml</a>.</p></body></html>\n");
    crate::demo_balls::run(&dir, a.size.0, a.env.as_deref(), a.balls_spp, quiet)?;
    crate::demo_room::run(&dir, a.size, a.env.as_deref(), (a.spp, a.balls_spp), quiet)?;
    write_text(&dir.join("index.html"), &html)?;
    if !quiet {
        eprintln!("wrote {}", dir.join("index.html").display());
    }
    Ok(())
}

/// `img` against the ray-traced `reference` on display values, with the demo's threshold
/// (0.05) and heat scale (0 to 0.5); the figure is written to `dir/diff_FILE`. Returns the
/// figure's name and the comparison.
pub(crate) fn against_traced(
    reference: &Image,
    img: &Image,
    title: &str,
    file: &str,
    dir: &Path,
) -> Result<(String, crate::compare::Comparison)> {
    let c = compare_images(
        reference,
        img,
        Space::Srgb,
        0.05,
        Some(0.5),
        ["RAY TRACED", title, "ERROR"],
    );
    let diff = format!("diff_{file}");
    mirrorball_io::write_image(&c.figure, &dir.join(&diff), &WriteOptions::default())?;
    Ok((diff, c))
}

/// Refuses to run when anything the demo writes in `dir` is the environment it is given.
fn check_outputs(dir: &Path, env: Option<&str>) -> Result<()> {
    // nothing the demo writes may be the environment it is given
    let env: Vec<&str> = env.into_iter().collect();
    let files = ["checker.png", "scene.toml", "results.json", "index.html"];
    let pictures = [
        "raytraced.png",
        "cube.png",
        "sphere.png",
        "probe.png",
        "sphere_stale.png",
    ];
    // each picture but the ray-traced one also gets its comparison, diff_NAME
    let diffs = pictures[1..].iter().map(|p| format!("diff_{p}"));
    let outputs = files
        .iter()
        .chain(&pictures)
        .chain(&crate::demo_balls::FILES)
        .chain(&crate::demo_room::FILES)
        .map(|f| f.to_string());
    for name in outputs.chain(diffs) {
        let out = dir.join(name).display().to_string();
        mirrorball_io::check_output_not_input(&out, &env)?;
    }
    Ok(())
}

/// Writes a text file atomically.
pub(crate) fn write_text(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp-mirrorball");
    std::fs::write(&tmp, text).with_context(|| format!("{}: cannot write", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(())
}
