//! What a render does: the mapping, sampling and background.

use glam::Vec3;
use mirrorball_core::ibl::Diffuse;
use mirrorball_core::DEFAULT_MAX_TEXELS;
use mirrorball_scene::{Camera, Mapping};
use std::str::FromStr;

/// The most reflection bounces a ray may take (the tracer follows a path iteratively; each
/// bounce keeps 16 bytes of the path, on the stack, to shade on the way back).
pub const MAX_DEPTH: u32 = 256;

/// What primary rays that miss every object see.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Background {
    /// The environment itself through the same camera (a skybox; the default).
    #[default]
    Env,
    /// A constant linear colour.
    Color(Vec3),
    /// The environment blurred as a surface of this perceptual roughness reflects it (the
    /// scene's baked lighting, `Lighting::background`), as engines show a sky behind rough
    /// objects.
    Blur(f32),
}

impl FromStr for Background {
    type Err = String;
    /// `env`, `blur:R` (R from 0 to 1), or a linear colour `r,g,b`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "env" {
            return Ok(Background::Env);
        }
        if let Some(r) = s.strip_prefix("blur:") {
            return match r.trim().parse::<f32>() {
                Ok(v) if (0.0..=1.0).contains(&v) => Ok(Background::Blur(v)),
                _ => Err(format!(
                    "background '{s}': the roughness of blur:R is from 0 to 1"
                )),
            };
        }
        let v: Vec<f32> = s
            .split(',')
            .map(|p| p.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("background '{s}': expected env, blur:R or r,g,b"))?;
        match v[..] {
            [r, g, b] if v.iter().all(|x| x.is_finite()) => {
                Ok(Background::Color(Vec3::new(r, g, b)))
            }
            _ => Err(format!("background '{s}': expected env, blur:R or r,g,b")),
        }
    }
}

/// Options of a render. The defaults give a per-pixel direct-mapped image at 1 sample per
/// pixel.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// The lookup (default [`Mapping::Direct`]).
    pub mapping: Mapping,
    /// Reflection vectors (and sphere-map coordinates) computed at the vertices and
    /// interpolated across each triangle, as the lecture's vertex shaders do (default off:
    /// per pixel).
    pub per_vertex: bool,
    /// Samples per pixel (default 1: each pixel's exact centre). More samples are stratified
    /// and seeded from the pixel, the sample index and `seed`.
    pub spp: u32,
    /// Seed of the sample pattern (default 0).
    pub seed: u64,
    /// Every sample through the pixel's centre (default off): more samples then average
    /// Monte Carlo paths alone, with no antialiasing, to compare with a render of one sample.
    pub centred: bool,
    /// What misses see (default the environment).
    pub background: Background,
    /// Edge of the sphere map made when the environment is not one (default 512).
    pub sphere_size: u32,
    /// Face edge of the cube map made when the environment is not one (default 512).
    pub cube_size: u32,
    /// With [`Mapping::Cube`] and [`Mapping::DynamicCube`]: compute the reflection in eye
    /// space and turn it to world space, as the lecture's first cube-mapping shader does
    /// (default off: in world space; the two agree up to rounding).
    pub cube_eye_space: bool,
    /// Trilinear cube lookups with the level chosen from the reflected ray's footprint
    /// (default off: bilinear).
    pub trilinear: bool,
    /// Make the sphere map for this camera instead of the rendering one: reusing a sphere
    /// map from another view shows the view dependence of sphere mapping.
    pub sphere_from_view: Option<Camera>,
    /// Reflection bounces of [`Mapping::Raytrace`] and of probes (default 8, at most
    /// [`MAX_DEPTH`]).
    pub max_depth: u32,
    /// The most texels a map made for the render (cube map, sphere map, probes) may have
    /// (default [`DEFAULT_MAX_TEXELS`]).
    pub max_texels: u64,
    /// With [`Mapping::Cube`], give every object its own cube map ray traced from the centre
    /// of its bounds with the object left out (default off: one cube map of the environment).
    pub probe_at_centre: bool,
    /// With [`Mapping::Cube`] and a scene's local probes: read each probe's cube map in the
    /// direction of the reflection ray's hit on the probe's proxy (default on; off: in the
    /// reflection's direction, as for a probe at infinite distance).
    pub parallax: bool,
    /// Face edge of the local probes' cube maps (default 256).
    pub probe_size: u32,
    /// How `pbr` objects read diffuse light with a map mapping (default the irradiance cube).
    pub diffuse: Diffuse,
    /// Add the multiple-scattering energy of rough specular surfaces to `pbr` objects on every
    /// mapping (default off: single scattering, as the glTF specification's BRDF).
    pub multiscatter: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            mapping: Mapping::Direct,
            per_vertex: false,
            spp: 1,
            seed: 0,
            centred: false,
            background: Background::Env,
            sphere_size: 512,
            cube_size: 512,
            cube_eye_space: false,
            trilinear: false,
            sphere_from_view: None,
            max_depth: 8,
            max_texels: DEFAULT_MAX_TEXELS,
            probe_at_centre: false,
            parallax: true,
            probe_size: 256,
            diffuse: Diffuse::Cube,
            multiscatter: false,
        }
    }
}
