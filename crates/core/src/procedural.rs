//! Built-in procedural environments, so every command works with no files at all.
//!
//! - `sky`: a blue sky graded to a hazy horizon, a sun (HDR, about 2 degrees wide, 40 times the
//!   sky's brightness) up and to the front right, a checkered ground fading into haze, and four
//!   coloured landmarks on the horizon (red ahead at -Z, green to the right at +X, blue behind
//!   at +Z, yellow to the left at -X) so reflections are legible and orientation is obvious;
//! - `smooth`: a smooth, band-limited function of direction (for accuracy tests and checks);
//! - `grid`: colour by direction with lines every 15 degrees of latitude and longitude, for
//!   checking orientation and seams.

use crate::resample::{fill_map, integrate_texel};
use crate::{EnvMap, Orientation, Projection, TexCoord};
use glam::{DVec3, Vec4};
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// A built-in environment defined analytically for every direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Procedural {
    /// Sky, sun, ground and coloured landmarks.
    Sky,
    /// A smooth function of direction.
    Smooth,
    /// Direction colours with a 15-degree grid.
    Grid,
}

/// The sun direction of [`Procedural::Sky`].
pub fn sun_direction() -> DVec3 {
    DVec3::new(0.45, 0.5, -0.74).normalize()
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A checker of unit squares, 1 where `floor(x) + floor(z)` is even and 0 where it is odd,
/// averaged over a `w` x `w` box (the integral of the square wave in closed form).
fn filtered_checker(x: f64, z: f64, w: f64) -> f64 {
    // the integral of the square wave s(t) = +1 on [0, 1), -1 on [1, 2), period 2, is the
    // triangle wave tri(t) = 1 - |((t mod 2) - 1)| ... shifted; box average over [t - w/2, t + w/2]
    let tri = |t: f64| {
        let m = t.rem_euclid(2.0);
        if m < 1.0 {
            m
        } else {
            2.0 - m
        }
    };
    let avg = |t: f64| {
        if w < 1e-9 {
            if t.rem_euclid(2.0) < 1.0 {
                1.0
            } else {
                -1.0
            }
        } else {
            (tri(t + w * 0.5) - tri(t - w * 0.5)) / w
        }
    };
    0.5 + 0.5 * avg(x) * avg(z)
}

fn sky(d: DVec3) -> DVec3 {
    let horizon = DVec3::new(0.85, 0.9, 1.0);
    let zenith = DVec3::new(0.18, 0.36, 0.85);
    let mut c = if d.y >= 0.0 {
        let t = d.y.powf(0.5);
        horizon.lerp(zenith, t)
    } else {
        // ground plane one unit below the viewer, in 1 x 1 checks, fading into haze far away
        let dy = d.y.min(-1e-9);
        let p = d * (-1.0 / dy);
        // the checker box-filtered over about one texel of a 2048-wide lat-long (0.003 rad
        // seen at distance 1/|dy|, stretched by 1/|dy| along the view), so that sampling it
        // once per texel does not alias
        let w = (0.003 / (dy * dy)).min(1e3);
        let a = filtered_checker(p.x, p.z, w);
        let ground = DVec3::new(0.12, 0.10, 0.08).lerp(DVec3::new(0.30, 0.22, 0.14), a);
        let haze = smoothstep(0.0, 0.25, -d.y);
        DVec3::new(0.35, 0.35, 0.38).lerp(ground, haze)
    };
    // landmarks: 16 degrees wide, up to 14 degrees above the horizon, edges 0.2 degrees soft
    // (about a texel of a 2048-wide lat-long), so one sample per texel does not alias them
    let soft = 0.2f64.to_radians();
    let inside = |x: f64, lo: f64, hi: f64| {
        smoothstep(lo - soft, lo, x) * (1.0 - smoothstep(hi, hi + soft, x))
    };
    // every landmark's weight is 0 (exactly) outside its band of elevation, -0.7 to 14.2
    // degrees: directions clearly outside it skip the landmarks' arithmetic
    if d.y > (-0.8f64).to_radians().sin() && d.y < 14.3f64.to_radians().sin() {
        let azimuth = d.x.atan2(-d.z); // 0 ahead (-Z), +pi/2 at +X
        let elevation = d.y.clamp(-1.0, 1.0).asin();
        let marks = [
            (0.0, DVec3::new(0.9, 0.08, 0.05)),
            (PI / 2.0, DVec3::new(0.1, 0.75, 0.1)),
            (PI, DVec3::new(0.1, 0.2, 0.95)),
            (-PI / 2.0, DVec3::new(0.95, 0.8, 0.05)),
        ];
        for (a, col) in marks {
            let mut da = (azimuth - a).abs();
            if da > PI {
                da = 2.0 * PI - da;
            }
            let w = inside(-da, -8f64.to_radians(), 8f64.to_radians())
                * inside(elevation, -0.5f64.to_radians(), 14f64.to_radians());
            if w > 0.0 {
                c = c.lerp(col, w);
            }
        }
    }
    // sun: a 2-degree disc with a soft edge, plus a glow
    let cos_sun = d.dot(sun_direction());
    // the disc is 0 (exactly) past 1.1 degrees: directions clearly outside skip the acos
    let disc = if cos_sun > 1.2f64.to_radians().cos() {
        let angle = cos_sun.clamp(-1.0, 1.0).acos();
        1.0 - smoothstep(0.9f64.to_radians(), 1.1f64.to_radians(), angle)
    } else {
        0.0
    };
    let glow = (cos_sun.max(0.0)).powi(64) * 0.6;
    c + DVec3::new(1.0, 0.95, 0.85) * (disc * 40.0 + glow)
}

fn smooth(d: DVec3) -> DVec3 {
    DVec3::new(
        0.5 + 0.3 * d.x + 0.1 * d.y * d.z,
        0.5 + 0.25 * d.y + 0.15 * d.x * d.x,
        0.5 - 0.2 * d.z + 0.1 * (2.0 * d.x).sin() * d.y,
    )
}

fn grid(d: DVec3) -> DVec3 {
    let base = d * 0.4 + DVec3::splat(0.5);
    let lon = d.x.atan2(-d.z).to_degrees();
    let lat = d.y.clamp(-1.0, 1.0).asin().to_degrees();
    let near = |x: f64| {
        let r = x.rem_euclid(15.0);
        r.min(15.0 - r)
    };
    let line = near(lon) * lat.to_radians().cos() < 0.6 || near(lat) < 0.6;
    if line {
        DVec3::splat(1.0)
    } else {
        base
    }
}

impl Procedural {
    /// Every built-in, in a fixed order.
    pub const ALL: [Procedural; 3] = [Procedural::Sky, Procedural::Smooth, Procedural::Grid];

    /// The name after `builtin:`.
    pub fn name(self) -> &'static str {
        match self {
            Procedural::Sky => "sky",
            Procedural::Smooth => "smooth",
            Procedural::Grid => "grid",
        }
    }

    /// Radiance (linear RGB, alpha 1) in world direction `d` (unit).
    pub fn eval(self, d: DVec3) -> Vec4 {
        let c = match self {
            Procedural::Sky => sky(d),
            Procedural::Smooth => smooth(d),
            Procedural::Grid => grid(d),
        };
        c.as_vec3().extend(1.0)
    }

    /// The environment rendered into projection `to` at `size`, each texel the average of
    /// `samples` x `samples` solid-angle-weighted samples over the texel (1 samples its exact
    /// centre), the environment turned by `orientation`. Texels outside a disc map's disc are
    /// black with alpha 0.
    pub fn render(
        self,
        to: Projection,
        size: u32,
        samples: u32,
        orientation: &Orientation,
    ) -> EnvMap {
        let k = samples.max(1);
        if to == Projection::LatLong && k == 1 {
            return self.render_latlong_centres(size, orientation);
        }
        fill_map(to, size, &|_| {}, |face, i, j, w, h| {
            let centre = TexCoord::centre(face, i, j, w, h);
            if to.is_disc() && to.coord_to_dir(centre).is_none() {
                return Vec4::ZERO;
            }
            let (sum, wsum) = integrate_texel(to, face, i, j, w, h, k, |d| {
                Some(self.eval(orientation.source_dir(d)))
            });
            sum / wsum as f32
        })
    }
}

