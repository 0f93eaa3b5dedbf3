//! `mirrorball compare`: two images side by side with an error heat map and the numbers.

use crate::common::usage;
use crate::figure::{draw_text, fill, short_number, text_width};
use anyhow::Result;
use glam::Vec3;
use mirrorball_core::compare::{diff_stats, heat_colour, heat_map, DiffStats};
use mirrorball_core::srgb::{linear_to_srgb, srgb_to_linear};
use mirrorball_core::Image;
use serde_json::json;
use std::path::Path;

/// Arguments of `mirrorball compare`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
The error of a pixel is its largest channel difference. By default differences are measured
on display values (sRGB-encoded, clamped to [0, 1]) when both images are PNG or JPEG, and on
linear values otherwise (--space). FLIP (NVIDIA's perceptual difference, through the nv-flip
crate) is computed on the sRGB 8-bit images.")]
pub struct Args {
    /// The reference image.
    pub a: String,
    /// The image compared with it.
    pub b: String,
    /// Write the figure here: A, B and the heat map side by side, with a legend and the numbers.
    #[arg(short, long)]
    pub output: Option<String>,
    /// Pixels whose error exceeds this count as over the threshold.
    #[arg(long, default_value_t = 0.01)]
    pub threshold: f64,
    /// The error at the top of the heat map's scale (default: the largest error).
    #[arg(long)]
    pub scale: Option<f32>,
    /// Where differences are measured: srgb or linear.
    #[arg(long)]
    pub space: Option<Space>,
    /// Print JSON for scripts.
    #[arg(long)]
    pub json: bool,
    /// Refuse images with more texels than this.
    #[arg(long, default_value_t = mirrorball_core::DEFAULT_MAX_TEXELS)]
    pub max_texels: u64,
    /// Exit with status 1 when a number is above its limit, for scripts and CI: METRIC=X with
    /// METRIC one of mae, rmse, max, flip, over (the share of pixels over --threshold, 0 to
    /// 1); may be given more than once. The numbers and the figure are still written.
    #[arg(long, value_parser = parse_limit, value_name = "METRIC=X")]
    pub fail_above: Vec<(Metric, f64)>,
}

/// A number `--fail-above` can bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// Mean absolute difference.
    Mae,
    /// Root mean square difference.
    Rmse,
    /// The largest per-pixel error.
    Max,
    /// FLIP's mean.
    Flip,
    /// The share of pixels over the threshold.
    Over,
}

impl Metric {
    fn name(self) -> &'static str {
        match self {
            Metric::Mae => "mae",
            Metric::Rmse => "rmse",
            Metric::Max => "max",
            Metric::Flip => "flip",
            Metric::Over => "over",
        }
    }
}

fn parse_limit(s: &str) -> Result<(Metric, f64), String> {
    let expected = "expected METRIC=X, METRIC one of mae, rmse, max, flip, over";
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}': {expected}"))?;
    let metric = [
        Metric::Mae,
        Metric::Rmse,
        Metric::Max,
        Metric::Flip,
        Metric::Over,
    ]
    .into_iter()
    .find(|m| m.name() == name.trim().to_ascii_lowercase())
    .ok_or_else(|| format!("'{s}': unknown metric '{name}' ({expected})"))?;
    match value.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok((metric, v)),
        _ => Err(format!("'{s}': the limit must be a number of at least 0")),
    }
}

/// Where differences are measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Space {
    /// sRGB-encoded display values, clamped to [0, 1].
    Srgb,
    /// Linear light, as stored.
    Linear,
}

fn is_ldr(p: &str) -> bool {
    let l = p.to_ascii_lowercase();
    l.ends_with(".png") || l.ends_with(".jpg") || l.ends_with(".jpeg")
}

fn to_srgb(img: &Image) -> Image {
    Image::from_fn(img.width(), img.height(), |i, j| {
        let t = img.get(i, j);
        linear_to_srgb(t.truncate()).extend(t.w)
    })
}

