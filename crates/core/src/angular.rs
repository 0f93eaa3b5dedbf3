//! Angular map (Debevec's light probe format): radius linear in the angle from +Z.
//!
//! `(x, y) = (2s - 1, 2t - 1)` with `t` growing upwards, `rho = acos(z) / pi` and
//! `(x, y) = (dx, dy) * rho / sqrt(dx^2 + dy^2)`. The centre is +Z, the rim -Z.

use glam::DVec3;
use std::f64::consts::PI;

/// `(s, t)` of a unit direction (`t` upwards); `None` for exactly -Z, which is the whole rim.
#[inline]
pub fn dir_to_st(d: DVec3) -> Option<(f64, f64)> {
    let len = (d.x * d.x + d.y * d.y).sqrt();
    if len == 0.0 {
        return if d.z > 0.0 { Some((0.5, 0.5)) } else { None };
    }
    let rho = d.z.clamp(-1.0, 1.0).acos() / PI;
    let k = rho / len;
    Some(((d.x * k + 1.0) * 0.5, (d.y * k + 1.0) * 0.5))
}

/// The unit direction at `(s, t)` (`t` upwards); `None` outside the disc.
#[inline]
pub fn st_to_dir(s: f64, t: f64) -> Option<DVec3> {
    let x = 2.0 * s - 1.0;
    let y = 2.0 * t - 1.0;
    let rho = (x * x + y * y).sqrt();
    if rho > 1.0 {
        return None;
    }
    if rho == 0.0 {
        return Some(DVec3::Z);
    }
    let theta = PI * rho;
    let k = theta.sin() / rho;
    Some(DVec3::new(x * k, y * k, theta.cos()))
}

/// Solid angle per unit area of `(s, t)`: `4 pi^2 sin(pi rho) / (pi rho)`.
#[inline]
pub fn density(s: f64, t: f64) -> f64 {
    let x = 2.0 * s - 1.0;
    let y = 2.0 * t - 1.0;
    let a = PI * (x * x + y * y).sqrt();
    let sinc = if a < 1e-8 { 1.0 } else { a.sin() / a };
    4.0 * PI * PI * sinc
}