impl Procedural {
    /// [`Procedural::render`] into a lat-long at one sample per texel: the same arithmetic as
    /// the general path (`latlong::uv_to_dir` and the density weight), with the sines and
    /// cosines of each column's longitude and each row's latitude computed once.
    fn render_latlong_centres(self, size: u32, orientation: &Orientation) -> EnvMap {
        let (w, h) = Projection::LatLong.face_size(size);
        let u = |i: u32| (i as f64 + 0.5) / w as f64;
        let v = |j: u32| (j as f64 + 0.5) / h as f64;
        let cols: Vec<(f64, f64)> = (0..w)
            .map(|i| (2.0 * PI * (u(i) - 0.5)).sin_cos())
            .collect();
        let rows: Vec<(f64, f64, f64)> = (0..h)
            .map(|j| {
                let (st, ct) = (PI * v(j)).sin_cos();
                (st, ct, crate::latlong::density(0.5, v(j)).max(1e-12))
            })
            .collect();
        fill_map(Projection::LatLong, size, &|_| {}, |_, i, j, _, _| {
            let (sp, cp) = cols[i as usize];
            let (st, ct, wgt) = rows[j as usize];
            let d = DVec3::new(st * sp, ct, -st * cp);
            let mut sum = Vec4::ZERO;
            sum += self.eval(orientation.source_dir(d)) * wgt as f32;
            sum / wgt as f32
        })
    }
}

