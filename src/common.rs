//! What the subcommands share: loading environments, sizes, and error reporting.

use anyhow::Result;
use mirrorball_core::{EnvMap, Orientation, Procedural, Projection};
use mirrorball_cpu::RenderError;
use mirrorball_gpu::GpuError;
use mirrorball_io::{IoError, Layout, ReadOptions};
use mirrorball_scene::SceneError;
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

/// Prints `mirrorball: <error chain> (<hint>)` and picks the exit code: 2 for bad input or
/// usage, 0 for a closed pipe, 1 for everything else. The libraries' errors say what is wrong;
/// the hint says which option changes it.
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
    if let Some(h) = e.chain().find_map(hint) {
        msg.push_str(&format!(" ({h})"));
    }
    eprintln!("mirrorball: {msg}");
    ExitCode::from(if e.chain().any(is_bad_input) { 2 } else { 1 })
}

/// Whether an error is about the files or options given (exit code 2).
fn is_bad_input(c: &(dyn std::error::Error + 'static)) -> bool {
    c.downcast_ref::<UsageError>().is_some()
        || c.downcast_ref::<mirrorball_core::ShapeError>().is_some()
        || c.downcast_ref::<mirrorball_core::NotAMatcap>().is_some()
        || c.downcast_ref::<mirrorball_core::SizeError>().is_some()
        || c.downcast_ref::<mirrorball_core::MemoryError>().is_some()
        || c.downcast_ref::<IoError>().is_some_and(|io| io.is_bad_input())
        // every scene and render error is about the files and options given
        || c.downcast_ref::<SceneError>().is_some()
        || c.downcast_ref::<RenderError>().is_some()
        || c.downcast_ref::<GpuError>().is_some_and(|g| g.is_bad_input())
}

/// The option that changes what an error complains of, where there is one.
fn hint(c: &(dyn std::error::Error + 'static)) -> Option<&'static str> {
    if let Some(io) = c.downcast_ref::<IoError>() {
        return match io {
            IoError::TooLarge { .. } | IoError::DecodeLimit { .. } => {
                Some("raise the limit with --max-texels")
            }
            IoError::UnknownLayout { .. } => Some("name it with --from"),
            IoError::NonFinite { .. } => Some("pass --replace-non-finite to set them to 0"),
            IoError::Unrepresentable { largest, .. } if largest.starts_with("16-bit") => {
                Some("lower --exposure, or leave out --half")
            }
            IoError::Unrepresentable { .. } => Some("lower --exposure"),
            IoError::Layout {
                source:
                    mirrorball_io::LayoutError::Shape {
                        layout: Layout::Sphere | Layout::Angular,
                        ..
                    },
                ..
            } => Some("give the ball's place in the photograph with --disc CX,CY,R"),
            _ => None,
        };
    }
    if c.downcast_ref::<mirrorball_core::MemoryError>().is_some()
        || matches!(
            c.downcast_ref(),
            Some(mirrorball_core::SizeError::Memory(_))
        )
    {
        return Some("a smaller size, or raise the limit with --max-memory");
    }
    if let Some(mirrorball_core::SizeError::TooLarge { .. }) = c.downcast_ref() {
        return Some("a smaller size, or raise the limit with --max-texels");
    }
    let mut scene = c.downcast_ref::<SceneError>();
    while let Some(SceneError::InScene { source, .. }) = scene {
        scene = Some(source.as_ref());
    }
    match scene {
        Some(SceneError::OutsideFolder { .. }) => {
            return Some("pass --allow-outside-paths to read it")
        }
        Some(SceneError::TooManyTriangles { .. }) => {
            return Some("fewer or coarser meshes, or raise the limit with --max-triangles")
        }
        _ => {}
    }
    if c.downcast_ref::<mirrorball_core::NotAMatcap>().is_some() {
        return Some("pass the matcap with --env IMAGE --from sphere");
    }
    if let Some(r) = c.downcast_ref::<RenderError>() {
        return match r {
            RenderError::ZeroSpp => Some("--spp must be at least 1"),
            RenderError::PerVertexRaytrace => Some("leave out --per-vertex"),
            RenderError::ProbesNeedCube { .. } => Some("use --probe-at with --mapping cube"),
            _ => None,
        };
    }
    match c.downcast_ref::<GpuError>() {
        Some(GpuError::NoAdapter(_)) => Some("leave out --gpu to render on the CPU"),
        Some(GpuError::Unsupported { .. }) => Some("leave out --gpu to render it on the CPU"),
        _ => None,
    }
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

/// Checks that `output`, a file or a face pattern (its first face standing for all six), names
/// a format mirrorball writes.
pub fn check_output_format(output: &str) -> Result<(), mirrorball_io::IoError> {
    let first = mirrorball_io::expand_faces(output)
        .map_or_else(|| std::path::PathBuf::from(output), |p| p[0].clone());
    mirrorball_io::format_from_path(&first).map(|_| ())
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

/// The convention `input` is read in: `given` (`--from-convention`), else the one its header
/// names (what `--to-convention` wrote, or `openexr` for an EXR with OpenEXR's `envmap`
/// attribute), else mirrorball's. A built-in environment is mirrorball's: naming another is a
/// usage error.
pub fn input_convention(
    input: &str,
    given: Option<mirrorball_core::Convention>,
) -> Result<mirrorball_core::Convention> {
    use mirrorball_core::Convention;
    if is_builtin(input) {
        return match given {
            Some(c) if c != Convention::Mirrorball => {
                usage("a built-in environment is mirrorball's: leave out --from-convention")
            }
            _ => Ok(Convention::Mirrorball),
        };
    }
    Ok(given
        .or_else(|| mirrorball_io::metadata::file_convention(input))
        .unwrap_or_default())
}

/// Loads `input`: a built-in name or a file / `{face}` pattern read with `layout`.
/// Non-finite texels are refused unless `replace_non_finite`, which sets them to 0 (and says
/// how many unless `quiet`).
pub fn load_env(
    input: &str,
    (layout, disc): (Option<Layout>, Option<mirrorball_io::Disc>),
    max_texels: u64,
    replace_non_finite: bool,
    quiet: bool,
) -> Result<EnvSource> {
    if is_builtin(input) {
        let p: Procedural = input.parse().map_err(UsageError)?;
        return Ok(EnvSource::Builtin(p));
    }
    let opts = ReadOptions {
        layout,
        max_texels,
        disc,
    };
    let bar = crate::progress::Progress::new(1000, "reading", quiet);
    let map = mirrorball_io::read_env_with(input, &opts, &|f| bar.set_fraction(f))?;
    bar.finish();
    let (map, replaced) = mirrorball_io::check_finite(map, input, replace_non_finite)?;
    if replaced > 0 && !quiet {
        eprintln!("mirrorball: {input}: replaced {replaced} non-finite texels with 0");
    }
    Ok(EnvSource::Map(map))
}

/// The default output size: the power of two whose centre texels are closest in angle to the
/// source's, or a fixed size for built-in sources; halved until the map is within
/// `max_texels`.
pub fn default_size(source: &EnvSource, to: Projection, max_texels: u64) -> u32 {
    let mut size = match source {
        EnvSource::Builtin(_) => match to {
            Projection::Cube => 512,
            _ => 1024,
        },
        EnvSource::Map(map) => {
            let angle = map.projection().centre_texel_angle(map.size());
            let want = to.centre_texel_angle(1) / angle;
            let p = want.max(1.0).log2().round() as u32;
            1u32 << p.min(15)
        }
    };
    // the largest power of two within the texel limit, when the matching one is over it
    while size > 1 && mirrorball_core::map_texels(to, size) > max_texels {
        size /= 2;
    }
    size
}

/// Parses `1` or `4` samples per pixel (`--msaa`).
pub fn parse_msaa(s: &str) -> Result<u32, String> {
    match s {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err(format!("expected 1 or 4 samples per pixel, got '{s}'")),
    }
}
