//! Sampling an environment map in a direction: nearest, bilinear and trilinear.
//!
//! Samples sit on texel centres: texel `(i, j)` is hit exactly at `u = (i + 0.5)/W`,
//! `v = (j + 0.5)/H`. Bilinear taps that fall past an edge are wrapped the way the projection
//! continues on the sphere:
//! - lat-long wraps in `u`, and a tap above the top row (below the bottom row) is the row
//!   itself half a turn round, so filtering is continuous across the poles;
//! - cube maps are seamless: a tap past a face's edge is read from the neighbouring face (as
//!   GL_TEXTURE_CUBE_MAP_SEAMLESS does);
//! - the octahedral square folds its border onto itself;
//! - disc maps clamp to the disc: taps whose centres fall outside it are left out and the
//!   others reweighted.

use crate::{cube, EnvMap, Projection, TexCoord};
use glam::{DVec3, Vec4};
use std::fmt;
use std::str::FromStr;

/// A texture filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The texel containing the sample point.
    Nearest,
    /// Bilinear interpolation between the four nearest texel centres (the default).
    #[default]
    Bilinear,
}

impl Filter {
    /// The filter's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
        }
    }
}

impl fmt::Display for Filter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Filter {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "nearest" => Ok(Filter::Nearest),
            "bilinear" | "linear" => Ok(Filter::Bilinear),
            _ => Err(format!(
                "unknown filter '{s}' (expected nearest or bilinear)"
            )),
        }
    }
}

/// `x.floor()` for the range texel coordinates take, without a libm call on CPUs lacking
/// SSE4.1's rounding instruction.
#[inline(always)]
pub(crate) fn fast_floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The four texels a bilinear read blends, as indices into its level's texels, and the
/// weights ([`EnvMap::latlong_taps`], [`EnvMap::bilinear_taps`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BilinearTaps {
    /// Indices into the level's texels: top left, top right, bottom left, bottom right.
    at: [usize; 4],
    ax: f32,
    ay: f32,
}

impl BilinearTaps {
    /// The blend of the taps in `texels` (the texels of the level they were found in).
    #[inline]
    pub fn blend(&self, texels: &[Vec4]) -> Vec4 {
        let [a, b, c, d] = self.at.map(|k| texels[k]);
        let top = a + (b - a) * self.ax;
        let bottom = c + (d - c) * self.ax;
        top + (bottom - top) * self.ay
    }
}

impl EnvMap {
    /// The texel `(i, j)` of `face` at `level`, where `i` and `j` may lie one texel (or more)
    /// outside the face: the tap is wrapped as the projection continues on the sphere. `None`
    /// for a disc map's texel outside the disc.
    #[inline]
    pub fn fetch(&self, level: usize, face: u8, i: i64, j: i64) -> Option<Vec4> {
        let (w, h) = self.face_size(level);
        let (w, h) = (w as i64, h as i64);
        let inside = i >= 0 && i < w && j >= 0 && j < h;
        match self.projection() {
            Projection::LatLong => {
                let (mut i, mut j) = (i, j);
                if j < 0 {
                    j = -1 - j;
                    i += w / 2;
                } else if j >= h {
                    j = 2 * h - 1 - j;
                    i += w / 2;
                }
                let j = j.clamp(0, h - 1);
                Some(self.texel(level, 0, i.rem_euclid(w) as u32, j as u32))
            }
            Projection::Cube => {
                if inside {
                    return Some(self.texel(level, face, i as u32, j as u32));
                }
                // the tap's centre on the face's plane extended, read from the face it falls on
                let n = w as f64;
                let a = 2.0 * (i as f64 + 0.5) / n - 1.0;
                let b = 2.0 * (j as f64 + 0.5) / n - 1.0;
                let d = cube::face_ab_to_dir(face, a, b);
                let (f2, s, t) = cube::dir_to_face_st(d);
                Some(self.bilinear_in_face(level, f2, s, t))
            }
            Projection::Octahedral => {
                let (mut i, mut j) = (i, j);
                for _ in 0..2 {
                    if i < 0 {
                        i = -1 - i;
                        j = h - 1 - j;
                    } else if i >= w {
                        i = 2 * w - 1 - i;
                        j = h - 1 - j;
                    }
                    if j < 0 {
                        j = -1 - j;
                        i = w - 1 - i;
                    } else if j >= h {
                        j = 2 * h - 1 - j;
                        i = w - 1 - i;
                    }
                }
                let i = i.clamp(0, w - 1);
                let j = j.clamp(0, h - 1);
                Some(self.texel(level, 0, i as u32, j as u32))
            }
            Projection::Sphere | Projection::Angular => {
                if !inside {
                    return None;
                }
                let x = 2.0 * (i as f64 + 0.5) / w as f64 - 1.0;
                let y = 2.0 * (j as f64 + 0.5) / h as f64 - 1.0;
                (x * x + y * y <= 1.0).then(|| self.texel(level, 0, i as u32, j as u32))
            }
        }
    }

