//! mirrorball's own writer of scanline OpenEXR files with ZIP or ZIPS compression (and none),
//! the format every environment-map tool reads, with a faster deflate than the `exr` crate's.
//!
//! The file (OpenEXR's "file layout", single part, scanlines): the magic number and version 2,
//! the header's attributes (name, type name, 4-byte size, value; an empty name ends it), an
//! offset table of one 8-byte file position per block, and the blocks: a 4-byte first line,
//! a 4-byte size and the data. A block holds 16 lines for ZIP, 1 for ZIPS; the data of each
//! line is each channel's samples in turn, channels in name order (A, B, G, R), little-endian.
//! ZIP codes a block as OpenEXR does: the bytes split into those at even and at odd places
//! (the two halves one after the other), each byte replaced by its difference to the one
//! before plus 128 (mod 256), then zlib (mirrorball's own encoder, [`crate::deflate`]); a block that would not shrink is stored as it is.
//!
//! Blocks are coded in parallel, each on its own, so the file is the same whatever the
//! thread count.

use crate::deflate;
use crate::exr_scan::first;
use crate::metadata::Tags;
use crate::write::unrepresentable;
use half::f16;
use mirrorball_core::RowSource;
use rayon::prelude::*;
use std::io::{self, Write};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};

/// How the blocks are coded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coding {
    /// Stored as they are, 1 line a block.
    None,
    /// zlib, 1 line a block.
    Zips,
    /// zlib, 16 lines a block.
    Zip,
}

impl Coding {
    fn lines(self) -> usize {
        match self {
            Coding::Zip => 16,
            _ => 1,
        }
    }

    /// OpenEXR's number for the compression attribute.
    fn id(self) -> u8 {
        match self {
            Coding::None => 0,
            Coding::Zips => 2,
            Coding::Zip => 3,
        }
    }
}

/// Why [`write`] wrote nothing.
#[derive(Debug)]
pub enum Refusal {
    /// Writing failed.
    Io(io::Error),
    /// Some value is not finite or over the limit checked (see [`write`]).
    Unrepresentable,
}

impl From<io::Error> for Refusal {
    fn from(e: io::Error) -> Self {
        Refusal::Io(e)
    }
}

/// OpenEXR's compressions that [`write`] codes.
pub fn coding(c: crate::ExrCompression) -> Option<Coding> {
    match c {
        crate::ExrCompression::None => Some(Coding::None),
        crate::ExrCompression::Zips => Some(Coding::Zips),
        crate::ExrCompression::Zip => Some(Coding::Zip),
        _ => None,
    }
}

/// Writes `img` (colours times `factor`) as a scanline EXR file: R, G, B and, unless every
/// alpha is 1 within 1e-5 (resampling leaves alpha within rounding of 1 where the source was
/// opaque), A; `f16` samples when `half`. With `check` (the largest value the file may hold,
/// and whether alpha is held to it), nothing is written when a colour value times `factor`, or
/// an alpha value, is not finite or is over it. `progress` hears the fraction of blocks coded.
///
/// Each block's texels are read while it is coded: the checks see them there, and an image
/// computed as it is read ([`mirrorball_core::Resampler`]) is never held whole. The blocks are
/// first coded without alpha; a block that finds an alpha other than 1 stops them, and they
/// are all coded again with it (a map whose alpha differs from 1 only in its last rows costs
/// about two codings).
pub fn write(
    img: &dyn RowSource,
    factor: f32,
    (half, coding): (bool, Coding),
    check: Option<(f32, bool)>,
    tags: &Tags,
    out: &mut impl Write,
    progress: crate::write::OnProgress,
) -> Result<(), Refusal> {
    let (w, h) = img.size();
    let (w, h) = (w as usize, h as usize);
    let code = |opaque| blocks(img, factor, (half, opaque, coding), check, progress);
    let (opaque, blocks) = match code(true)? {
        Some(without_alpha) => (true, without_alpha),
        None => (
            false,
            code(false)?.expect("no alpha is checked when it is written"),
        ),
    };
    let header = header(w, h, half, channels(opaque), coding, tags);
    out.write_all(&header)?;
    // the offset table, then each block at the place it names
    let lines = coding.lines();
    let mut at = (header.len() + 8 * blocks.len()) as u64;
    for block in &blocks {
        out.write_all(&at.to_le_bytes())?;
        at += 8 + block.len() as u64;
    }
    for (b, block) in blocks.iter().enumerate() {
        out.write_all(&((b * lines) as i32).to_le_bytes())?;
        out.write_all(&(block.len() as i32).to_le_bytes())?;
        out.write_all(block)?;
    }
    Ok(())
}

