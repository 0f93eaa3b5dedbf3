//! `mirrorball view`: the scene in a window, drawn by the GPU renderer each frame, with the
//! camera on an orbit and a panel (egui) for every setting.

mod script;

use crate::common::usage;
use crate::scene_input::{self, SceneArgs};
use anyhow::{Context, Result};
use glam::Vec3;
use mirrorball_core::{EnvMap, Projection};
use mirrorball_cpu::{Environment, Mapping};
use mirrorball_gpu::{
    wgpu, FrameOptions, Gpu, GpuMapping, Present, ReadBack, RenderTarget, SceneRenderer,
};
use mirrorball_io::{Tonemap, WriteOptions};
use mirrorball_scene::{Blend, Camera};
use script::Command;
use std::collections::VecDeque;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

const KEYS: &str = "\
Mouse: drag to orbit, wheel to zoom, right button (or shift + drag) to pan.
Keys:
  1 2 3 4 5   mapping: sphere, cube, direct, dynamic cube, matcap
  V           per vertex / per pixel
  B           next blend (env, add, mix, multiply);  [ ]  blend factor -/+ 0.05
  F           Fresnel on / off
  Z           sphere map: regenerate per view / frozen (turn the camera to see it go stale)
  M           next mesh (teapot, sphere, torus, cube)
  E           next environment (builtin:sky, builtin:smooth, builtin:grid)
  Left Right  rotate the environment 15 degrees
  + -         exposure +/- 1/2 stop;  T  next tone curve (none, reinhard, aces)
  R           reset the camera;  H  panel -> status line only -> nothing -> panel
  S           screenshot (the picture without the panel, tone mapped as `render` writes it)
  G           grab the window as it is shown (panel included, if shown)
  Esc Q       quit
Drop a mesh (.obj, .gltf, .glb) or an environment map on the window to load it.";

/// Arguments of `mirrorball view`.
#[derive(clap::Args, Debug)]
#[command(after_help = format!("{KEYS}

Scripts (--script FILE), one command a frame:
  orbit YAW PITCH | zoom F | pan RIGHT UP | key K | set NAME VALUE | drop PATH |
  resize W H | wait N | screenshot PATH | grab PATH | quit
  (set: mapping, per-vertex, blend, fresnel, freeze, exposure, tonemap, env-yaw,
   panel on|status|off)

Examples:
  mirrorball view
  mirrorball view --env studio.hdr --mesh bunny.obj --mapping sphere
  mirrorball view --frames 10 --screenshot shot.png
  mirrorball view --script tour.txt"))]
pub struct Args {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Window size WIDTHxHEIGHT in pixels.
    #[arg(long, value_parser = scene_input::parse_size, default_value = "1024x768")]
    pub size: (u32, u32),
    /// Starting mapping: sphere, cube, direct, dynamic-cube or matcap.
    #[arg(long, default_value = "cube")]
    pub mapping: Mapping,
    /// Start with reflections per vertex.
    #[arg(long)]
    pub per_vertex: bool,
    /// Samples per pixel, 1 or 4 (4x MSAA).
    #[arg(long, default_value_t = 4, value_parser = parse_msaa)]
    pub msaa: u32,
    /// Face edge of the environment's cube map (and height of the lat-long map for direct).
    #[arg(long, default_value_t = 512)]
    pub cube_size: u32,
    /// Face edge of the dynamic cube maps, drawn every frame.
    #[arg(long, default_value_t = 256)]
    pub dynamic_size: u32,
    /// Edge of the sphere map made for the view.
    #[arg(long, default_value_t = 512)]
    pub sphere_size: u32,
    /// Exposure in stops.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Tone curve: none, reinhard or aces.
    #[arg(long, default_value = "none")]
    pub tonemap: Tonemap,
    /// Close the window after N frames (with --screenshot: after writing it).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Where screenshots go: written after the last frame with --frames, and by the S key
    /// (default: mirrorball-view-N.png).
    #[arg(long)]
    pub screenshot: Option<String>,
    /// A script of camera moves, keys, settings and screenshots (see below).
    #[arg(long)]
    pub script: Option<String>,
}

fn parse_msaa(s: &str) -> Result<u32, String> {
    match s {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err(format!("expected 1 or 4 samples per pixel, got '{s}'")),
    }
}

/// The camera on its orbit around a target (+Y up).
#[derive(Clone, Copy, Debug)]
struct Orbit {
    target: Vec3,
    distance: f32,
    yaw: f32,
    pitch: f32,
    fov: f32,
}

impl Orbit {
    fn from_camera(c: &Camera) -> Orbit {
        let d = c.eye - c.target;
        let distance = d.length().max(1e-4);
        Orbit {
            target: c.target,
            distance,
            yaw: d.x.atan2(d.z),
            pitch: (d.y / distance).clamp(-1.0, 1.0).asin(),
            fov: c.fov_y_deg,
        }
    }

    fn camera(&self, width: u32, height: u32) -> Camera {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        Camera {
            eye: self.target + dir * self.distance,
            target: self.target,
            up: Vec3::Y,
            fov_y_deg: self.fov,
            width: width.max(1),
            height: height.max(1),
        }
    }

    fn turn(&mut self, yaw_deg: f32, pitch_deg: f32) {
        self.yaw += yaw_deg.to_radians();
        let limit = 89.0f32.to_radians();
        self.pitch = (self.pitch + pitch_deg.to_radians()).clamp(-limit, limit);
    }

