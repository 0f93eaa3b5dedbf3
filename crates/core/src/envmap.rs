//! An environment map: a projection and a chain of mip levels.
//!
//! Level 0 is the full-resolution image; level `k` of a map whose faces are `N` texels wide has
//! `max(1, N >> k)` texels across (and the same aspect). A cube map stores its six faces stacked
//! top to bottom in one `N` x `6N` image, in face order +X, -X, +Y, -Y, +Z, -Z.

use crate::{Image, ImageRef, Projection};
use glam::Vec4;
use rayon::prelude::*;
use std::fmt;

/// The image does not have the shape its projection needs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShapeError {
    /// The projection asked for.
    pub projection: Projection,
    /// Width of the image offered.
    pub width: u32,
    /// Height of the image offered.
    pub height: u32,
}

impl fmt::Display for ShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let need = match self.projection {
            Projection::LatLong => "a 2:1 image",
            Projection::Cube => "six square faces stacked into an N x 6N image",
            _ => "a square image",
        };
        write!(
            f,
            "a {} map needs {}, got {}x{}",
            self.projection, need, self.width, self.height
        )
    }
}

impl std::error::Error for ShapeError {}

/// An environment map: a projection and its mip levels.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMap {
    projection: Projection,
    levels: Vec<Image>,
}

impl EnvMap {
    /// An environment map with one level. Fails when the image's shape does not fit the
    /// projection (lat-long 2:1, cube `N` x `6N`, the others square, nothing empty).
    pub fn new(projection: Projection, base: Image) -> Result<Self, ShapeError> {
        let (w, h) = (base.width(), base.height());
        let ok = w > 0
            && h > 0
            && match projection {
                Projection::LatLong => w == 2 * h,
                Projection::Cube => h == 6 * w,
                _ => w == h,
            };
        if !ok {
            return Err(ShapeError {
                projection,
                width: w,
                height: h,
            });
        }
        Ok(EnvMap {
            projection,
            levels: vec![base],
        })
    }

    /// A cube map from six square faces of equal size, in face order.
    pub fn from_faces(faces: &[Image; 6]) -> Result<Self, ShapeError> {
        let n = faces[0].width();
        if faces.iter().any(|f| f.width() != n || f.height() != n) {
            let bad = faces
                .iter()
                .find(|f| f.width() != n || f.height() != n)
                .unwrap_or(&faces[0]);
            return Err(ShapeError {
                projection: Projection::Cube,
                width: bad.width(),
                height: bad.height(),
            });
        }
        let mut base = Image::new(n, 6 * n, Vec4::ZERO);
        for (k, f) in faces.iter().enumerate() {
            base.paste(f, 0, k as u32 * n);
        }
        EnvMap::new(Projection::Cube, base)
    }

    /// The projection.
    pub fn projection(&self) -> Projection {
        self.projection
    }

    /// Level 0.
    pub fn base(&self) -> &Image {
        &self.levels[0]
    }

    /// All levels, level 0 first.
    pub fn levels(&self) -> &[Image] {
        &self.levels
    }

    /// A 64-bit hash of the projection, the size and the bit patterns of level 0's texels:
    /// the same on every machine and in every run (a key for maps made from this one).
    pub fn content_hash(&self) -> u64 {
        let mut h = Hasher64::new(self.projection as u64);
        let base = self.base();
        h.word(base.width() as u64);
        h.word(base.height() as u64);
        for t in base.texels() {
            let [a, b, c, d] = t.to_array().map(f32::to_bits);
            h.word((a as u64) << 32 | b as u64);
            h.word((c as u64) << 32 | d as u64);
        }
        h.finish()
    }

    /// Consumes the map, returning level 0.
    pub fn into_base(mut self) -> Image {
        self.levels.swap_remove(0)
    }

    /// A map of projection `to` and `size` (see [`Projection::image_size`]) whose texel
    /// `(i, j)` of face `face` is `texel(face, i, j, w, h)`, faces `w` x `h` (one face but for
    /// cube maps). Rows are filled in parallel and reported to `progress` as they finish; the
    /// result does not depend on the number of threads.
    ///
    /// ```
    /// use mirrorball_core::{EnvMap, Projection};
    /// let m = EnvMap::from_fn(Projection::Cube, 4, &|_| {}, |face, i, j, _, _| {
    ///     glam::Vec4::new(face as f32, i as f32, j as f32, 1.0)
    /// });
    /// assert_eq!(m.texel(0, 5, 3, 1).x, 5.0);
    /// ```
    pub fn from_fn(
        to: Projection,
        size: u32,
        progress: &(dyn Fn(u64) + Sync),
        texel: impl Fn(u8, u32, u32, u32, u32) -> Vec4 + Sync,
    ) -> EnvMap {
        crate::resample::fill_map(to, size, progress, texel)
    }

    /// The map's size as [`Projection::image_size`] takes it: the face edge of a cube map,
    /// the height of a lat-long map, the edge of a square map.
    pub fn size(&self) -> u32 {
        let (w, h) = self.face_size(0);
        match self.projection {
            Projection::LatLong => h,
            _ => w,
        }
    }

