//! A scene's local probes (SCENE_FORMAT.md, "Probes"): their cube maps, ray traced from their
//! positions, and their baked lighting; the blended, parallax-corrected lookups of mirrors and
//! of `pbr` objects inside their influence.

use super::{probe, Frame, ProbeSpec};
use crate::{RenderError, RenderOptions};
use glam::Vec3;
use mirrorball_core::ibl::Lighting;
use mirrorball_core::{check_map_size, map_texels, memory, EnvMap, Filter, Projection, SizeError};
use mirrorball_core::{resample, ResampleOptions};
use mirrorball_scene::RenderScene;
use std::sync::Arc;

/// The maps of a scene's local probes, in the order of `RenderScene::probes`.
#[derive(Clone, Debug, Default)]
pub struct LocalProbeMaps {
    /// Each probe's cube map with its mip chain: what mirrors read.
    pub cubes: Vec<EnvMap>,
    /// Each probe's baked lighting (`RenderScene::probe_lighting`): what `pbr` objects read.
    /// Empty when no object of the scene uses the material model.
    pub lighting: Vec<Arc<Lighting>>,
}

/// The maps of the scene's local probes as the renderers read them (`opts.probe_size` a face,
/// `opts.max_depth` bounces, within `opts.max_texels` and the memory limit): each cube map ray
/// traced from its probe's position in the scene without its reflective objects, or read from
/// the probe's file (resampled to that face), with its mip chain, and, when the scene has
/// `pbr` objects, the lighting: the file's chain, or one baked from the cube map. The GPU renderer
/// uploads these (`SceneRenderer::set_local_probes`).
pub fn local_probe_maps(
    scene: &RenderScene,
    opts: &RenderOptions,
) -> Result<LocalProbeMaps, RenderError> {
    if scene.probes.is_empty() {
        return Ok(LocalProbeMaps::default());
    }
    let size = opts.probe_size;
    check_map_size("a local probe", Projection::Cube, size, opts.max_texels)?;
    let one = map_texels(Projection::Cube, size);
    let texels = (one + one / 3).saturating_mul(scene.probes.len() as u64);
    let what = format!("the cube maps of {} local probes", scene.probes.len());
    if texels > opts.max_texels {
        return Err(RenderError::Size(SizeError::TooLarge {
            what,
            size,
            texels,
            limit: opts.max_texels,
        }));
    }
    memory::reserve(&what, memory::texel_bytes(texels, 16))
        .map_err(|e| RenderError::Size(SizeError::Memory(e)))?;
    let matte = scene.without_mirrors();
    let (mut cubes, mut chains) = (Vec::new(), Vec::new());
    for p in &scene.probes {
        let (cube, chain) = match p.read_file(opts.max_texels)? {
            // a file's cube at the probes' face, so that they all have one size
            Some(f) if f.cube.face_size(0).0 == size => (f.cube, f.chain),
            Some(f) => {
                let o = ResampleOptions::default();
                let cube = resample(&f.cube, Projection::Cube, size, &o, &|_| {});
                (cube.with_mips(), f.chain)
            }
            None => {
                let spec = ProbeSpec {
                    at: p.position,
                    projection: Projection::Cube,
                    size,
                    spp: 1,
                    max_depth: opts.max_depth,
                    max_texels: opts.max_texels,
                };
                (probe(&matte, &spec, &|_| {})?.with_mips(), None)
            }
        };
        cubes.push(cube);
        chains.push(chain);
    }
    let lighting = scene.probe_lighting(&cubes, chains, &|_| {})?;
    Ok(LocalProbeMaps { cubes, lighting })
}

impl Frame<'_> {
    /// Calls `f(k, w)` for each local probe `k` whose weight `w` at `p` is positive (the
    /// weights scaled to add up to 1 where they add up to more) and returns the weight left
    /// to the global environment (see mirrorball_scene::local_probe). No allocation.
    fn probe_shares(&self, p: Vec3, mut f: impl FnMut(usize, f32)) -> f32 {
        let probes = &self.scene.probes;
        let sum: f32 = probes.iter().map(|q| q.weight(p)).sum();
        let scale = if sum > 1.0 { 1.0 / sum } else { 1.0 };
        for (k, probe) in probes.iter().enumerate() {
            let w = probe.weight(p) * scale;
            if w > 0.0 {
                f(k, w);
            }
        }
        1.0 - (sum * scale).min(1.0)
    }

    /// The reflection `r` at `p` from the scene's local probes: each probe's cube map read in
    /// the direction of the ray's hit on its proxy, the probes averaged by their weights at
    /// `p`, and `global` (the environment's cube map) in `r` for what their weights leave.
    pub(super) fn local_colour(&self, p: Vec3, r: Vec3, global: &EnvMap) -> Vec3 {
        let mut colour = Vec3::ZERO;
        let rest = self.probe_shares(p, |k, w| {
            let d = self.scene.probes[k].lookup_dir(p, r, self.opts.parallax);
            colour += w * self.local.cubes[k]
                .sample_lod(d.as_dvec3(), Filter::Bilinear, 0.0)
                .truncate();
        });
        if rest > 0.0 {
            colour += rest
                * global
                    .sample_lod(r.as_dvec3(), Filter::Bilinear, 0.0)
                    .truncate();
        }
        colour
    }

    /// The split sum's two integrals at `p` (normal `n`, unit reflection `r`, perceptual
    /// `roughness`; no specular integral unless `specular`) from the local probes' lighting,
    /// blended as [`Frame::local_colour`] blends their cube maps, and `global` for what their
    /// weights leave. The specular lobe is read in the parallax-corrected direction of `r`;
    /// the irradiance in `n` itself, as each probe's irradiance is that of its position.
    pub(super) fn local_lighting(
        &self,
        p: Vec3,
        n: Vec3,
        r: Vec3,
        (roughness, specular): (f32, bool),
        global: &Lighting,
    ) -> (Vec3, Vec3) {
        let diffuse = self.opts.diffuse;
        let (mut spec, mut irr) = (Vec3::ZERO, Vec3::ZERO);
        let rest = self.probe_shares(p, |k, w| {
            let lighting = &self.local.lighting[k];
            if specular {
                let d = self.scene.probes[k].lookup_dir(p, r, self.opts.parallax);
                spec += w * lighting.specular(d, roughness);
            }
            irr += w * lighting.irradiance(n, diffuse);
        });
        if rest > 0.0 {
            if specular {
                spec += rest * global.specular(r, roughness);
            }
            irr += rest * global.irradiance(n, diffuse);
        }
        (spec, irr)
    }
}
