//! Resampling an environment map into any projection at any size.
//!
//! Every output texel is computed on its own from its exact centre direction, so the result is
//! the same whatever the number of threads.
//!
//! - Enlarging (an output texel covers less solid angle than a source texel): the source is
//!   interpolated at the output texel's centre.
//! - Shrinking: the source is integrated over the output texel's solid angle. The output texel is
//!   split into `k` x `k` cells sampled at their centres, each weighted by the solid angle it
//!   covers, and each reading the source from the mip level whose texels are about as large as a
//!   cell. An 8192 x 4096 lat-long becoming a 32-texel cube gives each texel the area average of
//!   what it covers, with no aliasing.
//!
//! The footprint ratio `L = sqrt(solid angle of the output texel / solid angle of the source
//! texel under it)` decides: `L <= sqrt(2)` interpolates (a bilinear tap already spans two
//! source texels, as a GPU's mip selection rounds to the nearest level); otherwise the level is
//! `max(0, ceil(log2(L / 4)))` (clamped to the levels present) and `k = ceil(L / 2^level)`
//! (between 2 and 4, or up to 16 when the source has too few levels).

use crate::{EnvMap, Filter, Image, Orientation, Projection, RowSource, TexCoord};
use glam::{DVec3, Vec4};
use rayon::prelude::*;

/// Options of [`resample`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ResampleOptions {
    /// Filter used to read the source (default bilinear). With `Nearest` every output texel
    /// reads the single source texel under its centre (no area integration).
    pub filter: Filter,
    /// Rotation and mirroring applied to the environment (default none).
    pub orientation: Orientation,
}

/// Solid angle of the source texel under coordinate `c` at level 0, as the footprint measure.
/// A lat-long texel near a pole is much narrower than it is tall; it counts as the square of
/// its height, so the poles are filtered no wider than the rows are apart.
fn source_texel_solid_angle(src: &EnvMap, c: TexCoord) -> f64 {
    let (w, h) = src.face_size(0);
    let p = src.projection();
    match p {
        Projection::LatLong => {
            let side = std::f64::consts::PI / h as f64;
            side * side
        }
        _ => {
            let d = p.density(c).max(p.density(TexCoord::new(0.5, 0.5)) * 1e-3);
            d / (w as f64 * h as f64)
        }
    }
}

/// An upper bound of the footprint ratio over a whole output map, from the largest output
/// texel and the smallest source footprint.
fn max_footprint(src: &EnvMap, to: Projection, w: u32, h: u32) -> f64 {
    use std::f64::consts::PI;
    let area = w as f64 * h as f64;
    let out = match to {
        Projection::LatLong => 2.0 * PI * PI,
        Projection::Cube => 4.0,
        Projection::Sphere => crate::sphere::DENSITY,
        Projection::Angular => 4.0 * PI * PI,
        Projection::Octahedral => crate::octahedral::DENSITY,
    } / area;
    let (sw, sh) = src.face_size(0);
    let sarea = sw as f64 * sh as f64;
    let centre = src.projection().density(TexCoord::new(0.5, 0.5));
    let min_src = match src.projection() {
        Projection::LatLong => (PI / sh as f64).powi(2),
        Projection::Cube => 4.0 / 3f64.powf(1.5) / sarea,
        Projection::Angular => centre * 1e-3 / sarea,
        _ => centre / sarea,
    };
    (out / min_src).sqrt()
}

/// How many mip levels of `src` (level 0 included) resampling it into `to` at `size` can
/// read: 1 when every output texel only interpolates, else one more than the level chosen for
/// the largest footprint (see [`resample`]). A source with at least this many levels
/// ([`EnvMap::build_mips_to`]) gives the same texels as one with the full chain, and the
/// levels past it are never built.
pub fn mip_levels_needed(src: &EnvMap, to: Projection, size: u32, filter: Filter) -> usize {
    let (w, h) = to.face_size(size);
    let l = max_footprint(src, to, w, h);
    if filter == Filter::Nearest || l <= std::f64::consts::SQRT_2 {
        return 1;
    }
    // the level `resample` picks for a footprint of l source texels
    (l / 4.0).log2().ceil().max(0.0) as usize + 1
}

