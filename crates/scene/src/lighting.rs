//! The baked image-based lighting of a scene's environment ([`Lighting`]: the prefiltered
//! chain, the irradiance cube, SH9), made when a renderer first asks for it and shared by
//! every copy of the scene. It is kept with the key of what it was made from (the
//! environment's texels, its orientation, the sizes), so a copy given another environment
//! bakes its own. With a cache folder the lighting is also kept on disk under that key
//! (`mirrorball_io::encode_lighting`) and read back by the next run instead of baked again; a
//! cache file that cannot be read, is damaged or of another key is baked over.

use crate::{RenderScene, SceneError};
use mirrorball_core::ibl::{Lighting, LightingOptions};
use mirrorball_core::Environment;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Where a scene's lighting comes from, and the lighting once made.
#[derive(Default)]
pub(crate) struct LightingCell {
    /// The environment as named, for messages.
    pub spec: String,
    /// The sizes of the maps baked.
    pub opts: LightingOptions,
    /// The folder of the lighting cache, if any.
    pub cache: Option<PathBuf>,
    /// A prefiltered chain to read instead of baking one.
    pub file: Option<PathBuf>,
    baked: Mutex<Option<(u64, Arc<Lighting>)>>,
}

impl LightingCell {
    pub(crate) fn new(
        spec: String,
        opts: LightingOptions,
        cache: Option<PathBuf>,
        file: Option<PathBuf>,
    ) -> Arc<LightingCell> {
        Arc::new(LightingCell {
            spec,
            opts,
            cache,
            file,
            baked: Mutex::new(None),
        })
    }
}

