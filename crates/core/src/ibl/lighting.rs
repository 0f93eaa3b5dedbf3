//! What a renderer reads to light rough and diffuse surfaces: the baked maps ([`Lighting`]:
//! the prefiltered chain, the irradiance cube, SH9) and the same integrals taken from the
//! source without baking ([`Exact`]).

use super::tree::Tree;
use super::{irradiance, level_face, prefilter_levels, reserve_tree, sh, Cosine, Ggx};
use super::{Sh9, IRRADIANCE_TREE_NODES, TREE_MAX_NODES};
use crate::{EnvMap, Filter, Orientation, Projection, SizeError};
use glam::{DVec3, Vec3};

/// How diffuse light is looked up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Diffuse {
    /// The irradiance cube map, bilinear (the default: within 0.5 % of the exact integral).
    #[default]
    Cube,
    /// The nine spherical-harmonic coefficients (what Filament and three.js read; smooth, but
    /// off by a few percent next to a bright sun).
    Sh,
}

impl Diffuse {
    /// The name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Diffuse::Cube => "cube",
            Diffuse::Sh => "sh",
        }
    }
}

impl std::str::FromStr for Diffuse {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "cube" => Ok(Diffuse::Cube),
            "sh" => Ok(Diffuse::Sh),
            _ => Err(format!(
                "unknown diffuse lookup '{s}' (expected cube or sh)"
            )),
        }
    }
}

/// The sizes of the baked maps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightingOptions {
    /// Face edge of the prefiltered chain's level 0 (default 256). The chain has
    /// `log2(size) + 1` levels on the linear schedule; their faces halve down to
    /// [`MIN_FACE`] and stay there (a cube of 1 x 1 or 2 x 2 faces, bilinear, is far from the
    /// smooth radiance of a rough lobe).
    pub size: u32,
    /// Face edge of the irradiance cube (default 32).
    pub irradiance_size: u32,
}

impl Default for LightingOptions {
    fn default() -> Self {
        LightingOptions {
            size: 256,
            irradiance_size: 32,
        }
    }
}

/// The smallest face of the chain [`Lighting`] bakes.
pub const MIN_FACE: u32 = 16;

/// The baked image-based lighting of an environment, in world space.
#[derive(Clone, Debug)]
pub struct Lighting {
    /// One cube map per level (faces halving down to [`MIN_FACE`]).
    specular: Vec<EnvMap>,
    /// Levels made for one roughness each (of materials that use nothing else), read instead
    /// of the chain at exactly that roughness.
    exact: Vec<(f32, EnvMap)>,
    irradiance: EnvMap,
    sh: Sh9,
}

