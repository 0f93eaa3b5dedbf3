//! Drawing one frame into the window: the surface's next texture, the scene, the tone-mapping
//! present pass, the panel, a grab of the window where one was asked for, and the timings;
//! and screenshots of the last frame drawn.

use super::panel::{panel, UiState};
use super::surface::Acquired;
use super::App;
use anyhow::{Context, Result};
use glam::Vec3;
use mirrorball_gpu::{wgpu, FrameOptions, Gpu, ReadBack, RenderTarget, SphereMap};
use mirrorball_io::{Tonemap, WriteOptions};
use mirrorball_scene::Camera;
use std::path::Path;
use std::time::Instant;
use winit::event_loop::ActiveEventLoop;

fn curve(t: Tonemap) -> mirrorball_gpu::Curve {
    match t {
        Tonemap::None => mirrorball_gpu::Curve::Clamp,
        Tonemap::Reinhard => mirrorball_gpu::Curve::Reinhard,
        Tonemap::Aces => mirrorball_gpu::Curve::Aces,
    }
}

/// The frame being drawn: the surface's texture and the commands recorded for it.
struct Frame {
    texture: wgpu::SurfaceTexture,
    view: wgpu::TextureView,
    encoder: wgpu::CommandEncoder,
}

/// The panel as recorded into a frame: what it changed, the command buffers egui made for its
/// buffers, and its textures' changes (those it frees are freed once the frame is shown).
struct PanelPass {
    ui: UiState,
    extra: Vec<wgpu::CommandBuffer>,
    textures: egui::TexturesDelta,
}

/// A grab of the window: where it goes and its pixels as read back.
type Grabbed = (String, Result<mirrorball_core::Image>);

impl App {
    /// Draws a frame (after making what the settings changed), shows it, and takes what the
    /// panel changed; nothing is drawn while there is no window, it is empty, or the surface
    /// gives no texture.
    pub(super) fn frame(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        self.rebuild()?;
        let started = Instant::now();
        let camera = self.camera();
        let Some(mut frame) = self.acquire()? else {
            return Ok(());
        };
        self.record_scene(&mut frame.encoder, &camera)?;
        self.tone_map(&mut frame);
        let pass = self.record_panel(&mut frame);
        let grab = self.record_grab(&mut frame);
        let grabbed = self.submit(frame, pass.extra, &pass.textures, grab);
        if let Some((path, image)) = grabbed {
            self.write_grab(&path, image);
        }
        self.take_panel(pass.ui, event_loop);
        self.count_frame(started);
        Ok(())
    }

