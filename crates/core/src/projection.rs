//! The projections an environment map can be stored in.
//!
//! Every projection maps a unit direction to a texture coordinate and back. Coordinates are
//! image coordinates: `u` grows to the right, `v` grows down the stored image (row `j` has texel
//! centre `v = (j + 0.5) / H`), and cube maps add a face index. Disc projections (sphere and
//! angular maps) are defined inside the unit disc only; texels outside it are black with alpha 0.

use crate::{angular, cube, latlong, octahedral, sphere};
use glam::DVec3;
use std::fmt;
use std::str::FromStr;

/// A projection of the sphere of directions onto an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Projection {
    /// Equirectangular, 2:1 (see [`crate::latlong`]).
    LatLong,
    /// Six square faces, stored as one `N` x `6N` image (see [`crate::cube`]).
    Cube,
    /// GL_SPHERE_MAP mirror ball, square (see [`crate::sphere`]).
    Sphere,
    /// Debevec angular light probe, square (see [`crate::angular`]).
    Angular,
    /// Octahedral equal-area, square (see [`crate::octahedral`]).
    Octahedral,
}

/// A texture coordinate: face (0 for everything but cube maps) and image coordinates with `v`
/// growing downwards.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexCoord {
    /// Cube face 0..5 (+X, -X, +Y, -Y, +Z, -Z); 0 for other projections.
    pub face: u8,
    /// Horizontal image coordinate in `[0, 1]`.
    pub u: f64,
    /// Vertical image coordinate in `[0, 1]`, growing downwards.
    pub v: f64,
}

impl TexCoord {
    /// The centre of cell `(a, b)` of a `k` x `k` grid over texel `(i, j)` of `face`, faces
    /// `w` x `h` texels: `((i + (a + 0.5) / k) / w, (j + (b + 0.5) / k) / h)`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn sub(face: u8, i: u32, j: u32, a: u32, b: u32, k: u32, w: u32, h: u32) -> Self {
        TexCoord {
            face,
            u: (i as f64 + (a as f64 + 0.5) / k as f64) / w as f64,
            v: (j as f64 + (b as f64 + 0.5) / k as f64) / h as f64,
        }
    }

    /// A coordinate on face 0.
    pub fn new(u: f64, v: f64) -> Self {
        TexCoord { face: 0, u, v }
    }

    /// The centre of texel `(i, j)` of face `face`, faces `w` x `h` texels:
    /// `((i + 0.5) / w, (j + 0.5) / h)`.
    #[inline]
    pub fn centre(face: u8, i: u32, j: u32, w: u32, h: u32) -> Self {
        TexCoord {
            face,
            u: (i as f64 + 0.5) / w as f64,
            v: (j as f64 + 0.5) / h as f64,
        }
    }
}

impl Projection {
    /// Every projection, in a fixed order.
    pub const ALL: [Projection; 5] = [
        Projection::LatLong,
        Projection::Cube,
        Projection::Sphere,
        Projection::Angular,
        Projection::Octahedral,
    ];

