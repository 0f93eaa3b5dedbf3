//! `mirrorball prefilter`: the maps of image-based lighting (GGX specular levels, irradiance,
//! spherical harmonics, the DFG table) from any environment map.

use crate::common::{self, usage, EnvSource};
use crate::progress::Progress;
use anyhow::Result;
use mirrorball_core::convention::{turn, Convention};
use mirrorball_core::ibl::{self, LutKind, PrefilterOptions, Schedule};
use mirrorball_core::{EnvMap, Orientation, Projection};
use mirrorball_io::ktx2::Texture;
use mirrorball_io::{ExrCompression, GpuFormat, Layout, OutputSet, WriteOptions};
use std::path::PathBuf;

/// Arguments of `mirrorball prefilter`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  mirrorball prefilter builtin:sky -o 'spec/{level}/{face}.exr'
  mirrorball prefilter studio.hdr -o 'spec/{level}/{face}.hdr' --levels 5 --schedule filament
  mirrorball prefilter studio.hdr --diffuse 'irr/{face}.exr' --sh sh.json
  mirrorball prefilter builtin:sky --lut dfg.exr --lut-size 128 --lut-kind multiscatter
  mirrorball prefilter studio.hdr --preset bevy -o assets/studio

Specular level k holds the GGX lobe (n = v = r) of perceptual roughness k / (levels - 1)
(linear) or 1 - sqrt(1 - k / (levels - 1)) (filament), alpha = roughness^2, each texel
integrated over the whole sphere. The irradiance map and the SH irradiance hold
(1/pi) * integral of L(l) max(0, n.l) dl: multiply by the albedo for the diffuse colour.
Faces follow the OpenGL/Vulkan/KTX table (posx negx posy negy posz negz), as `convert` writes
them.")]
pub struct Args {
    /// Input file, `{face}` pattern of six files, or builtin:sky | builtin:smooth | builtin:grid.
    pub input: String,
    /// Write what an engine loads into the folder -o DIR: bevy (specular.ktx2, diffuse.ktx2,
    /// z flipped), gltf (specular.ktx2, lambertian.ktx2, lut_ggx.png) or filament
    /// (DIR_ibl.ktx with its sh key, DIR_skybox.ktx, sh.txt: cmgen --deploy's set) or three
    /// (specular.ktx2 on three.js's own schedule, x mirrored, and mirrorball_pmrem.js, the
    /// module that loads it as an environment three.js does not filter again).
    #[arg(long, value_parser = crate::preset::parse)]
    pub preset: Option<crate::preset::Preset>,
    /// Specular output: one .ktx2, .ktx or .dds file holding every level, or a pattern holding {level} and
    /// {face}, e.g. 'spec/{level}/{face}.exr' (folders are made; format from the extension:
    /// .hdr .exr .png .jpg).
    #[arg(long, short)]
    pub output: Option<String>,
    /// Input projection or layout (default: detected from the aspect ratio).
    #[arg(long, value_parser = common::parse_layout)]
    pub from: Option<Layout>,
    /// Where the mirror ball lies in a photograph, CX,CY,R in pixels (from the top-left
    /// corner): the disc is cut out and resampled to a square (with --from sphere or angular).
    #[arg(long)]
    pub disc: Option<mirrorball_io::Disc>,
    /// Face edge of the specular level 0, a power of two.
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Specular levels (default: the full chain down to 1 x 1, log2(size) + 1).
    #[arg(long)]
    pub levels: Option<u32>,
    /// Roughness of each level: linear (glTF-IBL-Sampler, Bevy) or filament (cmgen).
    #[arg(long, default_value = "linear", value_parser = parse_schedule)]
    pub schedule: Schedule,
    /// Irradiance output: a .ktx2, .ktx or .dds cube map or a {face} pattern, e.g. 'irr/{face}.exr'.
    #[arg(long)]
    pub diffuse: Option<String>,
    /// Face edge of the irradiance map.
    #[arg(long, default_value_t = 32)]
    pub diffuse_size: u32,
    /// Spherical harmonics output (JSON: the nine radiance coefficients, their irradiance
    /// form, and the basis written out).
    #[arg(long)]
    pub sh: Option<PathBuf>,
    /// Window the SH (a Hann window reaching zero at this band, e.g. 3): less ringing around a
    /// bright sun, more blur. Off by default; when on, the error it adds against the exact
    /// irradiance is printed and written into the JSON.
    #[arg(long, value_name = "CUTOFF")]
    pub sh_window: Option<f64>,
    /// DFG table output (an image: EXR, HDR, 16-bit PNG or KTX2).
    #[arg(long)]
    pub lut: Option<PathBuf>,
    /// Edge of the DFG table.
    #[arg(long, default_value_t = 128)]
    pub lut_size: u32,
    /// What the DFG table holds: split-sum (A, B) or multiscatter (B, A + B).
    #[arg(long, default_value = "split-sum", value_parser = parse_lut_kind)]
    pub lut_kind: LutKind,
    /// Limit every colour channel of the source to V before filtering (for engines that cannot
    /// take a sun's range); prints the share of the energy it took away. Off by default.
    #[arg(long, value_name = "V")]
    pub clamp: Option<f32>,
    /// Rotate the environment: yaw,pitch,roll in degrees (as `convert --rotate`).
    #[arg(long, value_parser = common::parse_rotation, allow_hyphen_values = true)]
    pub rotate: Option<[f64; 3]>,
    /// Read a map authored for the opposite handedness (negate world X).
    #[arg(long)]
    pub mirror_x: bool,
    /// The tool whose orientation the input file has: mirrorball, three, blender, cmgen,
    /// bevy, unity, mitsuba or openexr (lat-long centre and cube faces; see the README's
    /// table). Default: the one the file's header names, else mirrorball.
    #[arg(long)]
    pub from_convention: Option<Convention>,
    /// Write the cube maps in this tool's orientation (a --preset sets its engine's own):
    /// mirrorball, three, blender, cmgen, bevy, unity or mitsuba.
    #[arg(long, default_value = "mirrorball")]
    pub to_convention: Convention,
    /// Texel format of .ktx2, .ktx (Filament) and .dds outputs: rgba16f, rgba32f, b10g11r11 or
    /// rgb9e5 (not in .ktx: Filament does not load it).
    #[arg(long, default_value = "rgba16f")]
    pub format: GpuFormat,
    /// Compress each level of .ktx2 outputs with Zstandard.
    #[arg(long)]
    pub zstd: bool,
    /// Write half-float EXR (default: 32-bit float).
    #[arg(long)]
    pub half: bool,
    /// EXR compression: none, rle, zips, zip, piz, pxr24, dwaa or dwab (lossy DCT of the
    /// colour, OpenEXR level 45).
    #[arg(long, default_value = "zip")]
    pub compression: ExrCompression,
    /// The most texels an input image may have.
    #[arg(long, default_value_t = mirrorball_core::DEFAULT_MAX_TEXELS)]
    pub max_texels: u64,
    /// Replace NaN and infinite input texels with 0 instead of refusing the input.
    #[arg(long)]
    pub replace_non_finite: bool,
}