    /// The render target at the window's size (made again when the size changed) and the
    /// surface's next texture, if there is a window to draw into and it gives one.
    fn acquire(&mut self) -> Result<Option<Frame>> {
        let Some(win) = self.win.as_mut() else {
            return Ok(None);
        };
        let (w, h) = win.surface.size();
        if w == 0 || h == 0 {
            return Ok(None);
        }
        if win.target.as_ref().map(|t| t.size()) != Some((w, h)) {
            win.target = Some(RenderTarget::new(&win.gpu, w, h, self.args.msaa)?);
        }
        let texture = match win.surface.acquire(&win.gpu.device)? {
            Acquired::Frame(t) => t,
            Acquired::Skip => return Ok(None),
            Acquired::Remade => {
                self.say("the window's surface was lost and made again", false);
                return Ok(None);
            }
        };
        let encoder = win
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("mirrorball view"),
            });
        let view = texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        Ok(Some(Frame {
            texture,
            view,
            encoder,
        }))
    }

    /// Records the scene into the render target (the GPU renderer's frame: with sphere mapping
    /// the sphere map first where there is none yet, or the view turned and it is not frozen;
    /// with dynamic-cube mapping the dynamic cubes; then the picture).
    fn record_scene(&mut self, encoder: &mut wgpu::CommandEncoder, camera: &Camera) -> Result<()> {
        let win = self.win.as_mut().expect("acquired");
        let s = &self.settings;
        let size = self.args.sphere_size;
        let opts = FrameOptions {
            mapping: s.mapping,
            cube_eye_space: false,
            per_vertex: s.per_vertex,
            sphere: if s.freeze {
                SphereMap::Frozen { size }
            } else {
                SphereMap::PerView { size }
            },
            dynamic_size: self.args.dynamic_size,
            background: None,
        };
        let target = win.target.as_ref().expect("made");
        win.renderer
            .frame(&win.gpu, encoder, target, camera, &opts)?;
        Ok(())
    }

    /// Records the present pass: the render target, exposed and tone mapped, into the window.
    fn tone_map(&mut self, frame: &mut Frame) {
        let win = self.win.as_mut().expect("acquired");
        let target = win.target.as_ref().expect("made");
        win.present.draw(
            &win.gpu,
            &mut frame.encoder,
            target.view(),
            &frame.view,
            self.settings.exposure,
            curve(self.settings.tonemap),
        );
    }

    /// Runs the panel for this frame and records it over the picture.
    fn record_panel(&mut self, frame: &mut Frame) -> PanelPass {
        let input = {
            let win = self.win.as_mut().expect("acquired");
            win.egui_state.take_egui_input(&win.window)
        };
        let mut ui = self.ui_state();
        let win = self.win.as_mut().expect("acquired");
        let full = win.egui.run_pass(input, |ctx| panel(ctx, &mut ui));
        win.egui_state
            .handle_platform_output(&win.window, full.platform_output);
        let prims = win.egui.tessellate(full.shapes, full.pixels_per_point);
        for (id, deltas) in &full.textures_delta.set {
            for delta in deltas {
                win.egui_renderer
                    .update_texture(&win.gpu.device, &win.gpu.queue, *id, delta);
            }
        }
        let (w, h) = win.surface.size();
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: full.pixels_per_point,
        };
        let extra = win.egui_renderer.update_buffers(
            &win.gpu.device,
            &win.gpu.queue,
            &mut frame.encoder,
            &prims,
            &screen,
        );
        {
            let pass = frame
                .encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("mirrorball panel"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &frame.view,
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
        PanelPass {
            ui,
            extra,
            textures: full.textures_delta,
        }
    }

    /// Records the copy of the window's texture for a grab asked for, where the surface can be
    /// read back.
    fn record_grab(&mut self, frame: &mut Frame) -> Option<(String, ReadBack)> {
        let win = self.win.as_mut().expect("acquired");
        match self.grab.take() {
            Some(path) if win.surface.can_read_back() => Some((
                path,
                ReadBack::record(&win.gpu, &mut frame.encoder, &frame.texture.texture, 0, 4),
            )),
            Some(path) => {
                self.say(
                    format!("grab {path}: this window's surface cannot be read back"),
                    true,
                );
                None
            }
            None => None,
        }
    }

    /// Submits the frame, reads the grab back, shows the frame and frees the panel's textures.
    fn submit(
        &mut self,
        frame: Frame,
        extra: Vec<wgpu::CommandBuffer>,
        textures: &egui::TexturesDelta,
        grab: Option<(String, ReadBack)>,
    ) -> Option<Grabbed> {
        let win = self.win.as_mut().expect("acquired");
        let Frame {
            texture, encoder, ..
        } = frame;
        win.gpu
            .queue
            .submit(extra.into_iter().chain([encoder.finish()]));
        let (w, h) = win.surface.size();
        let format = win.surface.format();
        let grabbed = grab.map(|(path, copy)| (path, read_surface(&win.gpu, &copy, w, h, format)));
        win.window.pre_present_notify();
        win.gpu.queue.present(texture);
        for id in &textures.free {
            win.egui_renderer.free_texture(id);
        }
        grabbed
    }

    /// Writes a grab of the window as shown.
    fn write_grab(&mut self, path: &str, image: Result<mirrorball_core::Image>) {
        let (w, h) = self.win.as_ref().expect("acquired").surface.size();
        self.grabs += 1;
        let written = image.and_then(|img| {
            crate::scene_input::check_output(path, &self.content.loaded)?;
            mirrorball_io::write_image(&img, Path::new(path), &WriteOptions::default())?;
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

    /// Counts the frame: its time from recording to present, and the fps from the time between
    /// frames (both smoothed).
    fn count_frame(&mut self, started: Instant) {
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
    }

    /// Writes the last frame (without the panel) as `render` writes its output.
    pub(super) fn screenshot(&mut self, path: Option<String>) {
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
            crate::scene_input::check_output(&path, &self.content.loaded)?;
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
        .map(|v| mirrorball_core::srgb::srgb_to_linear(Vec3::splat(v as f32 / 255.0)).x)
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
