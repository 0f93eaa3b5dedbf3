//! Lat-long (equirectangular) projection, 2:1.
//!
//! `u = 0.5 + atan2(x, -z) / (2 pi)`, `v = acos(y) / pi`, with `v` growing down the stored
//! image. The inverse is `phi = 2 pi (u - 0.5)`, `theta = pi v`,
//! `d = (sin theta sin phi, cos theta, -sin theta cos phi)`. The image centre looks down -Z,
//! `u = 0.75` is +X and the top row is +Y. The same lat-long is used by skylibs; Mitsuba 3's is
//! this one turned 180 degrees about Y.

use glam::DVec3;
use std::f64::consts::PI;

/// Image coordinates `(u, v)` of a unit direction.
#[inline]
pub fn dir_to_uv(d: DVec3) -> (f64, f64) {
    let u = 0.5 + d.x.atan2(-d.z) / (2.0 * PI);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    (u, v)
}

/// The unit direction at image coordinates `(u, v)`.
#[inline]
pub fn uv_to_dir(u: f64, v: f64) -> DVec3 {
    let phi = 2.0 * PI * (u - 0.5);
    let theta = PI * v;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * sp, ct, -st * cp)
}

/// Solid angle per unit area of `(u, v)`: `2 pi^2 sin(pi v)`.
#[inline]
pub fn density(_u: f64, v: f64) -> f64 {
    2.0 * PI * PI * (PI * v).sin()
}

/// Exact solid angle of texel row `j` of a `width` x `height` lat-long (every texel of a row
/// covers the same solid angle).
pub fn texel_solid_angle(j: u32, width: u32, height: u32) -> f64 {
    let t0 = PI * j as f64 / height as f64;
    let t1 = PI * (j + 1) as f64 / height as f64;
    2.0 * PI / width as f64 * (t0.cos() - t1.cos())
}
