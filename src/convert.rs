//! `mirrorball convert`: any projection or layout to any other.

use crate::common::{self, usage, EnvSource};
use crate::progress::Progress;
use anyhow::Result;
use mirrorball_core::convention::{turn, Convention};
use mirrorball_core::{mip_levels_needed, Filter, ResampleOptions, Resampler};
use mirrorball_io::{ExrCompression, GpuFormat, Layout, Tonemap, WriteOptions};

/// Arguments of `mirrorball convert`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  mirrorball convert builtin:sky sky.png --to hcross
  mirrorball convert studio.hdr 'faces/{face}.hdr' --to cube --size 512
  mirrorball convert probe.exr ball.png --from angular --to sphere --exposure -1 --tonemap aces
  mirrorball convert cross.exr pano.exr --to latlong --rotate 90,0,0
  mirrorball convert studio.hdr 'three/{face:px}.hdr' --to cube --to-convention three
  mirrorball convert 'cmgen/{face:px}.hdr' pano.exr --to latlong --from-convention cmgen

Layouts: latlong (2:1), cube (six files, OUT contains {face} = posx negx posy negy posz negz,
{face:px} = px nx py ny pz nz, or {face:right} = right left top bottom front back),
hcross (4:3), vcross (3:4, -Z turned 180 degrees), hstrip (6:1), vstrip (1:6), sphere
(GL_SPHERE_MAP mirror ball), angular (Debevec light probe), octahedral (equal-area).
Without --from the input's layout follows from its aspect ratio; square images need --from.")]
pub struct Args {
    /// Input file, `{face}` pattern of six files, or builtin:sky | builtin:smooth | builtin:grid.
    pub input: String,
    /// Output file (format from the extension: .hdr .exr .png .jpg .ktx2), or a `{face}`
    /// pattern with --to cube; a .ktx2 with --to cube is one cube-map file.
    pub output: String,
    /// Output projection or layout.
    #[arg(long, value_parser = common::parse_layout)]
    pub to: Layout,
    /// Input projection or layout (default: detected from the aspect ratio).
    #[arg(long, value_parser = common::parse_layout)]
    pub from: Option<Layout>,
    /// Where the mirror ball lies in a photograph, CX,CY,R in pixels (from the top-left
    /// corner): the disc is cut out and resampled to a square (with --from sphere or angular).
    #[arg(long)]
    pub disc: Option<mirrorball_io::Disc>,
    /// Output size: face edge for cube layouts, height for lat-long (width = 2 x height), edge
    /// for square maps. Default: the power of two closest to the input's resolution.
    #[arg(long)]
    pub size: Option<u32>,
    /// Filter for reading the input: nearest or bilinear (bilinear integrates over each
    /// output texel when shrinking).
    #[arg(long, default_value = "bilinear")]
    pub filter: Filter,
    /// Rotate the environment: yaw,pitch,roll in degrees (yaw about +Y, then pitch about
    /// +X, then roll about +Z; positive yaw turns what was ahead to the left).
    #[arg(long, value_parser = common::parse_rotation, allow_hyphen_values = true)]
    pub rotate: Option<[f64; 3]>,
    /// Read a map authored for the opposite handedness (negate world X).
    #[arg(long)]
    pub mirror_x: bool,
    /// The tool whose orientation the input file has: mirrorball, three, blender, cmgen,
    /// bevy, unity, mitsuba or openexr (lat-long centre and cube faces; see the README's
    /// table). Default: the one the file's header names (what --to-convention wrote, or
    /// openexr for an EXR with OpenEXR's envmap attribute), else mirrorball.
    #[arg(long)]
    pub from_convention: Option<Convention>,
    /// Write the output in this tool's orientation, so that it shows there what mirrorball
    /// shows: mirrorball, three, blender, cmgen, bevy, unity, mitsuba or openexr (a lat-long
    /// or vstrip EXR then carries OpenEXR's envmap attribute). The file's header names it, so
    /// that mirrorball reads it back as it was.
    #[arg(long, default_value = "mirrorball")]
    pub to_convention: Convention,
    /// Exposure in stops applied to the output (x 2^E).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Tone curve for PNG and JPEG output: none, reinhard or aces.
    #[arg(long, default_value = "none")]
    pub tonemap: Tonemap,
    /// Write 16-bit PNG.
    #[arg(long)]
    pub png16: bool,
    /// Write half-float EXR (default: 32-bit float).
    #[arg(long)]
    pub half: bool,
    /// EXR compression: none, rle, zips, zip, piz, pxr24, dwaa or dwab (lossy DCT of the
    /// colour, OpenEXR level 45).
    #[arg(long, default_value = "zip")]
    pub compression: ExrCompression,
    /// Texel format of a .ktx2, .ktx or .dds output: rgba16f, rgba32f, b10g11r11 or rgb9e5.
    #[arg(long, default_value = "rgba16f")]
    pub format: GpuFormat,
    /// Compress each level of a .ktx2 output with Zstandard.
    #[arg(long)]
    pub zstd: bool,
    /// Write a .ktx2 cube map with its mip chain down to 1 x 1 (box-filtered levels).
    #[arg(long)]
    pub mips: bool,
    /// The most texels an image may have: the input (refused before anything is allocated)
    /// and the output.
    #[arg(long, default_value_t = mirrorball_core::DEFAULT_MAX_TEXELS)]
    pub max_texels: u64,
    /// Replace NaN and infinite input texels with 0 instead of refusing the input.
    #[arg(long)]
    pub replace_non_finite: bool,
}