    fn pan(&mut self, right: f32, up: f32) {
        let c = self.camera(1, 1);
        let f = (c.target - c.eye).normalize();
        let r = f.cross(Vec3::Y).normalize_or_zero();
        let u = r.cross(f);
        self.target += (r * right + u * up) * self.distance;
    }
}

/// What the panel and the keys change.
#[derive(Clone, Debug)]
struct Settings {
    mapping: Mapping,
    per_vertex: bool,
    blend: Blend,
    fresnel: bool,
    freeze: bool,
    exposure: f32,
    tonemap: Tonemap,
    env_yaw: f32,
    panel: Panel,
}

/// How much of the user interface is drawn over the picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Panel {
    /// Every setting.
    Full,
    /// The mode, frame time and fps, and messages.
    Status,
    /// The picture alone.
    Off,
}

const MESHES: [&str; 4] = ["teapot", "sphere", "torus", "cube"];
const ENVS: [&str; 3] = ["builtin:sky", "builtin:smooth", "builtin:grid"];
const MAPPINGS: [Mapping; 5] = [
    Mapping::Sphere,
    Mapping::Cube,
    Mapping::Direct,
    Mapping::DynamicCube,
    Mapping::Matcap,
];

fn blend_factor(b: Blend) -> f32 {
    match b {
        Blend::Add(k) | Blend::Mix(k) => k,
        _ => 1.0,
    }
}

fn with_factor(b: Blend, k: f32) -> Blend {
    match b {
        Blend::Add(_) => Blend::Add(k.max(0.0)),
        Blend::Mix(_) => Blend::Mix(k.clamp(0.0, 1.0)),
        b => b,
    }
}

/// env, add:0.4 (`color + env*0.4`), mix:0.8 (`mix(base, cube, 0.8)`), multiply: the lecture's
/// two shaders' factors.
fn next_blend(b: Blend) -> Blend {
    match b {
        Blend::Env => Blend::Add(0.4),
        Blend::Add(_) => Blend::Mix(0.8),
        Blend::Mix(_) => Blend::Multiply,
        Blend::Multiply => Blend::Env,
    }
}

fn next_tonemap(t: Tonemap) -> Tonemap {
    match t {
        Tonemap::None => Tonemap::Reinhard,
        Tonemap::Reinhard => Tonemap::Aces,
        Tonemap::Aces => Tonemap::None,
    }
}

fn curve(t: Tonemap) -> mirrorball_gpu::Curve {
    match t {
        Tonemap::None => mirrorball_gpu::Curve::Clamp,
        Tonemap::Reinhard => mirrorball_gpu::Curve::Reinhard,
        Tonemap::Aces => mirrorball_gpu::Curve::Aces,
    }
}

fn gpu_mapping(m: Mapping) -> GpuMapping {
    match m {
        Mapping::Sphere => GpuMapping::Sphere,
        Mapping::Direct => GpuMapping::Direct,
        Mapping::Matcap => GpuMapping::Matcap,
        _ => GpuMapping::Cube,
    }
}

/// The scene as loaded, and the maps made from it.
struct Content {
    scene: SceneArgs,
    loaded: scene_input::Loaded,
    /// The environment turned by the viewer's yaw.
    environment: Environment,
    latlong_ready: bool,
    matcap_ready: bool,
    matcap_note: Option<String>,
}

/// Everything that needs the window.
struct Window3d {
    window: Arc<Window>,
    instance: wgpu::Instance,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    renderer: SceneRenderer,
    target: Option<RenderTarget>,
    present: Present,
    egui: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
}

struct App {
    args: Args,
    content: Content,
    settings: Settings,
    orbit: Orbit,
    home: Orbit,
    win: Option<Window3d>,
    script: VecDeque<Command>,
    waiting: u32,
    frames: u32,
    screenshots: u32,
    /// A grab of the window asked for: its path.
    grab: Option<String>,
    grabs: u32,
    /// The view the sphere map was last made for (remade only when the view changes).
    sphere_view: Option<(Vec3, Vec3)>,
    messages: Vec<(Instant, String, bool)>,
    fatal: Option<anyhow::Error>,
    drag: Option<(MouseButton, winit::dpi::PhysicalPosition<f64>)>,
    cursor: winit::dpi::PhysicalPosition<f64>,
    shift: bool,
    frame_ms: f64,
    fps: f64,
    last_frame: Option<Instant>,
    dirty_materials: bool,
    /// The blend and Fresnel were set by the user: every mirror takes them (until then each
    /// object keeps its own material).
    materials_set: bool,
    dirty_scene: bool,
    dirty_env: bool,
}

/// The scene and the environment's cube map on the GPU (the other maps are made when a mapping
/// needs them).
fn make_renderer(content: &mut Content, cube_size: u32, gpu: &Gpu) -> Result<SceneRenderer> {
    let geo = &content.loaded.geometry;
    let objects: Vec<_> = (0..geo.len() as u32)
        .map(|k| (geo.mesh(k), geo.material(k)))
        .collect();
    let mut r = SceneRenderer::new(gpu, &objects)?;
    let cube = content.environment.cube_map(cube_size);
    r.set_environment(gpu, &cube)?;
    content.latlong_ready = false;
    content.matcap_ready = false;
    Ok(r)
}

/// Prints a message on stderr and keeps it for the panel (the last six).
fn say(messages: &mut Vec<(Instant, String, bool)>, text: String, error: bool) {
    eprintln!("{}{text}", if error { "mirrorball view: " } else { "" });
    messages.push((Instant::now(), text, error));
    if messages.len() > 6 {
        messages.remove(0);
    }
}

