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

use crate::{EnvMap, Filter, Image, Orientation, Projection, TexCoord};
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
    let from = src.projection();
    let top = src.levels().len() - 1;
    let orient = opts.orientation;
    let identity = orient.is_identity();
    let (ow, oh) = to.face_size(size);
    let interpolate_only = opts.filter == Filter::Nearest
        || max_footprint(src, to, ow, oh) <= std::f64::consts::SQRT_2;
    let source_coord = |d: DVec3| -> Option<TexCoord> {
        let s = if identity {
            d
        } else {
            orient.source_dir(d).normalize()
        };
        from.unit_dir_to_coord_fast(s)
    };
    // a lat-long output's texel centres from per-row and per-column sines and cosines
    let (ow, oh) = to.image_size(size);
    type SinCos = Vec<(f64, f64)>;
    let (rows, cols): (SinCos, SinCos) = if to == Projection::LatLong {
        (
            (0..oh)
                .map(|j| (std::f64::consts::PI * (j as f64 + 0.5) / oh as f64).sin_cos())
                .collect(),
            (0..ow)
                .map(|i| {
                    (2.0 * std::f64::consts::PI * ((i as f64 + 0.5) / ow as f64 - 0.5)).sin_cos()
                })
                .collect(),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    let centre_dir = |c: TexCoord, i: u32, j: u32| -> Option<DVec3> {
        if to == Projection::LatLong {
            let (st, ct) = rows[j as usize];
            let (sp, cp) = cols[i as usize];
            Some(DVec3::new(st * sp, ct, -st * cp))
        } else {
            to.coord_to_dir(c)
        }
    };
    if interpolate_only && from == Projection::LatLong && opts.filter == Filter::Bilinear {
        return latlong_rows(src, to, size, &orient, &centre_dir, progress);
    }
    fill_map(to, size, progress, |face, i, j, w, h| {
        let centre = TexCoord::centre(face, i, j, w, h);
        let Some(d) = centre_dir(centre, i, j) else {
            return Vec4::ZERO;
        };
        let Some(sc) = source_coord(d) else {
            return src.sample_coord(TexCoord::new(1.0, 0.5), 0, opts.filter);
        };
        let mut value;
        let l = if interpolate_only {
            1.0
        } else {
            let out_sa = to.density(centre) / (w as f64 * h as f64);
            (out_sa / source_texel_solid_angle(src, sc)).sqrt()
        };
        if l <= std::f64::consts::SQRT_2 {
            value = src.sample_coord(sc, 0, opts.filter);
        } else {
            let level = ((l / 4.0).log2().ceil().max(0.0) as usize).min(top);
            let k = ((l / (1u64 << level) as f64).ceil() as u32).clamp(2, 16);
            let (sum, wsum) = integrate_texel(to, face, i, j, w, h, k, |d| {
                source_coord(d).map(|c| src.sample_coord(c, level, Filter::Bilinear))
            });
            value = if wsum > 0.0 {
                sum / wsum as f32
            } else {
                src.sample_coord(sc, 0, opts.filter)
            };
        }
        if to.is_disc() {
            value.w = if value.w > 0.0 { value.w } else { 1.0 };
        }
        value
    })
}

/// Rows of [`latlong_rows`]'s bands, and texels of its spans.
const BAND: usize = 8;
const SPAN: usize = 64;

/// Interpolating a lat-long source, a span of a row at a time: the directions of the span's
/// texel centres, then their lat-long coordinates in a loop the compiler can vectorise, then
/// the bilinear taps. The result is the same texel for texel as the general path.
fn latlong_rows(
    src: &EnvMap,
    to: Projection,
    size: u32,
    orient: &Orientation,
    centre_dir: &(impl Fn(TexCoord, u32, u32) -> Option<DVec3> + Sync),
    progress: &(dyn Fn(u64) + Sync),
) -> EnvMap {
    let identity = orient.is_identity();
    let (width, height) = to.image_size(size);
    let fh = to.face_size(size).1;
    let n = width as usize;
    // texels `i0..i0 + out.len()` of row `row`
    let span = |row: u32, i0: usize, out: &mut [Vec4]| {
        let (face, j) = ((row / fh) as u8, row % fh);
        let m = out.len();
        let (mut x, mut y, mut z) = ([0f32; SPAN], [0f32; SPAN], [0f32; SPAN]);
        let mut valid = [false; SPAN];
        if to == Projection::Cube && identity {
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
                if let Some(d) = centre_dir(c, i, j) {
                    let s = if identity {
                        d
                    } else {
                        orient.source_dir(d).normalize()
                    };
                    (x[k], y[k], z[k], valid[k]) = (s.x as f32, s.y as f32, s.z as f32, true);
                }
            }
        }
        let (mut u, mut v) = ([0f32; SPAN], [0f32; SPAN]);
        for k in 0..m {
            (u[k], v[k]) = crate::latlong::dir_to_uv_f32(x[k], y[k], z[k]);
        }
        for k in 0..m {
            if valid[k] {
                let mut t = src.sample_latlong_uv(u[k], v[k]);
                if to.is_disc() && t.w <= 0.0 {
                    t.w = 1.0;
                }
                out[k] = t;
            }
        }
    };
    let mut data = crate::image::zeroed_texels(n * height as usize);
    // bands of rows, a span of columns at a time across the band: the source texels a span
    // reads stay in cache for the band's next row, even where rows sweep across the source
    // (cube faces about the poles)
    data.par_chunks_mut(n * BAND)
        .enumerate()
        .for_each(|(band, out)| {
            let rows = out.len() / n;
            for i0 in (0..n).step_by(SPAN) {
                let i1 = (i0 + SPAN).min(n);
                for r in 0..rows {
                    let row = (band * BAND + r) as u32;
                    span(row, i0, &mut out[r * n + i0..r * n + i1]);
                }
            }
            progress(rows as u64);
        });
    let img = Image::from_texels(width, height, data).expect("size matches");
    EnvMap::new(to, img).expect("shape matches the projection")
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
}
