//! `mirrorball probe`: an environment map ray traced from a point in a scene.

use crate::progress::Progress;
use crate::scene_input::{self, SceneArgs};
use anyhow::Result;
use glam::Vec3;
use mirrorball_core::ibl::{self, PrefilterOptions, Schedule};
use mirrorball_core::EnvMap;
use mirrorball_io::ktx2::Texture;
use mirrorball_io::{GpuFormat, Layout, OutputSet, WriteOptions};
use mirrorball_scene::{LocalProbe, Proxy};
use std::path::Path;

/// Arguments of `mirrorball probe`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Fires a ray from --at through every texel of the chosen projection (the lecture's
gen_sphere_map with fire_ray, with texel centres at (i + 0.5)/N), so the map holds the scene's
objects as well as the environment behind them.

Examples:
  mirrorball probe --scene room.toml --at 0,1,0 --to cube --size 256 -o 'probe/{face}.hdr'
  mirrorball probe --mesh teapot --at 0,0,3 --to sphere --size 512 -o ball.png
  mirrorball probe --scene room.toml --all -o 'probes/{name}/{face}.exr'
  mirrorball probe --scene room.toml --all -o 'probes/{name}.ktx2'

With --all, every [[probe]] of the scene is ray traced from its position in the scene
without its reflective objects (what `render --mapping cube` reads with parallax
correction), and written where {name} is the probe's name; all the files, or none.

