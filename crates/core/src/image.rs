//! Linear-light RGBA images.
//!
//! Every texel is four `f32` (red, green, blue, alpha) in linear light, stored row by row, top
//! row first: texel `(i, j)` is column `i` from the left and row `j` from the top, at index
//! `j * width + i`. Its centre sits at `((i + 0.5) / width, (j + 0.5) / height)` in normalised
//! image coordinates.

use glam::Vec4;

/// Where [`zeroed_texels`] takes its buffers from, when a program has said
/// ([`set_zeroed_texels`]).
static ZEROED: std::sync::OnceLock<fn(usize) -> Vec<Vec4>> = std::sync::OnceLock::new();

/// Makes [`zeroed_texels`] take its buffers from `source`, which must give `n` texels of zero:
/// a program that can ask its allocator for zeroed memory (pages the kernel clears on first
/// touch, by the thread that fills them) saves the pass of zeros. The first call wins.
pub fn set_zeroed_texels(source: fn(usize) -> Vec<Vec4>) {
    let _ = ZEROED.set(source);
}

/// `n` texels of zero: from the source [`set_zeroed_texels`] gave, or else written by every
/// thread, so that the first touch of a large buffer's pages (the kernel clearing each fresh
/// page) is shared out instead of falling to one thread writing zeros before a parallel fill.
pub fn zeroed_texels(n: usize) -> Vec<Vec4> {
    use rayon::prelude::*;
    if let Some(source) = ZEROED.get() {
        let data = source(n);
        debug_assert!(data.len() == n && data.iter().take(64).all(|t| *t == Vec4::ZERO));
        return data;
    }
    let mut data = Vec::with_capacity(n);
    data.par_extend(rayon::iter::repeat_n(Vec4::ZERO, n));
    data
}

/// A linear-light RGBA image, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    data: Vec<Vec4>,
}

impl Image {
    /// A `width` x `height` image filled with `value`.
    pub fn new(width: u32, height: u32, value: Vec4) -> Self {
        Image {
            width,
            height,
            data: if value == Vec4::ZERO {
                zeroed_texels(width as usize * height as usize)
            } else {
                vec![value; width as usize * height as usize]
            },
        }
    }

    /// Wraps texels stored top row first. Returns `None` when `data.len() != width * height`.
    pub fn from_texels(width: u32, height: u32, data: Vec<Vec4>) -> Option<Self> {
        (data.len() == width as usize * height as usize).then_some(Image {
            width,
            height,
            data,
        })
    }

    /// An image whose texel `(i, j)` is `f(i, j)`, evaluated in parallel rows.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(u32, u32) -> Vec4 + Sync) -> Self {
        use rayon::prelude::*;
        let mut data = zeroed_texels(width as usize * height as usize);
        if width > 0 {
            data.par_chunks_mut(width as usize)
                .enumerate()
                .for_each(|(j, row)| {
                    for (i, t) in row.iter_mut().enumerate() {
                        *t = f(i as u32, j as u32);
                    }
                });
        }
        Image {
            width,
            height,
            data,
        }
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of texels.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// True when the image has no texels.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The texels, top row first.
    pub fn texels(&self) -> &[Vec4] {
        &self.data
    }

    /// The texels, top row first, mutable.
    pub fn texels_mut(&mut self) -> &mut [Vec4] {
        &mut self.data
    }

    /// Texel `(i, j)`. Panics when out of range.
    #[inline]
    pub fn get(&self, i: u32, j: u32) -> Vec4 {
        self.data[j as usize * self.width as usize + i as usize]
    }

    /// Sets texel `(i, j)`. Panics when out of range.
    #[inline]
    pub fn set(&mut self, i: u32, j: u32, value: Vec4) {
        let w = self.width as usize;
        self.data[j as usize * w + i as usize] = value;
    }

    /// One row of texels.
    pub fn row(&self, j: u32) -> &[Vec4] {
        let w = self.width as usize;
        &self.data[j as usize * w..(j as usize + 1) * w]
    }