    /// Bilinear interpolation of level 0 of a lat-long map at `(u, v)`: the taps of
    /// [`EnvMap::sample_bilinear`], read directly away from the rows next to the poles.
    #[inline]
    pub fn sample_latlong_uv(&self, u: f32, v: f32) -> Vec4 {
        match self.latlong_taps(u, v) {
            Some(taps) => taps.blend(self.levels()[0].texels()),
            None => self.sample_bilinear(TexCoord::new(u as f64, v as f64), 0),
        }
    }

    /// Where [`EnvMap::sample_latlong_uv`] reads level 0 of a lat-long map at `(u, v)`, or
    /// `None` next to the poles (where it reads through [`EnvMap::sample_bilinear`]): the
    /// taps found first, then read ([`BilinearTaps::blend`]), so that a loop over many samples
    /// can have many reads under way at once.
    #[inline]
    pub fn latlong_taps(&self, u: f32, v: f32) -> Option<BilinearTaps> {
        debug_assert_eq!(self.projection(), Projection::LatLong);
        let img = &self.levels()[0];
        let (sw, sh) = (img.width() as i64, img.height() as i64);
        let c = TexCoord::new(u as f64, v as f64);
        let fx = c.u * sw as f64 - 0.5;
        let fy = c.v * sh as f64 - 0.5;
        let (x0, y0) = (fast_floor(fx), fast_floor(fy));
        let (i0, j0) = (x0 as i64, y0 as i64);
        if j0 < 0 || j0 + 1 >= sh {
            return None;
        }
        let (ax, ay) = ((fx - x0) as f32, (fy - y0) as f32);
        // u is in [0, 1], so i0 is in [-1, sw - 1]: the wrap without a division
        let (c0, c1) = if (0..sw - 1).contains(&i0) {
            (i0 as usize, i0 as usize + 1)
        } else {
            (i0.rem_euclid(sw) as usize, (i0 + 1).rem_euclid(sw) as usize)
        };
        let r0 = j0 as usize * sw as usize;
        Some(BilinearTaps {
            at: [
                r0 + c0,
                r0 + c1,
                r0 + sw as usize + c0,
                r0 + sw as usize + c1,
            ],
            ax,
            ay,
        })
    }

    /// Level 0 of a lat-long map in the unit direction `d`, bilinear, computed in single
    /// precision (coordinates within 1e-6 of the exact ones): the renderer's environment lookup.
    #[inline]
    pub fn sample_latlong_dir(&self, d: glam::Vec3) -> Vec4 {
        let (u, v) = crate::latlong::dir_to_uv_f32(d.x, d.y, d.z);
        self.sample_latlong_uv(u, v)
    }

    /// Bilinear interpolation inside one cube face, taps clamped to the face.
    fn bilinear_in_face(&self, level: usize, face: u8, s: f64, t: f64) -> Vec4 {
        let n = self.face_size(level).0 as i64;
        let x = s * n as f64 - 0.5;
        let y = t * n as f64 - 0.5;
        let (x0, y0) = (fast_floor(x), fast_floor(y));
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let at = |i: i64, j: i64| {
            self.texel(
                level,
                face,
                i.clamp(0, n - 1) as u32,
                j.clamp(0, n - 1) as u32,
            )
        };
        let (i0, j0) = (x0 as i64, y0 as i64);
        let top = at(i0, j0) + (at(i0 + 1, j0) - at(i0, j0)) * fx;
        let bottom = at(i0, j0 + 1) + (at(i0 + 1, j0 + 1) - at(i0, j0 + 1)) * fx;
        top + (bottom - top) * fy
    }

