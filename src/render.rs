//! `mirrorball render`: shiny objects, environment mapped or ray traced, on the CPU.

use crate::common::usage;
use crate::progress::Progress;
use crate::scene_input::{self, SceneArgs};
use anyhow::Result;
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_io::{Tonemap, WriteOptions};
use mirrorball_scene::{Mapping, RenderScene};
use std::path::Path;

/// Arguments of `mirrorball render`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
With no arguments: a mirror teapot in builtin:sky, cube mapped, written to render.png.

Mappings (the lecture's methods, and the references they approximate):
  sphere    eye-space reflection -> GL_SPHERE_MAP (s, t); the sphere map is made for the
            camera by resampling unless the environment already is one (--from sphere)
  cube      world-space reflection -> cube map (made at --cube-size unless given one)
  direct    world-space reflection -> the source map itself (the ideal)
  matcap    eye-space normal -> uv = n.xy/2 + 1/2 in a matcap image (--env ball.png --from sphere)
  raytrace  real reflection rays, inter-object and self reflection (--max-depth bounces)
  dynamic-cube  each object reflects its own cube map seen from its centre, itself left out
            (drawn per frame with --gpu; ray traced probes on the CPU)
Blends: env (perfect mirror), add:K (colour + env*K), mix:K (mix(colour, env, K)), multiply.

Examples:
  mirrorball render --mapping sphere --per-vertex --mesh sphere:8 -o coarse.png
  mirrorball render --env studio.hdr --mesh bunny.obj --blend mix:0.8 --color 0.8,0.2,0.1
  mirrorball render --mapping sphere --sphere-from-view 4,0,0 -o stale.png
  mirrorball render --scene demo/scene.toml --mapping cube --probe-at centre
  mirrorball render --scene demo.toml --mapping raytrace --spp 16 -o traced.exr")]
pub struct Args {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Image size WIDTHxHEIGHT (default: a scene file's, else 1024x768).
    #[arg(long, value_parser = scene_input::parse_size)]
    pub size: Option<(u32, u32)>,
    /// How reflections are looked up: sphere, cube, direct, matcap, raytrace or dynamic-cube.
    #[arg(long, default_value = "cube")]
    pub mapping: Mapping,
    /// Compute reflection vectors (and sphere-map coordinates) per vertex and interpolate them,
    /// as the lecture's vertex shaders do (default: per pixel).
    #[arg(long)]
    pub per_vertex: bool,
    /// Samples per pixel: 1 samples each pixel's centre; more are stratified and seeded.
    #[arg(long, default_value_t = 4)]
    pub spp: u32,
    /// Seed of the sample pattern.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Every sample through the pixel's centre: with --mapping raytrace the samples average
    /// paths alone, no antialiasing (to compare with a one-sample render of another mapping).
    #[arg(long)]
    pub centred: bool,
    /// What misses see: env (the environment, a skybox), blur:R (the environment blurred as
    /// a surface of roughness R reflects it, from the prefiltered lighting) or a linear colour
    /// r,g,b.
    #[arg(long, default_value = "env")]
    pub background: Background,
    /// Edge of the sphere map made for the camera (its texels within --max-texels).
    #[arg(long, default_value_t = 512)]
    pub sphere_size: u32,
    /// Face edge of the cube map made from the environment (its texels within --max-texels;
    /// with probes or dynamic-cube, one cube map per object, all within it together).
    #[arg(long, default_value_t = 512)]
    pub cube_size: u32,
    /// Cube lookups trilinear, the mip level chosen from each reflected ray's footprint.
    #[arg(long)]
    pub trilinear: bool,
    /// Make the sphere map for the view from this eye position x,y,z (looking at the same
    /// target) instead of the rendering camera's, and reuse it: shows how a sphere map goes
    /// stale when the view turns.
    #[arg(long, value_parser = scene_input::parse_vec3, allow_hyphen_values = true)]
    pub sphere_from_view: Option<glam::Vec3>,
    /// Reflection bounces for --mapping raytrace (at most 256).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(0..=256))]
    pub max_depth: u32,
    /// With --mapping cube and `centre`: give each object its own cube map ray traced from the
    /// centre of its bounds, itself left out (brings back reflections of the other objects).
    #[arg(long, value_parser = parse_probe_at)]
    pub probe_at: Option<ProbeAt>,
    /// With --mapping cube and a scene's [[probe]] entries: which proxy the probes' lookups
    /// are corrected with. Default each probe's own; `none` reads them in the reflection's
    /// direction, as probes at infinite distance; `box` or `sphere` insist that every probe
    /// has that proxy.
    #[arg(long)]
    pub probe_proxy: Option<ProbeProxy>,
    /// Face edge of the cube maps of a scene's [[probe]] entries, ray traced at each probe.
    #[arg(long, default_value_t = 256)]
    pub probe_size: u32,
    /// Draw on the GPU through wgpu with the lecture's GLSL shaders (sphere and cube mapping,
    /// per vertex or per pixel; one sample per pixel, --spp is not used) instead of the CPU ray
    /// caster.
    #[arg(long)]
    pub gpu: bool,
    /// How pbr objects read diffuse light with a map mapping: cube (the irradiance cube) or
    /// sh (nine spherical-harmonic coefficients). Direct mapping integrates it exactly.
    #[arg(long, default_value = "cube")]
    pub diffuse: mirrorball_core::ibl::Diffuse,
    /// Add the multiple-scattering energy of rough specular surfaces to pbr objects (a white
    /// rough metal then reflects all the light it gets).
    #[arg(long)]
    pub multiscatter: bool,
    /// With --mapping cube or dynamic-cube: compute the reflection in eye space and turn it to
    /// world space (the lecture's first cube-mapping shader) instead of computing it in world
    /// space; the two agree up to rounding.
    #[arg(long)]
    pub cube_eye_space: bool,
    /// With --gpu: samples per pixel of the colour and depth buffers, 1 or 4 (4x MSAA smooths
    /// silhouettes; each pixel is still shaded once, at its centre).
    #[arg(long, default_value_t = 4, value_parser = crate::common::parse_msaa)]
    pub msaa: u32,
    /// With --gpu: draw the frame N times and print the median time per frame (set-up, the
    /// first frame and the read back not counted; dynamic cube maps are redrawn every frame,
    /// the sphere map only when the view changes, which it does not here).
    #[arg(long, default_value_t = 1, requires = "gpu", value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Output image (PNG and JPEG tone-mapped, HDR and EXR linear).
    #[arg(short, long, default_value = "render.png")]
    pub output: String,
    /// Exposure in stops (x 2^E).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Tone curve for PNG and JPEG: none, reinhard or aces.
    #[arg(long, default_value = "none")]
    pub tonemap: Tonemap,
}

/// `render --gpu`: the same scene, camera and maps drawn by the GPU renderer, the environment
/// behind the objects drawn as a skybox from its cube map.
fn render_gpu(a: &Args, scene: &RenderScene, opts: &RenderOptions, quiet: bool) -> Result<()> {
    use mirrorball_gpu::{FrameOptions, RenderTarget, SceneRenderer, SphereMap};
    if opts.probe_at_centre || opts.trilinear {
        return usage("--gpu draws without probes or trilinear lookups (leave out --gpu for them)");
    }
    // the camera does not move between the frames: the sphere map for its view is made once,
    // the dynamic cube maps every frame
    let sphere = match &opts.sphere_from_view {
        Some(view) => SphereMap::ForView {
            world_from_eye: glam::Mat3::from_mat4(view.world_from_eye()),
            size: opts.sphere_size,
        },
        None => SphereMap::PerView {
            size: opts.sphere_size,
        },
    };
    let frame = FrameOptions {
        mapping: opts.mapping,
        cube_eye_space: opts.cube_eye_space,
        per_vertex: opts.per_vertex,
        sphere,
        dynamic_size: opts.cube_size,
        background: match opts.background {
            Background::Color(c) => Some(c),
            Background::Env | Background::Blur(_) => None,
        },
    };
    // a mapping the GPU does not draw is refused before the GPU is opened
    frame.check()?;
    let gpu = mirrorball_gpu::Gpu::new()?;
    let camera = scene.camera;
    let setup = std::time::Instant::now();
    let target = RenderTarget::new(&gpu, camera.width, camera.height, a.msaa)?;
    let mut renderer = SceneRenderer::for_scene(&gpu, scene, opts.cube_size, opts.max_texels)?;
    renderer.set_lighting_options(&gpu, opts.diffuse, opts.multiscatter);
    if opts.mapping == Mapping::Cube && !scene.probes.is_empty() {
        // the local probes, ray traced as the CPU renderer traces them
        let maps = mirrorball_cpu::local_probe_maps(scene, opts)?;
        renderer.set_local_probes(
            &gpu,
            &scene.probes,
            &maps.cubes,
            &maps.lighting,
            opts.parallax,
        )?;
    }
    if let Background::Blur(r) = opts.background {
        renderer.set_background(&gpu, Some(&scene.lighting(&|_| {})?.background(r)))?;
    }
    let draw = |r: &mut SceneRenderer| -> Result<()> {
        let mut encoder =
            gpu.device
                .create_command_encoder(&mirrorball_gpu::wgpu::CommandEncoderDescriptor {
                    label: Some("mirrorball render"),
                });
        r.frame(&gpu, &mut encoder, &target, &camera, &frame)?;
        gpu.queue.submit([encoder.finish()]);
        gpu.wait()?;
        Ok(())
    };
    draw(&mut renderer)?;
    let setup_ms = setup.elapsed().as_secs_f64() * 1e3;
    if a.frames > 1 {
        let mut times = Vec::with_capacity(a.frames as usize);
        for _ in 1..a.frames {
            let t = std::time::Instant::now();
            draw(&mut renderer)?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        eprintln!(
            "gpu {} ({:?}): first frame with set-up {setup_ms:.1} ms; {} more frames: median \
             {:.2} ms, fastest {:.2} ms ({}x{}, {} triangles, {}x MSAA)",
            gpu.info.name,
            gpu.info.backend,
            times.len(),
            times[times.len() / 2],
            times[0],
            camera.width,
            camera.height,
            scene.triangle_count(),
            a.msaa,
        );
    } else if std::env::var_os("MIRRORBALL_TIMING").is_some() {
        eprintln!(
            "gpu {} ({:?}): set-up and frame {setup_ms:.1} ms",
            gpu.info.name, gpu.info.backend
        );
    }
    let image = target.read(&gpu)?;
    write_output(a, &image, quiet, &format!("on the GPU: {}", gpu.info.name))
}

/// What `--probe-proxy` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProbeProxy {
    /// Every probe's box (an error for a probe with a sphere).
    Box,
    /// Every probe's sphere (an error for a probe with a box).
    Sphere,
    /// No correction: the probes read as if at infinite distance.
    None,
}

/// `--probe-proxy`, checked against the scene's probes: whether to correct the lookups.
fn parallax(want: Option<ProbeProxy>, probes: &[mirrorball_scene::LocalProbe]) -> Result<bool> {
    use mirrorball_scene::Proxy;
    let wanted = match want {
        Some(ProbeProxy::None) => return Ok(false),
        Some(ProbeProxy::Box) => "box",
        Some(ProbeProxy::Sphere) => "sphere",
        None => return Ok(true),
    };
    for p in probes {
        let has = match p.proxy {
            Proxy::Box { .. } => "box",
            Proxy::Sphere { .. } => "sphere",
        };
        if has != wanted {
            return usage(format!(
                "--probe-proxy {wanted}: the probe '{}' has a {has} for its proxy",
                p.name
            ));
        }
    }
    Ok(true)
}

/// Where `--probe-at` takes its probes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProbeAt {
    /// The centre of each object's bounds.
    Centre,
}

fn parse_probe_at(s: &str) -> Result<ProbeAt, String> {
    match s {
        "centre" | "center" => Ok(ProbeAt::Centre),
        _ => Err(format!("expected centre, got '{s}'")),
    }
}

/// Runs the render.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    if !a.exposure.is_finite() {
        return usage("--exposure must be a finite number of stops");
    }
    mirrorball_io::check_output_not_input(&a.output, &a.scene.named_inputs())?;
    mirrorball_io::format_from_path(Path::new(&a.output))?;
    let folders = mirrorball_io::make_output_folders(&a.output)?;
    let started = std::time::Instant::now();
    let scene = scene_input::load(&a.scene, a.size, quiet)?;
    // every file the scene read, its models' materials and textures included
    scene_input::check_output(&a.output, &scene)?;
    let camera = scene.camera;
    let sphere_from_view = a.sphere_from_view.map(|eye| {
        let mut c = camera;
        c.eye = eye;
        c
    });
    if let Some(c) = &sphere_from_view {
        c.validate("--sphere-from-view")?;
    }
    let opts = RenderOptions {
        mapping: a.mapping,
        per_vertex: a.per_vertex,
        spp: a.spp,
        seed: a.seed,
        centred: a.centred,
        background: a.background,
        sphere_size: a.sphere_size,
        cube_size: a.cube_size,
        cube_eye_space: a.cube_eye_space,
        trilinear: a.trilinear,
        sphere_from_view,
        max_depth: a.max_depth,
        max_texels: a.scene.max_texels,
        probe_at_centre: a.probe_at == Some(ProbeAt::Centre),
        parallax: parallax(a.probe_proxy, &scene.probes)?,
        probe_size: a.probe_size,
        diffuse: a.diffuse,
        multiscatter: a.multiscatter,
    };
    let baked = !matches!(a.mapping, Mapping::Direct | Mapping::Raytrace) || a.gpu;
    let blurred = matches!(a.background, Background::Blur(_));
    if (scene.uses_pbr() && baked) || blurred {
        let bar = Progress::new(scene.lighting_rows(), "prefiltering the lighting", quiet);
        scene.lighting(&|n| bar.inc(n))?;
        bar.finish();
    }
    let load_seconds = started.elapsed().as_secs_f64();
    if a.gpu {
        render_gpu(&a, &scene, &opts, quiet)?;
        folders.keep();
        return Ok(());
    }
    let bar = Progress::new(camera.height as u64, "rendering", quiet);
    let done = mirrorball_cpu::render(&scene, &opts, &|n| bar.inc(n))?;
    bar.finish();
    if std::env::var_os("MIRRORBALL_TIMING").is_some() {
        eprintln!(
            "load {:.1} ms, prepare {:.1} ms, trace {:.1} ms, {} rays, {:.2} M rays/s, {} triangles",
            load_seconds * 1e3,
            done.prepare_seconds * 1e3,
            done.trace_seconds * 1e3,
            done.rays,
            done.rays as f64 / done.trace_seconds / 1e6,
            scene.triangle_count(),
        );
    }
    write_output(&a, &done.image, quiet, &format!("{} spp", a.spp))?;
    folders.keep();
    Ok(())
}

/// Writes the picture (PNG and JPEG tone-mapped, HDR and EXR linear) and says what it is.
fn write_output(a: &Args, image: &mirrorball_core::Image, quiet: bool, how: &str) -> Result<()> {
    let wopts = WriteOptions {
        exposure: a.exposure,
        tonemap: a.tonemap,
        ..WriteOptions::default()
    };
    mirrorball_io::write_image(image, Path::new(&a.output), &wopts)?;
    if !quiet {
        eprintln!(
            "wrote {} ({}x{}, {} mapping{}, {how})",
            a.output,
            image.width(),
            image.height(),
            a.mapping,
            if a.per_vertex { " per vertex" } else { "" },
        );
    }
    Ok(())
}
