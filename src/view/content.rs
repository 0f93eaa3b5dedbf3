//! What the viewer shows: the scene and environment as loaded (by name, path or drop), and
//! what is made from them on the GPU: the renderer, the maps a mapping needs, the materials.

use super::orbit::Orbit;
use super::{App, MESHES};
use crate::scene_input::{self, SceneArgs};
use anyhow::Result;
use mirrorball_core::{EnvMap, Projection};
use mirrorball_cpu::{Environment, Mapping};
use mirrorball_gpu::{Gpu, SceneRenderer};

/// The scene as loaded, and the maps made from it.
pub(super) struct Content {
    pub(super) scene: SceneArgs,
    pub(super) loaded: scene_input::Loaded,
    /// The environment turned by the viewer's yaw.
    pub(super) environment: Environment,
    pub(super) latlong_ready: bool,
    pub(super) matcap_ready: bool,
    pub(super) matcap_note: Option<String>,
}

/// The scene and the environment's cube map on the GPU (the other maps are made when a mapping
/// needs them).
pub(super) fn make_renderer(
    content: &mut Content,
    cube_size: u32,
    gpu: &Gpu,
) -> Result<SceneRenderer> {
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

impl App {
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
    pub(super) fn user_materials(&mut self) {
        self.materials_set = true;
        self.dirty_materials = true;
    }

    /// Gives the renderer every object's material; a mirror takes the settings' blend and
    /// Fresnel once the user has set them.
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
    pub(super) fn load(&mut self, what: &str) {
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

    /// Makes what the settings and loads changed: the environment turned by its yaw, the
    /// renderer for a new scene or environment, the maps the mapping needs, the materials.
    pub(super) fn rebuild(&mut self) -> Result<()> {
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
}
