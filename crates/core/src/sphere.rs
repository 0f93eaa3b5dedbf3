//! Sphere map (OpenGL's GL_SPHERE_MAP): the image of a perfect mirror ball seen from infinity.
//!
//! In eye space, the viewer looking down -Z: `m = 2 sqrt(rx^2 + ry^2 + (rz + 1)^2)`,
//! `s = rx/m + 1/2`, `t = ry/m + 1/2`. `t` grows upwards, so the stored image is upright like a
//! photograph of a mirror ball: row `j` has `t = 1 - (j + 0.5)/H`. The centre is `r = +Z`
//! (straight back at the viewer) and the rim is `r = -Z`, a single direction smeared around the
//! whole circle.
//!
//! The inverse, for `(x, y) = (2s - 1, 2t - 1)` inside the unit disc, puts the ball's normal at
//! `n = (x, y, sqrt(1 - x^2 - y^2))` and reflects the view ray `e = (0, 0, -1)` about it:
//! `r = (2 nx nz, 2 ny nz, 2 nz^2 - 1)`. Texels outside the disc are black with alpha 0.
//!
//! A mirror ball maps disc area to solid angle at a constant rate: `dOmega = 4 dx dy`, so every
//! texel inside the disc covers the same solid angle. A sphere map is valid for one camera
//! orientation only.

use glam::DVec3;

/// The seed's `(s, t)` of an eye-space reflection vector (`t` upwards). `None` for `r = -Z`,
/// where the map is singular.
#[inline]
pub fn dir_to_st(r: DVec3) -> Option<(f64, f64)> {
    let q = r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0);
    if q.is_nan() || q <= 0.0 {
        return None;
    }
    let m = 2.0 * q.sqrt();
    Some((r.x / m + 0.5, r.y / m + 0.5))
}

/// The reflection direction at `(s, t)` (`t` upwards), `None` outside the disc.
#[inline]
pub fn st_to_dir(s: f64, t: f64) -> Option<DVec3> {
    let x = 2.0 * s - 1.0;
    let y = 2.0 * t - 1.0;
    let rr = x * x + y * y;
    if rr > 1.0 {
        return None;
    }
    let nz = (1.0 - rr).sqrt();
    Some(DVec3::new(2.0 * x * nz, 2.0 * y * nz, 2.0 * nz * nz - 1.0))
}

/// Solid angle per unit area of `(s, t)` inside the disc: 16.
pub const DENSITY: f64 = 16.0;
