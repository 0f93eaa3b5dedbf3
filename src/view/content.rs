//! What the viewer shows: the scene and environment as loaded (by name, path or drop), and
//! what is made from them on the GPU: the renderer, the maps a mapping needs, the materials.

use super::orbit::Orbit;
use super::{App, MESHES};
use crate::scene_input::{self, SceneArgs};
use anyhow::Result;
use mirrorball_core::Environment;
use mirrorball_gpu::{Gpu, SceneRenderer};
use mirrorball_scene::{Mapping, RenderScene};

/// The scene as loaded, and the maps made from it.
pub(super) struct Content {
    pub(super) scene: SceneArgs,
    pub(super) loaded: RenderScene,
    /// The environment turned by the viewer's yaw.
    pub(super) environment: Environment,
    pub(super) matcap_ready: bool,
    pub(super) matcap_note: Option<String>,
    /// The renderer has the lighting of the material model.
    pub(super) lighting_ready: bool,
    /// The cube maps of the scene's local probes, ray traced when the renderer is made.
    pub(super) probe_maps: mirrorball_cpu::LocalProbeMaps,
}

/// The scene and the environment (turned by the viewer's yaw) on the GPU; the renderer makes
/// the other maps when a mapping needs them.
pub(super) fn make_renderer(
    content: &mut Content,
    (cube_size, max_texels): (u32, u64),
    parallax: bool,
    gpu: &Gpu,
) -> Result<SceneRenderer> {
    let mut r = SceneRenderer::new(gpu, &content.loaded)?;
    r.place_environment(gpu, &content.environment, cube_size, max_texels)?;
    content.matcap_ready = false;
    content.lighting_ready = false;
    // the scene's local probes, ray traced in the environment as the viewer turns it
    content.probe_maps = Default::default();
    if !content.loaded.probes.is_empty() {
        let mut turned = content.loaded.clone();
        turned.environment = content.environment.clone();
        let opts = mirrorball_cpu::RenderOptions {
            max_texels,
            ..Default::default()
        };
        content.probe_maps = mirrorball_cpu::local_probe_maps(&turned, &opts)?;
        r.set_local_probes(
            gpu,
            &content.loaded.probes,
            &content.probe_maps.cubes,
            &content.probe_maps.lighting,
            parallax,
        )?;
    }
    Ok(r)
}

impl App {
    /// With matcap mapping, the matcap image: the environment when it is one, else the
    /// environment's sphere map from the first view.
    fn prepare_maps(&mut self) -> Result<()> {
        let Some(win) = self.win.as_mut() else {
            return Ok(());
        };
        let c = &mut self.content;
        if self.settings.mapping == Mapping::Matcap && !c.matcap_ready {
            let matcap = if c.environment.map().check_matcap().is_ok() {
                c.matcap_note = None;
                c.environment.map().clone()
            } else {
                c.matcap_note = Some(
                    "matcap: the sphere map of the environment from the first view \
                     (drop a square matcap image to use one)"
                        .into(),
                );
                let first = self.home.camera(1, 1).world_from_eye();
                c.environment
                    .sphere_map(glam::Mat3::from_mat4(first), self.args.sphere_size)
            };
            win.renderer.set_matcap(&win.gpu, &matcap)?;
            c.matcap_ready = true;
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
        let scene = &self.content.loaded;
        for k in 0..scene.len() {
            let mut m = scene.material(k as u32).clone();
            if m.mirror && self.materials_set {
                m.blend = self.settings.blend;
                m.fresnel = self.settings.fresnel;
                m.roughness = self.settings.roughness;
                m.metallic = self.settings.metallic;
            }
            win.renderer.set_material(&win.gpu, k, &m);
        }
        self.dirty_materials = false;
        if !self.content.lighting_ready {
            self.dirty_lighting = true;
        }
    }

    /// The lighting of the material model and the blurred background, when the objects or
    /// the background need them and the renderer has not got them: baked for the environment
    /// as the viewer turns it (once per environment and turn: the scene keeps it).
    fn prepare_lighting(&mut self) -> Result<()> {
        let Some(win) = self.win.as_mut() else {
            return Ok(());
        };
        if !self.dirty_lighting {
            return Ok(());
        }
        self.dirty_lighting = false;
        let blur = self.settings.background_blur;
        if !win.renderer.uses_pbr() && blur.is_none() {
            win.renderer.set_background(&win.gpu, None)?;
            return Ok(());
        }
        let c = &self.content;
        let lighting = c.loaded.lighting_in(&c.environment, &|_| {})?;
        if win.renderer.uses_pbr() && !self.content.lighting_ready {
            win.renderer
                .set_lighting(&win.gpu, &lighting, Default::default(), false)?;
            self.content.lighting_ready = true;
        }
        let background = blur.map(|r| lighting.background(r));
        win.renderer.set_background(&win.gpu, background.as_ref())?;
        Ok(())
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
        match scene_input::load(&scene, Some((w, h)), true) {
            Ok(loaded) => {
                let kind = if is_mesh { "mesh" } else { "environment" };
                self.say(format!("loaded the {kind} {what}"), false);
                for w in &loaded.warnings {
                    self.say(w.clone(), false);
                }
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
            self.content.environment = self.content.loaded.environment.reoriented(orientation);
        }
        if self.dirty_scene || self.dirty_env {
            if let Some(win) = self.win.as_mut() {
                win.renderer = make_renderer(
                    &mut self.content,
                    (self.args.cube_size, self.args.scene.max_texels),
                    self.settings.parallax,
                    &win.gpu,
                )?;
                self.dirty_materials = true;
            }
            self.dirty_scene = false;
            self.dirty_env = false;
        }
        if self.dirty_probes {
            self.dirty_probes = false;
            if let Some(win) = self.win.as_mut() {
                let c = &self.content;
                if !c.loaded.probes.is_empty() {
                    let p = self.settings.parallax;
                    win.renderer.set_local_probes(
                        &win.gpu,
                        &c.loaded.probes,
                        &c.probe_maps.cubes,
                        &c.probe_maps.lighting,
                        p,
                    )?;
                }
            }
        }
        self.prepare_maps()?;
        if self.dirty_materials {
            self.apply_materials();
        }
        self.prepare_lighting()?;
        Ok(())
    }
}