    /// The texel containing coordinate `c` at `level`.
    pub fn sample_nearest(&self, c: TexCoord, level: usize) -> Vec4 {
        let (w, h) = self.face_size(level);
        let i = ((c.u * w as f64).floor() as i64).clamp(0, w as i64 - 1);
        let j = ((c.v * h as f64).floor() as i64).clamp(0, h as i64 - 1);
        match self.fetch(level, c.face, i, j) {
            Some(t) => t,
            None => self.disc_clamped(c, level),
        }
    }

    /// The taps of [`EnvMap::sample_bilinear`] at `c` and `level` where all four lie inside
    /// the face (and the map is not a disc), read without wrapping; `None` elsewhere. Found
    /// for many samples first and read after ([`BilinearTaps::blend`]), many reads are under
    /// way at once.
    #[inline]
    pub fn bilinear_taps(&self, c: TexCoord, level: usize) -> Option<BilinearTaps> {
        let (w, h) = self.face_size(level);
        let x = c.u * w as f64 - 0.5;
        let y = c.v * h as f64 - 0.5;
        let x0 = fast_floor(x);
        let y0 = fast_floor(y);
        let (i0, j0) = (x0 as i64, y0 as i64);
        let inside = i0 >= 0 && j0 >= 0 && i0 + 1 < w as i64 && j0 + 1 < h as i64;
        if !inside || self.projection().is_disc() {
            return None;
        }
        let row0 = if self.projection() == Projection::Cube {
            (c.face as usize * h as usize + j0 as usize) * w as usize
        } else {
            j0 as usize * w as usize
        };
        let k = row0 + i0 as usize;
        let w = w as usize;
        Some(BilinearTaps {
            at: [k, k + 1, k + w, k + w + 1],
            ax: (x - x0) as f32,
            ay: (y - y0) as f32,
        })
    }

    /// Bilinear interpolation at coordinate `c` of `level`, wrapping per projection.
    pub fn sample_bilinear(&self, c: TexCoord, level: usize) -> Vec4 {
        if let Some(taps) = self.bilinear_taps(c, level) {
            // every tap inside the face: the four texels read directly
            return taps.blend(self.levels()[level].texels());
        }
        let (w, h) = self.face_size(level);
        let x = c.u * w as f64 - 0.5;
        let y = c.v * h as f64 - 0.5;
        let x0 = fast_floor(x);
        let y0 = fast_floor(y);
        let fx = (x - x0) as f32;
        let fy = (y - y0) as f32;
        let (i0, j0) = (x0 as i64, y0 as i64);
        let taps = [
            (i0, j0, (1.0 - fx) * (1.0 - fy)),
            (i0 + 1, j0, fx * (1.0 - fy)),
            (i0, j0 + 1, (1.0 - fx) * fy),
            (i0 + 1, j0 + 1, fx * fy),
        ];
        let mut sum = Vec4::ZERO;
        let mut wsum = 0.0f32;
        for (i, j, wgt) in taps {
            if let Some(t) = self.fetch(level, c.face, i, j) {
                sum += t * wgt;
                wsum += wgt;
            }
        }
        if wsum >= 0.999_999 {
            sum
        } else if wsum > 1e-6 {
            sum / wsum
        } else {
            self.disc_clamped(c, level)
        }
    }

    /// For a disc map: the texel nearest to `c` that lies inside the disc.
    fn disc_clamped(&self, c: TexCoord, level: usize) -> Vec4 {
        let (w, h) = self.face_size(level);
        let x = 2.0 * c.u - 1.0;
        let y = 2.0 * c.v - 1.0;
        let r = (x * x + y * y).sqrt();
        let rmax = 1.0 - 1.5 / w.max(h) as f64;
        let k = if r > rmax && r > 0.0 { rmax / r } else { 1.0 };
        let u = (x * k + 1.0) * 0.5;
        let v = (y * k + 1.0) * 0.5;
        let i = ((u * w as f64) as i64).clamp(0, w as i64 - 1);
        let j = ((v * h as f64) as i64).clamp(0, h as i64 - 1);
        self.fetch(level, 0, i, j)
            .unwrap_or_else(|| self.texel(level, 0, i as u32, j as u32))
    }