/// The solid-angle-weighted sum of `f` over `k` x `k` cell centres of texel `(i, j)` of
/// `face` (faces `w` x `h`), and the sum of the weights. Cells outside a disc map's disc, or
/// where `f` gives nothing, are left out.
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_texel(
    to: Projection,
    face: u8,
    i: u32,
    j: u32,
    w: u32,
    h: u32,
    k: u32,
    f: impl Fn(DVec3) -> Option<Vec4>,
) -> (Vec4, f64) {
    let mut sum = Vec4::ZERO;
    let mut wsum = 0.0f64;
    for b in 0..k {
        for a in 0..k {
            let c = TexCoord::sub(face, i, j, a, b, k, w, h);
            let Some(value) = to.coord_to_dir(c).and_then(&f) else {
                continue;
            };
            let wgt = to.density(c).max(1e-12);
            sum += value * wgt as f32;
            wsum += wgt;
        }
    }
    (sum, wsum)
}

/// Calls `texel(face, i, j, w, h)` for every texel of a `to` map of `size`, rows in parallel,
/// reporting finished rows to `progress`.
pub(crate) fn fill_map(
    to: Projection,
    size: u32,
    progress: &(dyn Fn(u64) + Sync),
    texel: impl Fn(u8, u32, u32, u32, u32) -> Vec4 + Sync,
) -> EnvMap {
    let (width, height) = to.image_size(size);
    let (fw, fh) = to.face_size(size);
    let mut data = crate::image::zeroed_texels(width as usize * height as usize);
    data.par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(row, out)| {
            let row = row as u32;
            let (face, j) = (row / fh, row % fh);
            for (i, t) in out.iter_mut().enumerate() {
                *t = texel(face as u8, i as u32, j, fw, fh);
            }
            progress(1);
        });
    let img = Image::from_texels(width, height, data).expect("size matches");
    EnvMap::new(to, img).expect("shape matches the projection")
}

/// Resamples `src` into projection `to` at `size` (the face edge for cube maps, the height for
/// lat-long, the edge for square maps). `src` should carry a mip chain
/// ([`EnvMap::build_mips`]) when it is much larger than the output; with fewer levels the area
/// integration takes more samples from the levels present. `progress` is called with the number
/// of output rows finished (the total is `to.image_size(size).1`).
pub fn resample(
    src: &EnvMap,
    to: Projection,
    size: u32,
    opts: &ResampleOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> EnvMap {
    Resampler::new(src, to, size, opts).map(progress)
}

/// Rows of a band of [`Resampler::map`], and texels of the spans the lat-long fast path
/// computes at a time.
const BAND: usize = 8;
const SPAN: usize = 64;

/// [`resample`] as an image computed a band of rows at a time ([`RowSource`]): a writer can
/// encode the output band by band as it is computed, with no whole output map in memory. Every
/// texel is the one [`resample`] gives, whatever the bands asked for.
pub struct Resampler<'a> {
    src: &'a EnvMap,
    to: Projection,
    filter: Filter,
    orient: Orientation,
    identity: bool,
    /// every output texel interpolates the source (no area integration)
    interpolate_only: bool,
    /// a bilinear lat-long source read by [`Resampler::span`]
    fast: bool,
    /// output image and face sizes
    size: (u32, u32),
    face: (u32, u32),
    /// a lat-long output's per-row and per-column sines and cosines of its texel centres
    rows: Vec<(f64, f64)>,
    cols: Vec<(f64, f64)>,
}