/// Runs the conversion.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    if a.exposure.is_nan() || a.exposure.is_infinite() {
        return usage("--exposure must be a finite number of stops");
    }
    if a.size == Some(0) || a.size.is_some_and(|s| s > 32768) {
        return usage("--size must be between 1 and 32768");
    }
    let builtin = common::is_builtin(&a.input);
    if !builtin {
        mirrorball_io::check_output_not_input(&a.output, &[a.input.as_str()])?;
    }
    let ktx2 = mirrorball_io::format_from_path(std::path::Path::new(&a.output))
        .is_ok_and(|f| f.is_texture());
    if a.mips && !(ktx2 && a.to == Layout::Faces) {
        return usage("--mips is for a .ktx2, .ktx or .dds cube map (--to cube)");
    }
    if a.to == Layout::Faces && !mirrorball_io::has_faces(&a.output) && !ktx2 {
        return usage(format!(
            "{}: --to cube writes six files; the output must contain {{face}}, e.g. 'out/{{face}}.hdr'",
            a.output
        ));
    }
    common::check_output_format(&a.output)?;
    let folders = mirrorball_io::make_output_folders(&a.output)?;
    let timing = std::env::var_os("MIRRORBALL_TIMING").is_some();
    let lap = |what: &str, since: std::time::Instant| {
        if timing {
            eprintln!("{what:>10}: {:.1} ms", since.elapsed().as_secs_f64() * 1e3);
        }
    };
    let read = (a.from, a.disc);
    let from_convention = common::input_convention(&a.input, a.from_convention)?;
    let source = common::load_env(&a.input, read, a.max_texels, a.replace_non_finite, quiet)?;
    lap("read", t0);
    let t1 = std::time::Instant::now();
    let to = a.to.projection();
    let size = a
        .size
        .unwrap_or_else(|| common::default_size(&source, to, a.max_texels));
    mirrorball_core::check_map_size("the output", to, size, a.max_texels)?;
    let user = common::orientation(a.rotate, a.mirror_x);
    let wopts = WriteOptions {
        exposure: a.exposure,
        tonemap: a.tonemap,
        exr_half: a.half,
        exr_compression: a.compression,
        png_16bit: a.png16,
        gpu_format: a.format,
        zstd: a.zstd,
        convention: a.to_convention,
        ..WriteOptions::default()
    };
    let report = |written: Vec<std::path::PathBuf>| {
        lap("total", t0);
        if !quiet {
            for p in written {
                eprintln!("wrote {}", p.display());
            }
        }
    };
    let out = match source {
        EnvSource::Builtin(p) => {
            let orientation = turn((Convention::Mirrorball, to), &user, (a.to_convention, to));
            p.render(to, size, 2, &orientation)
        }
        EnvSource::Map(map) => {
            let mut map = from_convention.stored_faces(map);
            let from = (from_convention, map.projection());
            let orientation = turn(from, &user, (a.to_convention, to));
            // only the levels the resampling reads
            map.build_mips_to(mip_levels_needed(&map, to, size, a.filter));
            lap("mips", t1);
            let opts = ResampleOptions {
                filter: a.filter,
                orientation,
            };
            let resampler = Resampler::new(&map, to, size, &opts);
            if !a.mips
                && !a.to_convention.swaps_faces(to)
                && mirrorball_io::writes_rows(&a.output, a.to, &wopts)
            {
                // each block of the file resampled as it is coded: no whole output in memory
                let bar = Progress::new(1000, "converting", quiet);
                let written =
                    mirrorball_io::write_env_rows(&resampler, to, &a.output, a.to, &wopts, &|f| {
                        bar.set_fraction(f)
                    })?;
                bar.finish();
                lap("convert and write", t1);
                report(written);
                folders.keep();
                return Ok(());
            }
            let rows = to.image_size(size).1 as u64;
            let bar = Progress::new(rows, "converting", quiet);
            let out = resampler.map(&|n| bar.inc(n));
            bar.finish();
            out
        }
    };
    let out = a.to_convention.stored_faces(out);
    let out = if a.mips { out.with_mips() } else { out };
    lap("convert", t1);
    let t2 = std::time::Instant::now();
    let bar = Progress::new(1000, "writing", quiet);
    let written =
        mirrorball_io::write_env_with(&out, &a.output, a.to, &wopts, &|f| bar.set_fraction(f))?;
    bar.finish();
    lap("write", t2);
    report(written);
    folders.keep();
    Ok(())
}
