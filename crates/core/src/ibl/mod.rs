//! Image-based lighting: the maps a renderer reads for rough and diffuse surfaces.
//!
//! - [`prefilter`]: a cube map whose level `k` holds the GGX-filtered radiance for the
//!   roughness of the [`Schedule`] (n = v = r, the split-sum assumption); level 0 is the
//!   mirror.
//! - [`irradiance`]: a cube map of the cosine-weighted radiance, `(1 / pi) * integral of
//!   L(l) max(0, n . l) dl`: the radiance a white Lambertian surface facing `n` sends back.
//! - [`sh`]: the nine spherical-harmonic coefficients of the radiance and of that irradiance.
//! - [`dfg_lut`]: the split sum's scale and bias table for GGX with the height-correlated Smith
//!   visibility.
//! - [`Lighting`]: those maps together, as renderers read them; [`Exact`]: the same integrals
//!   from the source itself; [`brdf`]: the material model they light.
//!
//! Every texel of every level is an integral over the whole sphere of the source map (no face
//! of the output sees only its own face of the input, so there are no seams), taken
//! deterministically: a hierarchy of the source's texels ([`tree`]) is walked per output texel
//! and the kernel is expanded to second order over each node it takes whole.

pub mod brdf;
mod lighting;
mod lut;
mod sh;
mod tree;

pub use lighting::{Diffuse, Exact, Lighting, LightingOptions, MIN_FACE};
pub use lut::{dfg_lut, dfg_texel, LutKind};
pub use sh::{sh, Sh9, SH_BASIS, SH_CONSTANTS};

use crate::memory;
use crate::{
    check_map_size, resample, EnvMap, Image, Orientation, Projection, ResampleOptions, SizeError,
    TexCoord,
};
use glam::{Vec3, Vec4};
use std::f64::consts::PI;
use tree::{Tree, Zonal};

/// The most finest nodes of the hierarchy of a source: 2^22 (a 2048 x 2048 lat-long map has
/// one node a texel; a larger map gets nodes of 2 x 2 texels or more, each with the moments of
/// all its texels).
pub const TREE_MAX_NODES: u64 = 1 << 22;

/// The most finest nodes of the irradiance's hierarchy: 2^16 (about 0.7 degrees a node; the
/// cosine is linear in the direction, so a node's mean direction places its light exactly
/// wherever it is taken whole).
pub const IRRADIANCE_TREE_NODES: u64 = 1 << 16;

/// How roughness grows along the mip levels of a prefiltered map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Schedule {
    /// Perceptual roughness `level / (levels - 1)` (glTF-IBL-Sampler, Bevy, glTF Sample Viewer).
    #[default]
    Linear,
    /// Filament's cmgen: roughness `1 - sqrt(1 - level / (levels - 1))`.
    Filament,
}

impl Schedule {
    /// The schedule's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Schedule::Linear => "linear",
            Schedule::Filament => "filament",
        }
    }

    /// The perceptual roughness of `level` of `levels`.
    pub fn roughness(self, level: u32, levels: u32) -> f64 {
        if levels <= 1 {
            return 0.0;
        }
        let t = level as f64 / (levels - 1) as f64;
        match self {
            Schedule::Linear => t,
            Schedule::Filament => 1.0 - (1.0 - t).max(0.0).sqrt(),
        }
    }

    /// The GGX alpha (roughness squared) of `level` of `levels`.
    pub fn alpha(self, level: u32, levels: u32) -> f64 {
        self.roughness(level, levels).powi(2)
    }
}

/// What [`prefilter`] makes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrefilterOptions {
    /// Face edge of level 0 (default 256).
    pub size: u32,
    /// Number of levels (default 9: down to 1 x 1 from 256, `log2(size) + 1`).
    pub levels: u32,
    /// The roughness of each level (default linear).
    pub schedule: Schedule,
    /// How the environment is turned or mirrored in the output (default not at all): each
    /// texel integrates about the source direction of its own, so no resampling is added.
    pub orientation: Orientation,
}

impl Default for PrefilterOptions {
    fn default() -> Self {
        PrefilterOptions {
            size: 256,
            levels: 9,
            schedule: Schedule::Linear,
            orientation: Orientation::default(),
        }
    }
}

/// The levels a full chain from a face of `size` has: `log2(size) + 1`.
pub fn full_chain(size: u32) -> u32 {
    32 - size.max(1).leading_zeros()
}