/// Runs the viewer until its window closes.
pub fn run(args: Args, quiet: bool) -> Result<()> {
    if !args.exposure.is_finite() {
        return usage("--exposure must be a finite number of stops");
    }
    if matches!(args.mapping, Mapping::Raytrace) {
        return usage(
            "the viewer draws sphere, cube, direct, dynamic-cube and matcap mapping; \
             ray trace with `mirrorball render --mapping raytrace`",
        );
    }
    if let Some(s) = &args.screenshot {
        mirrorball_io::format_from_path(Path::new(s))?;
    }
    let script: VecDeque<Command> = match &args.script {
        Some(p) => script::load(Path::new(p))?.into(),
        None => VecDeque::new(),
    };
    let loaded = scene_input::load(&args.scene, Some(args.size))?;
    // the panel starts from the first mirror's material (each object keeps its own until the
    // blend or Fresnel is changed)
    let first_mirror = (0..loaded.geometry.len() as u32)
        .map(|k| loaded.geometry.material(k))
        .find(|m| m.mirror)
        .unwrap_or(loaded.geometry.material(0));
    let (blend, fresnel) = (first_mirror.blend, first_mirror.fresnel);
    let settings = Settings {
        mapping: args.mapping,
        per_vertex: args.per_vertex,
        blend,
        fresnel,
        freeze: false,
        exposure: args.exposure,
        tonemap: args.tonemap,
        env_yaw: 0.0,
        panel: Panel::Full,
    };
    let environment = Environment::new(
        loaded.environment.map().clone(),
        loaded.environment.orientation(),
    );
    let orbit = Orbit::from_camera(&loaded.camera);
    if cfg!(all(unix, not(target_os = "macos")))
        && std::env::var_os("DISPLAY").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
    {
        anyhow::bail!(
            "cannot open a window: no display (DISPLAY is not set). Run under an X server (for \
             example xvfb-run mirrorball view ...), or draw without a window with \
             `mirrorball render --gpu`"
        );
    }
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow::anyhow!(
            "cannot open a window ({e}): no display? Set DISPLAY, or run under xvfb-run; \
             `mirrorball render --gpu` draws without a window"
        )
    })?;
    let mut app = App {
        content: Content {
            scene: args.scene.clone(),
            loaded,
            environment,
            latlong_ready: false,
            matcap_ready: false,
            matcap_note: None,
        },
        args,
        settings,
        orbit,
        home: orbit,
        win: None,
        script,
        waiting: 0,
        frames: 0,
        screenshots: 0,
        grab: None,
        grabs: 0,
        sphere_view: None,
        messages: Vec::new(),
        fatal: None,
        drag: None,
        cursor: Default::default(),
        shift: false,
        frame_ms: 0.0,
        fps: 0.0,
        last_frame: None,
        dirty_materials: false,
        materials_set: false,
        dirty_scene: false,
        dirty_env: false,
    };
    let _ = quiet;
    event_loop.set_control_flow(ControlFlow::Poll);
    event_loop
        .run_app(&mut app)
        .context("the window's event loop failed")?;
    match app.fatal.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

impl App {
    fn say(&mut self, text: impl Into<String>, error: bool) {
        say(&mut self.messages, text.into(), error);
    }