    /// `Ok` when the map can be read as a matcap: a square 2D image (any projection but a
    /// cube map), read by the eye-space normal as `uv = n.xy / 2 + 1/2`.
    pub fn check_matcap(&self) -> Result<(), NotAMatcap> {
        let (w, h) = self.face_size(0);
        if w != h || self.projection == Projection::Cube {
            return Err(NotAMatcap {
                width: w,
                height: h,
                projection: self.projection,
            });
        }
        Ok(())
    }

    /// Width and height of one face at `level` (the whole image for non-cube maps).
    pub fn face_size(&self, level: usize) -> (u32, u32) {
        let img = &self.levels[level];
        match self.projection {
            Projection::Cube => (img.width(), img.width()),
            _ => (img.width(), img.height()),
        }
    }

    /// Face `face` of `level` as its own image (the whole image for non-cube maps).
    pub fn face(&self, level: usize, face: u8) -> Image {
        self.face_view(level, face).to_image()
    }

    /// Face `face` of `level` borrowed, with no copy (the whole image for non-cube maps).
    pub fn face_view(&self, level: usize, face: u8) -> ImageRef<'_> {
        let img = &self.levels[level];
        match self.projection {
            Projection::Cube => {
                let n = img.width();
                img.rows(face as u32 * n, n)
            }
            _ => img.view(),
        }
    }

    /// The same cube map with faces `a` and `b` exchanged at every level (a map of another
    /// projection is returned as it is).
    pub fn with_faces_swapped(mut self, a: u8, b: u8) -> Self {
        if self.projection == Projection::Cube && a != b {
            for img in &mut self.levels {
                let n = img.width();
                let (fa, fb) = (
                    img.crop(0, a as u32 * n, n, n),
                    img.crop(0, b as u32 * n, n, n),
                );
                img.paste(&fb, 0, a as u32 * n);
                img.paste(&fa, 0, b as u32 * n);
            }
        }
        self
    }

    /// Texel `(i, j)` of `face` at `level`, all in range.
    #[inline]
    pub fn texel(&self, level: usize, face: u8, i: u32, j: u32) -> Vec4 {
        let img = &self.levels[level];
        let row = if self.projection == Projection::Cube {
            face as u32 * img.width() + j
        } else {
            j
        };
        img.get(i, row)
    }

    /// Replaces the levels above 0 by a full mip chain down to one texel, each level the box
    /// average of the one above (disc maps average colour over the disc only, weighted by alpha).
    pub fn build_mips(&mut self) {
        self.build_mips_to(usize::MAX);
    }

    /// Rebuilds the mip chain down to `levels` levels at most (level 0 included), or to 1 x 1
    /// when that comes first: the first levels of the full chain, no more.
    pub fn build_mips_to(&mut self, levels: usize) {
        self.levels.truncate(1);
        while self.levels.len() < levels {
            let (w, h) = self.face_size(self.levels.len() - 1);
            if w == 1 && h == 1 {
                break;
            }
            let next = downsample(self.projection, self.levels.last().unwrap());
            self.levels.push(next);
        }
    }

    /// The same map with a full mip chain.
    pub fn with_mips(mut self) -> Self {
        self.build_mips();
        self
    }

    /// A map of `levels`, largest first, each the shape of the level before it halved
    /// (rounded down, at least 1). Returns `None` when a level's size is wrong.
    ///
    /// ```
    /// use mirrorball_core::{EnvMap, Image, Projection};
    /// let levels = vec![Image::new(8, 4, glam::Vec4::ONE), Image::new(4, 2, glam::Vec4::ONE)];
    /// assert_eq!(EnvMap::with_levels(Projection::LatLong, levels).unwrap().levels().len(), 2);
    /// let wrong = vec![Image::new(8, 4, glam::Vec4::ONE), Image::new(3, 2, glam::Vec4::ONE)];
    /// assert!(EnvMap::with_levels(Projection::LatLong, wrong).is_none());
    /// ```
    pub fn with_levels(projection: Projection, levels: Vec<Image>) -> Option<Self> {
        let mut it = levels.into_iter();
        let mut map = EnvMap::new(projection, it.next()?).ok()?;
        for img in it {
            let (w, h) = map.face_size(map.levels.len() - 1);
            let (ew, eh) = ((w >> 1).max(1), (h >> 1).max(1));
            let ok = match projection {
                Projection::Cube => img.width() == ew && img.height() == 6 * ew,
                _ => img.width() == ew && img.height() == eh,
            };
            if !ok {
                return None;
            }
            map.levels.push(img);
        }
        Some(map)
    }
}

/// Box weights of the source texels covering output texel `o` when `n_src` texels shrink to
/// `n_dst`: pairs of (source index, weight), weights summing to 1.
fn box_taps(o: u32, n_src: u32, n_dst: u32) -> Vec<(u32, f32)> {
    let scale = n_src as f64 / n_dst as f64;
    let x0 = o as f64 * scale;
    let x1 = x0 + scale;
    let mut taps = Vec::new();
    let mut i = x0.floor() as u32;
    while (i as f64) < x1 && i < n_src {
        let lo = (i as f64).max(x0);
        let hi = ((i + 1) as f64).min(x1);
        if hi > lo {
            taps.push((i, ((hi - lo) / scale) as f32));
        }
        i += 1;
    }
    taps
}