/// FLIP mean of `b` against `a`, both display-encoded in `[0, 1]`.
fn flip_mean(a_srgb: &Image, b_srgb: &Image) -> f32 {
    let bytes = |img: &Image| -> Vec<u8> {
        img.texels()
            .iter()
            .flat_map(|t| {
                t.truncate()
                    .to_array()
                    .map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
            })
            .collect()
    };
    let (w, h) = (a_srgb.width(), a_srgb.height());
    let fa = nv_flip::FlipImageRgb8::with_data(w, h, &bytes(a_srgb));
    let fb = nv_flip::FlipImageRgb8::with_data(w, h, &bytes(b_srgb));
    let err = nv_flip::flip(fa, fb, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&err).mean()
}

/// The figure: A | B | heat map, titles above, the colour bar and the numbers below.
pub fn figure(
    a: &Image,
    b: &Image,
    heat: &Image,
    scale: f32,
    stats: &DiffStats,
    flip: f32,
    titles: [&str; 3],
) -> Image {
    let (w, h) = (a.width(), a.height());
    let s = if w >= 512 { 2 } else { 1 };
    let pad = 8 * s;
    let title_h = 7 * s + 2 * pad;
    let bar_h = 12 * s;
    let lines = [
        format!(
            "MEAN ABS {}   RMSE {}   PSNR {} DB   MAX {}",
            short_number(stats.mean_abs),
            short_number(stats.rmse),
            short_number(stats.psnr),
            short_number(stats.max)
        ),
        format!(
            "OVER {}: {}%   FLIP {}",
            short_number(stats.threshold),
            short_number(stats.over_threshold * 100.0),
            short_number(flip as f64)
        ),
    ];
    let legend_h = pad + bar_h + pad + 7 * s + pad + lines.len() as u32 * (7 * s + pad);
    let fw = 3 * w + 4 * pad;
    let fh = title_h + h + legend_h;
    let bg = srgb_to_linear(Vec3::splat(0.12)).extend(1.0);
    let mut img = Image::new(fw, fh, bg);
    let ink = Vec3::splat(0.9);
    for (k, part) in [a, b, heat].iter().enumerate() {
        let x = pad + k as u32 * (w + pad);
        let mut opaque = (*part).clone();
        for t in opaque.texels_mut() {
            t.w = 1.0;
        }
        img.paste(&opaque, x, title_h);
        let tw = text_width(titles[k], s);
        draw_text(
            &mut img,
            x + w.saturating_sub(tw) / 2,
            pad,
            titles[k],
            s,
            ink,
        );
    }
    // colour bar under the heat map
    let bx = pad + 2 * (w + pad);
    let by = title_h + h + pad;
    for i in 0..w {
        let c = srgb_to_linear(heat_colour(i as f32 / (w.max(2) - 1) as f32));
        fill(&mut img, bx + i, by, 1, bar_h, c.extend(1.0));
    }
    let ty = by + bar_h + pad / 2;
    draw_text(&mut img, bx, ty, "0", s, ink);
    let top = short_number(scale as f64);
    draw_text(
        &mut img,
        bx + w.saturating_sub(text_width(&top, s)),
        ty,
        &top,
        s,
        ink,
    );
    let mut y = ty + 7 * s + pad;
    for l in &lines {
        draw_text(&mut img, pad, y, l, s, ink);
        y += 7 * s + pad;
    }
    img
}

/// The outcome of comparing two images.
pub struct Comparison {
    /// Error statistics in the chosen space.
    pub stats: DiffStats,
    /// FLIP mean on the sRGB 8-bit images.
    pub flip: f32,
    /// The error at the top of the heat map's scale.
    pub scale: f32,
    /// The figure: A, B and the heat map, with legend and numbers.
    pub figure: Image,
}