fn parse_schedule(s: &str) -> Result<Schedule, String> {
    match s {
        "linear" => Ok(Schedule::Linear),
        "filament" => Ok(Schedule::Filament),
        _ => Err(format!(
            "unknown schedule '{s}' (expected linear or filament)"
        )),
    }
}

fn parse_lut_kind(s: &str) -> Result<LutKind, String> {
    match s {
        "split-sum" | "split" => Ok(LutKind::SplitSum),
        "multiscatter" | "multi" => Ok(LutKind::Multiscatter),
        _ => Err(format!(
            "unknown DFG table '{s}' (expected split-sum or multiscatter)"
        )),
    }
}

/// Whether `path` names a texture container (KTX2, KTX1, DDS), one file for every level.
fn is_texture(path: &str) -> bool {
    mirrorball_io::format_from_path(std::path::Path::new(path)).is_ok_and(|f| f.is_texture())
}

/// The files of a `{level}` and `{face}` pattern: `[level][face]`.
fn level_paths(pattern: &str, levels: u32) -> Vec<[PathBuf; 6]> {
    (0..levels)
        .map(|k| {
            let p = pattern.replace("{level}", &k.to_string());
            mirrorball_io::expand_faces(&p).unwrap_or_else(|| unreachable!("checked {{face}}"))
        })
        .collect()
}

