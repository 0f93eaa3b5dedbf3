//! Octahedral equal-area map (Clarberg 2008, "Fast Equal-Area Mapping of the (Hemi)Sphere using
//! SIMD"), the square-to-sphere map pbrt-v4 calls `EqualAreaSquareToSphere`.
//!
//! The mapping is defined in a Z-up frame; mirrorball turns it to its own Y-up axes with
//! `ours = (xp, zp, -yp)`, so the square's centre is +Y and its four corners are -Y. Image
//! coordinates are `u = (i + 0.5)/W` and `v = (j + 0.5)/H` with `v` growing down the image.
//! Every texel covers the same solid angle, `4 pi / (W H)`.
//!
//! The square's border folds onto itself: the texel past the left edge at row `j` is the edge
//! texel at row `H - 1 - j` (and likewise for the other edges), which makes filtering across the
//! border seamless.

use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

fn square_to_zup(px: f64, py: f64) -> DVec3 {
    let u = 2.0 * px - 1.0;
    let v = 2.0 * py - 1.0;
    let (up, vp) = (u.abs(), v.abs());
    let signed_distance = 1.0 - (up + vp);
    let r = 1.0 - signed_distance.abs();
    let phi = if r == 0.0 { 1.0 } else { (vp - up) / r + 1.0 } * FRAC_PI_4;
    let z = (1.0 - r * r).copysign(signed_distance);
    let (sin_phi, cos_phi) = phi.sin_cos();
    let k = r * (2.0 - r * r).max(0.0).sqrt();
    DVec3::new(cos_phi.copysign(u) * k, sin_phi.copysign(v) * k, z)
}

fn zup_to_square(d: DVec3) -> (f64, f64) {
    let (x, y, z) = (d.x.abs(), d.y.abs(), d.z.abs());
    let r = (1.0 - z).max(0.0).sqrt();
    let a = x.max(y);
    let b = if a == 0.0 { 0.0 } else { x.min(y) / a };
    let mut phi = b.atan() / FRAC_PI_2;
    if x < y {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if d.z < 0.0 {
        std::mem::swap(&mut u, &mut v);
        u = 1.0 - u;
        v = 1.0 - v;
    }
    u = u.copysign(d.x);
    v = v.copysign(d.y);
    ((u + 1.0) * 0.5, (v + 1.0) * 0.5)
}

/// Image coordinates `(u, v)` of a unit direction.
#[inline]
pub fn dir_to_uv(d: DVec3) -> (f64, f64) {
    zup_to_square(DVec3::new(d.x, -d.z, d.y))
}

/// The unit direction at image coordinates `(u, v)`.
#[inline]
pub fn uv_to_dir(u: f64, v: f64) -> DVec3 {
    let p = square_to_zup(u, v);
    DVec3::new(p.x, p.z, -p.y)
}

/// Solid angle per unit area of `(u, v)`: `4 pi`.
pub const DENSITY: f64 = 4.0 * std::f64::consts::PI;