    fn camera(&self) -> Camera {
        let (w, h) = self
            .win
            .as_ref()
            .map_or(self.args.size, |w| (w.config.width, w.config.height));
        self.orbit.camera(w, h)
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (w, h) = self.args.size;
        let attrs = Window::default_attributes()
            .with_title("mirrorball")
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("cannot create the window")?,
        );
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
            event_loop.owned_display_handle(),
        ));
        desc.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(window.clone()).map_err(|e| {
            mirrorball_gpu::GpuError::Surface(format!(
                "cannot draw into the window ({e}): no Vulkan or OpenGL driver that presents to \
                 this display? Install one (Debian: mesa-vulkan-drivers), or draw without a \
                 window with `mirrorball render --gpu`"
            ))
        })?;
        let gpu = Gpu::for_surface(&instance, &surface)?;
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or_else(|| {
                mirrorball_gpu::GpuError::Surface(format!(
                    "the adapter {} cannot present to this window",
                    gpu.info.name
                ))
            })?;
        let size = window.inner_size();
        // read back too, for grabs, where the surface allows it
        let usage =
            wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&gpu.device, &config);
        let present = Present::new(&gpu, format);
        let renderer = make_renderer(&mut self.content, self.args.cube_size, &gpu)?;
        self.dirty_materials = true;
        let egui = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            &*window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer =
            egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        eprintln!(
            "mirrorball view: {} ({:?}), {}x{} {:?}",
            gpu.info.name, gpu.info.backend, config.width, config.height, format
        );
        self.win = Some(Window3d {
            window,
            instance,
            surface,
            config,
            gpu,
            renderer,
            target: None,
            present,
            egui,
            egui_state,
            egui_renderer,
        });
        Ok(())
    }

    /// Uploads what the current mapping needs and has not been made yet.
    fn prepare_maps(&mut self) -> Result<()> {
        let Some(win) = self.win.as_mut() else {
            return Ok(());
        };
        let c = &mut self.content;
        match self.settings.mapping {
            Mapping::Direct if !c.latlong_ready => {
                let ll = c.environment.latlong_map(self.args.cube_size);
                win.renderer.set_latlong(&win.gpu, &ll)?;
                c.latlong_ready = true;
            }
            Mapping::Matcap if !c.matcap_ready => {
                let m = c.environment.map();
                let (w, h) = m.face_size(0);
                let matcap: EnvMap = if w == h && m.projection() != Projection::Cube {
                    c.matcap_note = None;
                    m.clone()
                } else {
                    c.matcap_note = Some(
                        "matcap: the sphere map of the environment from the first view \
                         (drop a square matcap image to use one)"
                            .into(),
                    );
                    c.environment
                        .sphere_map_for(&self.home.camera(1, 1), self.args.sphere_size)
                };
                win.renderer.set_matcap(&win.gpu, &matcap)?;
                c.matcap_ready = true;
            }
            _ => {}
        }
        Ok(())
    }

    /// The user changed the blend or Fresnel.
    fn user_materials(&mut self) {
        self.materials_set = true;
        self.dirty_materials = true;
    }

    fn apply_materials(&mut self) {
        let Some(win) = self.win.as_mut() else {
            return;
        };
        let geo = &self.content.loaded.geometry;
        for k in 0..geo.len() {
            let mut m = geo.material(k as u32).clone();
            if m.mirror && self.materials_set {
                m.blend = self.settings.blend;
                m.fresnel = self.settings.fresnel;
            }
            win.renderer.set_material(&win.gpu, k, &m);
        }
        self.dirty_materials = false;
    }

    /// Loads a mesh or an environment by name or path; on failure the old one stays.
    fn load(&mut self, what: &str) {
        let lower = what.to_ascii_lowercase();
        let is_mesh = [".obj", ".gltf", ".glb", ".toml"]
            .iter()
            .any(|e| lower.ends_with(e))
            || MESHES
                .iter()
                .any(|m| lower == *m || lower.starts_with("sphere:"));
        let mut scene = self.content.scene.clone();
        if is_mesh {
            if lower.ends_with(".toml") {
                scene.scene = Some(what.to_string());
                scene.mesh = None;
            } else {
                scene.scene = None;
                scene.mesh = Some(what.to_string());
            }
        } else {
            scene.env = Some(what.to_string());
            scene.from = None;
        }
        let (w, h) = self.args.size;
        match scene_input::load(&scene, Some((w, h))) {
            Ok(loaded) => {
                let kind = if is_mesh { "mesh" } else { "environment" };
                self.say(format!("loaded the {kind} {what}"), false);
                self.content.scene = scene;
                self.content.loaded = loaded;
                if is_mesh {
                    self.dirty_scene = true;
                    self.home = Orbit::from_camera(&self.content.loaded.camera);
                    self.orbit = self.home;
                }
                self.dirty_env = true;
            }
            Err(e) => self.say(format!("{what}: {e:#}"), true),
        }
    }

    fn rebuild(&mut self) -> Result<()> {
        if self.dirty_env {
            let o = self.content.loaded.environment.orientation();
            let yaw = mirrorball_core::Orientation::from_yaw_pitch_roll(
                self.settings.env_yaw as f64,
                0.0,
                0.0,
            );
            let orientation = mirrorball_core::Orientation {
                rotation: yaw.rotation * o.rotation,
                mirror_x: o.mirror_x,
            };
            self.content.environment =
                Environment::new(self.content.loaded.environment.map().clone(), orientation);
        }
        if self.dirty_scene || self.dirty_env {
            if let Some(win) = self.win.as_mut() {
                win.renderer = make_renderer(&mut self.content, self.args.cube_size, &win.gpu)?;
                self.dirty_materials = true;
                self.sphere_view = None;
            }
            self.dirty_scene = false;
            self.dirty_env = false;
        }
        self.prepare_maps()?;
        if self.dirty_materials {
            self.apply_materials();
        }
        Ok(())
    }

    /// A key by name, as the keyboard or a script presses it.
    fn key(&mut self, name: &str, event_loop: &ActiveEventLoop) {
        let lower = name.to_ascii_lowercase();
        match lower.as_str() {
            "m" => {
                // sphere:24 counts as the sphere; a file as none of them
                let cur = self.content.scene.mesh.as_deref().unwrap_or("teapot");
                let cur = cur.split(':').next().unwrap_or(cur);
                let k = MESHES.iter().position(|m| *m == cur).map_or(0, |k| k + 1);
                let next = MESHES[k % MESHES.len()];
                self.load(next);
                return;
            }
            "e" => {
                let cur = self.content.scene.env.as_deref().unwrap_or("builtin:sky");
                let k = ENVS.iter().position(|m| *m == cur).map_or(0, |k| k + 1);
                self.load(ENVS[k % ENVS.len()]);
                return;
            }
            "s" => {
                self.screenshot(None);
                return;
            }
            _ => {}
        }
        let s = &mut self.settings;
        match lower.as_str() {
            k @ ("1" | "2" | "3" | "4" | "5") => {
                s.mapping = MAPPINGS[k.parse::<usize>().expect("digit") - 1];
            }
            "v" => s.per_vertex = !s.per_vertex,
            "b" => {
                s.blend = next_blend(s.blend);
                self.user_materials();
            }
            "[" | "]" => {
                let d = if name == "[" { -0.05 } else { 0.05 };
                s.blend = with_factor(s.blend, blend_factor(s.blend) + d);
                self.user_materials();
            }
            "f" => {
                s.fresnel = !s.fresnel;
                self.user_materials();
            }
            "z" => s.freeze = !s.freeze,
            "left" | "right" => {
                s.env_yaw += if name.eq_ignore_ascii_case("left") {
                    -15.0
                } else {
                    15.0
                };
                s.env_yaw = (s.env_yaw + 540.0).rem_euclid(360.0) - 180.0;
                self.dirty_env = true;
            }
            "+" | "=" => s.exposure += 0.5,
            "-" => s.exposure -= 0.5,
            "t" => s.tonemap = next_tonemap(s.tonemap),
            "r" => self.orbit = self.home,
            "h" => {
                s.panel = match s.panel {
                    Panel::Full => Panel::Status,
                    Panel::Status => Panel::Off,
                    Panel::Off => Panel::Full,
                }
            }
            "g" => {
                self.grab = Some(format!("mirrorball-window-{}.png", self.grabs + 1));
            }
            "escape" | "q" => event_loop.exit(),
            other => self.say(
                format!("no key '{other}' (see mirrorball view --help)"),
                true,
            ),
        }
    }

    fn set(&mut self, name: &str, value: &str) -> Result<()> {
        let on = |v: &str| match v {
            "on" | "true" | "1" | "yes" => Ok(true),
            "off" | "false" | "0" | "no" => Ok(false),
            _ => Err(anyhow::anyhow!("{name}: expected on or off, got '{value}'")),
        };
        let s = &mut self.settings;
        match name {
            "mapping" => {
                let m: Mapping = value.parse().map_err(|e| anyhow::anyhow!("mapping: {e}"))?;
                if m == Mapping::Raytrace {
                    anyhow::bail!("the viewer does not ray trace");
                }
                s.mapping = m;
            }
            "per-vertex" => s.per_vertex = on(value)?,
            "blend" => {
                s.blend = value.parse().map_err(|e| anyhow::anyhow!("blend: {e}"))?;
                self.user_materials();
            }
            "fresnel" => {
                s.fresnel = on(value)?;
                self.user_materials();
            }
            "freeze" => s.freeze = on(value)?,
            "exposure" => {
                let e: f32 = value.parse().context("exposure: not a number")?;
                anyhow::ensure!(e.is_finite(), "exposure must be finite");
                s.exposure = e;
            }
            "tonemap" => s.tonemap = value.parse().map_err(|e| anyhow::anyhow!("{e}"))?,
            "env-yaw" => {
                let y: f32 = value.parse().context("env-yaw: not a number")?;
                anyhow::ensure!(y.is_finite(), "env-yaw must be finite");
                s.env_yaw = y;
                self.dirty_env = true;
            }
            "panel" => {
                s.panel = match value {
                    "status" => Panel::Status,
                    v => {
                        if on(v).map_err(|_| {
                            anyhow::anyhow!("panel: expected on, status or off, got '{v}'")
                        })? {
                            Panel::Full
                        } else {
                            Panel::Off
                        }
                    }
                }
            }
            _ => anyhow::bail!("unknown setting {name}"),
        }
        Ok(())
    }

    /// Writes the last frame (without the panel) as `render` writes its output.
    fn screenshot(&mut self, path: Option<String>) {
        let path = path.unwrap_or_else(|| match &self.args.screenshot {
            Some(p) if self.screenshots == 0 => p.clone(),
            _ => format!("mirrorball-view-{}.png", self.screenshots + 1),
        });
        let result = (|| -> Result<String> {
            let win = self.win.as_ref().context("no window yet")?;
            let target = win.target.as_ref().context("nothing drawn yet")?;
            let image = target.read(&win.gpu)?;
            let wopts = WriteOptions {
                exposure: self.settings.exposure,
                tonemap: self.settings.tonemap,
                ..WriteOptions::default()
            };
            mirrorball_io::write_image(&image, Path::new(&path), &wopts)?;
            let c = self.camera();
            Ok(format!(
                "wrote {path} ({}x{}; camera: --eye {},{},{} --target {},{},{} --up 0,1,0 \
                 --fov {})",
                image.width(),
                image.height(),
                c.eye.x,
                c.eye.y,
                c.eye.z,
                c.target.x,
                c.target.y,
                c.target.z,
                c.fov_y_deg
            ))
        })();
        self.screenshots += 1;
        match result {
            Ok(m) => self.say(m, false),
            Err(e) => self.say(format!("screenshot {path}: {e:#}"), true),
        }
    }

    /// Runs script commands until one needs a frame drawn.
    fn step_script(&mut self, event_loop: &ActiveEventLoop) {
        if self.waiting > 0 {
            self.waiting -= 1;
            return;
        }
        while let Some(cmd) = self.script.pop_front() {
            match cmd {
                Command::Orbit(y, p) => self.orbit.turn(y, p),
                Command::Zoom(f) => self.orbit.distance *= f,
                Command::Pan(r, u) => self.orbit.pan(r, u),
                Command::Key(k) => self.key(&k, event_loop),
                Command::Set(n, v) => {
                    if let Err(e) = self.set(&n, &v) {
                        self.say(format!("script: {e:#}"), true);
                    }
                }
                Command::Drop(p) => self.load(&p),
                Command::Resize(w, h) => {
                    if let Some(win) = &self.win {
                        let _ = win
                            .window
                            .request_inner_size(winit::dpi::PhysicalSize::new(w, h));
                    }
                    // give the window a few frames to change
                    self.waiting = 3;
                    return;
                }
                Command::Wait(n) => {
                    self.waiting = n.saturating_sub(1);
                    return;
                }
                Command::Screenshot(p) => {
                    self.screenshot(Some(p));
                    continue;
                }
                Command::Grab(p) => {
                    // taken from the next frame shown
                    self.grab = Some(p);
                    return;
                }
                Command::Quit => {
                    event_loop.exit();
                    return;
                }
            }
            // camera moves and settings take effect in the next frame
            return;
        }
    }

    fn frame(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        self.rebuild()?;
        let started = Instant::now();
        let camera = self.camera();
        let Some(win) = self.win.as_mut() else {
            return Ok(());
        };
        if win.config.width == 0 || win.config.height == 0 {
            return Ok(());
        }
        let (w, h) = (win.config.width, win.config.height);
        if win.target.as_ref().map(|t| t.size()) != Some((w, h)) {
            win.target = Some(RenderTarget::new(&win.gpu, w, h, self.args.msaa)?);
        }
        let surface_texture = match win.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(())
            }
            wgpu::CurrentSurfaceTexture::Outdated => {
                win.surface.configure(&win.gpu.device, &win.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                // a lost surface is made again for the same window
                win.surface = win
                    .instance
                    .create_surface(win.window.clone())
                    .map_err(|e| mirrorball_gpu::GpuError::Surface(format!("lost, then {e}")))?;
                win.surface.configure(&win.gpu.device, &win.config);
                say(
                    &mut self.messages,
                    "the window's surface was lost and made again".into(),
                    false,
                );
                return Ok(());
            }
            other => {
                return Err(mirrorball_gpu::GpuError::Surface(format!(
                    "cannot get the next frame: {other:?}"
                ))
                .into())
            }
        };
        let s = &self.settings;
        let gm = gpu_mapping(s.mapping);
        let mut encoder = win
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("mirrorball view"),
            });
        let r = &mut win.renderer;
        r.begin_frame();
        let view_now = Some((camera.eye, camera.target));
        if gm == GpuMapping::Sphere
            && (!r.has_sphere_map() || (!s.freeze && self.sphere_view != view_now))
        {
            r.draw_sphere_map(&win.gpu, &mut encoder, &camera, self.args.sphere_size)?;
            self.sphere_view = view_now;
        }
        if s.mapping == Mapping::DynamicCube {
            r.draw_dynamic_cubes(&win.gpu, &mut encoder, self.args.dynamic_size, s.per_vertex)?;
        } else {
            r.clear_dynamic_cubes();
        }
        let target = win.target.as_ref().expect("made");
        r.draw(
            &win.gpu,
            &mut encoder,
            target,
            &camera,
            &FrameOptions {
                mapping: gm,
                per_vertex: s.per_vertex,
                sky: true,
                background: None,
            },
        )?;
        let view = surface_texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        win.present.draw(
            &win.gpu,
            &mut encoder,
            target.view(),
            &view,
            s.exposure,
            curve(s.tonemap),
        );
        // the panel
        let input = win.egui_state.take_egui_input(&win.window);
        let geo = &self.content.loaded.geometry;
        let mirrors: Vec<_> = (0..geo.len() as u32)
            .map(|k| geo.material(k))
            .filter(|m| m.mirror)
            .map(|m| (m.blend, m.fresnel))
            .collect();
        let own_materials = !self.materials_set && mirrors.windows(2).any(|w| w[0] != w[1]);
        let mut ui_state = UiState {
            settings: self.settings.clone(),
            own_materials,
            frame_ms: self.frame_ms,
            fps: self.fps,
            messages: self
                .messages
                .iter()
                .filter(|m| m.0.elapsed().as_secs() < 8 || m.2)
                .map(|m| (m.1.clone(), m.2))
                .collect(),
            note: self
                .content
                .matcap_note
                .clone()
                .filter(|_| s.mapping == Mapping::Matcap),
            mesh: self
                .content
                .scene
                .mesh
                .clone()
                .or(self.content.scene.scene.clone())
                .unwrap_or_else(|| "teapot".into()),
            env: self
                .content
                .scene
                .env
                .clone()
                .unwrap_or_else(|| "builtin:sky".into()),
            actions: Vec::new(),
        };
        let full = win.egui.run_pass(input, |ctx| panel(ctx, &mut ui_state));
        win.egui_state
            .handle_platform_output(&win.window, full.platform_output);
        let prims = win.egui.tessellate(full.shapes, full.pixels_per_point);
        for (id, deltas) in &full.textures_delta.set {
            for delta in deltas {
                win.egui_renderer
                    .update_texture(&win.gpu.device, &win.gpu.queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: full.pixels_per_point,
        };
        let extra = win.egui_renderer.update_buffers(
            &win.gpu.device,
            &win.gpu.queue,
            &mut encoder,
            &prims,
            &screen,
        );
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("mirrorball panel"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let mut pass = pass.forget_lifetime();
            win.egui_renderer.render(&mut pass, &prims, &screen);
        }
        let grab = match self.grab.take() {
            Some(path) if win.config.usage.contains(wgpu::TextureUsages::COPY_SRC) => Some((
                path,
                ReadBack::record(&win.gpu, &mut encoder, &surface_texture.texture, 0, 4),
            )),
            Some(path) => {
                say(
                    &mut self.messages,
                    format!("grab {path}: this window's surface cannot be read back"),
                    true,
                );
                None
            }
            None => None,
        };
        win.gpu
            .queue
            .submit(extra.into_iter().chain([encoder.finish()]));
        let grabbed =
            grab.map(|(path, copy)| (path, read_surface(&win.gpu, &copy, w, h, win.config.format)));
        win.window.pre_present_notify();
        win.gpu.queue.present(surface_texture);
        for id in &full.textures_delta.free {
            win.egui_renderer.free_texture(id);
        }
        if let Some((path, image)) = grabbed {
            self.grabs += 1;
            let written = image.and_then(|img| {
                mirrorball_io::write_image(&img, Path::new(&path), &WriteOptions::default())?;
                Ok(())
            });
            match written {
                Ok(()) => self.say(
                    format!("wrote {path} ({w}x{h}, the window as shown)"),
                    false,
                ),
                Err(e) => self.say(format!("grab {path}: {e:#}"), true),
            }
        }
        // the panel's changes take effect next frame
        let changed = ui_state.settings;
        if changed.blend != self.settings.blend || changed.fresnel != self.settings.fresnel {
            self.user_materials();
        }
        if changed.env_yaw != self.settings.env_yaw {
            self.dirty_env = true;
        }
        self.settings = changed;
        for a in ui_state.actions {
            match a {
                Action::Load(x) => self.load(&x),
                Action::Screenshot => self.screenshot(None),
                Action::ResetCamera => self.orbit = self.home,
                Action::Quit => event_loop.exit(),
            }
        }
        // frame time: record to present; fps from the time between frames
        let now = Instant::now();
        let ms = (now - started).as_secs_f64() * 1e3;
        self.frame_ms = if self.frames == 0 {
            ms
        } else {
            0.9 * self.frame_ms + 0.1 * ms
        };
        if let Some(last) = self.last_frame {
            let dt = (now - last).as_secs_f64().max(1e-6);
            self.fps = if self.fps == 0.0 {
                1.0 / dt
            } else {
                0.9 * self.fps + 0.1 / dt
            };
        }
        self.last_frame = Some(now);
        self.frames += 1;
        Ok(())
    }
}