impl Lighting {
    /// Bakes the maps of `source` turned into the world by `orientation`: the GGX chain on the
    /// linear schedule (level `k` of `n` has roughness `k / (n - 1)`), a level for each of the
    /// perceptual roughnesses `exact` that the chain has no level for ([`exact_face`]), the
    /// irradiance cube and SH9.
    pub fn bake(
        source: &EnvMap,
        orientation: Orientation,
        opts: &LightingOptions,
        exact: &[f32],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Lighting, SizeError> {
        let levels = super::full_chain(opts.size);
        let (lobes, extra) = lobes(opts, exact);
        let cow = std::borrow::Cow::Borrowed(source);
        let (images, _) = prefilter_levels(cow, orientation, &lobes, progress)?;
        let mut maps: Vec<EnvMap> = images
            .into_iter()
            .map(|i| EnvMap::new(Projection::Cube, i).expect("six square faces"))
            .collect();
        let exact = extra
            .into_iter()
            .zip(maps.split_off(levels as usize))
            .collect();
        let irradiance = irradiance(source, opts.irradiance_size, &orientation, progress)?;
        let sh = sh(source, &orientation);
        Ok(Lighting {
            specular: maps,
            exact,
            irradiance,
            sh,
        })
    }

    /// The rows [`Lighting::bake`] reports to its progress callback.
    pub fn bake_rows(opts: &LightingOptions, exact: &[f32]) -> u64 {
        let specular: u64 = lobes(opts, exact).0.iter().map(|l| 6 * l.0 as u64).sum();
        specular + 6 * opts.irradiance_size as u64
    }

    /// Lighting from maps made elsewhere: the levels of a chain on the linear schedule and an
    /// irradiance cube (cube maps in world space) and their SH9.
    pub fn from_parts(specular: Vec<EnvMap>, irradiance: EnvMap, sh: Sh9) -> Lighting {
        Lighting {
            specular,
            exact: Vec::new(),
            irradiance,
            sh,
        }
    }

    /// The same lighting with `exact` as its levels made for one roughness each.
    pub fn with_exact(mut self, exact: Vec<(f32, EnvMap)>) -> Lighting {
        self.exact = exact;
        self
    }

    /// The levels made for one roughness each, `(roughness, map)`.
    pub fn exact_levels(&self) -> &[(f32, EnvMap)] {
        &self.exact
    }

    /// The prefiltered chain, one cube map per roughness (linear schedule).
    pub fn specular_levels(&self) -> &[EnvMap] {
        &self.specular
    }

    /// The irradiance cube.
    pub fn irradiance_map(&self) -> &EnvMap {
        &self.irradiance
    }

    /// The SH9 of the radiance.
    pub fn sh(&self) -> &Sh9 {
        &self.sh
    }

    /// The chain's level for perceptual `roughness` (fractional: the renderer blends the two
    /// levels about it).
    pub fn level_of(&self, roughness: f32) -> f32 {
        let top = (self.specular.len() - 1) as f32;
        (roughness.clamp(0.0, 1.0) * top).min(top)
    }

    /// The prefiltered radiance about world direction `r` at `roughness`: trilinear between the
    /// chain's two levels about it.
    pub fn specular(&self, r: Vec3, roughness: f32) -> Vec3 {
        if let Some((_, map)) = self.exact.iter().find(|(x, _)| *x == roughness) {
            return map.sample(r.as_dvec3(), Filter::Bilinear).truncate();
        }
        let l = self.level_of(roughness);
        let k = (l.floor() as usize).min(self.specular.len() - 1);
        let t = l - k as f32;
        let at = |k: usize| {
            self.specular[k]
                .sample(r.as_dvec3(), Filter::Bilinear)
                .truncate()
        };
        if t <= 0.0 || k + 1 >= self.specular.len() {
            at(k)
        } else {
            at(k).lerp(at(k + 1), t)
        }
    }

    /// The environment blurred as a surface of perceptual `roughness` reflects it, for a
    /// background: a cube map of the chain's face at that roughness (at least [`MIN_FACE`])
    /// holding [`Lighting::specular`] at its texel centres.
    pub fn background(&self, roughness: f32) -> EnvMap {
        let k = self.level_of(roughness).floor() as usize;
        let n = self.specular[k.min(self.specular.len() - 1)].face_size(0).0;
        EnvMap::from_fn(Projection::Cube, n, &|_| {}, |face, i, j, w, h| {
            let c = crate::TexCoord::centre(face, i, j, w, h);
            let d = Projection::Cube.coord_to_dir(c).unwrap_or(DVec3::Z);
            self.specular(d.as_vec3(), roughness).extend(1.0)
        })
    }

    /// The irradiance over pi about the world normal `n`.
    pub fn irradiance(&self, n: Vec3, diffuse: Diffuse) -> Vec3 {
        match diffuse {
            Diffuse::Cube => self
                .irradiance
                .sample(n.as_dvec3(), Filter::Bilinear)
                .truncate(),
            Diffuse::Sh => self
                .sh
                .irradiance_at(n.as_dvec3())
                .max(DVec3::ZERO)
                .as_vec3(),
        }
    }
}

/// What [`Lighting::bake`] prefilters, `(face edge, alpha)` each: the chain's levels, then a
/// level for each roughness of `exact` the chain has no level for (those roughnesses, in
/// order, second).
fn lobes(opts: &LightingOptions, exact: &[f32]) -> (Vec<(u32, f64)>, Vec<f32>) {
    let levels = super::full_chain(opts.size);
    let top = (levels - 1).max(1) as f64;
    let mut lobes: Vec<(u32, f64)> = (0..levels)
        .map(|k| (level_face(opts.size, k, MIN_FACE), (k as f64 / top).powi(2)))
        .collect();
    let extra = exact_levels(exact, levels);
    for &r in &extra {
        lobes.push((exact_face(opts.size, r), (r as f64).powi(2)));
    }
    (lobes, extra)
}

/// The face edge of a level made for perceptual roughness `r`: eight texels across the
/// lobe's width of about `2 alpha` radians (`n = 8 / alpha`, a power of two), within
/// [`MIN_FACE`] and twice the chain's `size` (a sharp lobe read bilinearly from fewer texels
/// misplaces the light of a small bright source by up to a percent).
pub fn exact_face(size: u32, r: f32) -> u32 {
    let alpha = (r * r).max(1e-4);
    let n = ((8.0 / alpha).ceil() as u32).next_power_of_two();
    n.clamp(MIN_FACE, 2 * size.max(MIN_FACE))
}

/// The distinct roughnesses of `exact` in 0..1, in order, that a chain of `levels` levels has
/// no level of its own for.
fn exact_levels(exact: &[f32], levels: u32) -> Vec<f32> {
    let top = (levels - 1) as f32;
    let mut v: Vec<f32> = exact
        .iter()
        .copied()
        .filter(|r| (0.0..=1.0).contains(r))
        .filter(|r| (r * top).fract() != 0.0)
        .collect();
    v.sort_by(f32::total_cmp);
    v.dedup();
    v
}

/// The split sum's two integrals taken from the source at any direction and roughness, with no
/// baked map: the hierarchy [`super::prefilter`] walks, at the source's full resolution (at
/// most [`TREE_MAX_NODES`] nodes).
pub struct Exact {
    specular: Tree,
    irradiance: Tree,
    orientation: Orientation,
}

impl Exact {
    /// The hierarchies of `source` turned into the world by `orientation`.
    pub fn new(source: &EnvMap, orientation: Orientation) -> Result<Exact, SizeError> {
        reserve_tree(source, TREE_MAX_NODES)?;
        let specular = Tree::new(source, TREE_MAX_NODES);
        let irr_nodes = IRRADIANCE_TREE_NODES.min(super::nodes_for(source, 0.25));
        reserve_tree(source, irr_nodes)?;
        let irradiance = Tree::new(source, irr_nodes);
        Ok(Exact {
            specular,
            irradiance,
            orientation,
        })
    }

    /// The GGX-filtered radiance about world direction `r` for `alpha` (n = v = r), or `None`
    /// below [`super::brdf::MIRROR_ALPHA`], where the caller looks the mirror direction up.
    pub fn specular(&self, r: Vec3, alpha: f32) -> Option<Vec3> {
        if alpha < super::brdf::MIRROR_ALPHA {
            return None;
        }
        let s = self.orientation.source_dir(r.as_dvec3()).as_vec3();
        let (sum, weight) = self.specular.integrate(s, &Ggx::new(alpha as f64));
        Some(if weight > 0.0 {
            (sum / weight).as_vec3()
        } else {
            Vec3::ZERO
        })
    }

    /// The irradiance over pi about the world normal `n`.
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        let s = self.orientation.source_dir(n.as_dvec3()).as_vec3();
        self.irradiance.integrate(s, &Cosine).0.as_vec3()
    }
}