/// Checks the arguments before any work: sizes, patterns, formats, outputs against the input.
fn check(a: &Args) -> Result<u32> {
    if a.output.is_none() && a.diffuse.is_none() && a.sh.is_none() && a.lut.is_none() {
        return usage("nothing to write: give -o, --diffuse, --sh or --lut");
    }
    for (what, size) in [("--size", a.size), ("--diffuse-size", a.diffuse_size)] {
        if !size.is_power_of_two() || size > 8192 {
            return usage(format!(
                "{what} must be a power of two from 1 to 8192, not {size}"
            ));
        }
    }
    if a.sh_window.is_some_and(|c| !(c.is_finite() && c > 0.0)) {
        return usage("--sh-window must be a positive band number, e.g. 3");
    }
    if a.sh_window.is_some() && a.sh.is_none() {
        return usage("--sh-window windows the coefficients --sh writes: give --sh too");
    }
    if a.clamp.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
        return usage("--clamp must be a positive number");
    }
    if a.lut_size == 0 || a.lut_size > 4096 {
        return usage("--lut-size must be between 1 and 4096");
    }
    let full = ibl::full_chain(a.size);
    let levels = a.levels.unwrap_or(full);
    if levels == 0 || levels > full {
        return usage(format!(
            "--levels must be between 1 and {full} (a {0}-texel face halves to 1 x 1 in {full} levels)",
            a.size
        ));
    }
    let mut outputs: Vec<PathBuf> = Vec::new();
    if let Some(o) = a.output.as_deref().filter(|o| is_texture(o)) {
        outputs.push(PathBuf::from(o));
    } else if let Some(o) = &a.output {
        if !o.contains("{level}") || !mirrorball_io::has_faces(o) {
            return usage(format!(
                "{o}: the specular output holds every level and face: it needs {{level}} and {{face}}, e.g. 'spec/{{level}}/{{face}}.exr'"
            ));
        }
        outputs.extend(level_paths(o, levels).into_iter().flatten());
    }
    if let Some(d) = a.diffuse.as_deref().filter(|d| is_texture(d)) {
        outputs.push(PathBuf::from(d));
    } else if let Some(d) = &a.diffuse {
        let faces = mirrorball_io::expand_faces(d).ok_or_else(|| {
            common::UsageError(format!(
                "{d}: the irradiance output is a cube: it needs {{face}}, e.g. 'irr/{{face}}.exr'"
            ))
        })?;
        outputs.extend(faces);
    }
    outputs.extend(a.lut.iter().cloned());
    for p in &outputs {
        mirrorball_io::format_from_path(p)?;
    }
    outputs.extend(a.sh.iter().cloned());
    if !common::is_builtin(&a.input) {
        for p in &outputs {
            mirrorball_io::check_output_not_input(&p.to_string_lossy(), &[a.input.as_str()])?;
        }
    }
    Ok(levels)
}

/// The environment to filter: a file, or a built-in rendered as a 2048 x 1024 lat-long map.
fn source(a: &Args, quiet: bool) -> Result<EnvMap> {
    let read = (a.from, a.disc);
    let loaded = common::load_env(&a.input, read, a.max_texels, a.replace_non_finite, quiet)?;
    Ok(match loaded {
        EnvSource::Builtin(p) => p.render(Projection::LatLong, 1024, 2, &Orientation::default()),
        EnvSource::Map(map) => map,
    })
}