/// The grabbed 8-bit surface as a linear image (its bytes are sRGB-encoded whatever the
/// format says: the present pass encodes them, or the format does).
fn read_surface(
    gpu: &Gpu,
    copy: &ReadBack,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
) -> Result<mirrorball_core::Image> {
    use wgpu::TextureFormat as F;
    let bgra = match format {
        F::Bgra8Unorm | F::Bgra8UnormSrgb => true,
        F::Rgba8Unorm | F::Rgba8UnormSrgb => false,
        f => anyhow::bail!("cannot read a {f:?} surface back"),
    };
    let data = copy.bytes(gpu)?;
    let lut: Vec<f32> = (0..256)
        .map(|v| mirrorball_core::compare::srgb_to_linear(Vec3::splat(v as f32 / 255.0)).x)
        .collect();
    let image = mirrorball_core::Image::from_fn(w, h, |i, j| {
        let p = &data[(j * w + i) as usize * 4..][..4];
        let (r, g, b) = if bgra {
            (p[2], p[1], p[0])
        } else {
            (p[0], p[1], p[2])
        };
        glam::Vec4::new(lut[r as usize], lut[g as usize], lut[b as usize], 1.0)
    });
    Ok(image)
}

/// What the panel asks for besides settings.
enum Action {
    Load(String),
    Screenshot,
    ResetCamera,
    Quit,
}

