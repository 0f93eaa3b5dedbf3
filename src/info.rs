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

/// Whether a KTX2 texture is a cube map, and a line on its container: format, levels,
/// compression, metadata keys.
fn ktx2_text(t: &mirrorball_io::ktx2::Texture) -> (bool, String) {
    let keys: Vec<&str> = t.metadata.iter().map(|(k, _)| k.as_str()).collect();
    let (w, h) = t.size();
    let text = format!(
        "KTX2, {} ({}x{}{}), {} level{}, {}, keys: {}",
        t.format.name(),
        w,
        h,
        if t.faces() == 6 { ", 6 faces" } else { "" },
        t.levels.len(),
        if t.levels.len() == 1 { "" } else { "s" },
        if t.zstd { "Zstandard" } else { "uncompressed" },
        keys.join(" ")
    );
    (t.faces() == 6, text)
}

/// Prints the report.
pub fn run(a: Args) -> Result<()> {
    use std::io::Write;
    // written with `?`: a closed pipe ends the command quietly instead of panicking
    let mut out = std::io::stdout().lock();
    let pattern = mirrorball_io::has_faces(&a.file);
    let mut ktx2 = None;
    let img = if pattern {
        let opts = mirrorball_io::ReadOptions {
            layout: Some(Layout::Faces),
            max_texels: a.max_texels,
            disc: None,
        };
        mirrorball_io::read_env(&a.file, &opts)?.into_base()
    } else if common::is_builtin(&a.file) {
        return common::usage("info reads files; builtin environments have no file to inspect");
    } else if a.file.to_ascii_lowercase().ends_with(".ktx2") {
        let tex = mirrorball_io::read_ktx2(std::path::Path::new(&a.file), a.max_texels)?;
        ktx2 = Some(ktx2_text(&tex));
        tex.into_base()
    } else {
        mirrorball_io::read_image(std::path::Path::new(&a.file), a.max_texels)?
    };
    let (layout, text) = match &ktx2 {
        Some((cube, _)) if *cube => (
            Some(Layout::Faces),
            "cube map (six faces, posx negx posy negy posz negz)".to_string(),
        ),
        _ => layout_text(&img, pattern, &a.file),
    };
    let s = img.stats();
    if a.json {
        let v = json!({
            "file": a.file,
            "width": img.width(),
            "height": img.height(),
            "layout": layout.map(|l| l.name()),
            "layout_text": text,
            "container": ktx2.as_ref().map(|k| k.1.clone()),
            "stats": stats_json(&s),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(out, "file:      {}", a.file)?;
    writeln!(out, "size:      {} x {}", img.width(), img.height())?;
    writeln!(out, "layout:    {text}")?;
    if let Some((_, k)) = &ktx2 {
        writeln!(out, "container: {k}")?;
    }
    writeln!(out, "texels:    {}", s.texels)?;
    for (k, name) in ["red", "green", "blue", "alpha"].iter().enumerate() {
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