/// A prefiltered cube map and what was done to make it.
#[derive(Clone, Debug)]
pub struct Prefiltered {
    /// The cube map, one level per roughness.
    pub map: EnvMap,
    /// The GGX alpha of each level.
    pub alphas: Vec<f64>,
    /// Source texels with a negative channel (set to 0 for the integration).
    pub negative: u64,
}

/// The GGX lobe about `n = v = r`, weighted by `n . l`, as a kernel of `x = r . l`:
/// `D(h) x` with `(n . h)^2 = (1 + x) / 2`.
pub(crate) struct Ggx {
    a2: f64,
    scale: f32,
}

impl Ggx {
    pub(crate) fn new(alpha: f64) -> Ggx {
        let alpha = alpha.max(1e-4);
        Ggx {
            a2: alpha * alpha,
            // l turns twice as fast as h: the lobe's width in l is about 2 alpha
            scale: (2.0 * alpha).min(2.0) as f32,
        }
    }
}

impl Zonal for Ggx {
    #[inline]
    fn eval(&self, x: f64) -> (f64, f64, f64) {
        if x <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let a = self.a2 - 1.0;
        let u = 1.0 + a * (1.0 + x) * 0.5;
        let inv = 1.0 / u;
        let d = self.a2 / PI * inv * inv;
        let d1 = -d * a * inv;
        let d2 = 1.5 * d * a * a * inv * inv;
        (d * x, d + x * d1, 2.0 * d1 + x * d2)
    }

    fn scale(&self) -> f32 {
        self.scale
    }

    // the kernel's slope at the horizon, over its peak, is 4 alpha^4 / (1 + alpha^2)^2: below
    // alpha 0.2 (a slope of 0.6 %) the horizon needs no finer nodes than elsewhere
    fn horizon_radius(&self) -> f32 {
        if self.a2 < 0.04 {
            0.5
        } else {
            0.02
        }
    }
}

/// The clamped cosine over pi, the kernel of irradiance.
pub(crate) struct Cosine;

impl Zonal for Cosine {
    #[inline]
    fn eval(&self, x: f64) -> (f64, f64, f64) {
        if x <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        (x / PI, 1.0 / PI, 0.0)
    }

    fn scale(&self) -> f32 {
        2.0
    }
}

/// The finest nodes a tree of `source` needs for kernels no narrower than `angle` radians
/// (at most [`TREE_MAX_NODES`]): texels merged in blocks of the largest power of two whose
/// side stays within a fifth of that angle.
fn nodes_for(source: &EnvMap, angle: f64) -> u64 {
    let p = source.projection();
    let texel = p.centre_texel_angle(source.size());
    let mut block = 1u64;
    while (2 * block) as f64 * texel <= 0.2 * angle && block < 1 << 12 {
        block *= 2;
    }
    let (w, h) = source.face_size(0);
    let faces = if p == Projection::Cube { 6 } else { 1 };
    let nodes = (w as u64).div_ceil(block) * (h as u64).div_ceil(block) * faces;
    nodes.min(TREE_MAX_NODES)
}

/// Checks the memory a tree of `source` with at most `max_nodes` finest nodes takes.
fn reserve_tree(source: &EnvMap, max_nodes: u64) -> Result<(), SizeError> {
    let (w, h) = source.face_size(0);
    let faces = if source.projection() == Projection::Cube {
        6
    } else {
        1
    };
    let nodes = (w as u64 * h as u64 * faces).min(max_nodes);
    memory::reserve(
        "the prefilter's hierarchy of the source",
        tree::tree_bytes(nodes),
    )
    .map_err(SizeError::Memory)
}

/// The face edge below which a level's texels are averaged over sub-texel samples.
pub const AVERAGED_BELOW: u32 = 16;