    /// Copies the `w` x `h` rectangle whose top-left texel is `(x, y)`.
    /// Panics when the rectangle does not fit.
    pub fn crop(&self, x: u32, y: u32, w: u32, h: u32) -> Image {
        assert!(
            x + w <= self.width && y + h <= self.height,
            "crop out of range"
        );
        let mut data = Vec::with_capacity(w as usize * h as usize);
        for j in y..y + h {
            let row = self.row(j);
            data.extend_from_slice(&row[x as usize..(x + w) as usize]);
        }
        Image {
            width: w,
            height: h,
            data,
        }
    }

    /// Copies `src` into this image with its top-left texel at `(x, y)`.
    /// Panics when it does not fit.
    pub fn paste(&mut self, src: &Image, x: u32, y: u32) {
        assert!(
            x + src.width <= self.width && y + src.height <= self.height,
            "paste out of range"
        );
        let w = self.width as usize;
        for j in 0..src.height {
            let dst = (y + j) as usize * w + x as usize;
            self.data[dst..dst + src.width as usize].copy_from_slice(src.row(j));
        }
    }

    /// The image turned by 180 degrees.
    pub fn rotated_180(&self) -> Image {
        let mut data = self.data.clone();
        data.reverse();
        Image {
            width: self.width,
            height: self.height,
            data,
        }
    }

    /// Every texel's colour multiplied by `factor` (alpha unchanged).
    pub fn scaled(&self, factor: f32) -> Image {
        self.view().scaled(factor)
    }

    /// The image borrowed as an [`ImageRef`].
    pub fn view(&self) -> ImageRef<'_> {
        ImageRef {
            width: self.width,
            height: self.height,
            data: &self.data,
        }
    }

    /// Rows `y..y + h` borrowed as an image of their own (a cube face of a stacked cube, with
    /// no copy). Panics when they do not fit.
    pub fn rows(&self, y: u32, h: u32) -> ImageRef<'_> {
        assert!(y + h <= self.height, "rows out of range");
        let w = self.width as usize;
        ImageRef {
            width: self.width,
            height: h,
            data: &self.data[y as usize * w..(y + h) as usize * w],
        }
    }
}

/// An image borrowed: the width, the height and the texels, top row first, of an [`Image`]
/// or of a band of its rows.
#[derive(Clone, Copy, Debug)]
pub struct ImageRef<'a> {
    width: u32,
    height: u32,
    data: &'a [Vec4],
}

impl<'a> ImageRef<'a> {
    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, top row first.
    pub fn texels(&self) -> &'a [Vec4] {
        self.data
    }

    /// Texel `(i, j)`. Panics when out of range.
    #[inline]
    pub fn get(&self, i: u32, j: u32) -> Vec4 {
        self.data[j as usize * self.width as usize + i as usize]
    }

    /// Row `j`. Panics when out of range.
    #[inline]
    pub fn row(&self, j: u32) -> &'a [Vec4] {
        let w = self.width as usize;
        &self.data[j as usize * w..(j as usize + 1) * w]
    }

    /// A copy with red, green and blue multiplied by `factor` (alpha kept).
    pub fn scaled(&self, factor: f32) -> Image {
        let s = Vec4::new(factor, factor, factor, 1.0);
        Image {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(|&t| t * s).collect(),
        }
    }

    /// An owned copy.
    pub fn to_image(&self) -> Image {
        Image {
            width: self.width,
            height: self.height,
            data: self.data.to_vec(),
        }
    }
}

/// An image read a band of rows at a time: one stored ([`ImageRef`]) or one computed as it is
/// read ([`crate::Resampler`]), so that a writer can encode an image band by band without all of
/// it in memory.
pub trait RowSource: Sync {
    /// Width and height in texels.
    fn size(&self) -> (u32, u32);

