//! What a render does: the mapping, sampling and background.

use glam::Vec3;
use mirrorball_scene::Camera;
use std::fmt;
use std::str::FromStr;

/// How the reflection is looked up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Mapping {
    /// The eye-space reflection vector through GL_SPHERE_MAP's formula into a sphere map made
    /// for the camera (or for `sphere_from_view`).
    Sphere,
    /// The world-space reflection vector into a cube map.
    Cube,
    /// The world-space reflection vector into the source environment, with no intermediate
    /// map: the ideal that sphere and cube mapping approximate (the default).
    #[default]
    Direct,
    /// The eye-space normal into a matcap image: `uv = n.xy / 2 + 1/2`.
    Matcap,
    /// Real reflection rays: inter-object and self reflection, up to `max_depth` bounces.
    Raytrace,
    /// Cube mapping where every object reflects its own cube map seen from its centre, the
    /// object left out (on the CPU the probes are ray traced; on the GPU they are drawn).
    DynamicCube,
}

impl Mapping {
    /// Every mapping, in a fixed order.
    pub const ALL: [Mapping; 6] = [
        Mapping::Sphere,
        Mapping::Cube,
        Mapping::Direct,
        Mapping::Matcap,
        Mapping::Raytrace,
        Mapping::DynamicCube,
    ];

    /// The name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Mapping::Sphere => "sphere",
            Mapping::Cube => "cube",
            Mapping::Direct => "direct",
            Mapping::Matcap => "matcap",
            Mapping::Raytrace => "raytrace",
            Mapping::DynamicCube => "dynamic-cube",
        }
    }
}

impl fmt::Display for Mapping {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Mapping {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Mapping::ALL
            .into_iter()
            .find(|m| m.name() == s.to_ascii_lowercase())
            .ok_or_else(|| {
                format!("unknown mapping '{s}' (expected sphere, cube, direct, matcap, raytrace or dynamic-cube)")
            })
    }
}

/// What primary rays that miss every object see.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Background {
    /// The environment itself through the same camera (a skybox; the default).
    #[default]
    Env,
    /// A constant linear colour.
    Color(Vec3),
}

impl FromStr for Background {
    type Err = String;
    /// `env`, or a linear colour `r,g,b`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "env" {
            return Ok(Background::Env);
        }
        let v: Vec<f32> = s
            .split(',')
            .map(|p| p.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("background '{s}': expected env or r,g,b"))?;
        match v[..] {
            [r, g, b] if v.iter().all(|x| x.is_finite()) => {
                Ok(Background::Color(Vec3::new(r, g, b)))
            }
            _ => Err(format!("background '{s}': expected env or r,g,b")),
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
    /// What misses see (default the environment).
    pub background: Background,
    /// Edge of the sphere map made when the environment is not one (default 512).
    pub sphere_size: u32,
    /// Face edge of the cube map made when the environment is not one (default 512).
    pub cube_size: u32,
    /// Trilinear cube lookups with the level chosen from the reflected ray's footprint
    /// (default off: bilinear).
    pub trilinear: bool,
    /// Make the sphere map for this camera instead of the rendering one: reusing a sphere
    /// map from another view shows the view dependence of sphere mapping.
    pub sphere_from_view: Option<Camera>,
    /// Reflection bounces of [`Mapping::Raytrace`] and of probes (default 8).
    pub max_depth: u32,
    /// With [`Mapping::Cube`], give every object its own cube map ray traced from the centre
    /// of its bounds with the object left out (default off: one cube map of the environment).
    pub probe_at_centre: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            mapping: Mapping::Direct,
            per_vertex: false,
            spp: 1,
            seed: 0,
            background: Background::Env,
            sphere_size: 512,
            cube_size: 512,
            trilinear: false,
            sphere_from_view: None,
            max_depth: 8,
            probe_at_centre: false,
        }
    }
}