    /// Samples coordinate `c` of `level` with `filter`.
    #[inline]
    pub fn sample_coord(&self, c: TexCoord, level: usize, filter: Filter) -> Vec4 {
        match filter {
            Filter::Nearest => self.sample_nearest(c, level),
            Filter::Bilinear => self.sample_bilinear(c, level),
        }
    }

    /// Samples level 0 in direction `d` (world or eye space as the projection expects). A disc
    /// map's singular direction (-Z) reads the rim.
    pub fn sample(&self, d: DVec3, filter: Filter) -> Vec4 {
        self.sample_lod(d, filter, 0.0)
    }

    /// Samples direction `d` at a fractional mip level `lod`, blending the two nearest levels
    /// (trilinear with a bilinear filter). `lod` is clamped to the levels present.
    pub fn sample_lod(&self, d: DVec3, filter: Filter, lod: f32) -> Vec4 {
        let c = match d
            .try_normalize()
            .and_then(|d| self.projection().unit_dir_to_coord_fast(d))
        {
            Some(c) => c,
            None => {
                if d.is_finite() && d != DVec3::ZERO {
                    TexCoord::new(1.0, 0.5) // the rim of a disc map
                } else {
                    return Vec4::ZERO;
                }
            }
        };
        self.sample_coord_lod(c, filter, lod)
    }

    /// Samples coordinate `c` at a fractional mip level `lod` (clamped to the levels present).
    pub fn sample_coord_lod(&self, c: TexCoord, filter: Filter, lod: f32) -> Vec4 {
        let top = (self.levels().len() - 1) as f32;
        let lod = if lod.is_finite() {
            lod.clamp(0.0, top)
        } else {
            0.0
        };
        let l0 = lod.floor() as usize;
        let f = lod - l0 as f32;
        let a = self.sample_coord(c, l0, filter);
        if f <= 0.0 || l0 + 1 >= self.levels().len() {
            return a;
        }
        let b = self.sample_coord(c, l0 + 1, filter);
        a + (b - a) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Image;

    #[test]
    fn bilinear_hits_texel_centres_exactly() {
        let img = Image::from_fn(8, 4, |i, j| Vec4::new(i as f32, j as f32, 0.0, 1.0));
        let map = EnvMap::new(Projection::LatLong, img).unwrap();
        let c = TexCoord::new(3.5 / 8.0, 1.5 / 4.0);
        assert_eq!(map.sample_bilinear(c, 0), Vec4::new(3.0, 1.0, 0.0, 1.0));
    }

    #[test]
    fn latlong_wraps_in_u() {
        let img = Image::from_fn(8, 4, |i, _| Vec4::splat(i as f32));
        let map = EnvMap::new(Projection::LatLong, img).unwrap();
        // halfway between the last column and the first
        let v = map.sample_bilinear(TexCoord::new(1.0, 0.5), 0);
        assert!((v.x - 3.5).abs() < 1e-6, "{v}");
    }

    #[test]
    fn cube_tap_past_edge_reads_neighbour_face() {
        let faces: [Image; 6] = std::array::from_fn(|k| Image::new(4, 4, Vec4::splat(k as f32)));
        let map = EnvMap::from_faces(&faces).unwrap();
        // right of +Z's right edge is +X
        assert_eq!(map.fetch(0, 4, 4, 1), Some(Vec4::splat(0.0)));
        // above +Z's top edge is +Y
        assert_eq!(map.fetch(0, 4, 1, -1), Some(Vec4::splat(2.0)));
        // left of +X is +Z, right of +X is -Z
        assert_eq!(map.fetch(0, 0, -1, 2), Some(Vec4::splat(4.0)));
        assert_eq!(map.fetch(0, 0, 4, 2), Some(Vec4::splat(5.0)));
    }

    #[test]
    fn disc_taps_outside_are_dropped() {
        let img = Image::from_fn(8, 8, |i, j| {
            let x = (i as f64 + 0.5) / 4.0 - 1.0;
            let y = (j as f64 + 0.5) / 4.0 - 1.0;
            if x * x + y * y <= 1.0 {
                Vec4::ONE
            } else {
                Vec4::ZERO
            }
        });
        let map = EnvMap::new(Projection::Sphere, img).unwrap();
        // at the very rim, the sample is still the disc's colour, not darkened
        let v = map.sample_bilinear(TexCoord::new(0.999, 0.5), 0);
        assert_eq!(v, Vec4::ONE);
    }
}