    /// Rows `y0..y0 + n`, top row first: borrowed where the image is stored, else computed
    /// into `scratch`. Panics when they do not fit.
    fn rows<'s>(&'s self, y0: u32, n: u32, scratch: &'s mut Vec<Vec4>) -> &'s [Vec4];
}

impl RowSource for ImageRef<'_> {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn rows<'s>(&'s self, y0: u32, n: u32, _: &'s mut Vec<Vec4>) -> &'s [Vec4] {
        assert!(y0 + n <= self.height, "rows out of range");
        let w = self.width as usize;
        &self.data[y0 as usize * w..(y0 + n) as usize * w]
    }
}

/// Rows `y0..y0 + height` of a [`RowSource`], as an image of their own (a cube face of a
/// stacked map).
#[derive(Clone, Copy)]
pub struct RowBand<'a> {
    /// The image the rows are taken from.
    pub source: &'a dyn RowSource,
    /// Its first row taken.
    pub y0: u32,
    /// How many rows are taken.
    pub height: u32,
}

impl RowSource for RowBand<'_> {
    fn size(&self) -> (u32, u32) {
        (self.source.size().0, self.height)
    }

    fn rows<'s>(&'s self, y0: u32, n: u32, scratch: &'s mut Vec<Vec4>) -> &'s [Vec4] {
        assert!(y0 + n <= self.height, "rows out of range");
        self.source.rows(self.y0 + y0, n, scratch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_borrow_the_texels_a_crop_copies() {
        let img = Image::from_fn(3, 8, |i, j| Vec4::new(i as f32, j as f32, 0.0, 1.0));
        let band = img.rows(2, 3);
        assert_eq!((band.width(), band.height()), (3, 3));
        assert_eq!(band.to_image(), img.crop(0, 2, 3, 3));
        assert_eq!(band.get(1, 2), img.get(1, 4));
        assert_eq!(band.row(0), img.row(2));
        assert_eq!(band.scaled(2.0).get(2, 0), Vec4::new(4.0, 4.0, 0.0, 1.0));
    }

    #[test]
    fn a_band_of_a_row_source_is_those_rows() {
        let img = Image::from_fn(3, 8, |i, j| Vec4::new(i as f32, j as f32, 0.0, 1.0));
        let view = img.view();
        let band = RowBand {
            source: &view,
            y0: 4,
            height: 4,
        };
        assert_eq!(band.size(), (3, 4));
        let mut scratch = Vec::new();
        assert_eq!(band.rows(1, 2, &mut scratch), img.rows(5, 2).texels());
        let past = std::panic::AssertUnwindSafe(|| band.rows(3, 2, &mut Vec::new()).len());
        assert!(std::panic::catch_unwind(past).is_err());
    }

    #[test]
    fn crop_paste_round_trip() {
        let img = Image::from_fn(5, 4, |i, j| Vec4::new(i as f32, j as f32, 0.0, 1.0));
        let part = img.crop(1, 2, 3, 2);
        assert_eq!(part.get(0, 0), Vec4::new(1.0, 2.0, 0.0, 1.0));
        assert_eq!(part.get(2, 1), Vec4::new(3.0, 3.0, 0.0, 1.0));
        let mut blank = Image::new(5, 4, Vec4::ZERO);
        blank.paste(&part, 1, 2);
        assert_eq!(blank.get(3, 3), img.get(3, 3));
        assert_eq!(blank.get(0, 0), Vec4::ZERO);
    }

    #[test]
    fn rotate_180_moves_corners() {
        let img = Image::from_fn(3, 2, |i, j| Vec4::splat((j * 3 + i) as f32));
        let r = img.rotated_180();
        assert_eq!(r.get(0, 0), img.get(2, 1));
        assert_eq!(r.get(2, 1), img.get(0, 0));
    }

    #[test]
    fn from_texels_checks_length() {
        assert!(Image::from_texels(2, 2, vec![Vec4::ZERO; 3]).is_none());
        assert!(Image::from_texels(2, 2, vec![Vec4::ZERO; 4]).is_some());
    }
}
