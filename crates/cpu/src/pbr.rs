//! Shading with the material model (`Blend::Pbr`, [`mirrorball_core::ibl::brdf`]).
//!
//! - With a map mapping (cube, sphere, dynamic cube, matcap): the split sum from the scene's
//!   baked lighting, the prefiltered chain at the material's roughness (trilinear between its
//!   levels) times the DFG table's albedo, plus the irradiance (cube or SH9) times the diffuse
//!   colour. Inside local probes (cube mapping), the same from each probe's own lighting, the
//!   chain read in the parallax-corrected direction, blended by the probes' weights.
//! - With direct mapping: the same split sum with both integrals taken from the source map at
//!   each pixel's own direction and roughness ([`Exact`]), no baked map: what is left of the
//!   difference to the cube mapping is the error of baking alone.
//! - With ray tracing: a Monte Carlo path. At each surface the specular lobe (GGX, visible
//!   normals sampled) or the Lambertian one is chosen in proportion to its albedo, the
//!   direction is sampled, and the path goes on to what that direction meets; the
//!   environment is the only light. No split sum, no `n = v = r`.

use super::Frame;
use crate::surface::SurfacePoint;
use glam::Vec3;
use mirrorball_core::ibl::brdf::{
    frame, sample_cosine, sample_vndf, schlick, smith_g1, smith_g2, Pbr, MIRROR_ALPHA,
};
use mirrorball_core::ibl::{Exact, Lighting};
use mirrorball_core::reflect::reflect;
use mirrorball_scene::{Mapping, Material, Ray, RenderScene};
use std::sync::Arc;

use crate::sampler::Rng;
use crate::{RenderError, RenderOptions};

/// Where the split sum's two integrals come from.
pub(super) enum Light {
    /// No object is shaded with the material model.
    None,
    /// The scene's baked lighting.
    Baked(Arc<Lighting>),
    /// The source map itself (direct mapping).
    Exact(Box<Exact>),
    /// Nothing: ray tracing samples the environment.
    Traced,
}

impl Light {
    /// What a render of `scene` with `opts` reads for its `pbr` objects.
    pub(super) fn for_render(
        scene: &RenderScene,
        opts: &RenderOptions,
    ) -> Result<Light, RenderError> {
        if !scene.uses_pbr() {
            return Ok(Light::None);
        }
        Ok(match opts.mapping {
            Mapping::Raytrace => Light::Traced,
            Mapping::Direct => {
                let env = &scene.environment;
                Light::Exact(Box::new(Exact::new(env.map(), env.orientation())?))
            }
            _ => Light::Baked(scene.lighting(&|_| {})?),
        })
    }
}

/// Luminance, for choosing between the lobes.
fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

impl Frame<'_> {
    /// The split sum at a surface point seen along `ray`, `r` the reflection vector.
    pub(super) fn shade_pbr(
        &self,
        ray: &Ray,
        sp: &SurfacePoint,
        r: Vec3,
        material: &Material,
    ) -> Vec3 {
        let p = material.pbr_at(sp.uv);
        let n = sp.normal;
        let nv = n.dot(-ray.dir).max(1e-4);
        let ms = self.opts.multiscatter;
        let r = r.normalize_or_zero();
        let (spec, irr) = match &self.light {
            Light::Baked(l) if !self.local.lighting.is_empty() => {
                self.local_lighting(sp.position, n, r, (p.roughness, p.specular), l)
            }
            Light::Baked(l) => (
                if p.specular {
                    l.specular(r, p.roughness)
                } else {
                    Vec3::ZERO
                },
                l.irradiance(n, self.opts.diffuse),
            ),
            Light::Exact(x) => (
                if p.specular {
                    x.specular(r, p.alpha())
                        .unwrap_or_else(|| self.env.lookup(r).truncate())
                } else {
                    Vec3::ZERO
                },
                x.irradiance(n),
            ),
            Light::None | Light::Traced => unreachable!("a pbr object with no light"),
        };
        p.split_sum(nv, spec, irr, ms)
    }

    /// The next direction of a Monte Carlo path at a `pbr` surface point seen along `ray`, and
    /// the path's weight for it (the BRDF times the cosine over the sampling density), or
    /// `None` where the path ends (a direction under the surface, or no albedo).
    pub(super) fn scatter_pbr(
        &self,
        ray: &Ray,
        sp: &SurfacePoint,
        material: &Material,
        rng: &mut Rng,
    ) -> Option<(Vec3, Vec3)> {
        let p: Pbr = material.pbr_at(sp.uv);
        let n = sp.normal;
        let v = -ray.dir;
        let nv = n.dot(v).max(1e-4);
        let ms = self.opts.multiscatter;
        let al = p.albedos(nv, ms);
        let spec = luminance(al.specular);
        let diffuse_colour = p.diffuse() * al.diffuse_weight;
        let diff = luminance(diffuse_colour);
        if spec + diff <= 0.0 {
            return None;
        }
        let ps = spec / (spec + diff);
        let choose = rng.next_f32();
        let u = rng.next2();
        let (l, w) = if choose < ps {
            let f0 = p.f0();
            let comp = al.compensation;
            let alpha = p.alpha();
            if alpha < MIRROR_ALPHA {
                // a mirror goes on wherever its reflection leads, as the mirror tracer does
                let l = reflect(ray.dir, n);
                return Some((l, schlick(f0, nv) * comp / ps));
            } else {
                let (t, b) = frame(n);
                let local = Vec3::new(v.dot(t), v.dot(b), nv);
                let h = sample_vndf(local, alpha, u);
                let l_local = 2.0 * local.dot(h) * h - local;
                if l_local.z <= 0.0 {
                    return None;
                }
                let a2 = alpha * alpha;
                let g = smith_g2(l_local.z, nv, a2) / smith_g1(nv, a2);
                let l = t * l_local.x + b * l_local.y + n * l_local.z;
                (l, schlick(f0, local.dot(h)) * comp * g / ps)
            }
        } else {
            let (t, b) = frame(n);
            let d = sample_cosine(u);
            (t * d.x + b * d.y + n * d.z, diffuse_colour / (1.0 - ps))
        };
        // a direction into the surface it leaves (shading normals bent from the facet)
        if l.dot(sp.geometric) <= 0.0 {
            return None;
        }
        Some((l.normalize(), w))
    }
}
