//! Nine spherical-harmonic coefficients (bands 0 to 2) of an environment.
//!
//! The basis is the real one in mirrorball's world axes (+Y up), in the order
//! `(l, m)` = (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2), each function as
//! [`SH_BASIS`] writes it. The radiance's coefficients are its exact projection over the
//! source texels, `L_lm = sum_t L_t Y_lm(d_t) omega_t`; the irradiance form multiplies band
//! `l` by `A_l / pi` (1, 2/3, 1/4: Ramamoorthi and Hanrahan 2001, divided by pi), so that
//! `sum L_lm A_l / pi Y_lm(n)` is the radiance a white Lambertian surface facing `n` sends back,
//! the quantity [`super::irradiance`] stores.

use crate::{EnvMap, Orientation, Projection, TexCoord};
use glam::DVec3;
use rayon::prelude::*;

/// The nine basis functions, as text (for files that write the convention out).
pub const SH_BASIS: [&str; 9] = [
    "0.282095",
    "0.488603 y",
    "0.488603 z",
    "0.488603 x",
    "1.092548 x y",
    "1.092548 y z",
    "0.315392 (3 z^2 - 1)",
    "1.092548 x z",
    "0.546274 (x^2 - y^2)",
];

/// The band-`l` factors `A_l / pi` of the irradiance form, per coefficient.
const IRRADIANCE: [f64; 9] = [
    1.0,
    2.0 / 3.0,
    2.0 / 3.0,
    2.0 / 3.0,
    0.25,
    0.25,
    0.25,
    0.25,
    0.25,
];

/// The constant factor of each basis function (the polynomials 1, y, z, x, xy, yz,
/// 3z^2 - 1, xz, x^2 - y^2): sqrt(1/4pi), sqrt(3/4pi) three times, sqrt(15/4pi) twice,
/// sqrt(5/16pi), sqrt(15/4pi), sqrt(15/16pi).
pub const SH_CONSTANTS: [f64; 9] = [
    0.282_094_791_773_878_1,
    0.488_602_511_902_919_9,
    0.488_602_511_902_919_9,
    0.488_602_511_902_919_9,
    1.092_548_430_592_079_2,
    1.092_548_430_592_079_2,
    0.315_391_565_252_520_05,
    1.092_548_430_592_079_2,
    0.546_274_215_296_039_6,
];

/// The basis functions at the unit direction `d`.
pub fn basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    let c = SH_CONSTANTS;
    [
        c[0],
        c[1] * y,
        c[2] * z,
        c[3] * x,
        c[4] * x * y,
        c[5] * y * z,
        c[6] * (3.0 * z * z - 1.0),
        c[7] * x * z,
        c[8] * (x * x - y * y),
    ]
}

/// Nine RGB coefficients of the radiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sh9 {
    /// `radiance[k]` is the RGB coefficient of basis function `k`.
    pub radiance: [DVec3; 9],
}

impl Sh9 {
    /// The irradiance form (band `l` times `A_l / pi`).
    pub fn irradiance(&self) -> [DVec3; 9] {
        std::array::from_fn(|k| self.radiance[k] * IRRADIANCE[k])
    }

    /// The band-limited radiance in direction `d`.
    pub fn radiance_at(&self, d: DVec3) -> DVec3 {
        let y = basis(d.normalize());
        (0..9).map(|k| self.radiance[k] * y[k]).sum()
    }

    /// The coefficients with band `l` scaled by a Hann window reaching zero at band `cutoff`:
    /// `(1 + cos(pi l / cutoff)) / 2` below it, 0 from it on (less ringing around a bright sun,
    /// at the price of blur).
    pub fn windowed(&self, cutoff: f64) -> Sh9 {
        let band = |k: usize| match k {
            0 => 0.0,
            1..=3 => 1.0,
            _ => 2.0,
        };
        let w = |l: f64| {
            if l >= cutoff {
                0.0
            } else {
                0.5 * (1.0 + (std::f64::consts::PI * l / cutoff).cos())
            }
        };
        Sh9 {
            radiance: std::array::from_fn(|k| self.radiance[k] * w(band(k))),
        }
    }

    /// The luminance errors (mean, largest) of the SH irradiance against an irradiance cube
    /// map `exact` ([`super::irradiance`]) at its texel centres, relative.
    pub fn irradiance_error(&self, exact: &EnvMap) -> (f64, f64) {
        let (n, _) = exact.face_size(0);
        let lum = |c: DVec3| 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
        let (mut sum, mut worst, mut count) = (0.0, 0.0f64, 0);
        for face in 0..6u8 {
            for j in 0..n {
                for i in 0..n {
                    let d = Projection::Cube
                        .coord_to_dir(TexCoord::centre(face, i, j, n, n))
                        .unwrap_or(DVec3::Z);
                    let t = exact.texel(0, face, i, j);
                    let want = lum(DVec3::new(t.x as f64, t.y as f64, t.z as f64));
                    if want <= 0.0 {
                        continue;
                    }
                    let e = (lum(self.irradiance_at(d)) - want).abs() / want;
                    sum += e;
                    worst = worst.max(e);
                    count += 1;
                }
            }
        }
        (sum / count.max(1) as f64, worst)
    }

    /// The band-limited irradiance (over pi) for the normal `n`.
    pub fn irradiance_at(&self, n: DVec3) -> DVec3 {
        let y = basis(n.normalize());
        let e = self.irradiance();
        (0..9).map(|k| e[k] * y[k]).sum()
    }
}

/// The exact projection of `map`'s base level, turned by `orientation`, on the nine basis
/// functions (double precision, summed row by row in a fixed order, so the same for any number
/// of threads).
pub fn sh(map: &EnvMap, orientation: &Orientation) -> Sh9 {
    let p = map.projection();
    let faces = if p == Projection::Cube { 6 } else { 1 };
    let (w, h) = map.face_size(0);
    let rows: Vec<[DVec3; 9]> = (0..faces * h)
        .into_par_iter()
        .map(|row| {
            let (face, j) = ((row / h) as u8, row % h);
            let mut acc = [DVec3::ZERO; 9];
            for i in 0..w {
                let omega = p.texel_solid_angle(face, i, j, w, h);
                let Some(d) = p.coord_to_dir(TexCoord::centre(face, i, j, w, h)) else {
                    continue;
                };
                if omega <= 0.0 {
                    continue;
                }
                let t = map.texel(0, face, i, j);
                let l = DVec3::new(t.x as f64, t.y as f64, t.z as f64) * omega;
                for (a, y) in acc.iter_mut().zip(basis(orientation.world_dir(d))) {
                    *a += l * y;
                }
            }
            acc
        })
        .collect();
    let mut radiance = [DVec3::ZERO; 9];
    for r in &rows {
        for k in 0..9 {
            radiance[k] += r[k];
        }
    }
    Sh9 { radiance }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_constants_are_the_normalisations() {
        let pi = std::f64::consts::PI;
        let want = [
            (1.0 / (4.0 * pi)).sqrt(),
            (3.0 / (4.0 * pi)).sqrt(),
            (3.0 / (4.0 * pi)).sqrt(),
            (3.0 / (4.0 * pi)).sqrt(),
            (15.0 / (4.0 * pi)).sqrt(),
            (15.0 / (4.0 * pi)).sqrt(),
            (5.0 / (16.0 * pi)).sqrt(),
            (15.0 / (4.0 * pi)).sqrt(),
            (15.0 / (16.0 * pi)).sqrt(),
        ];
        for (c, w) in SH_CONSTANTS.iter().zip(want) {
            assert!((c - w).abs() < 1e-15, "{c} {w}");
        }
    }
}