A .ktx2, .ktx or .dds output holds the probe's prefiltered chain on the linear schedule the
renderers read (level 0 the probe itself, the last level roughness 1), with the keys
mirrorball.prefilter and, with --all, mirrorball.probe (its position, proxy and influence);
a scene's [[probe]] reads it back with file = \"probes/room.ktx2\".")]
pub struct Args {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Where the probe sits (default: the centre of the scene's bounds).
    #[arg(long, value_parser = scene_input::parse_vec3, allow_hyphen_values = true, conflicts_with = "all")]
    pub at: Option<Vec3>,
    /// Every [[probe]] of the scene file, each written where the output's {name} is its name.
    #[arg(long)]
    pub all: bool,
    /// Projection or layout of the probe.
    #[arg(long, value_parser = crate::common::parse_layout, default_value = "cube")]
    pub to: Layout,
    /// Size: face edge for cube layouts, height for lat-long, edge for square maps (its texels
    /// within --max-texels).
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Rays per texel (1: each texel's exact centre; more are stratified).
    #[arg(long, default_value_t = 1)]
    pub spp: u32,
    /// Reflection bounces of the rays (at most 256).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(0..=256))]
    pub max_depth: u32,
    /// Output file, or a {face} pattern with --to cube.
    #[arg(short, long)]
    pub output: String,
    /// Exposure in stops for the output (image outputs).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Texel format of .ktx2, .ktx and .dds outputs: rgba16f, rgba32f, b10g11r11 or rgb9e5.
    #[arg(long, default_value = "rgba16f")]
    pub format: GpuFormat,
}

/// Runs the probe.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    let to = a.to.projection();
    mirrorball_core::check_map_size("the probe", to, a.size, a.scene.max_texels)?;
    mirrorball_io::check_output_not_input(&a.output, &a.scene.named_inputs())?;
    if !a.exposure.is_finite() {
        return crate::common::usage("--exposure must be a finite number of stops");
    }
    if a.to != Layout::Faces && mirrorball_io::has_faces(&a.output) {
        return crate::common::usage(format!(
            "{}: a {{face}} pattern names six cube faces; --to {} writes one file",
            a.output,
            a.to.name()
        ));
    }
    let texture = is_texture(&a.output);
    if a.to == Layout::Faces && !mirrorball_io::has_faces(&a.output) && !texture {
        return crate::common::usage(format!(
            "{}: --to cube writes six files; the output must contain {{face}} (or be a .ktx2, \
             .ktx or .dds cube map)",
            a.output
        ));
    }
    if texture && (a.to != Layout::Faces || a.exposure != 0.0) {
        return crate::common::usage(format!(
            "{}: a texture output holds the probe's prefiltered chain: a cube map (--to cube) \
             of its own radiance (no --exposure)",
            a.output
        ));
    }
    if a.all != a.output.contains("{name}") {
        return crate::common::usage(format!(
            "{}: --all writes one set of files per probe, named by {{name}} in the output; \
             use both or neither",
            a.output
        ));
    }
    crate::common::check_output_format(&a.output)?;
    if a.all {
        return all_probes(&a, quiet);
    }
    let folders = mirrorball_io::make_output_folders(&a.output)?;
    let scene = scene_input::load(&a.scene, Some((16, 16)), quiet)?;
    scene_input::check_output(&a.output, &scene)?;
    let at = a.at.unwrap_or_else(|| scene.bounds().center());
    if !at.is_finite() {
        return crate::common::usage("--at must be a finite point");
    }
    let rows = to.image_size(a.size).1 as u64;
    let bar = Progress::new(rows, "probing", quiet);
    let spec = mirrorball_cpu::ProbeSpec {
        at,
        projection: to,
        size: a.size,
        spp: a.spp,
        max_depth: a.max_depth,
        max_texels: a.scene.max_texels,
    };
    let map = mirrorball_cpu::probe(&scene, &spec, &|n| bar.inc(n))?;
    bar.finish();
    let wopts = WriteOptions {
        exposure: a.exposure,
        ..WriteOptions::default()
    };
    let written = if texture {
        let mut set = OutputSet::new();
        set.texture(&chain_texture(map, None, &a, quiet)?, Path::new(&a.output))?;
        set.commit()?
    } else {
        mirrorball_io::write_env(&map, &a.output, a.to, &wopts)?
    };
    if !quiet {
        for p in written {
            eprintln!("wrote {}", p.display());
        }
    }
    folders.keep();
    Ok(())
}

fn is_texture(output: &str) -> bool {
    mirrorball_io::format_from_path(Path::new(output)).is_ok_and(|f| f.is_texture())
}

/// A probe's cube map as a texture holding its prefiltered chain on the linear schedule (the
/// renderers' own, level 0 the probe itself), keyed `mirrorball.prefilter`, and with a
/// scene's `probe` its placing under `mirrorball.probe`.
fn chain_texture(
    map: EnvMap,
    probe: Option<&LocalProbe>,
    a: &Args,
    quiet: bool,
) -> Result<Texture> {
    let (size, levels) = (a.size, ibl::full_chain(a.size));
    let opts = PrefilterOptions {
        size,
        levels,
        schedule: Schedule::Linear,
        orientation: Default::default(),
    };
    let bar = Progress::new(ibl::prefilter_rows(size, levels), "prefiltering", quiet);
    let out = ibl::prefilter_owned(map, &opts, &|n| bar.inc(n))?;
    bar.finish();
    let mut tex = Texture::from_cube(&out.map, a.format);
    let schedule = crate::prefilter::schedule_json(Schedule::Linear, &out.alphas, size);
    tex.set_text("mirrorball.prefilter", &schedule);
    if let Some(p) = probe {
        tex.set_text("mirrorball.probe", &probe_json(p));
    }
    Ok(tex)
}

/// A probe's placing as JSON, for the file's metadata (world space, +Y up).
fn probe_json(p: &LocalProbe) -> String {
    let v = |v: glam::Vec3| v.to_array();
    let proxy = match p.proxy {
        Proxy::Box { min, max } => serde_json::json!({"box": {"min": v(min), "max": v(max)}}),
        Proxy::Sphere { centre, radius } => {
            serde_json::json!({"sphere": {"centre": v(centre), "radius": radius}})
        }
    };
    serde_json::json!({
        "name": p.name,
        "position": v(p.position),
        "proxy": proxy,
        "influence": {"min": v(p.influence.0), "max": v(p.influence.1)},
        "blend_distance": p.blend_distance,
    })
    .to_string()
}

/// A probe's name as a file name: letters, digits, `-` and `_` kept, the rest `_`.
fn file_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `probe --all`: every [[probe]] of the scene, staged and written all or none.
fn all_probes(a: &Args, quiet: bool) -> Result<()> {
    let scene = scene_input::load(&a.scene, Some((16, 16)), quiet)?;
    if scene.probes.is_empty() {
        return crate::common::usage("--all: the scene has no [[probe]] entries");
    }
    let mut outputs: Vec<String> = Vec::new();
    for p in &scene.probes {
        let out = a.output.replace("{name}", &file_name(&p.name));
        if outputs.contains(&out) {
            return crate::common::usage(format!(
                "--all: two probes are written to {out} (name them apart)"
            ));
        }
        mirrorball_io::check_output_not_input(&out, &a.scene.named_inputs())?;
        scene_input::check_output(&out, &scene)?;
        outputs.push(out);
    }
    let matte = scene.without_mirrors();
    let to = a.to.projection();
    let wopts = WriteOptions {
        exposure: a.exposure,
        ..WriteOptions::default()
    };
    let mut set = mirrorball_io::OutputSet::new();
    for (p, out) in scene.probes.iter().zip(&outputs) {
        let bar = Progress::new(to.image_size(a.size).1 as u64, &p.name, quiet);
        let spec = mirrorball_cpu::ProbeSpec {
            at: p.position,
            projection: to,
            size: a.size,
            spp: a.spp,
            max_depth: a.max_depth,
            max_texels: a.scene.max_texels,
        };
        let map = mirrorball_cpu::probe(&matte, &spec, &|n| bar.inc(n))?;
        bar.finish();
        if is_texture(out) {
            set.texture(&chain_texture(map, Some(p), a, quiet)?, Path::new(out))?;
        } else {
            set.env(&map, out, a.to, &wopts)?;
        }
    }
    for p in set.commit()? {
        if !quiet {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(())
}
