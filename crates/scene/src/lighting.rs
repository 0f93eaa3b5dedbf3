//! The baked image-based lighting of a scene's environment ([`Lighting`]: the prefiltered
//! chain, the irradiance cube, SH9), made when a renderer first asks for it and shared by
//! every copy of the scene. It is kept with the key of what it was made from (the
//! environment's texels, its orientation, the sizes), so a copy given another environment
//! bakes its own.

use crate::{RenderScene, SceneError};
use mirrorball_core::ibl::{Lighting, LightingOptions};
use std::sync::{Arc, Mutex};

/// Where a scene's lighting comes from, and the lighting once made.
#[derive(Default)]
pub(crate) struct LightingCell {
    /// The environment as named, for messages.
    pub spec: String,
    /// The sizes of the maps baked.
    pub opts: LightingOptions,
    baked: Mutex<Option<(u64, Arc<Lighting>)>>,
}

impl LightingCell {
    pub(crate) fn new(spec: String, opts: LightingOptions) -> Arc<LightingCell> {
        Arc::new(LightingCell {
            spec,
            opts,
            baked: Mutex::new(None),
        })
    }
}

impl std::fmt::Debug for LightingCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let baked = self.baked.lock().map(|b| b.is_some()).unwrap_or(false);
        f.debug_struct("LightingCell")
            .field("spec", &self.spec)
            .field("opts", &self.opts)
            .field("baked", &baked)
            .finish()
    }
}

impl RenderScene {
    /// Whether any object is shaded with the material model (`Blend::Pbr`).
    pub fn uses_pbr(&self) -> bool {
        (0..self.len() as u32).any(|k| self.material(k).blend == crate::Blend::Pbr)
    }

    /// The environment's baked lighting in world space, made on the first call (`progress`
    /// receives its rows) and kept for the scene and its copies.
    pub fn lighting(&self, progress: &(dyn Fn(u64) + Sync)) -> Result<Arc<Lighting>, SceneError> {
        let cell = &self.lighting;
        let key = self.lighting_key();
        let mut baked = cell.baked.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((k, l)) = baked.as_ref() {
            if *k == key {
                return Ok(l.clone());
            }
        }
        let env = &self.environment;
        let exact = self.exact_roughness();
        let made = Lighting::bake(env.map(), env.orientation(), &cell.opts, &exact, progress)
            .map_err(|source| SceneError::Lighting {
                spec: cell.spec.clone(),
                source,
            })?;
        let made = Arc::new(made);
        *baked = Some((key, made.clone()));
        Ok(made)
    }

    /// What the lighting is made from: the environment's texels and orientation, the sizes.
    pub fn lighting_key(&self) -> u64 {
        let env = &self.environment;
        let mut h = mirrorball_core::Hasher64::new(env.map().content_hash());
        let o = env.orientation();
        for v in o.rotation.to_cols_array() {
            h.word(v.to_bits());
        }
        h.word(o.mirror_x as u64);
        h.word(self.lighting.opts.size as u64);
        h.word(self.lighting.opts.irradiance_size as u64);
        for r in self.exact_roughness() {
            h.word(r.to_bits() as u64);
        }
        h.finish()
    }

    /// The roughnesses the lighting gets a level of its own for: those of the `pbr` objects
    /// with a specular layer and no roughness texture (the split sum then reads the lobe of
    /// exactly their roughness, not a blend of the chain's two levels about it).
    pub fn exact_roughness(&self) -> Vec<f32> {
        let mut v: Vec<f32> = (0..self.len() as u32)
            .map(|k| self.material(k))
            .filter(|m| m.blend == crate::Blend::Pbr && m.mirror)
            .filter(|m| m.metallic_roughness_texture.is_none())
            .map(|m| m.roughness)
            .collect();
        v.sort_by(f32::total_cmp);
        v.dedup();
        v
    }

    /// The rows [`RenderScene::lighting`] reports while baking (0 once baked).
    pub fn lighting_rows(&self) -> u64 {
        let cell = &self.lighting;
        let key = self.lighting_key();
        let done = cell
            .baked
            .lock()
            .map(|b| matches!(b.as_ref(), Some((k, _)) if *k == key));
        if done.unwrap_or(false) {
            return 0;
        }
        Lighting::bake_rows(&cell.opts, &self.exact_roughness())
    }
}
