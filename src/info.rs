//! `mirrorball info`: size, layout and texel statistics of a file.

use crate::common;
use anyhow::Result;
use mirrorball_core::{Image, ImageStats};
use mirrorball_io::{detect_layout, Layout};
use serde_json::json;
use std::path::Path;

/// Arguments of `mirrorball info`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// File or `{face}` pattern to inspect.
    pub file: String,
    /// Print JSON for scripts.
    #[arg(long)]
    pub json: bool,
    /// Refuse files with more texels than this.
    #[arg(long, default_value_t = mirrorball_core::DEFAULT_MAX_TEXELS)]
    pub max_texels: u64,
}

fn layout_text(img: &Image, pattern: bool, file: &str) -> (Option<Layout>, String) {
    if pattern {
        return (Some(Layout::Faces), "cube (six files)".to_string());
    }
    // the layout mirrorball named in the header of a file it wrote
    let named = mirrorball_io::metadata::file_layout(Path::new(file), img.width(), img.height());
    if let Some(l) = named {
        return (Some(l), format!("{} (named in the file)", l.name()));
    }
    match detect_layout(img.width(), img.height()) {
        Some(l) => (Some(l), l.name().to_string()),
        None if img.width() == img.height() => (
            None,
            "square: sphere, angular or octahedral (pass --from to say which)".to_string(),
        ),
        None => (
            None,
            "unknown (no layout has this aspect ratio)".to_string(),
        ),
    }
}

fn stats_json(s: &ImageStats) -> serde_json::Value {
    let f = |v: f32| if v.is_finite() { json!(v) } else { json!(null) };
    let g = |v: f64| if v.is_finite() { json!(v) } else { json!(null) };
    json!({
        "texels": s.texels,
        "min": s.min.map(f),
        "max": s.max.map(f),
        "mean": s.mean.map(g),
        "nan": s.nan,
        "inf": s.inf,
        "negative": s.negative,
    })
}

fn file_json(f: &mirrorball_io::FileInfo) -> serde_json::Value {
    json!({
        "format": f.format,
        "compression": f.compression,
        "channels": f.channels,
        "sample": f.sample,
        "alpha": f.alpha,
        "levels": f.levels,
        "keys": f.keys.iter().map(|(k, v)| json!({"key": k, "value": v})).collect::<Vec<_>>(),
    })
}

/// The report's lines on the container: format, compression, channels, levels, keys.
fn file_lines(f: &mirrorball_io::FileInfo) -> Vec<String> {
    let mut lines = vec![
        format!("format:    {}, {}", f.format, f.compression),
        format!(
            "channels:  {} ({}{})",
            f.channels.join(" "),
            f.sample,
            if f.alpha { "" } else { ", no alpha" }
        ),
        format!("levels:    {}", f.levels),
    ];
    if !f.keys.is_empty() {
        let keys: Vec<String> = f
            .keys
            .iter()
            .map(|(k, v)| {
                if v.is_empty() {
                    k.clone()
                } else {
                    format!("{k}={v}")
                }
            })
            .collect();
        lines.push(format!("keys:      {}", keys.join(", ")));
    }
    lines
}

/// Prints the report.
pub fn run(a: Args) -> Result<()> {
    use std::io::Write;
    // written with `?`: a closed pipe ends the command quietly instead of panicking
    let mut out = std::io::stdout().lock();
    let pattern = mirrorball_io::has_faces(&a.file);
    let mut cube = false;
    let (img, file) = if pattern {
        let opts = mirrorball_io::ReadOptions {
            layout: Some(Layout::Faces),
            max_texels: a.max_texels,
            disc: None,
        };
        let img = mirrorball_io::read_env(&a.file, &opts)?.into_base();
        let first = mirrorball_io::expand_faces(&a.file).map(|f| f[0].clone());
        let file = first
            .map(|f| mirrorball_io::describe(&f, a.max_texels))
            .transpose()?;
        (img, file)
    } else if common::is_builtin(&a.file) {
        return common::usage("info reads files; builtin environments have no file to inspect");
    } else if a.file.to_ascii_lowercase().ends_with(".ktx2") {
        let tex = mirrorball_io::read_ktx2(Path::new(&a.file), a.max_texels)?;
        cube = tex.faces() == 6;
        let mut file = mirrorball_io::ktx2_info(&tex);
        file.keys = tex
            .metadata
            .iter()
            .map(|(k, _)| (k.clone(), String::new()))
            .collect();
        (tex.into_base(), Some(file))
    } else {
        let img = mirrorball_io::read_image(Path::new(&a.file), a.max_texels)?;
        (
            img,
            Some(mirrorball_io::describe(Path::new(&a.file), a.max_texels)?),
        )
    };
    let (layout, text) = if cube {
        (
            Some(Layout::Faces),
            "cube map (six faces, posx negx posy negy posz negz)".to_string(),
        )
    } else {
        layout_text(&img, pattern, &a.file)
    };
    let alpha = file.as_ref().is_none_or(|f| f.alpha);
    let s = img.stats();
    if a.json {
        let v = json!({
            "file": a.file,
            "width": img.width(),
            "height": img.height(),
            "layout": layout.map(|l| l.name()),
            "layout_text": text,
            "file_format": file.as_ref().map(file_json),
            "stats": stats_json(&s),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(out, "file:      {}", a.file)?;
    writeln!(out, "size:      {} x {}", img.width(), img.height())?;
    writeln!(out, "layout:    {text}")?;
    for line in file.iter().flat_map(file_lines) {
        writeln!(out, "{line}")?;
    }
    writeln!(out, "texels:    {}", s.texels)?;
    let channels = if alpha { 4 } else { 3 };
    for (k, name) in ["red", "green", "blue", "alpha"]
        .iter()
        .enumerate()
        .take(channels)
    {
        writeln!(
            out,
            "{name:<6}     min {:<12.6} max {:<12.6} mean {:.6}",
            s.min[k], s.max[k], s.mean[k]
        )?;
    }
    writeln!(out, "NaN:       {}", s.nan)?;
    writeln!(out, "infinite:  {}", s.inf)?;
    writeln!(out, "negative:  {}", s.negative)?;
    Ok(())
}
