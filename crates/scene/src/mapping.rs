//! How a renderer looks a reflection up: the lecture's mappings and the ray-traced reference
//! they approximate. Both renderers take this one enum; one that does not draw a mapping
//! refuses it with an error of its own.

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