/// Fills a cube map level of face edge `n` with `f(direction)` at each texel centre, or, on
/// faces smaller than [`AVERAGED_BELOW`], with the solid-angle-weighted average of `f` over
/// `(16 / n)^2` points of each texel (a 1 x 1 face spans 90 degrees; its centre alone would
/// not hold the level's energy).
fn cube_level(n: u32, progress: &(dyn Fn(u64) + Sync), f: impl Fn(Vec3) -> Vec4 + Sync) -> Image {
    let sub = (AVERAGED_BELOW / n).max(1);
    EnvMap::from_fn(Projection::Cube, n, progress, |face, i, j, w, h| {
        if sub == 1 {
            let d = Projection::Cube
                .coord_to_dir(TexCoord::centre(face, i, j, w, h))
                .unwrap_or(glam::DVec3::Z);
            return f(d.as_vec3());
        }
        let (mut sum, mut weight) = (glam::DVec4::ZERO, 0.0);
        for b in 0..sub {
            for a in 0..sub {
                let c = TexCoord::sub(face, i, j, a, b, sub, w, h);
                let d = Projection::Cube.coord_to_dir(c).unwrap_or(glam::DVec3::Z);
                let omega = Projection::Cube.density(c);
                sum += f(d.as_vec3()).as_dvec4() * omega;
                weight += omega;
            }
        }
        (sum / weight).as_vec4()
    })
    .into_base()
}