struct UiState {
    settings: Settings,
    own_materials: bool,
    frame_ms: f64,
    fps: f64,
    messages: Vec<(String, bool)>,
    note: Option<String>,
    mesh: String,
    env: String,
    actions: Vec<Action>,
}

fn mode_line(s: &Settings, own_materials: bool) -> String {
    let blend = if own_materials {
        "each object's own blend".to_string()
    } else {
        format!("{}{}", s.blend, if s.fresnel { ", Fresnel" } else { "" })
    };
    format!(
        "{} mapping, per {}, {}{}",
        s.mapping,
        if s.per_vertex { "vertex" } else { "pixel" },
        blend,
        if s.mapping == Mapping::Sphere && s.freeze {
            ", sphere map frozen"
        } else {
            ""
        }
    )
}

fn panel(ctx: &egui::Context, u: &mut UiState) {
    let status = format!(
        "{}\n{:.1} ms a frame, {:.0} fps",
        mode_line(&u.settings, u.own_materials),
        u.frame_ms,
        u.fps
    );
    if u.settings.panel == Panel::Off {
        return;
    }
    if u.settings.panel == Panel::Status {
        egui::Area::new(egui::Id::unique("mirrorball status"))
            .fixed_pos(egui::pos2(8.0, 8.0))
            .show(ctx, |ui| {
                ui.label(
                    egui::RichText::new(status)
                        .color(egui::Color32::WHITE)
                        .monospace(),
                );
                messages(ui, &u.messages);
            });
        return;
    }
    egui::Window::new("mirrorball")
        .default_pos(egui::pos2(8.0, 8.0))
        .resizable(false)
        .show(ctx, |ui| {
            ui.label(egui::RichText::new(status).monospace());
            if let Some(n) = &u.note {
                ui.label(n);
            }
            let s = &mut u.settings;
            ui.separator();
            ui.horizontal_wrapped(|ui| {
                for (k, m) in MAPPINGS.iter().enumerate() {
                    ui.selectable_value(&mut s.mapping, *m, format!("{} {m}", k + 1));
                }
            });
            ui.horizontal(|ui| {
                ui.checkbox(&mut s.per_vertex, "per vertex (V)");
                ui.checkbox(&mut s.fresnel, "Fresnel (F)");
            });
            ui.checkbox(
                &mut s.freeze,
                "freeze the sphere map (Z): turn the camera to see it go stale",
            );
            ui.horizontal(|ui| {
                ui.label("blend (B)");
                let k = blend_factor(s.blend);
                for b in [
                    Blend::Env,
                    Blend::Add(k),
                    Blend::Mix(k.min(1.0)),
                    Blend::Multiply,
                ] {
                    let name = match b {
                        Blend::Env => "env",
                        Blend::Add(_) => "add",
                        Blend::Mix(_) => "mix",
                        Blend::Multiply => "multiply",
                    };
                    let same = std::mem::discriminant(&b) == std::mem::discriminant(&s.blend);
                    if ui.selectable_label(same, name).clicked() && !same {
                        s.blend = b;
                    }
                }
            });
            if let Blend::Add(k) | Blend::Mix(k) = s.blend {
                let max = if matches!(s.blend, Blend::Add(_)) {
                    2.0
                } else {
                    1.0
                };
                let mut v = k;
                ui.add(egui::Slider::new(&mut v, 0.0..=max).text("factor ([ ])"));
                s.blend = with_factor(s.blend, v);
            }
            ui.add(egui::Slider::new(&mut s.exposure, -8.0..=8.0).text("exposure (+ -)"));
            ui.horizontal(|ui| {
                ui.label("tone curve (T)");
                for t in [Tonemap::None, Tonemap::Reinhard, Tonemap::Aces] {
                    ui.selectable_value(&mut s.tonemap, t, t.name());
                }
            });
            ui.add(
                egui::Slider::new(&mut s.env_yaw, -180.0..=180.0)
                    .text("environment yaw (Left Right)"),
            );
            ui.separator();
            ui.horizontal_wrapped(|ui| {
                ui.label("mesh (M)");
                for m in MESHES {
                    if ui.selectable_label(u.mesh == m, m).clicked() && u.mesh != m {
                        u.actions.push(Action::Load(m.to_string()));
                    }
                }
            });
            ui.horizontal_wrapped(|ui| {
                ui.label("environment (E)");
                for e in ENVS {
                    let name = e.trim_start_matches("builtin:");
                    if ui.selectable_label(u.env == e, name).clicked() && u.env != e {
                        u.actions.push(Action::Load(e.to_string()));
                    }
                }
            });
            ui.label("drop a mesh or an environment map on the window to load it");
            ui.horizontal(|ui| {
                if ui.button("screenshot (S)").clicked() {
                    u.actions.push(Action::Screenshot);
                }
                if ui.button("reset camera (R)").clicked() {
                    u.actions.push(Action::ResetCamera);
                }
                if ui.button("hide panel (H)").clicked() {
                    s.panel = Panel::Status;
                }
                if ui.button("quit (Esc)").clicked() {
                    u.actions.push(Action::Quit);
                }
            });
            messages(ui, &u.messages);
        });
}