/// The channels written, in name order, with their lane in a texel.
fn channels(opaque: bool) -> &'static [(&'static str, usize)] {
    if opaque {
        &[("B", 2), ("G", 1), ("R", 0)]
    } else {
        &[("A", 3), ("B", 2), ("G", 1), ("R", 0)]
    }
}

/// Every block of `img` coded, in order, or `None` when `opaque` and some alpha is not 1
/// within 1e-5.
fn blocks(
    img: &dyn RowSource,
    factor: f32,
    (half, opaque, coding): (bool, bool, Coding),
    check: Option<(f32, bool)>,
    progress: crate::write::OnProgress,
) -> Result<Option<Vec<Vec<u8>>>, Refusal> {
    let (w, h) = img.size();
    let (w, h) = (w as usize, h as usize);
    let channels = channels(opaque);
    let lines = coding.lines();
    let count = h.div_ceil(lines);
    let done = AtomicUsize::new(0);
    // set by the first block that finds an alpha other than 1 (1) or a value over the limit
    // (2): the blocks after it are not coded
    const TRANSLUCENT: u8 = 1;
    const OVER: u8 = 2;
    let stop = AtomicU8::new(0);
    let blocks: Vec<Vec<u8>> = (0..count)
        .into_par_iter()
        .map_init(Scratch::default, |scratch, b| {
            if stop.load(Ordering::Relaxed) != 0 {
                return Vec::new();
            }
            let rows = b * lines..((b + 1) * lines).min(h);
            let texels = img.rows(rows.start as u32, rows.len() as u32, &mut scratch.texels);
            let over = |c| texels.iter().any(|t| unrepresentable(t, factor, c));
            if check.is_some_and(over) {
                stop.fetch_max(OVER, Ordering::Relaxed);
                return Vec::new();
            }
            if opaque && !texels.iter().all(|t| (t.w - 1.0).abs() <= 1e-5) {
                stop.fetch_max(TRANSLUCENT, Ordering::Relaxed);
                return Vec::new();
            }
            let coded = match coding {
                Coding::None => samples(texels, w, factor, half, channels),
                _ => {
                    let t = split_samples(texels, w, factor, half, channels, &mut scratch.split);
                    zip_split(t, &mut scratch.predicted, &mut scratch.deflate)
                        .unwrap_or_else(|| samples(texels, w, factor, half, channels))
                }
            };
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_multiple_of(64) || n == count {
                progress(n as f64 / count as f64);
            }
            coded
        })
        .collect();
    match stop.into_inner() {
        0 => Ok(Some(blocks)),
        // the blocks not coded may hold a value over the limit: the coding with alpha checks
        // every block
        TRANSLUCENT => Ok(None),
        _ => Err(Refusal::Unrepresentable),
    }
}

