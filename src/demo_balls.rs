//! The demo's material-ball page: a row of metal spheres and a row of dielectric ones from
//! roughness 0 to 1, lit by the environment, rendered with the split sum from the baked
//! lighting (on the CPU and on the GPU), with the same split sum from the source, and by Monte
//! Carlo path tracing, with heat maps and the errors of each ball.

use crate::compare::{compare_images, Space};
use anyhow::Result;
use mirrorball_core::Image;
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_io::WriteOptions;
use mirrorball_scene::{Mapping, Overrides, RenderScene, Scene};
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

/// The roughness of each column.
const ROUGHNESS: [f32; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// The files the page writes, for the check against the inputs.
pub const FILES: [&str; 10] = [
    "balls.toml",
    "balls_cube.png",
    "balls_gpu.png",
    "balls_direct.png",
    "balls_raytraced.png",
    "diff_balls_cube.png",
    "diff_balls_direct.png",
    "diff_balls_baking.png",
    "balls.json",
    "balls.html",
];

/// The scene: two rows of five spheres, metal (gold) on top, red plastic below.
fn scene_text(width: u32, height: u32, env: &str) -> String {
    let mut s = format!(
        "# The material balls of `mirrorball demo`: metal (top) and dielectric (bottom) from\n\
         # roughness 0 to 1.\n[camera]\neye = [0.0, 0.0, 14.0]\ntarget = [0.0, 0.0, 0.0]\n\
         fov = 18\nwidth = {width}\nheight = {height}\n\n[environment]\nfile = \"{env}\"\n"
    );
    for (kind, metallic, color, y) in [
        ("metal", 1.0, [1.0, 0.78, 0.34], 1.0),
        ("dielectric", 0.0, [0.7, 0.08, 0.06], -1.0),
    ] {
        for (k, r) in ROUGHNESS.iter().enumerate() {
            let x = (k as f32 - 2.0) * 2.1;
            let _ = write!(
                s,
                "\n[[object]]\nname = \"{kind} {r}\"\nmesh = \"sphere:64\"\n\
                 translate = [{x}, {y}, 0.0]\nscale = 0.9\n[object.material]\n\
                 color = [{}, {}, {}]\nblend = \"pbr\"\nmetallic = {metallic}\nroughness = {r}\n",
                color[0], color[1], color[2]
            );
        }
    }
    s
}

/// Per object: the mean absolute difference of `a` from `b` over the pixels whose centre sees
/// it, over the mean of `b` there (all channels, linear).
fn per_ball(scene: &RenderScene, a: &Image, b: &Image) -> Vec<f64> {
    let cam = &scene.camera;
    let rays = cam.primary_rays();
    let mut sums = vec![(0.0f64, 0.0f64); scene.len()];
    for j in 0..cam.height {
        for i in 0..cam.width {
            let ray = rays.ray(i as f32 + 0.5, j as f32 + 0.5);
            if let Some(hit) = scene.intersect(&ray, 0.0) {
                let (x, y) = (a.get(i, j).truncate(), b.get(i, j).truncate());
                let s = &mut sums[hit.object as usize];
                s.0 += (x - y).abs().element_sum() as f64;
                s.1 += y.element_sum() as f64;
            }
        }
    }
    sums.iter()
        .map(|(d, s)| if *s > 0.0 { d / s } else { 0.0 })
        .collect()
}

/// The split sum drawn on the GPU, or why it could not be.
fn gpu_render(scene: &RenderScene) -> std::result::Result<Image, String> {
    use mirrorball_gpu::{FrameOptions, Gpu, SceneRenderer, SphereMap};
    let gpu = Gpu::new().map_err(|e| e.to_string())?;
    let run = || -> std::result::Result<Image, mirrorball_gpu::GpuError> {
        let mut r = SceneRenderer::for_scene(&gpu, scene, 256, u64::MAX)?;
        let frame = FrameOptions {
            mapping: Mapping::Cube,
            cube_eye_space: false,
            per_vertex: false,
            sphere: SphereMap::PerView { size: 256 },
            dynamic_size: 64,
            background: None,
        };
        r.render_image(&gpu, &scene.camera, &frame)
    };
    let name = gpu.info.name.clone();
    run().map_err(|e| format!("{name}: {e}"))
}

/// A render in which every sample goes through the pixel's centre, as the one-sample split
/// sums: the pictures differ by the method alone, not by antialiasing.
fn centred(scene: &RenderScene, mapping: Mapping, spp: u32, seed: u64) -> Result<Image> {
    let o = RenderOptions {
        mapping,
        spp,
        seed,
        centred: true,
        background: Background::Env,
        ..RenderOptions::default()
    };
    Ok(mirrorball_cpu::render(scene, &o, &|_| {})?.image)
}

/// Monte Carlo with each ball traced alone (the split sums see no other ball either), the
/// pictures put together by the object each pixel's centre sees.
fn traced_alone(scene: &RenderScene, spp: u32, seed: u64) -> Result<Image> {
    let cam = &scene.camera;
    let rays = cam.primary_rays();
    let owner: Vec<Option<u32>> = (0..cam.width * cam.height)
        .map(|p| {
            let ray = rays.ray((p % cam.width) as f32 + 0.5, (p / cam.width) as f32 + 0.5);
            scene.intersect(&ray, 0.0).map(|h| h.object)
        })
        .collect();
    let mut out = centred(&scene.only(0), Mapping::Raytrace, spp, seed)?;
    for k in 1..scene.len() as u32 {
        let alone = centred(&scene.only(k), Mapping::Raytrace, spp, seed)?;
        for (p, o) in owner.iter().enumerate() {
            if *o == Some(k) {
                out.texels_mut()[p] = alone.texels()[p];
            }
        }
    }
    Ok(out)
}

/// The pictures of the page and their comparisons.
fn write_pictures(
    dir: &Path,
    truth: &Image,
    cube: &Image,
    direct: &Image,
    gpu: Option<&Image>,
) -> Result<()> {
    let wopts = WriteOptions::default();
    for (name, img) in [
        ("balls_cube.png", Some(cube)),
        ("balls_direct.png", Some(direct)),
        ("balls_raytraced.png", Some(truth)),
        ("balls_gpu.png", gpu),
    ] {
        if let Some(img) = img {
            mirrorball_io::write_image(img, &dir.join(name), &wopts)?;
        }
    }
    for (file, a, b, titles) in [
        (
            "diff_balls_cube.png",
            truth,
            cube,
            ["MONTE CARLO", "SPLIT SUM, BAKED", "ERROR"],
        ),
        (
            "diff_balls_direct.png",
            truth,
            direct,
            ["MONTE CARLO", "SPLIT SUM, SOURCE", "ERROR"],
        ),
        (
            "diff_balls_baking.png",
            direct,
            cube,
            ["SOURCE", "BAKED", "ERROR"],
        ),
    ] {
        let c = compare_images(a, b, Space::Srgb, 0.05, Some(0.25), titles);
        mirrorball_io::write_image(&c.figure, &dir.join(file), &wopts)?;
    }
    Ok(())
}

/// Writes the page's pictures, balls.json and balls.html into `dir`.
pub fn run(dir: &Path, width: u32, env: Option<&str>, spp: u32, quiet: bool) -> Result<()> {
    let height = (width * 2 / 5).max(2);
    let path = dir.join("balls.toml");
    let text = scene_text(width, height, env.unwrap_or("builtin:sky"));
    super::demo::write_text(&path, &text)?;
    let overrides = Overrides {
        env: env.map(String::from),
        ..Overrides::default()
    };
    let scene = Scene::load(&path)?.resolve(&overrides)?;
    let say = |what: &str| {
        if !quiet {
            eprintln!("material balls: {what}");
        }
    };
    say("baking the lighting");
    scene.lighting(&|_| {})?;
    say("split sum from the baked lighting");
    let cube = centred(&scene, Mapping::Cube, 1, 0)?;
    say("split sum from the source");
    let direct = centred(&scene, Mapping::Direct, 1, 0)?;
    say("Monte Carlo");
    // two half runs: their mean is the truth, their spread its noise
    let half = (spp / 2).max(1);
    let (mc1, mc2) = (
        traced_alone(&scene, half, 1)?,
        traced_alone(&scene, half, 2)?,
    );
    let truth = Image::from_fn(width, height, |i, j| (mc1.get(i, j) + mc2.get(i, j)) * 0.5);
    let noise: Vec<f64> = per_ball(&scene, &mc1, &mc2)
        .iter()
        .map(|e| e * 0.5)
        .collect();
    say("split sum on the GPU");
    let gpu = gpu_render(&scene);
    write_pictures(dir, &truth, &cube, &direct, gpu.as_ref().ok())?;
    let baking = per_ball(&scene, &cube, &direct);
    let split = per_ball(&scene, &direct, &truth);
    let total = per_ball(&scene, &cube, &truth);
    let gpu_err = gpu.as_ref().ok().map(|g| per_ball(&scene, g, &cube));
    let rows: Vec<serde_json::Value> = (0..scene.len())
        .map(|k| {
            json!({
                "ball": scene.name(k as u32),
                "baking": baking[k], "split_sum": split[k], "total": total[k],
                "gpu_vs_cpu": gpu_err.as_ref().map(|g| g[k]), "monte_carlo_noise": noise[k],
            })
        })
        .collect();
    let summary = json!({
        "errors": "mean |a - b| over the ball's pixels (linear, all channels) over the mean of b",
        "baking": "split sum from the baked lighting against the same from the source",
        "split_sum": "split sum from the source against Monte Carlo",
        "total": "split sum from the baked lighting against Monte Carlo",
        "gpu_vs_cpu": "the GPU's split sum against the CPU's",
        "spp": half * 2, "size": [width, height], "balls": rows,
        "gpu": match &gpu { Ok(_) => json!("drawn"), Err(e) => json!(format!("not drawn: {e}")) },
    });
    let json_text = serde_json::to_string_pretty(&summary)?;
    super::demo::write_text(&dir.join("balls.json"), &json_text)?;
    let html = page(&summary, &gpu, half * 2, (width, height));
    super::demo::write_text(&dir.join("balls.html"), &html)?;
    Ok(())
}

fn page(
    summary: &serde_json::Value,
    gpu: &std::result::Result<Image, String>,
    spp: u32,
    (w, h): (u32, u32),
) -> String {
    let mut html = String::new();
    let _ = write!(html, "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mirrorball: material balls</title>\n<style>body{{font-family:sans-serif;background:#1e1e1e;color:#ddd;max-width:1400px;margin:2em auto;padding:0 1em}}img{{max-width:100%}}table{{border-collapse:collapse}}td,th{{padding:4px 10px;border-bottom:1px solid #444;text-align:right}}td:first-child,th:first-child{{text-align:left}}figure{{margin:2em 0}}</style></head><body>\n<h1>Material balls: prefiltered lighting against Monte Carlo</h1>\n<p>Gold metal (top) and red plastic (bottom), perceptual roughness 0, 0.25, 0.5, 0.75 and 1 from left to right, the glTF metallic-roughness model lit by the environment alone ({w}x{h}). <b>Split sum, baked</b>: the prefiltered chain at the ball's roughness, the DFG table and the irradiance cube (<code>--mapping cube --blend pbr</code>), on the CPU and on the GPU. <b>Split sum, source</b>: the same approximation with both integrals taken from the source map at each pixel (<code>--mapping direct</code>): the difference to the baked one is the error of baking. <b>Monte Carlo</b>: GGX with visible-normal sampling and Lambert, {spp} paths a pixel (<code>--mapping raytrace --centred</code>), each ball traced alone so that, like the split sums, it sees no other ball: the truth, with no split sum and no n = v = r. Every picture samples each pixel at its centre. Errors per ball: mean absolute difference over the ball's pixels over the mean of the reference, linear light; the Monte Carlo noise is half the spread of two independent runs of half the paths each.</p>\n");
    html.push_str("<table><tr><th>ball</th><th>baking</th><th>split sum vs Monte Carlo</th><th>baked vs Monte Carlo</th><th>GPU vs CPU</th><th>Monte Carlo noise</th></tr>\n");
    let pct = |v: &serde_json::Value| {
        v.as_f64()
            .map_or("-".to_string(), |x| format!("{:.2}%", x * 100.0))
    };
    for b in summary["balls"].as_array().into_iter().flatten() {
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            b["ball"].as_str().unwrap_or(""),
            pct(&b["baking"]),
            pct(&b["split_sum"]),
            pct(&b["total"]),
            pct(&b["gpu_vs_cpu"]),
            pct(&b["monte_carlo_noise"])
        );
    }
    html.push_str("</table>\n");
    for (img, caption) in [
        ("balls_raytraced.png", "Monte Carlo, the truth."),
        ("diff_balls_cube.png", "The split sum from the baked lighting against Monte Carlo. Rough balls seen at grazing angles differ most: the split sum takes the lobe about the reflection vector (n = v = r) where the true lobe leans towards the normal."),
        ("diff_balls_direct.png", "The split sum from the source against Monte Carlo: the approximation alone."),
        ("diff_balls_baking.png", "Baked against taken from the source: the error of the prefiltered chain, the irradiance cube and their sampling."),
    ] {
        let _ = writeln!(html, "<figure><img src=\"{img}\" alt=\"{img}\"><figcaption>{caption}</figcaption></figure>");
    }
    match gpu {
        Ok(_) => html.push_str("<figure><img src=\"balls_gpu.png\" alt=\"GPU\"><figcaption>The split sum on the GPU (the pbr shader variant).</figcaption></figure>\n"),
        Err(e) => {
            let _ = writeln!(html, "<p>The GPU picture was not drawn: {e}.</p>");
        }
    }
    html.push_str("<p>Made by <code>mirrorball demo</code>; the scene is <a href=\"balls.toml\">balls.toml</a>, the numbers <a href=\"balls.json\">balls.json</a>. Back to <a href=\"index.html\">environment mapped vs ray traced</a>.</p></body></html>\n");
    html
}
