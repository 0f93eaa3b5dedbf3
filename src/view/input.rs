//! What the viewer is told to do: keys by name (from the keyboard or a script), settings by
//! name (`set` in scripts), the script runner, and the blend and tone-curve steps they take.

use super::script::Command;
use super::{App, Panel, ENVS, MAPPINGS, MESHES};
use anyhow::{Context, Result};
use mirrorball_io::Tonemap;
use mirrorball_scene::Blend;
use mirrorball_scene::Mapping;
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{Key, NamedKey};

/// The factor of an add or mix blend (1 for the others).
pub(super) fn blend_factor(b: Blend) -> f32 {
    match b {
        Blend::Add(k) | Blend::Mix(k) => k,
        _ => 1.0,
    }
}

/// The blend with a new factor: at least 0 for add, 0 to 1 for mix; the others have none.
pub(super) fn with_factor(b: Blend, k: f32) -> Blend {
    match b {
        Blend::Add(_) => Blend::Add(k.max(0.0)),
        Blend::Mix(_) => Blend::Mix(k.clamp(0.0, 1.0)),
        b => b,
    }
}

/// env, add:0.4 (`color + env*0.4`), mix:0.8 (`mix(base, cube, 0.8)`), multiply (the lecture's
/// two shaders' factors), then the material model.
fn next_blend(b: Blend) -> Blend {
    match b {
        Blend::Env => Blend::Add(0.4),
        Blend::Add(_) => Blend::Mix(0.8),
        Blend::Mix(_) => Blend::Multiply,
        Blend::Multiply => Blend::Pbr,
        Blend::Pbr => Blend::Env,
    }
}

/// none, reinhard, aces, and round again.
fn next_tonemap(t: Tonemap) -> Tonemap {
    match t {
        Tonemap::None => Tonemap::Reinhard,
        Tonemap::Reinhard => Tonemap::Aces,
        Tonemap::Aces => Tonemap::None,
    }
}

/// The name `App::key` knows a pressed key by, if it is one of the viewer's.
pub(super) fn key_name(key: &Key) -> Option<String> {
    match key {
        Key::Named(NamedKey::Escape) => Some("escape".into()),
        Key::Named(NamedKey::ArrowLeft) => Some("left".into()),
        Key::Named(NamedKey::ArrowRight) => Some("right".into()),
        Key::Character(c) => Some(c.to_string()),
        _ => None,
    }
}

impl App {
    /// A key by name, as the keyboard or a script presses it.
    pub(super) fn key(&mut self, name: &str, event_loop: &ActiveEventLoop) {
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
            "j" | "k" => {
                let d = if lower == "j" { -0.05 } else { 0.05 };
                s.roughness = ((s.roughness + d) * 100.0).round().clamp(0.0, 100.0) / 100.0;
                self.user_materials();
            }
            "u" | "i" => {
                let d = if lower == "u" { -0.1 } else { 0.1 };
                s.metallic = ((s.metallic + d) * 10.0).round().clamp(0.0, 10.0) / 10.0;
                self.user_materials();
            }
            "l" => {
                s.background_blur = match s.background_blur {
                    None => Some(0.25),
                    Some(b) if b < 0.5 => Some(0.5),
                    Some(b) if b < 1.0 => Some(1.0),
                    Some(_) => None,
                };
                self.dirty_lighting = true;
            }
            "z" => s.freeze = !s.freeze,
            "p" => {
                s.parallax = !s.parallax;
                self.dirty_probes = true;
            }
            "w" => s.wireframes = !s.wireframes,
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

    /// A setting by name, as a script's `set` gives it.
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
            "roughness" | "metallic" => {
                let v: f32 = value
                    .parse()
                    .with_context(|| format!("{name}: not a number"))?;
                anyhow::ensure!((0.0..=1.0).contains(&v), "{name} is from 0 to 1");
                if name == "roughness" {
                    s.roughness = v;
                } else {
                    s.metallic = v;
                }
                self.user_materials();
            }
            "background-blur" => {
                s.background_blur = if value == "off" {
                    None
                } else {
                    let v: f32 = value.parse().context("background-blur: off or 0 to 1")?;
                    anyhow::ensure!((0.0..=1.0).contains(&v), "background-blur is from 0 to 1");
                    Some(v)
                };
                self.dirty_lighting = true;
            }
            "freeze" => s.freeze = on(value)?,
            "parallax" => {
                s.parallax = on(value)?;
                self.dirty_probes = true;
            }
            "wireframes" => s.wireframes = on(value)?,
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

    /// Runs script commands until one needs a frame drawn.
    pub(super) fn step_script(&mut self, event_loop: &ActiveEventLoop) {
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
}