/// Filament's skybox: the source as a cube map of about its resolution (at most 1024 a face),
/// turned like the specular levels.
fn skybox(env: &EnvMap, orientation: Orientation, quiet: bool) -> Texture {
    let source = EnvSource::Map(env.clone());
    let size = common::default_size(&source, Projection::Cube, 1 << 22).min(1024);
    let mut map = env.clone();
    map.build_mips_to(mirrorball_core::mip_levels_needed(
        &map,
        Projection::Cube,
        size,
        mirrorball_core::Filter::Bilinear,
    ));
    let opts = mirrorball_core::ResampleOptions {
        orientation,
        ..Default::default()
    };
    let bar = Progress::new(6 * size as u64, "skybox", quiet);
    let cube = mirrorball_core::resample(&map, Projection::Cube, size, &opts, &|n| bar.inc(n));
    bar.finish();
    Texture::from_cube(&cube, GpuFormat::B10g11r11)
}

/// Runs the prefiltering.
pub fn run(mut a: Args, quiet: bool) -> Result<()> {
    let extras = match a.preset {
        Some(p) => crate::preset::apply(p, &mut a)?,
        None => crate::preset::Extras::default(),
    };
    let levels = check(&a)?;
    for p in extras
        .skybox
        .iter()
        .chain(&extras.filament_sh)
        .chain(&extras.three_loader)
    {
        if !common::is_builtin(&a.input) {
            mirrorball_io::check_output_not_input(&p.to_string_lossy(), &[a.input.as_str()])?;
        }
    }
    if a.preset.is_some() && a.to_convention != Convention::Mirrorball {
        return usage("--preset writes its engine's orientation: leave out --to-convention");
    }
    if a.to_convention == Convention::OpenExr {
        return usage(
            "OpenEXR's environment maps have no prefiltered levels: write mirrorball's and \
             convert one level with `convert --to-convention openexr`",
        );
    }
    let from_convention = common::input_convention(&a.input, a.from_convention)?;
    let need_source = a.output.is_some() || a.diffuse.is_some() || a.sh.is_some();
    let mut env = if need_source {
        Some(from_convention.stored_faces(source(&a, quiet)?))
    } else {
        None
    };
    let from = env.as_ref().map_or(Projection::LatLong, |m| m.projection());
    let user = common::orientation(a.rotate, a.mirror_x);
    let orientation = extras.orientation.followed_by(&turn(
        (from_convention, from),
        &user,
        (a.to_convention, Projection::Cube),
    ));
    if let (Some(limit), Some(map)) = (a.clamp, env.as_mut()) {
        let c = ibl::clamp(map, limit);
        if !quiet {
            eprintln!(
                "clamped {} texels to {limit}: {:.3} % of the energy taken away",
                c.texels,
                100.0 * c.removed
            );
        }
    }
    let wopts = WriteOptions {
        exr_half: a.half,
        exr_compression: a.compression,
        png_16bit: true,
        gpu_format: a.format,
        zstd: a.zstd,
        ..WriteOptions::default()
    };
    let mut set = OutputSet::new();
    if let Some(env) = env {
        let job = Job {
            a: &a,
            orientation,
            wopts,
            quiet,
        };
        if let Some(pattern) = &a.diffuse {
            job.diffuse(&env, pattern, &mut set)?;
        }
        if let Some(path) = &a.sh {
            job.sh(&env, path, &mut set)?;
        }
        if let Some(path) = &extras.skybox {
            set.texture(&skybox(&env, orientation, quiet), path)?;
        }
        // last: the specular chain may keep the source for its level 0
        if let Some(pattern) = &a.output {
            job.specular(env, pattern, levels, &extras, &mut set)?;
        }
    }
    if let Some(path) = &extras.three_loader {
        set.bytes(crate::preset::THREE_LOADER.as_bytes(), path)?;
    }
    if let Some(path) = &a.lut {
        let lut = ibl::dfg_lut(a.lut_size, a.lut_kind);
        set.image(&lut, path, &wopts)?;
    }
    let written = set.commit()?;
    if !quiet {
        eprintln!("wrote {} files", written.len());
    }
    Ok(())
}

