//! The panel drawn over the picture (egui): every setting, or the status line alone, and the
//! messages; what it is shown of the viewer each frame and what it changes.

use super::input::{blend_factor, with_factor};
use super::{App, Panel, Settings, ENVS, MAPPINGS, MESHES};
use mirrorball_io::Tonemap;
use mirrorball_scene::Blend;
use mirrorball_scene::Mapping;
use winit::event_loop::ActiveEventLoop;

/// What the panel asks for besides settings.
enum Action {
    Load(String),
    Screenshot,
    ResetCamera,
    Quit,
}

/// What the panel shows and changes in one frame.
pub(super) struct UiState {
    settings: Settings,
    own_materials: bool,
    frame_ms: f64,
    fps: f64,
    messages: Vec<(String, bool)>,
    note: Option<String>,
    mesh: String,
    env: String,
    actions: Vec<Action>,
    /// The view's camera and the proxies' wireframes (empty unless shown).
    camera: mirrorball_scene::Camera,
    wires: Vec<super::overlay::Segment>,
}

fn mode_line(s: &Settings, own_materials: bool) -> String {
    let blend = if own_materials {
        "each object's own blend".to_string()
    } else if s.blend == Blend::Pbr {
        format!(
            "pbr, roughness {:.2}, metallic {:.1}",
            s.roughness, s.metallic
        )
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

/// Draws the panel as `u.settings.panel` asks: the whole window, the status line, or nothing.
pub(super) fn panel(ctx: &egui::Context, u: &mut UiState) {
    super::overlay::paint(ctx, &u.camera, &u.wires);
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
            ui.separator();
            drawing(ui, &mut u.settings);
            ui.separator();
            scene(ui, u);
            messages(ui, &u.messages);
        });
}

/// The panel's settings of the drawing: mapping, per vertex, Fresnel, freeze, blend,
/// exposure, tone curve and the environment's yaw.
fn drawing(ui: &mut egui::Ui, s: &mut Settings) {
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
        ui.checkbox(&mut s.parallax, "parallax-corrected local probes (P)");
        ui.checkbox(&mut s.wireframes, "their proxies (W)");
    });
    ui.horizontal(|ui| {
        ui.label("blend (B)");
        let k = blend_factor(s.blend);
        for b in [
            Blend::Env,
            Blend::Add(k),
            Blend::Mix(k.min(1.0)),
            Blend::Multiply,
            Blend::Pbr,
        ] {
            let name = match b {
                Blend::Env => "env",
                Blend::Add(_) => "add",
                Blend::Mix(_) => "mix",
                Blend::Multiply => "multiply",
                Blend::Pbr => "pbr",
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
    if s.blend == Blend::Pbr {
        ui.add(egui::Slider::new(&mut s.roughness, 0.0..=1.0).text("roughness (J K)"));
        ui.add(egui::Slider::new(&mut s.metallic, 0.0..=1.0).text("metallic (U I)"));
    }
    ui.horizontal(|ui| {
        let mut blurred = s.background_blur.is_some();
        ui.checkbox(&mut blurred, "blurred background (L)");
        let mut r = s.background_blur.unwrap_or(0.5);
        if blurred {
            ui.add(egui::Slider::new(&mut r, 0.0..=1.0).text("at roughness"));
        }
        s.background_blur = blurred.then_some(r);
    });
    ui.add(egui::Slider::new(&mut s.exposure, -8.0..=8.0).text("exposure (+ -)"));
    ui.horizontal(|ui| {
        ui.label("tone curve (T)");
        for t in [Tonemap::None, Tonemap::Reinhard, Tonemap::Aces] {
            ui.selectable_value(&mut s.tonemap, t, t.name());
        }
    });
    ui.add(egui::Slider::new(&mut s.env_yaw, -180.0..=180.0).text("environment yaw (Left Right)"));
}

/// The panel's mesh and environment choices and its buttons.
fn scene(ui: &mut egui::Ui, u: &mut UiState) {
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
            u.settings.panel = Panel::Status;
        }
        if ui.button("quit (Esc)").clicked() {
            u.actions.push(Action::Quit);
        }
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

impl App {
    /// What the panel shows this frame: the settings, the timings, the recent messages (errors
    /// until the end) and the mesh and environment loaded.
    pub(super) fn ui_state(&self) -> UiState {
        let scene = &self.content.loaded;
        let mirrors: Vec<_> = (0..scene.len() as u32)
            .map(|k| scene.material(k))
            .filter(|m| m.mirror)
            .map(|m| (m.blend, m.fresnel))
            .collect();
        let own_materials = !self.materials_set && mirrors.windows(2).any(|w| w[0] != w[1]);
        UiState {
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
                .filter(|_| self.settings.mapping == Mapping::Matcap),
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
            camera: self.camera(),
            wires: if self.settings.wireframes {
                super::overlay::segments(&self.content.loaded.probes)
            } else {
                Vec::new()
            },
        }
    }

    /// Takes what the panel changed and asked for; the changes take effect next frame.
    pub(super) fn take_panel(&mut self, u: UiState, event_loop: &ActiveEventLoop) {
        let changed = u.settings;
        let before = &self.settings;
        if changed.blend != before.blend
            || changed.fresnel != before.fresnel
            || changed.roughness != before.roughness
            || changed.metallic != before.metallic
        {
            self.user_materials();
        }
        if changed.background_blur != self.settings.background_blur {
            self.dirty_lighting = true;
        }
        if changed.parallax != self.settings.parallax {
            self.dirty_probes = true;
        }
        if changed.env_yaw != self.settings.env_yaw {
            self.dirty_env = true;
        }
        self.settings = changed;
        for a in u.actions {
            match a {
                Action::Load(x) => self.load(&x),
                Action::Screenshot => self.screenshot(None),
                Action::ResetCamera => self.orbit = self.home,
                Action::Quit => event_loop.exit(),
            }
        }
    }
}