fn messages(ui: &mut egui::Ui, messages: &[(String, bool)]) {
    for (m, error) in messages {
        let text = egui::RichText::new(m);
        ui.label(if *error {
            text.color(egui::Color32::from_rgb(255, 110, 90))
        } else {
            text
        });
    }
}

fn key_name(key: &Key) -> Option<String> {
    match key {
        Key::Named(NamedKey::Escape) => Some("escape".into()),
        Key::Named(NamedKey::ArrowLeft) => Some("left".into()),
        Key::Named(NamedKey::ArrowRight) => Some("right".into()),
        Key::Character(c) => Some(c.to_string()),
        _ => None,
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.win.is_some() {
            return;
        }
        if let Err(e) = self.open(event_loop) {
            self.fatal = Some(e);
            event_loop.exit();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let consumed = match self.win.as_mut() {
            Some(win) => win.egui_state.on_window_event(&win.window, &event).consumed,
            None => return,
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                let win = self.win.as_mut().expect("open");
                win.config.width = size.width;
                win.config.height = size.height;
                if size.width > 0 && size.height > 0 {
                    win.surface.configure(&win.gpu.device, &win.config);
                }
            }
            WindowEvent::DroppedFile(path) => {
                let p = path.to_string_lossy().into_owned();
                self.load(&p);
            }
            WindowEvent::ModifiersChanged(m) => self.shift = m.state().shift_key(),
            WindowEvent::KeyboardInput { event, .. }
                if !consumed && event.state == ElementState::Pressed && !event.repeat =>
            {
                if let Some(k) = key_name(&event.logical_key) {
                    self.key(&k, event_loop);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                if state == ElementState::Pressed && !consumed {
                    self.drag = Some((button, self.cursor));
                } else if state == ElementState::Released {
                    self.drag = None;
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((button, from)) = self.drag {
                    let (dx, dy) = ((position.x - from.x) as f32, (position.y - from.y) as f32);
                    let h = self.win.as_ref().map_or(768, |w| w.config.height.max(1)) as f32;
                    if button == MouseButton::Right || (button == MouseButton::Left && self.shift) {
                        let scale = 2.0 * (self.orbit.fov.to_radians() * 0.5).tan() / h;
                        self.orbit.pan(-dx * scale, dy * scale);
                    } else if button == MouseButton::Left {
                        self.orbit.turn(-dx * 0.3, dy * 0.3);
                    }
                    self.drag = Some((button, position));
                }
                self.cursor = position;
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.orbit.distance *= 0.9f32.powf(lines);
            }
            WindowEvent::RedrawRequested => {
                self.step_script(event_loop);
                if let Err(e) = self.frame(event_loop) {
                    let lost = e
                        .downcast_ref::<mirrorball_gpu::GpuError>()
                        .is_some_and(|g| matches!(g, mirrorball_gpu::GpuError::Lost(_)));
                    self.say(format!("{e:#}"), true);
                    if lost {
                        self.fatal = Some(e);
                        event_loop.exit();
                        return;
                    }
                }
                if let Some(n) = self.args.frames {
                    if self.frames >= n && self.script.is_empty() && self.waiting == 0 {
                        if self.args.screenshot.is_some() && self.screenshots == 0 {
                            self.screenshot(None);
                        }
                        event_loop.exit();
                    }
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(win) = &self.win {
            win.window.request_redraw();
        }
    }
}