/// The levels of `tex` (read from `context`), a chain made by `mirrorball prefilter` on the
/// linear schedule the renderers read: refused when it is not a cube map, has no
/// `mirrorball.prefilter` key or was made on another schedule.
pub(crate) fn chain_levels(
    tex: &mirrorball_io::ktx2::Texture,
    context: &str,
) -> Result<Vec<mirrorball_core::EnvMap>, SceneError> {
    let invalid = |message: String| SceneError::Invalid {
        context: context.to_string(),
        message,
    };
    let Some(chain) = tex.to_cube() else {
        return Err(invalid("not a cube map".into()));
    };
    match tex.text("mirrorball.prefilter") {
        None => {
            return Err(invalid(
                "has no mirrorball.prefilter key: the roughness of its levels is not known \
                 (make it with mirrorball prefilter)"
                    .into(),
            ))
        }
        Some(t) if !t.contains("\"schedule\":\"linear\"") => {
            return Err(invalid(
                "was prefiltered on another schedule than the linear one the renderers read \
                 (mirrorball prefilter --schedule linear)"
                    .into(),
            ))
        }
        Some(_) => {}
    }
    chain
        .levels()
        .iter()
        .map(|l| mirrorball_core::EnvMap::new(mirrorball_core::Projection::Cube, l.clone()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| invalid(e.to_string()))
}

/// The largest cache file read: 4 GiB.
const MAX_CACHE_BYTES: u64 = 1 << 32;

/// The lighting of `key` in the cache file `path`, if it is there and sound.
fn read_cached(path: &Path, key: u64) -> Option<Lighting> {
    let meta = std::fs::metadata(path).ok()?;
    if !meta.is_file() || meta.len() > MAX_CACHE_BYTES {
        return None;
    }
    mirrorball_core::memory::reserve("the cached lighting", meta.len()).ok()?;
    let bytes = std::fs::read(path).ok()?;
    mirrorball_io::decode_lighting(&bytes, key, path).ok()
}

/// Keeps `lighting` in the cache file `path` (a temporary file renamed into place; a cache that
/// cannot be written is left as it is).
fn write_cached(path: &Path, lighting: &Lighting, key: u64) {
    let Some(dir) = path.parent() else { return };
    if std::fs::create_dir_all(dir).is_err() {
        return;
    }
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    let bytes = mirrorball_io::encode_lighting(lighting, key);
    if std::fs::write(&tmp, bytes).is_ok() && std::fs::rename(&tmp, path).is_ok() {
        return;
    }
    let _ = std::fs::remove_file(&tmp);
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
        self.lighting_in(&self.environment, progress)
    }

    /// [`RenderScene::lighting`] of the scene's materials in another placing of its
    /// environment (a viewer turning it), kept under that placing's key.
    pub fn lighting_in(
        &self,
        env: &Environment,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Arc<Lighting>, SceneError> {
        let cell = &self.lighting;
        let key = self.lighting_key_in(env);
        let mut baked = cell.baked.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((k, l)) = baked.as_ref() {
            if *k == key {
                return Ok(l.clone());
            }
        }
        if let Some(chain) = &cell.file {
            let l = Arc::new(self.lighting_from_file(chain, env)?);
            *baked = Some((key, l.clone()));
            return Ok(l);
        }
        let file = cell
            .cache
            .as_ref()
            .map(|dir| dir.join(format!("lighting-{key:016x}.bin")));
        if let Some(l) = file.as_deref().and_then(|f| read_cached(f, key)) {
            let l = Arc::new(l);
            *baked = Some((key, l.clone()));
            return Ok(l);
        }
        let exact = self.exact_roughness();
        let made = Lighting::bake(env.map(), env.orientation(), &cell.opts, &exact, progress)
            .map_err(|source| SceneError::Lighting {
                spec: cell.spec.clone(),
                source,
            })?;
        if let Some(f) = &file {
            write_cached(f, &made, key);
        }
        let made = Arc::new(made);
        *baked = Some((key, made.clone()));
        Ok(made)
    }

    /// The chain of `path` (made by `mirrorball prefilter` on the linear schedule), with the
    /// irradiance cube and SH9 made from the environment.
    fn lighting_from_file(&self, path: &Path, env: &Environment) -> Result<Lighting, SceneError> {
        let tex = mirrorball_io::read_ktx2(path, mirrorball_core::DEFAULT_MAX_TEXELS)?;
        let levels = chain_levels(&tex, &path.display().to_string())?;
        let o = env.orientation();
        let size = self.lighting.opts.irradiance_size;
        let irradiance =
            mirrorball_core::ibl::irradiance(env.map(), size, &o, &|_| {}).map_err(|source| {
                SceneError::Lighting {
                    spec: self.lighting.spec.clone(),
                    source,
                }
            })?;
        let sh = mirrorball_core::ibl::sh(env.map(), &o);
        Ok(Lighting::from_parts(levels, irradiance, sh))
    }

    /// The lighting of each of the scene's local probes from its cube map (`cubes`, in the
    /// order of [`RenderScene::probes`], world space), or from the chain its file holds
    /// (`chains`, [`LocalProbe::read_file`](crate::LocalProbe::read_file)): a baked chain is
    /// on the linear schedule at the smaller of the scene's chain size and the probe's face
    /// (no level of a material's own roughness: every renderer reads the chain's two levels
    /// about it); the irradiance cube and SH9 come from the cube map. The `pbr` objects
    /// inside a probe's influence read it as they read the environment's
    /// [`RenderScene::lighting`]. Empty when no object uses the material model.
    pub fn probe_lighting(
        &self,
        cubes: &[mirrorball_core::EnvMap],
        chains: Vec<Option<Vec<mirrorball_core::EnvMap>>>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<Arc<Lighting>>, SceneError> {
        if !self.uses_pbr() {
            return Ok(Vec::new());
        }
        let o = mirrorball_core::Orientation::default();
        let wrap = |name: &str| {
            let spec = format!("seen by the local probe {name}");
            move |source| SceneError::Lighting { spec, source }
        };
        self.probes
            .iter()
            .zip(cubes)
            .zip(chains.into_iter().chain(std::iter::repeat(None)))
            .map(|((probe, cube), chain)| {
                let lighting = match chain {
                    Some(levels) => {
                        let size = self.lighting.opts.irradiance_size;
                        let irradiance = mirrorball_core::ibl::irradiance(cube, size, &o, &|_| {})
                            .map_err(wrap(&probe.name))?;
                        let sh = mirrorball_core::ibl::sh(cube, &o);
                        Lighting::from_parts(levels, irradiance, sh)
                    }
                    None => {
                        let opts = LightingOptions {
                            size: self.lighting.opts.size.min(cube.face_size(0).0),
                            ..self.lighting.opts
                        };
                        Lighting::bake(cube, o, &opts, &[], progress).map_err(wrap(&probe.name))?
                    }
                };
                Ok(Arc::new(lighting))
            })
            .collect()
    }

    /// What the lighting is made from: the environment's texels and orientation, the sizes.
    pub fn lighting_key(&self) -> u64 {
        self.lighting_key_in(&self.environment)
    }

    fn lighting_key_in(&self, env: &Environment) -> u64 {
        let mut h = mirrorball_core::Hasher64::new(env.content_hash());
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
