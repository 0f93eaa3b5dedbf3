//! What the subcommands share: loading environments, sizes, and error reporting.

use anyhow::{Context, Result};
use mirrorball_core::{EnvMap, Orientation, Procedural, Projection};
use mirrorball_io::{IoError, Layout, ReadOptions};
use std::process::ExitCode;

/// An error in the command line itself (exit code 2).
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Returns a usage error.
pub fn usage<T>(msg: impl Into<String>) -> Result<T> {
    Err(UsageError(msg.into()).into())
}

/// Prints `mirrorball: <error chain>` (with the hint to leave out `--gpu` when no GPU adapter
/// was found) and picks the exit code: 2 for bad input or usage, 0 for a closed pipe, 1 for
/// everything else.
pub fn report(e: &anyhow::Error) -> ExitCode {
    for cause in e.chain() {
        if let Some(io) = cause.downcast_ref::<std::io::Error>() {
            if io.kind() == std::io::ErrorKind::BrokenPipe {
                return ExitCode::SUCCESS;
            }
        }
    }
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    let no_adapter = e.chain().any(|c| {
        c.downcast_ref::<mirrorball_gpu::GpuError>()
            .is_some_and(|g| matches!(g, mirrorball_gpu::GpuError::NoAdapter(_)))
    });
    if no_adapter {
        msg.push_str(" (leave out --gpu to render on the CPU)");
    }
    eprintln!("mirrorball: {msg}");
    let bad_input = e.chain().any(|c| {
        c.downcast_ref::<UsageError>().is_some()
            || c.downcast_ref::<mirrorball_core::ShapeError>().is_some()
            || c.downcast_ref::<IoError>()
                .is_some_and(|io| io.is_bad_input())
            // every scene and render error is about the files and options given
            || c.downcast_ref::<mirrorball_scene::SceneError>().is_some()
            || c.downcast_ref::<mirrorball_cpu::RenderError>().is_some()
            || c.downcast_ref::<mirrorball_gpu::GpuError>()
                .is_some_and(|g| g.is_bad_input())
    });
    ExitCode::from(if bad_input { 2 } else { 1 })
}

/// Parses `yaw,pitch,roll` in degrees.
pub fn parse_rotation(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected yaw,pitch,roll in degrees, got '{s}'"));
    }
    let mut out = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        out[k] = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("'{p}' in '{s}' is not a number of degrees"))?;
    }
    Ok(out)
}

/// Parses a layout name for clap.
pub fn parse_layout(s: &str) -> Result<Layout, String> {
    s.parse::<Layout>().map_err(|e| e.to_string())
}

/// The orientation from `--rotate` and `--mirror-x`.
pub fn orientation(rotate: Option<[f64; 3]>, mirror_x: bool) -> Orientation {
    let [y, p, r] = rotate.unwrap_or([0.0; 3]);
    Orientation::from_yaw_pitch_roll(y, p, r).with_mirror_x(mirror_x)
}

/// Where an environment comes from.
pub enum EnvSource {
    /// A built-in procedural environment.
    Builtin(Procedural),
    /// A file (or a `{face}` pattern), read.
    Map(EnvMap),
}

/// True when `input` names a built-in environment.
pub fn is_builtin(input: &str) -> bool {
    input.starts_with("builtin:")
}

/// Loads `input`: a built-in name or a file / `{face}` pattern read with `layout`.
/// Non-finite texels are refused unless `replace_non_finite`, which sets them to 0.
pub fn load_env(
    input: &str,
    layout: Option<Layout>,
    max_texels: u64,
    replace_non_finite: bool,
) -> Result<EnvSource> {
    if is_builtin(input) {
        let p: Procedural = input.parse().map_err(UsageError)?;
        return Ok(EnvSource::Builtin(p));
    }
    let opts = ReadOptions { layout, max_texels };
    let map = mirrorball_io::read_env(input, &opts)?;
    let (nan, inf) = map.base().count_non_finite();
    if nan + inf > 0 {
        if !replace_non_finite {
            return usage(format!(
                "{input}: {nan} texels are NaN and {inf} are infinite; pass --replace-non-finite to set them to 0"
            ));
        }
        let projection = map.projection();
        let mut base = map.into_base();
        let n = base.replace_non_finite(0.0);
        eprintln!("mirrorball: {input}: replaced {n} non-finite texels with 0");
        let map = EnvMap::new(projection, base)
            .with_context(|| format!("{input}: rebuilding the map"))?;
        return Ok(EnvSource::Map(map));
    }
    Ok(EnvSource::Map(map))
}

/// The angle between neighbouring texel centres at the middle of a map (radians).
fn centre_texel_angle(p: Projection, size: u32) -> f64 {
    let s = size as f64;
    match p {
        Projection::LatLong => std::f64::consts::PI / s,
        Projection::Cube => 2.0 / s,
        Projection::Sphere => 4.0 / s,
        Projection::Angular => 2.0 * std::f64::consts::PI / s,
        Projection::Octahedral => (4.0 * std::f64::consts::PI).sqrt() / s,
    }
}

/// The `size` of a map (face edge, lat-long height, square edge).
pub fn map_size(map: &EnvMap) -> u32 {
    let (w, h) = map.face_size(0);
    match map.projection() {
        Projection::LatLong => h,
        _ => w.max(1),
    }
}

/// The default output size: the power of two whose centre texels are closest in angle to the
/// source's, or a fixed size for built-in sources.
pub fn default_size(source: &EnvSource, to: Projection) -> u32 {
    match source {
        EnvSource::Builtin(_) => match to {
            Projection::Cube => 512,
            _ => 1024,
        },
        EnvSource::Map(map) => {
            let angle = centre_texel_angle(map.projection(), map_size(map));
            let want = centre_texel_angle(to, 1) / angle;
            let p = want.max(1.0).log2().round() as u32;
            1u32 << p.min(15)
        }
    }
}