/// The GGX-prefiltered cube map of `source` (any projection): level `k` has face edge
/// `size >> k` and the alpha of `opts.schedule`; level 0 is `source` resampled (area
/// averaged). `progress` receives rows of output finished (the total is [`prefilter_rows`]).
pub fn prefilter(
    source: &EnvMap,
    opts: &PrefilterOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Prefiltered, SizeError> {
    prefilter_from(std::borrow::Cow::Borrowed(source), opts, progress)
}

/// [`prefilter`] of a source it may keep: its mip levels are built in place for level 0,
/// where [`prefilter`] builds them on a copy (for a large source, the difference between
/// fitting the memory budget and not).
pub fn prefilter_owned(
    source: EnvMap,
    opts: &PrefilterOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Prefiltered, SizeError> {
    prefilter_from(std::borrow::Cow::Owned(source), opts, progress)
}

fn prefilter_from(
    source: std::borrow::Cow<'_, EnvMap>,
    opts: &PrefilterOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Prefiltered, SizeError> {
    let PrefilterOptions {
        size,
        levels,
        schedule,
        orientation,
    } = *opts;
    let levels = levels.clamp(1, full_chain(size));
    let lobes: Vec<(u32, f64)> = (0..levels)
        .map(|k| (level_face(size, k, 1), schedule.alpha(k, levels)))
        .collect();
    let (images, negative) = prefilter_levels(source, orientation, &lobes, progress)?;
    let alphas = lobes.iter().map(|l| l.1).collect();
    let map = EnvMap::with_levels(Projection::Cube, images)
        .unwrap_or_else(|| unreachable!("each level halves the one before"));
    Ok(Prefiltered {
        map,
        alphas,
        negative,
    })
}

/// The face edge of level `k` of a chain from `size` whose faces stop shrinking at
/// `min_face`.
pub(crate) fn level_face(size: u32, k: u32, min_face: u32) -> u32 {
    (size >> k).max(min_face.min(size)).max(1)
}

/// The cube maps (each an image of six faces) of `lobes`, `(face edge, GGX alpha)` each, in
/// world space turned by `orientation`, and the negative texels of the source. A lobe of
/// alpha 0 is the source resampled (area averaged): the mirror.
pub(crate) fn prefilter_levels(
    source: std::borrow::Cow<'_, EnvMap>,
    orientation: Orientation,
    lobes: &[(u32, f64)],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Vec<Image>, u64), SizeError> {
    for &(n, _) in lobes {
        check_map_size("the prefiltered map", Projection::Cube, n, u64::MAX)?;
    }
    // the sharpest lobe is about 2 alpha wide
    let sharpest = lobes
        .iter()
        .map(|l| l.1)
        .filter(|&a| a > 0.0)
        .fold(1.0, f64::min);
    let max_nodes = nodes_for(&source, 2.0 * sharpest);
    reserve_tree(&source, max_nodes)?;
    let tree = Tree::new(&source, max_nodes);
    let mut images: Vec<Option<Image>> = vec![None; lobes.len()];
    let mirror_face = lobes.iter().find(|l| l.1 <= 0.0).map(|l| l.0);
    if let Some(size) = mirror_face {
        // the mirror resamples the source with the mip levels it reads (a third more), built
        // on a copy when the source is borrowed
        let (w, h) = source.face_size(0);
        let faces = if source.projection() == Projection::Cube {
            6
        } else {
            1
        };
        let texels = w as u64 * h as u64 * faces;
        let copy = match &source {
            std::borrow::Cow::Borrowed(_) => memory::texel_bytes(texels, 16),
            std::borrow::Cow::Owned(_) => 0,
        };
        let what = "the source's mip levels for level 0";
        memory::reserve(what, copy + memory::texel_bytes(texels, 16) / 3)
            .map_err(SizeError::Memory)?;
        let mut mirror = source.into_owned();
        let needed =
            crate::mip_levels_needed(&mirror, Projection::Cube, size, crate::Filter::Bilinear);
        mirror.build_mips_to(needed);
        let ro = ResampleOptions {
            orientation,
            ..ResampleOptions::default()
        };
        let base = resample(&mirror, Projection::Cube, size, &ro, progress).into_base();
        for (k, l) in lobes.iter().enumerate() {
            if l.1 <= 0.0 {
                images[k] = Some(base.clone());
            }
        }
    }
    for (k, &(n, alpha)) in lobes.iter().enumerate() {
        if alpha <= 0.0 {
            continue;
        }
        let kernel = Ggx::new(alpha);
        images[k] = Some(cube_level(n, progress, |r| {
            let r = orientation.source_dir(r.as_dvec3()).as_vec3();
            let (sum, weight) = tree.integrate(r, &kernel);
            let v = if weight > 0.0 {
                sum / weight
            } else {
                glam::DVec3::ZERO
            };
            v.as_vec3().extend(1.0)
        }));
    }
    let images = images
        .into_iter()
        .map(|i| i.unwrap_or_else(|| unreachable!("every lobe made")))
        .collect();
    Ok((images, tree.negative))
}

/// The output rows [`prefilter`] reports to its progress callback.
pub fn prefilter_rows(size: u32, levels: u32) -> u64 {
    let levels = levels.clamp(1, full_chain(size));
    (0..levels).map(|k| 6 * level_face(size, k, 1) as u64).sum()
}

/// The irradiance cube map of `source` at face edge `size`, turned by `orientation`:
/// `(1 / pi) * integral of L(l) max(0, n . l) dl` for the direction `n` of each texel.
pub fn irradiance(
    source: &EnvMap,
    size: u32,
    orientation: &Orientation,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<EnvMap, SizeError> {
    check_map_size("the irradiance map", Projection::Cube, size, u64::MAX)?;
    let max_nodes = IRRADIANCE_TREE_NODES.min(nodes_for(source, 0.25));
    reserve_tree(source, max_nodes)?;
    let tree = Tree::new(source, max_nodes);
    let image = cube_level(size, progress, |n| {
        let n = orientation.source_dir(n.as_dvec3()).as_vec3();
        let (sum, _) = tree.integrate(n, &Cosine);
        sum.as_vec3().extend(1.0)
    });
    EnvMap::new(Projection::Cube, image).map_err(|_| SizeError::Zero {
        what: "the irradiance map".into(),
    })
}

/// What [`clamp`] removed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clamped {
    /// Texels with a channel above the limit.
    pub texels: u64,
    /// The share of the map's energy (luminance times solid angle) taken away.
    pub removed: f64,
}

/// Limits every colour channel of `map`'s base level to `limit` (a bright sun made dimmer, for
/// engines that cannot take its range) and says how much of the energy that took away.
pub fn clamp(map: &mut EnvMap, limit: f32) -> Clamped {
    let p = map.projection();
    let faces = if p == Projection::Cube { 6 } else { 1 };
    let (w, h) = map.face_size(0);
    let lum = |c: Vec3| 0.2126 * c.x as f64 + 0.7152 * c.y as f64 + 0.0722 * c.z as f64;
    let (mut before, mut after, mut texels) = (0.0f64, 0.0f64, 0u64);
    let mut base = map.levels()[0].clone();
    for face in 0..faces {
        for j in 0..h {
            for i in 0..w {
                let omega = p.texel_solid_angle(face as u8, i, j, w, h);
                let y = face * h + j;
                let t = base.get(i, y);
                let c = t.truncate();
                let limited = c.min(Vec3::splat(limit));
                before += lum(c.max(Vec3::ZERO)) * omega;
                after += lum(limited.max(Vec3::ZERO)) * omega;
                if limited != c {
                    texels += 1;
                    base.set(i, y, limited.extend(t.w));
                }
            }
        }
    }
    *map = EnvMap::new(p, base).unwrap_or_else(|_| unreachable!("the same shape"));
    Clamped {
        texels,
        removed: if before > 0.0 {
            1.0 - after / before
        } else {
            0.0
        },
    }
}

#[cfg(test)]
mod tests;