/// One run's source, its turn and how files are written.
struct Job<'a> {
    a: &'a Args,
    orientation: Orientation,
    wopts: WriteOptions,
    quiet: bool,
}

impl Job<'_> {
    /// Stages the specular chain: one texture file, or every level's faces.
    fn specular(
        &self,
        env: EnvMap,
        pattern: &str,
        levels: u32,
        extras: &crate::preset::Extras,
        set: &mut OutputSet,
    ) -> Result<()> {
        let a = self.a;
        let opts = PrefilterOptions {
            size: a.size,
            levels,
            schedule: a.schedule,
            orientation: self.orientation,
        };
        // Filament's SH key, from the source before the chain takes it
        let filament = extras.filament_sh.as_ref().map(|txt| {
            (
                txt,
                crate::preset::filament_sh(&ibl::sh(&env, &self.orientation)),
            )
        });
        let bar = Progress::new(ibl::prefilter_rows(a.size, levels), "specular", self.quiet);
        let out = ibl::prefilter_owned(env, &opts, &|n| bar.inc(n))
            .map_err(|e| anyhow::Error::new(e).context(a.input.clone()))?;
        bar.finish();
        if out.negative > 0 && !self.quiet {
            eprintln!(
                "mirrorball: {}: {} texels with a negative channel were taken as 0",
                a.input, out.negative
            );
        }
        if !self.quiet {
            print_schedule(a.schedule, &out.alphas, a.size);
        }
        if !is_texture(pattern) {
            for (k, paths) in level_paths(pattern, levels).iter().enumerate() {
                for (f, p) in paths.iter().enumerate() {
                    set.image(&out.map.face(k, f as u8), p, &self.wopts)?;
                }
            }
            return Ok(());
        }
        let mut tex = Texture::from_cube(&out.map, a.format);
        tex.zstd = a.zstd;
        tex.set_text(
            "mirrorball.prefilter",
            &schedule_json(a.schedule, &out.alphas, a.size),
        );
        if let Some((txt, (key, file))) = filament {
            tex.metadata.push(("sh".into(), key.into_bytes()));
            set.bytes(file.as_bytes(), txt)?;
        }
        set.texture(&tex, &PathBuf::from(pattern))?;
        Ok(())
    }

    /// Stages the irradiance cube: one texture file or six faces.
    fn diffuse(&self, env: &EnvMap, pattern: &str, set: &mut OutputSet) -> Result<()> {
        let a = self.a;
        let bar = Progress::new(6 * a.diffuse_size as u64, "irradiance", self.quiet);
        let irr = ibl::irradiance(env, a.diffuse_size, &self.orientation, &|n| bar.inc(n))
            .map_err(|e| anyhow::Error::new(e).context(a.input.clone()))?;
        bar.finish();
        if is_texture(pattern) {
            let mut tex = Texture::from_cube(&irr, a.format);
            tex.zstd = a.zstd;
            tex.set_text("mirrorball.irradiance", IRRADIANCE_NOTE);
            set.texture(&tex, &PathBuf::from(pattern))?;
        } else {
            let paths = mirrorball_io::expand_faces(pattern)
                .unwrap_or_else(|| unreachable!("checked {{face}}"));
            for (f, p) in paths.iter().enumerate() {
                set.image(&irr.face(0, f as u8), p, &self.wopts)?;
            }
        }
        Ok(())
    }

    /// Stages the SH JSON, windowed when asked (with the errors measured both ways).
    fn sh(&self, env: &EnvMap, path: &std::path::Path, set: &mut OutputSet) -> Result<()> {
        let exact = ibl::sh(env, &self.orientation);
        let window = match self.a.sh_window {
            Some(cutoff) => {
                let cube = ibl::irradiance(env, 32, &self.orientation, &|_| {})?;
                let windowed = exact.windowed(cutoff);
                let (e0, m0) = exact.irradiance_error(&cube);
                let (e1, m1) = windowed.irradiance_error(&cube);
                if !self.quiet {
                    eprintln!(
                        "SH irradiance against the exact integral (luminance, 32x32 faces): \
                         {:.2} % mean, {:.2} % max; windowed at band {cutoff}: {:.2} % mean, \
                         {:.2} % max",
                        100.0 * e0,
                        100.0 * m0,
                        100.0 * e1,
                        100.0 * m1
                    );
                }
                Some((cutoff, windowed, [e0, m0, e1, m1]))
            }
            None => None,
        };
        let text = sh_json(&exact, window.as_ref(), &self.a.input);
        set.bytes(text.as_bytes(), path)?;
        Ok(())
    }
}