    /// The projection's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Projection::LatLong => "latlong",
            Projection::Cube => "cube",
            Projection::Sphere => "sphere",
            Projection::Angular => "angular",
            Projection::Octahedral => "octahedral",
        }
    }

    /// True for projections defined inside a disc only.
    pub fn is_disc(self) -> bool {
        matches!(self, Projection::Sphere | Projection::Angular)
    }

    /// The stored image size for a map of `size`: the face edge for cube maps (`N` x `6N`),
    /// the height for lat-long (`2 size` x `size`), the edge for the square maps.
    pub fn image_size(self, size: u32) -> (u32, u32) {
        match self {
            Projection::LatLong => (2 * size, size),
            Projection::Cube => (size, 6 * size),
            _ => (size, size),
        }
    }

    /// The size of one face of a map of `size`: `size` x `size` for cube maps and the square
    /// maps, `2 size` x `size` for lat-long (whose one face is the whole image).
    pub fn face_size(self, size: u32) -> (u32, u32) {
        match self {
            Projection::Cube => (size, size),
            _ => self.image_size(size),
        }
    }

    /// The angle between neighbouring texel centres at the middle of a map of `size`
    /// (radians): pi / N for lat-long (N rows over 180 degrees), 2 / N for a cube face (its
    /// centre spans tan = 1 in N / 2 texels), 4 / N for the sphere map (its centre spans
    /// 180 degrees of reflection in N / 2 texels: r = 2 sin(theta / 2) doubles the angle),
    /// 2 pi / N for the angular map (360 degrees over N) and sqrt(4 pi) / N for the equal-area
    /// octahedral map (4 pi steradians over N^2 texels).
    pub fn centre_texel_angle(self, size: u32) -> f64 {
        let s = size as f64;
        match self {
            Projection::LatLong => std::f64::consts::PI / s,
            Projection::Cube => 2.0 / s,
            Projection::Sphere => 4.0 / s,
            Projection::Angular => 2.0 * std::f64::consts::PI / s,
            Projection::Octahedral => (4.0 * std::f64::consts::PI).sqrt() / s,
        }
    }

    /// The texture coordinate of a direction (normalised here). `None` where the projection is
    /// singular (-Z for the disc maps) or the direction is zero or not finite.
    #[inline]
    pub fn dir_to_coord(self, d: DVec3) -> Option<TexCoord> {
        self.unit_dir_to_coord(d.try_normalize()?)
    }

    /// [`Projection::dir_to_coord`] for a direction already of unit length.
    #[inline]
    pub fn unit_dir_to_coord(self, d: DVec3) -> Option<TexCoord> {
        Some(match self {
            Projection::LatLong => {
                let (u, v) = latlong::dir_to_uv(d);
                TexCoord::new(u, v)
            }
            Projection::Cube => {
                let (face, s, t) = cube::dir_to_face_st(d);
                TexCoord { face, u: s, v: t }
            }
            Projection::Sphere => {
                let (s, t) = sphere::dir_to_st(d)?;
                TexCoord::new(s, 1.0 - t)
            }
            Projection::Angular => {
                let (s, t) = angular::dir_to_st(d)?;
                TexCoord::new(s, 1.0 - t)
            }
            Projection::Octahedral => {
                let (u, v) = octahedral::dir_to_uv(d);
                TexCoord::new(u, v)
            }
        })
    }

    /// [`Projection::unit_dir_to_coord`] with lat-long coordinates from a single-precision
    /// polynomial arctangent (within 1e-6 of the exact ones, see
    /// [`crate::latlong::dir_to_uv_fast`]): what sampling uses.
    #[inline]
    pub fn unit_dir_to_coord_fast(self, d: DVec3) -> Option<TexCoord> {
        if self == Projection::LatLong {
            let (u, v) = latlong::dir_to_uv_fast(d);
            Some(TexCoord::new(u, v))
        } else {
            self.unit_dir_to_coord(d)
        }
    }

    /// The unit direction at a texture coordinate; `None` outside a disc map's disc.
    #[inline]
    pub fn coord_to_dir(self, c: TexCoord) -> Option<DVec3> {
        match self {
            Projection::LatLong => Some(latlong::uv_to_dir(c.u, c.v)),
            Projection::Cube => Some(cube::face_st_to_dir(c.face, c.u, c.v)),
            Projection::Sphere => sphere::st_to_dir(c.u, 1.0 - c.v),
            Projection::Angular => angular::st_to_dir(c.u, 1.0 - c.v),
            Projection::Octahedral => Some(octahedral::uv_to_dir(c.u, c.v)),
        }
    }

    /// True when the coordinate lies where the projection is defined (inside the disc for disc
    /// maps, everywhere for the others).
    #[inline]
    pub fn is_valid(self, c: TexCoord) -> bool {
        if self.is_disc() {
            let x = 2.0 * c.u - 1.0;
            let y = 2.0 * c.v - 1.0;
            x * x + y * y <= 1.0
        } else {
            true
        }
    }

    /// Solid angle per unit area of `(u, v)` on one face: multiply by `du dv` for the solid angle
    /// of a small patch. Zero outside a disc map's disc.
    #[inline]
    pub fn density(self, c: TexCoord) -> f64 {
        if !self.is_valid(c) {
            return 0.0;
        }
        match self {
            Projection::LatLong => latlong::density(c.u, c.v),
            Projection::Cube => cube::density(c.u, c.v),
            Projection::Sphere => sphere::DENSITY,
            Projection::Angular => angular::density(c.u, 1.0 - c.v),
            Projection::Octahedral => octahedral::DENSITY,
        }
    }

    /// The solid angle of texel `(i, j)` of `face` in a map whose faces are `w` x `h` texels:
    /// exact for lat-long and cube maps, density at the texel centre times its area otherwise.
    pub fn texel_solid_angle(self, face: u8, i: u32, j: u32, w: u32, h: u32) -> f64 {
        match self {
            Projection::LatLong => latlong::texel_solid_angle(j, w, h),
            Projection::Cube => cube::texel_solid_angle(i, j, w),
            _ => {
                let c = TexCoord::centre(face, i, j, w, h);
                self.density(c) / (w as f64 * h as f64)
            }
        }
    }
}

impl fmt::Display for Projection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for a projection name that is not known.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownProjection(pub String);

impl fmt::Display for UnknownProjection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown projection '{}' (expected latlong, cube, sphere, angular or octahedral)",
            self.0
        )
    }
}

impl std::error::Error for UnknownProjection {}

impl FromStr for Projection {
    type Err = UnknownProjection;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.to_ascii_lowercase().as_str() {
            "latlong" | "equirect" | "equirectangular" => Projection::LatLong,
            "cube" | "cubemap" => Projection::Cube,
            "sphere" | "spheremap" | "mirrorball" => Projection::Sphere,
            "angular" | "probe" => Projection::Angular,
            "octahedral" | "octa" => Projection::Octahedral,
            _ => return Err(UnknownProjection(s.to_string())),
        })
    }
}