/// Compares `b` against `a` (same size) in `space`; `scale` fixes the heat map's top (default
/// the largest error).
pub fn compare_images(
    a: &Image,
    b: &Image,
    space: Space,
    threshold: f64,
    scale: Option<f32>,
    titles: [&str; 3],
) -> Comparison {
    let (sa, sb) = (to_srgb(a), to_srgb(b));
    let (ma, mb) = match space {
        Space::Srgb => (&sa, &sb),
        Space::Linear => (a, b),
    };
    let stats = diff_stats(ma, mb, threshold, None).expect("sizes match");
    let flip = flip_mean(&sa, &sb);
    let scale = scale
        .filter(|s| *s > 0.0)
        .unwrap_or(stats.max.max(1e-6) as f32);
    let heat = heat_map(ma, mb, scale);
    let figure = figure(a, b, &heat, scale, &stats, flip, titles);
    Comparison {
        stats,
        flip,
        scale,
        figure,
    }
}

/// The statistics as JSON.
pub fn stats_json(s: &DiffStats) -> serde_json::Value {
    json!({
        "mean_abs": s.mean_abs,
        "rmse": s.rmse,
        "psnr": if s.psnr.is_finite() { json!(s.psnr) } else { json!(null) },
        "max": s.max,
        "threshold": s.threshold,
        "over_threshold": s.over_threshold,
    })
}

/// Runs the comparison.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    use std::io::Write;
    // written with `?`: a closed pipe ends the command quietly instead of panicking
    let mut out = std::io::stdout().lock();
    if let Some(out) = &a.output {
        mirrorball_io::check_output_not_input(out, &[a.a.as_str(), a.b.as_str()])?;
        mirrorball_io::format_from_path(Path::new(out))?;
    }
    let ia = mirrorball_io::read_image(Path::new(&a.a), a.max_texels)?;
    let ib = mirrorball_io::read_image(Path::new(&a.b), a.max_texels)?;
    if (ia.width(), ia.height()) != (ib.width(), ib.height()) {
        return usage(format!(
            "{}: is {}x{} but {} is {}x{}; compare needs images of one size",
            a.b,
            ib.width(),
            ib.height(),
            a.a,
            ia.width(),
            ia.height()
        ));
    }
    for (name, img) in [(&a.a, &ia), (&a.b, &ib)] {
        let (nan, inf) = img.count_non_finite();
        if nan + inf > 0 {
            return usage(format!(
                "{name}: {nan} texels are NaN and {inf} are infinite"
            ));
        }
    }
    let space = a.space.unwrap_or(if is_ldr(&a.a) && is_ldr(&a.b) {
        Space::Srgb
    } else {
        Space::Linear
    });
    let c = compare_images(&ia, &ib, space, a.threshold, a.scale, ["A", "B", "|A - B|"]);
    let (stats, flip, scale) = (c.stats, c.flip, c.scale);
    if a.json {
        let v = json!({
            "a": a.a, "b": a.b,
            "width": ia.width(), "height": ia.height(),
            "space": match space { Space::Srgb => "srgb", Space::Linear => "linear" },
            "stats": stats_json(&stats),
            "flip": flip,
            "scale": scale,
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        writeln!(out, "mean abs   {:.6}", stats.mean_abs)?;
        writeln!(out, "rmse       {:.6}", stats.rmse)?;
        writeln!(out, "psnr       {:.2} dB", stats.psnr)?;
        writeln!(out, "max        {:.6}", stats.max)?;
        writeln!(
            out,
            "over {:<6} {:.4}%",
            stats.threshold,
            stats.over_threshold * 100.0
        )?;
        writeln!(out, "flip       {flip:.6}")?;
    }
    if let Some(out) = &a.output {
        mirrorball_io::write_image(
            &c.figure,
            Path::new(out),
            &mirrorball_io::WriteOptions::default(),
        )?;
        if !quiet {
            eprintln!("wrote {out}");
        }
    }
    let over: Vec<String> = a
        .fail_above
        .iter()
        .filter_map(|&(m, limit)| {
            let v = match m {
                Metric::Mae => stats.mean_abs,
                Metric::Rmse => stats.rmse,
                Metric::Max => stats.max,
                Metric::Flip => flip as f64,
                Metric::Over => stats.over_threshold,
            };
            (v > limit).then(|| format!("{} {v:.6} is above {limit}", m.name()))
        })
        .collect();
    if !over.is_empty() {
        anyhow::bail!("{} against {}: {}", a.b, a.a, over.join(", "));
    }
    Ok(())
}