/// Prints each level's size, roughness and alpha.
fn print_schedule(schedule: Schedule, alphas: &[f64], size: u32) {
    eprintln!("schedule {} ({} levels):", schedule.name(), alphas.len());
    for (k, a) in alphas.iter().enumerate() {
        let n = (size >> k).max(1);
        eprintln!(
            "  level {k}: {n}x{n}, roughness {:.4}, alpha {:.5}",
            a.sqrt(),
            a
        );
    }
}

/// What an irradiance map holds, as its metadata says.
const IRRADIANCE_NOTE: &str = "(1/pi) * integral of L(l) max(0, n.l) dl: the radiance a white \
Lambertian surface facing n reflects; faces +X -X +Y -Y +Z -Z, rows top first";

/// The schedule as JSON, for a file's metadata: each level's size, roughness and alpha.
pub(crate) fn schedule_json(schedule: Schedule, alphas: &[f64], size: u32) -> String {
    let levels: Vec<serde_json::Value> = alphas
        .iter()
        .enumerate()
        .map(|(k, a)| {
            serde_json::json!({
                "level": k,
                "size": (size >> k).max(1),
                "roughness": a.sqrt(),
                "alpha": a,
            })
        })
        .collect();
    serde_json::json!({
        "schedule": schedule.name(),
        "lobe": "GGX D(h) (n.l) with n = v = r, normalised; level 0 the source resampled",
        "faces": "+X -X +Y -Y +Z -Z (OpenGL/Vulkan/KTX), rows top first",
        "axes": "right-handed, +Y up; a lat-long map's centre is -Z",
        "levels": levels,
    })
    .to_string()
}

/// The JSON of the nine coefficients, with the convention written out; with a window, the
/// irradiance form is the windowed one and the errors are recorded.
fn sh_json(sh: &ibl::Sh9, window: Option<&(f64, ibl::Sh9, [f64; 4])>, input: &str) -> String {
    let rgb = |v: &[glam::DVec3; 9]| -> Vec<[f64; 3]> { v.iter().map(|c| c.to_array()).collect() };
    let value = serde_json::json!({
        "source": input,
        "axes": "right-handed, +Y up, -Z ahead (mirrorball's world; a lat-long map's centre is -Z)",
        "basis": ibl::SH_BASIS,
        "order": ["0,0", "1,-1", "1,0", "1,1", "2,-2", "2,-1", "2,0", "2,1", "2,2"],
        "radiance": rgb(&sh.radiance),
        "irradiance_note": "band l times A_l / pi = 1, 2/3, 1/4: sum of irradiance[k] * basis[k](n) is (1/pi) * integral of L(l) max(0, n.l) dl, the radiance a white Lambertian surface facing n reflects",
        "irradiance": rgb(&window.map_or(*sh, |w| w.1).irradiance()),
    });
    let mut value = value;
    if let Some((cutoff, _, e)) = window {
        value["window"] = serde_json::json!({
            "kind": "hann",
            "cutoff_band": cutoff,
            "irradiance_error_exact": {"mean": e[0], "max": e[1]},
            "irradiance_error_windowed": {"mean": e[2], "max": e[3]},
        });
    }
    let mut text = serde_json::to_string_pretty(&value).unwrap_or_default();
    text.push('\n');
    text
}
