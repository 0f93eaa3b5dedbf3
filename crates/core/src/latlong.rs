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

/// `atan2(y, x)` in single precision within 3e-7 rad, for the resampler's inner loop:
/// `atan(a) = a P(a^2)` on `[0, 1]` with `P` of degree 6 fitted for the smallest largest error,
/// evaluated by Estrin's scheme; `0` for `(0, 0)`.
#[inline(always)]
pub fn fast_atan2_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI};
    const C: [f32; 7] = [
        0.999_996_1,
        -0.333_173_7,
        0.198_078_2,
        -0.132_333_4,
        0.079_623_62,
        -0.033_604_16,
        0.006_811_77,
    ];
    // branch-free (selects only), so that loops over many directions vectorise
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    let a = if hi > 0.0 { lo / hi } else { 0.0 };
    let t = a * a;
    let t2 = t * t;
    let p =
        (C[0] + C[1] * t) + (C[2] + C[3] * t) * t2 + ((C[4] + C[5] * t) + C[6] * t2) * (t2 * t2);
    let r = a * p;
    let r = if ay > ax { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// [`dir_to_uv_fast`] of the direction `(x, y, z)` (unit) in single precision.
#[inline(always)]
pub fn dir_to_uv_f32(x: f32, y: f32, z: f32) -> (f32, f32) {
    use std::f32::consts::FRAC_1_PI;
    let u = 0.5 + fast_atan2_f32(x, -z) * (0.5 * FRAC_1_PI);
    let v = fast_atan2_f32((x * x + z * z).sqrt(), y) * FRAC_1_PI;
    (u, v)
}

/// [`dir_to_uv`] computed in single precision with a polynomial arctangent: within 1e-6 of
/// the exact coordinates (a thousandth of a texel of an 8K lat-long). The resampler's fast path.
#[inline]
pub fn dir_to_uv_fast(d: DVec3) -> (f64, f64) {
    let (u, v) = dir_to_uv_f32(d.x as f32, d.y as f32, d.z as f32);
    (u as f64, v as f64)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_coordinates_match_the_exact_ones() {
        let mut worst: f64 = 0.0;
        let n = 400;
        // (the poles themselves have every u)
        for j in 1..n {
            for i in 0..=2 * n {
                let d = uv_to_dir(i as f64 / (2 * n) as f64, j as f64 / n as f64);
                let (u0, v0) = dir_to_uv(d);
                let (u1, v1) = dir_to_uv_fast(d);
                // u wraps: 0 and 1 are the same meridian
                let du = (u0 - u1).abs();
                worst = worst.max(du.min(1.0 - du)).max((v0 - v1).abs());
            }
        }
        assert!(worst < 1e-6, "fast lat-long coordinates off by {worst:e}");
        for (y, x) in [
            (1.0f32, 0.0f32),
            (-1.0, 0.0),
            (0.0, -1.0),
            (0.0, 1.0),
            (1.0, -1.0),
            (-2.0, -1.0),
        ] {
            let e = (fast_atan2_f32(y, x) as f64 - f64::atan2(y as f64, x as f64)).abs();
            assert!(e < 1e-6, "atan2({y}, {x}) off by {e}");
        }
    }
}