impl fmt::Display for Procedural {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "builtin:{}", self.name())
    }
}

impl FromStr for Procedural {
    type Err = String;
    /// Parses `sky`, `smooth`, `grid`, with or without the `builtin:` prefix.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.strip_prefix("builtin:").unwrap_or(s);
        Procedural::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| format!("unknown built-in environment '{s}' (expected builtin:sky, builtin:smooth or builtin:grid)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_lat_longs_equal_the_general_path_bit_for_bit() {
        let orientation = Orientation::default();
        for p in Procedural::ALL {
            let fast = p.render(Projection::LatLong, 64, 1, &orientation);
            let general = fill_map(Projection::LatLong, 64, &|_| {}, |face, i, j, w, h| {
                let (sum, wsum) = integrate_texel(Projection::LatLong, face, i, j, w, h, 1, |d| {
                    Some(p.eval(orientation.source_dir(d)))
                });
                sum / wsum as f32
            });
            let (a, b) = (fast.levels()[0].texels(), general.levels()[0].texels());
            assert_eq!(a.len(), 128 * 64);
            let same = a
                .iter()
                .zip(b)
                .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits));
            assert!(same, "{p}");
        }
    }

    #[test]
    fn filtered_checker_is_the_checker_when_sharp_and_grey_when_wide() {
        for (x, z) in [(0.5, 0.5), (1.5, 0.5), (0.5, 1.5), (-0.5, 0.5), (2.3, -3.7)] {
            let even = ((f64::floor(x) + f64::floor(z)) as i64).rem_euclid(2) == 0;
            let c = filtered_checker(x, z, 1e-4);
            assert!(
                (c - if even { 1.0 } else { 0.0 }).abs() < 1e-9,
                "({x}, {z}) -> {c}"
            );
            assert!((filtered_checker(x, z, 40.0) - 0.5).abs() < 0.05);
        }
    }
}
