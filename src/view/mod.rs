//! `mirrorball view`: the scene in a window, drawn by the GPU renderer each frame, with the
//! camera on an orbit and a panel (egui) for every setting.
//!
//! This module holds the arguments, the settings, the viewer's state and its window's event
//! loop; `content` loads the scene and makes its maps, `orbit` is the camera, `input` the keys,
//! settings by name and scripts (parsed in `script`), `panel` the egui panel, `frame` draws a
//! frame and writes screenshots, and `surface` is the window's wgpu surface.

mod content;
mod frame;
mod input;
mod orbit;
mod overlay;
mod panel;
mod script;
mod surface;

use crate::common::usage;
use crate::scene_input::{self, SceneArgs};
use anyhow::{Context, Result};
use content::{make_renderer, Content};
use mirrorball_gpu::{wgpu, Gpu, Present, RenderTarget, SceneRenderer};
use mirrorball_io::Tonemap;
use mirrorball_scene::Mapping;
use mirrorball_scene::{Blend, Camera};
use orbit::Orbit;
use script::Command;
use std::collections::VecDeque;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;
use surface::WindowSurface;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

const KEYS: &str = "\
Mouse: drag to orbit, wheel to zoom, right button (or shift + drag) to pan.
Keys:
  1 2 3 4 5   mapping: sphere, cube, direct, dynamic cube, matcap
  V           per vertex / per pixel
  B           next blend (env, add, mix, multiply, pbr);  [ ]  blend factor -/+ 0.05
  J K         pbr: roughness -/+ 0.05;  U I  metallic -/+ 0.1
  L           background: the environment, or blurred (roughness 0.25, 0.5, 1)
  F           Fresnel on / off
  Z           sphere map: regenerate per view / frozen (turn the camera to see it go stale)
  P           a scene's local probes ([[probe]]): parallax-corrected / at infinite distance
  W           the local probes' proxies (yellow) and influence boxes (cyan) as wireframes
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
  (set: mapping, per-vertex, blend, fresnel, roughness, metallic, background-blur
   (off or 0 to 1), freeze, parallax, wireframes, exposure, tonemap, env-yaw,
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
    #[arg(long, default_value_t = 4, value_parser = crate::common::parse_msaa)]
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

/// What the panel and the keys change.
#[derive(Clone, Debug)]
struct Settings {
    mapping: Mapping,
    per_vertex: bool,
    blend: Blend,
    fresnel: bool,
    /// The material model's roughness and metalness (with `Blend::Pbr`).
    roughness: f32,
    metallic: f32,
    /// The background blurred at this roughness, or the environment itself.
    background_blur: Option<f32>,
    freeze: bool,
    /// The scene's local probes read with parallax correction.
    parallax: bool,
    /// The local probes' proxies drawn as wireframes.
    wireframes: bool,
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

/// Everything that needs the window.
struct Window3d {
    window: Arc<Window>,
    surface: WindowSurface,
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
    /// The renderer has the lighting of the material model and the background it needs.
    dirty_lighting: bool,
    /// The local probes' parallax setting changed.
    dirty_probes: bool,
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
    let limit = args.scene.max_texels;
    for (what, projection, size) in [
        (
            "the environment's cube map",
            mirrorball_core::Projection::Cube,
            args.cube_size,
        ),
        (
            "a dynamic cube map",
            mirrorball_core::Projection::Cube,
            args.dynamic_size,
        ),
        (
            "the sphere map",
            mirrorball_core::Projection::Sphere,
            args.sphere_size,
        ),
    ] {
        mirrorball_core::check_map_size(what, projection, size, limit)?;
    }
    if let Some(s) = &args.screenshot {
        mirrorball_io::format_from_path(Path::new(s))?;
    }
    let script: VecDeque<Command> = match &args.script {
        Some(p) => script::load(Path::new(p))?.into(),
        None => VecDeque::new(),
    };
    let loaded = scene_input::load(&args.scene, Some(args.size), quiet)?;
    // the panel starts from the first mirror's material (each object keeps its own until the
    // blend or Fresnel is changed)
    let first_mirror = (0..loaded.len() as u32)
        .map(|k| loaded.material(k))
        .find(|m| m.mirror)
        .unwrap_or(loaded.material(0));
    let (blend, fresnel) = (first_mirror.blend, first_mirror.fresnel);
    let settings = Settings {
        mapping: args.mapping,
        per_vertex: args.per_vertex,
        blend,
        fresnel,
        roughness: first_mirror.roughness,
        metallic: first_mirror.metallic,
        background_blur: None,
        freeze: false,
        parallax: true,
        wireframes: false,
        exposure: args.exposure,
        tonemap: args.tonemap,
        env_yaw: 0.0,
        panel: Panel::Full,
    };
    let environment = loaded.environment.clone();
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
            matcap_ready: false,
            matcap_note: None,
            lighting_ready: false,
            probe_maps: Default::default(),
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
        dirty_lighting: true,
        dirty_probes: false,
    };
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
    /// Prints a message on stderr and keeps it for the panel (the last six).
    fn say(&mut self, text: impl Into<String>, error: bool) {
        let text = text.into();
        eprintln!("{}{text}", if error { "mirrorball view: " } else { "" });
        self.messages.push((Instant::now(), text, error));
        if self.messages.len() > 6 {
            self.messages.remove(0);
        }
    }

    fn camera(&self) -> Camera {
        let (w, h) = self
            .win
            .as_ref()
            .map_or(self.args.size, |w| w.surface.size());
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
        let surface = surface::create(&instance, &window)?;
        let gpu = Gpu::for_surface(&instance, &surface)?;
        let surface = WindowSurface::new(instance, window.clone(), surface, &gpu)?;
        let format = surface.format();
        let present = Present::new(&gpu, format);
        let renderer = make_renderer(
            &mut self.content,
            (self.args.cube_size, self.args.scene.max_texels),
            self.settings.parallax,
            &gpu,
        )?;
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
        let (width, height) = surface.size();
        eprintln!(
            "mirrorball view: {} ({:?}), {}x{} {:?}",
            gpu.info.name, gpu.info.backend, width, height, format
        );
        self.win = Some(Window3d {
            window,
            surface,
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
                win.surface.resize(&win.gpu.device, size.width, size.height);
            }
            WindowEvent::DroppedFile(path) => {
                let p = path.to_string_lossy().into_owned();
                self.load(&p);
            }
            WindowEvent::ModifiersChanged(m) => self.shift = m.state().shift_key(),
            WindowEvent::KeyboardInput { event, .. }
                if !consumed && event.state == ElementState::Pressed && !event.repeat =>
            {
                if let Some(k) = input::key_name(&event.logical_key) {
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
                    let h = self.win.as_ref().map_or(768, |w| w.surface.size().1.max(1)) as f32;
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