impl<'a> Resampler<'a> {
    /// The resampling of `src` into `to` at `size` with `opts` (see [`resample`]).
    pub fn new(src: &'a EnvMap, to: Projection, size: u32, opts: &ResampleOptions) -> Self {
        let from = src.projection();
        let face = to.face_size(size);
        let interpolate_only = opts.filter == Filter::Nearest
            || max_footprint(src, to, face.0, face.1) <= std::f64::consts::SQRT_2;
        let (ow, oh) = to.image_size(size);
        let (rows, cols) = if to == Projection::LatLong {
            (
                (0..oh)
                    .map(|j| (std::f64::consts::PI * (j as f64 + 0.5) / oh as f64).sin_cos())
                    .collect(),
                (0..ow)
                    .map(|i| {
                        (2.0 * std::f64::consts::PI * ((i as f64 + 0.5) / ow as f64 - 0.5))
                            .sin_cos()
                    })
                    .collect(),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        Resampler {
            src,
            to,
            filter: opts.filter,
            orient: opts.orientation,
            identity: opts.orientation.is_identity(),
            interpolate_only,
            fast: interpolate_only
                && from == Projection::LatLong
                && opts.filter == Filter::Bilinear,
            size: (ow, oh),
            face,
            rows,
            cols,
        }
    }

    /// The projection resampled to.
    pub fn projection(&self) -> Projection {
        self.to
    }

    /// The whole output map, bands of rows in parallel; `progress` hears the rows finished.
    pub fn map(&self, progress: &(dyn Fn(u64) + Sync)) -> EnvMap {
        let (width, height) = self.size;
        let n = width as usize;
        let mut data = crate::image::zeroed_texels(n * height as usize);
        data.par_chunks_mut(n * BAND)
            .enumerate()
            .for_each(|(band, out)| {
                self.fill((band * BAND) as u32, out);
                progress((out.len() / n) as u64);
            });
        let img = Image::from_texels(width, height, data).expect("size matches");
        EnvMap::new(self.to, img).expect("shape matches the projection")
    }

    /// Rows `y0..` of the output image into `out` (whole rows), every texel written.
    pub fn fill(&self, y0: u32, out: &mut [Vec4]) {
        let n = self.size.0 as usize;
        let rows = out.len() / n;
        assert!(
            out.len() == rows * n && y0 as usize + rows <= self.size.1 as usize,
            "whole rows of the image"
        );
        if self.fast {
            // a span of columns at a time across the rows: the source texels a span reads stay
            // in cache for the next row, even where rows sweep across the source (cube faces
            // about the poles)
            for i0 in (0..n).step_by(SPAN) {
                let i1 = (i0 + SPAN).min(n);
                for r in 0..rows {
                    self.span(y0 + r as u32, i0, &mut out[r * n + i0..r * n + i1]);
                }
            }
            return;
        }
        let (fw, fh) = self.face;
        for (r, row) in out.chunks_exact_mut(n).enumerate() {
            let y = y0 + r as u32;
            let (face, j) = ((y / fh) as u8, y % fh);
            for (i, t) in row.iter_mut().enumerate() {
                *t = self.texel(face, i as u32, j, fw, fh);
            }
        }
    }

    /// The source coordinate of output direction `d`.
    fn source_coord(&self, d: DVec3) -> Option<TexCoord> {
        let s = if self.identity {
            d
        } else {
            self.orient.source_dir(d).normalize()
        };
        self.src.projection().unit_dir_to_coord_fast(s)
    }

    /// The direction of the centre `c` of output texel `(i, j)`.
    fn centre_dir(&self, c: TexCoord, i: u32, j: u32) -> Option<DVec3> {
        if self.to == Projection::LatLong {
            let (st, ct) = self.rows[j as usize];
            let (sp, cp) = self.cols[i as usize];
            Some(DVec3::new(st * sp, ct, -st * cp))
        } else {
            self.to.coord_to_dir(c)
        }
    }

    /// Output texel `(i, j)` of `face` (faces `w` x `h`): interpolated, or integrated over its
    /// solid angle (see the module notes).
    fn texel(&self, face: u8, i: u32, j: u32, w: u32, h: u32) -> Vec4 {
        let (src, to) = (self.src, self.to);
        let centre = TexCoord::centre(face, i, j, w, h);
        let Some(d) = self.centre_dir(centre, i, j) else {
            return Vec4::ZERO;
        };
        let Some(sc) = self.source_coord(d) else {
            return src.sample_coord(TexCoord::new(1.0, 0.5), 0, self.filter);
        };
        let mut value;
        let l = if self.interpolate_only {
            1.0
        } else {
            let out_sa = to.density(centre) / (w as f64 * h as f64);
            (out_sa / source_texel_solid_angle(src, sc)).sqrt()
        };
        if l <= std::f64::consts::SQRT_2 {
            value = src.sample_coord(sc, 0, self.filter);
        } else {
            let top = src.levels().len() - 1;
            let level = ((l / 4.0).log2().ceil().max(0.0) as usize).min(top);
            let k = ((l / (1u64 << level) as f64).ceil() as u32).clamp(2, 16);
            let (sum, wsum) = self.integrate((face, i, j), (w, h), k, level);
            value = if wsum > 0.0 {
                sum / wsum as f32
            } else {
                src.sample_coord(sc, 0, self.filter)
            };
        }
        if to.is_disc() {
            value.w = if value.w > 0.0 { value.w } else { 1.0 };
        }
        value
    }

    /// [`integrate_texel`] of output texel `(i, j)` of `face` (faces `w` x `h`) over `k` x
    /// `k` cells reading the source's `level` bilinear, the same sums: a row of cells at a
    /// time, their taps found first and read after, so that many reads are under way at once.
    fn integrate(
        &self,
        (face, i, j): (u8, u32, u32),
        (w, h): (u32, u32),
        k: u32,
        level: usize,
    ) -> (Vec4, f64) {
        const ROW: usize = 16;
        let (src, to) = (self.src, self.to);
        let texels = src.levels()[level].texels();
        let mut sum = Vec4::ZERO;
        let mut wsum = 0.0f64;
        for b in 0..k {
            // the row's cells: their source coordinates, weights and taps
            let mut cells = [None; ROW];
            for (a, cell) in cells.iter_mut().enumerate().take(k as usize) {
                let c = TexCoord::sub(face, i, j, a as u32, b, k, w, h);
                *cell = to
                    .coord_to_dir(c)
                    .and_then(|d| self.source_coord(d))
                    .map(|sc| (sc, src.bilinear_taps(sc, level), to.density(c).max(1e-12)));
            }
            for &(sc, taps, wgt) in cells.iter().take(k as usize).flatten() {
                let value = match taps {
                    Some(taps) => taps.blend(texels),
                    None => src.sample_bilinear(sc, level),
                };
                sum += value * wgt as f32;
                wsum += wgt;
            }
        }
        (sum, wsum)
    }

    /// Texels `i0..i0 + out.len()` of output row `row` from a lat-long source, bilinear: the
    /// directions of the span's texel centres, then their lat-long coordinates in a loop the
    /// compiler can vectorise, then the taps. The texels of [`Resampler::texel`] within the
    /// rounding of single-precision coordinates (within 1e-6 of the exact ones).
    fn span(&self, row: u32, i0: usize, out: &mut [Vec4]) {
        let (to, width, fh) = (self.to, self.size.0, self.face.1);
        let (face, j) = ((row / fh) as u8, row % fh);
        let m = out.len();
        let (mut x, mut y, mut z) = ([0f32; SPAN], [0f32; SPAN], [0f32; SPAN]);
        let mut valid = [false; SPAN];
        if to == Projection::Cube && self.identity {
            // cube texel centres straight from the face table, in single precision
            let b = (2.0 * (j as f64 + 0.5) / fh as f64 - 1.0) as f32;
            for k in 0..m {
                let i = i0 + k;
                let a = (2.0 * (i as f64 + 0.5) / width as f64 - 1.0) as f32;
                let d = crate::cube::face_ab_to_dir_f32(face, a, b);
                let q = 1.0 / (1.0 + a * a + b * b).sqrt();
                (x[k], y[k], z[k], valid[k]) = (d[0] * q, d[1] * q, d[2] * q, true);
            }
        } else {
            for k in 0..m {
                let i = (i0 + k) as u32;
                let c = TexCoord::centre(face, i, j, width, fh);
                if let Some(d) = self.centre_dir(c, i, j) {
                    let s = if self.identity {
                        d
                    } else {
                        self.orient.source_dir(d).normalize()
                    };
                    (x[k], y[k], z[k], valid[k]) = (s.x as f32, s.y as f32, s.z as f32, true);
                }
            }
        }
        let (mut u, mut v) = ([0f32; SPAN], [0f32; SPAN]);
        for k in 0..m {
            (u[k], v[k]) = crate::latlong::dir_to_uv_f32(x[k], y[k], z[k]);
        }
        // every texel's taps, then the reads: many reads under way at once
        let mut taps = [None; SPAN];
        for k in 0..m {
            taps[k] = self.src.latlong_taps(u[k], v[k]);
        }
        let texels = self.src.base().texels();
        for k in 0..m {
            out[k] = if valid[k] {
                let mut t = match &taps[k] {
                    Some(taps) => taps.blend(texels),
                    None => self.src.sample_latlong_uv(u[k], v[k]),
                };
                if to.is_disc() && t.w <= 0.0 {
                    t.w = 1.0;
                }
                t
            } else {
                Vec4::ZERO
            };
        }
    }
}

impl RowSource for Resampler<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn rows<'s>(&'s self, y0: u32, n: u32, scratch: &'s mut Vec<Vec4>) -> &'s [Vec4] {
        assert!(y0 + n <= self.size.1, "rows out of range");
        let len = n as usize * self.size.0 as usize;
        if scratch.len() < len {
            scratch.resize(len, Vec4::ZERO);
        }
        let out = &mut scratch[..len];
        self.fill(y0, out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn constant_map(p: Projection, size: u32) -> EnvMap {
        let (w, h) = p.image_size(size);
        EnvMap::new(p, Image::new(w, h, Vec4::new(0.25, 0.5, 1.0, 1.0))).unwrap()
    }

    #[test]
    fn constant_stays_constant_everywhere() {
        for from in Projection::ALL {
            let src = constant_map(from, 16).with_mips();
            for to in Projection::ALL {
                for size in [4, 32] {
                    let out = resample(&src, to, size, &ResampleOptions::default(), &|_| {});
                    for (k, t) in out.base().texels().iter().enumerate() {
                        if t.w == 0.0 {
                            continue; // outside a disc
                        }
                        assert!(
                            (*t - Vec4::new(0.25, 0.5, 1.0, 1.0)).abs().max_element() < 1e-5,
                            "{from} -> {to} {size}: texel {k} = {t}"
                        );
                    }
                }
            }
        }
    }

    /// The built-in sky as a lat-long of `size` rows.
    fn sky(size: u32) -> EnvMap {
        crate::Procedural::Sky.render(Projection::LatLong, size, 1, &Orientation::default())
    }

    /// Options that turn the environment off every axis.
    fn turned() -> ResampleOptions {
        ResampleOptions {
            orientation: Orientation::from_yaw_pitch_roll(20.0, 35.0, 0.0),
            ..Default::default()
        }
    }

    /// Bands of rows asked for in any order and size are the whole map's rows, bit for bit,
    /// through both paths (the lat-long fast path and the general one, interpolating and
    /// integrating) and a turned source.
    #[test]
    fn bands_of_a_resampler_are_its_map() {
        let (sky, turned) = (sky(32), turned());
        let cases = [
            (Projection::Cube, 24, ResampleOptions::default()),
            (Projection::Cube, 24, turned),
            (Projection::Sphere, 40, ResampleOptions::default()),
            (Projection::LatLong, 4, ResampleOptions::default()),
            (Projection::Cube, 3, ResampleOptions::default()),
        ];
        for (to, size, opts) in cases {
            let r = Resampler::new(&sky, to, size, &opts);
            let whole = r.map(&|_| {});
            let (w, h) = r.size();
            let mut scratch = vec![Vec4::splat(7.0); 3];
            let mut y = 0;
            for n in [5, 1, 16, 3].into_iter().cycle() {
                if y >= h {
                    break;
                }
                let n = n.min(h - y);
                let rows = r.rows(y, n, &mut scratch);
                assert_eq!(
                    rows,
                    whole.base().rows(y, n).texels(),
                    "{to} {size} rows {y}+{n}"
                );
                y += n;
            }
            assert_eq!(whole.base().width(), w);
        }
    }

    /// The lat-long fast path ([`Resampler::span`]) against the general path
    /// ([`Resampler::texel`]), texel by texel, relative to the value (at least 1): cube faces
    /// from the face table in single precision, turned, lat-long and disc outputs.
    #[test]
    fn the_fast_path_is_the_general_path() {
        let (sky, turned) = (sky(64), turned());
        let mut worst = 0f32;
        for (to, size, opts) in [
            (Projection::Cube, 40, ResampleOptions::default()),
            (Projection::Cube, 40, turned),
            (Projection::LatLong, 96, ResampleOptions::default()),
            (Projection::Sphere, 96, ResampleOptions::default()),
        ] {
            let r = Resampler::new(&sky, to, size, &opts);
            assert!(r.fast, "{to} {size} takes the fast path");
            let (w, h) = r.size();
            let (fw, fh) = r.face;
            for y in 0..h {
                let mut row = vec![Vec4::ZERO; w as usize];
                r.span(y, 0, &mut row[..SPAN.min(w as usize)]);
                for (i, t) in row.iter().enumerate().take(SPAN) {
                    let g = r.texel((y / fh) as u8, i as u32, y % fh, fw, fh);
                    let scale = g.abs().max_element().max(1.0);
                    worst = worst.max((*t - g).abs().max_element() / scale);
                }
            }
        }
        // 6.1e-6 when written
        assert!(worst < 2e-5, "{worst}");
    }
}