fn downsample_face(src: ImageRef<'_>, w: u32, h: u32, alpha_weighted: bool) -> Image {
    let xt: Vec<_> = (0..w).map(|i| box_taps(i, src.width(), w)).collect();
    let yt: Vec<_> = (0..h).map(|j| box_taps(j, src.height(), h)).collect();
    Image::from_fn(w, h, |i, j| {
        let mut sum = Vec4::ZERO;
        for &(sj, wy) in &yt[j as usize] {
            for &(si, wx) in &xt[i as usize] {
                let t = src.get(si, sj);
                let wgt = wx * wy;
                if alpha_weighted {
                    sum += Vec4::new(t.x * t.w, t.y * t.w, t.z * t.w, t.w) * wgt;
                } else {
                    sum += t * wgt;
                }
            }
        }
        if alpha_weighted {
            if sum.w > 0.0 {
                Vec4::new(sum.x / sum.w, sum.y / sum.w, sum.z / sum.w, sum.w)
            } else {
                Vec4::ZERO
            }
        } else {
            sum
        }
    })
}

fn downsample(projection: Projection, img: &Image) -> Image {
    match projection {
        Projection::Cube => {
            let n = img.width();
            let m = (n >> 1).max(1);
            let faces: Vec<Image> = (0..6u32)
                .into_par_iter()
                .map(|f| downsample_face(img.rows(f * n, n), m, m, false))
                .collect();
            let mut out = Image::new(m, 6 * m, Vec4::ZERO);
            for (k, f) in faces.iter().enumerate() {
                out.paste(f, 0, k as u32 * m);
            }
            out
        }
        p => {
            let w = (img.width() >> 1).max(1);
            let h = (img.height() >> 1).max(1);
            downsample_face(img.view(), w, h, p.is_disc())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_are_checked() {
        let sq = Image::new(8, 8, Vec4::ONE);
        assert!(EnvMap::new(Projection::LatLong, sq.clone()).is_err());
        assert!(EnvMap::new(Projection::Sphere, sq.clone()).is_ok());
        assert!(EnvMap::new(Projection::Cube, sq).is_err());
        assert!(EnvMap::new(Projection::Cube, Image::new(8, 48, Vec4::ONE)).is_ok());
        let e = EnvMap::new(Projection::LatLong, Image::new(1000, 700, Vec4::ONE)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a latlong map needs a 2:1 image, got 1000x700"
        );
    }

    #[test]
    fn mips_halve_and_average() {
        let img = Image::from_fn(6, 3, |i, _| Vec4::splat(i as f32));
        let map = EnvMap::new(Projection::LatLong, img).unwrap().with_mips();
        let sizes: Vec<_> = (0..map.levels().len()).map(|k| map.face_size(k)).collect();
        assert_eq!(sizes, vec![(6, 3), (3, 1), (1, 1)]);
        // level 1 column 0 averages columns 0 and 1 of level 0
        assert!((map.levels()[1].get(0, 0).x - 0.5).abs() < 1e-6);
        // the last level is the mean of everything
        assert!((map.levels()[2].get(0, 0).x - 2.5).abs() < 1e-5);
    }

    #[test]
    fn cube_mips_keep_faces_apart() {
        let faces: [Image; 6] = std::array::from_fn(|k| Image::new(4, 4, Vec4::splat(k as f32)));
        let map = EnvMap::from_faces(&faces).unwrap().with_mips();
        assert_eq!(map.levels().len(), 3);
        for k in 0..6u8 {
            assert_eq!(map.texel(2, k, 0, 0), Vec4::splat(k as f32));
        }
    }
}

/// A map that cannot be read as a matcap (see [`EnvMap::check_matcap`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotAMatcap {
    /// Face width of the map.
    pub width: u32,
    /// Face height of the map.
    pub height: u32,
    /// Its projection.
    pub projection: Projection,
}

impl fmt::Display for NotAMatcap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "a matcap must be a square image, got a {}x{} {} map",
            self.width, self.height, self.projection
        )
    }
}

impl std::error::Error for NotAMatcap {}

/// A 64-bit hash of a stream of words: each word mixed in by a multiply and a rotation, the
/// total through SplitMix64's finaliser. Own code, so its values never change with a
/// dependency.
#[derive(Clone, Copy, Debug)]
pub struct Hasher64(u64);

impl Hasher64 {
    /// A hash started from `seed`.
    pub fn new(seed: u64) -> Hasher64 {
        Hasher64(seed ^ 0x243F_6A88_85A3_08D3)
    }

    /// Mixes in one word.
    #[inline]
    pub fn word(&mut self, w: u64) {
        self.0 = (self.0 ^ w.wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .rotate_left(29)
            .wrapping_mul(0xBF58_476D_1CE4_E5B9);
    }

    /// The hash.
    pub fn finish(self) -> u64 {
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}