/// The samples of `texels` (whole rows of `w`), line by line, each channel's row in turn,
/// little-endian.
fn samples(
    texels: &[glam::Vec4],
    w: usize,
    factor: f32,
    half: bool,
    channels: &[(&str, usize)],
) -> Vec<u8> {
    let size = if half { 2 } else { 4 };
    let mut raw = Vec::with_capacity(texels.len() * channels.len() * size);
    for row in texels.chunks_exact(w) {
        for &(_, c) in channels {
            let scale = if c == 3 { 1.0 } else { factor };
            for t in row {
                let v = t[c] * scale;
                if half {
                    raw.extend_from_slice(&f16::from_f32(v).to_le_bytes());
                } else {
                    raw.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
    raw
}

/// One thread's buffers, kept from block to block.
#[derive(Default)]
struct Scratch {
    texels: Vec<glam::Vec4>,
    split: Vec<u8>,
    predicted: Vec<u8>,
    deflate: deflate::Scratch,
}

/// The bytes [`samples`] would give, already split as OpenEXR's ZIP codes them: those at even
/// places, then those at odd places. A float sample's bytes 0 and 2 go to the first half, 1
/// and 3 to the second; a half sample's byte 0 to the first, 1 to the second.
fn split_samples<'s>(
    texels: &[glam::Vec4],
    w: usize,
    factor: f32,
    half: bool,
    channels: &[(&str, usize)],
    split: &'s mut Vec<u8>,
) -> &'s [u8] {
    let size = if half { 2 } else { 4 };
    let n = texels.len() * channels.len() * size;
    let t = first(split, n);
    let (even, odd) = t.split_at_mut(n / 2);
    let per_row = w * size / 2;
    let mut at = 0;
    for row in texels.chunks_exact(w) {
        for &(_, c) in channels {
            let scale = if c == 3 { 1.0 } else { factor };
            let (e, o) = (&mut even[at..at + per_row], &mut odd[at..at + per_row]);
            if half {
                for ((t, e), o) in row.iter().zip(e).zip(o) {
                    let [lo, hi] = f16::from_f32(t[c] * scale).to_le_bytes();
                    *e = lo;
                    *o = hi;
                }
            } else {
                // four samples at a time: their bytes 0 and 2 packed in one word, 1 and 3 in
                // another
                let (mut e8, mut o8) = (e.chunks_exact_mut(8), o.chunks_exact_mut(8));
                let mut r4 = row.chunks_exact(4);
                for ((r, e), o) in (&mut r4).zip(&mut e8).zip(&mut o8) {
                    let (mut lo, mut hi) = (0u64, 0u64);
                    for (k, t) in r.iter().enumerate() {
                        let x = (t[c] * scale).to_bits() as u64;
                        lo |= ((x & 0xff) | ((x >> 8) & 0xff00)) << (16 * k);
                        hi |= (((x >> 8) & 0xff) | ((x >> 16) & 0xff00)) << (16 * k);
                    }
                    e.copy_from_slice(&lo.to_le_bytes());
                    o.copy_from_slice(&hi.to_le_bytes());
                }
                let pairs = e8.into_remainder().chunks_exact_mut(2);
                let pairs = pairs.zip(o8.into_remainder().chunks_exact_mut(2));
                for (t, (e, o)) in r4.remainder().iter().zip(pairs) {
                    let [b0, b1, b2, b3] = (t[c] * scale).to_le_bytes();
                    e.copy_from_slice(&[b0, b2]);
                    o.copy_from_slice(&[b1, b3]);
                }
            }
            at += per_row;
        }
    }
    t
}

/// OpenEXR's ZIP coding of one block's split bytes `t` (see the module notes), or `None`
/// when it would not shrink them.
fn zip_split(t: &[u8], predicted: &mut Vec<u8>, scratch: &mut deflate::Scratch) -> Option<Vec<u8>> {
    let n = t.len();
    let d = first(predicted, n);
    if let (Some(&t0), Some(d0)) = (t.first(), d.first_mut()) {
        *d0 = t0;
    }
    // each byte's difference to the one before, plus 128
    for ((d, &a), &b) in d.iter_mut().skip(1).zip(t).zip(&t[1.min(n)..]) {
        *d = b.wrapping_sub(a) ^ 0x80;
    }
    let mut coded = Vec::with_capacity(n / 2);
    deflate::zlib(d, &mut coded, scratch);
    (coded.len() < n).then_some(coded)
}

/// One attribute: name, type, size, value.
fn attribute(out: &mut Vec<u8>, name: &str, kind: &str, value: &[u8]) {
    out.extend_from_slice(name.as_bytes());
    out.push(0);
    out.extend_from_slice(kind.as_bytes());
    out.push(0);
    out.extend_from_slice(&(value.len() as i32).to_le_bytes());
    out.extend_from_slice(value);
}

/// The magic number, the version and the header, attributes in name order.
fn header(
    w: usize,
    h: usize,
    half: bool,
    channels: &[(&str, usize)],
    coding: Coding,
    tags: &Tags,
) -> Vec<u8> {
    let mut out = vec![0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0];
    let mut list = Vec::new();
    for (name, _) in channels {
        list.extend_from_slice(name.as_bytes());
        list.push(0);
        list.extend_from_slice(&(if half { 1i32 } else { 2 }).to_le_bytes());
        list.extend_from_slice(&[0, 0, 0, 0]); // pLinear and reserved
        list.extend_from_slice(&1i32.to_le_bytes());
        list.extend_from_slice(&1i32.to_le_bytes());
    }
    list.push(0);
    let window: Vec<u8> = [0, 0, w as i32 - 1, h as i32 - 1]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let mut text = tags.pairs();
    text.sort();
    attribute(&mut out, "channels", "chlist", &list);
    attribute(&mut out, "compression", "compression", &[coding.id()]);
    attribute(&mut out, "dataWindow", "box2i", &window);
    attribute(&mut out, "displayWindow", "box2i", &window);
    if let Some(e) = tags.exr_envmap() {
        attribute(&mut out, "envmap", "envmap", &[e]);
    }
    attribute(&mut out, "lineOrder", "lineOrder", &[0]);
    for (key, value) in &text {
        attribute(&mut out, key, "string", value.as_bytes());
    }
    attribute(&mut out, "pixelAspectRatio", "float", &1f32.to_le_bytes());
    let centre: Vec<u8> = [0f32, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    attribute(&mut out, "screenWindowCenter", "v2f", &centre);
    attribute(&mut out, "screenWindowWidth", "float", &1f32.to_le_bytes());
    attribute(&mut out, "software", "string", b"mirrorball");
    out.push(0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_that_does_not_shrink_is_stored_as_it_is() {
        // bytes with no pattern deflate to more than they were
        let raw = mirrorball_testkit::Rng::new(0x9e37_79b9_7f4a_7c15).bytes(64);
        let mut d = Vec::new();
        assert_eq!(zip_split(&raw, &mut d, &mut Default::default()), None);
        let flat = vec![7u8; 4096];
        let coded = zip_split(&flat, &mut d, &mut Default::default()).expect("coded");
        assert!(coded.len() < 100);
    }

    #[test]
    fn split_samples_are_the_samples_split_and_predicted_as_openexr_does() {
        use glam::Vec4;
        let texels: Vec<Vec4> = (0..15)
            .map(|k| {
                let k = k as f32;
                Vec4::new(k * 0.37 - 2.0, 1.0 / (k + 1.0), k * k * 10.5, 0.25 * k)
            })
            .collect();
        let img = mirrorball_core::Image::from_texels(5, 3, texels).expect("5 x 3");
        for half in [false, true] {
            for channels in [
                &[("B", 2), ("G", 1), ("R", 0)][..],
                &[("A", 3), ("B", 2), ("G", 1), ("R", 0)],
            ] {
                let raw = samples(img.texels(), 5, 2.0, half, channels);
                let mut s = Scratch::default();
                let t = split_samples(img.texels(), 5, 2.0, half, channels, &mut s.split).to_vec();
                let even = raw.iter().step_by(2);
                let split: Vec<u8> = even.chain(raw.iter().skip(1).step_by(2)).copied().collect();
                assert_eq!(t, split);
                // repeated, so that it shrinks; inflated, it is OpenEXR's predictor's output
                let t: Vec<u8> = t.iter().cycle().take(t.len() * 20).copied().collect();
                let coded = zip_split(&t, &mut s.predicted, &mut s.deflate).expect("coded");
                let mut inflated = Vec::new();
                std::io::Read::read_to_end(
                    &mut flate2::read::ZlibDecoder::new(&coded[..]),
                    &mut inflated,
                )
                .expect("zlib");
                let mut p = t[0];
                let predicted: Vec<u8> = t
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        let d = if i == 0 {
                            v
                        } else {
                            (v as i32 - p as i32 + 384) as u8
                        };
                        p = v;
                        d
                    })
                    .collect();
                assert_eq!(inflated, predicted);
            }
        }
    }
}
