//! mirrorball's own reader of the EXR files most tools write, mirrorball among them: one part,
//! scanlines, no, ZIPS or ZIP compression, half or float samples, no subsampling. Every other
//! EXR file is read through the `exr` crate.
//!
//! The blocks are decoded in parallel, each straight into its rows of the image, with every
//! thread's buffers kept from block to block: the `exr` crate decodes each block into fresh
//! memory and sets the pixels on one thread, which for an 8192 x 4096 float map costs about
//! half of its read. The texels are the same: halves are widened exactly, floats copied.
//!
//! A ZIP block is undone as [`crate::exr_zip`] codes it, in reverse: zlib inflates it to the
//! block's exact size (a block no shorter than that is stored as it is), the differences are
//! summed back (eight bytes at a time), and the two halves of the bytes are interleaved again.
//! Anything that does not fit the header (a block whose first line or size is wrong, zlib data
//! that is corrupt or decodes to another length) is an error naming the block.

use crate::error::IoError;
use exr::meta::attribute::SampleType;
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude as x;
use glam::Vec4;
use half::f16;
use mirrorball_core::Image;
use rayon::prelude::*;
use std::io;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A source of bytes read at any position, from several threads at once.
pub(crate) trait ReadAt: Sync {
    /// Fills `buf` with the bytes from `at` on; the end of the source is `UnexpectedEof`.
    fn read_at(&self, at: u64, buf: &mut [u8]) -> io::Result<()>;
}

impl ReadAt for &[u8] {
    fn read_at(&self, at: u64, buf: &mut [u8]) -> io::Result<()> {
        let start = usize::try_from(at).map_err(|_| io::ErrorKind::UnexpectedEof)?;
        let bytes = start
            .checked_add(buf.len())
            .and_then(|end| self.get(start..end))
            .ok_or(io::ErrorKind::UnexpectedEof)?;
        buf.copy_from_slice(bytes);
        Ok(())
    }
}

#[cfg(unix)]
impl ReadAt for std::fs::File {
    fn read_at(&self, at: u64, buf: &mut [u8]) -> io::Result<()> {
        std::os::unix::fs::FileExt::read_exact_at(self, buf, at)
    }
}

/// Whether this reader decodes the file `meta` describes.
pub(crate) fn handles(meta: &MetaData) -> bool {
    let [h] = &meta.headers[..] else {
        return false;
    };
    use x::Compression as C;
    !h.deep
        && !meta.requirements.is_multilayer()
        && matches!(h.blocks, BlockDescription::ScanLines)
        && matches!(h.compression, C::Uncompressed | C::ZIP1 | C::ZIP16)
        && h.channels
            .list
            .iter()
            .all(|c| c.sample_type != SampleType::U32 && c.sampling == x::Vec2(1, 1))
}

/// Where a channel's samples go.
#[derive(Clone, Copy)]
enum Lane {
    /// One of red, green, blue and alpha.
    One(usize),
    /// All three colours (`Y`, read as grey).
    Grey,
    /// Nowhere: a channel mirrorball does not read.
    Skip,
}

/// One channel of a line: where its samples go, where they start in the line, their size.
#[derive(Clone, Copy)]
struct Plan {
    lane: Lane,
    offset: usize,
    half: bool,
}

/// What every block shares.
struct Layout<'a> {
    src: &'a dyn ReadAt,
    path: &'a Path,
    len: u64,
    width: usize,
    /// Lines per block.
    lines: usize,
    line_bytes: usize,
    first_line: i64,
    zip: bool,
    plan: Vec<Plan>,
    alpha: bool,
    offsets: Vec<u64>,
}

/// One thread's buffers, kept from block to block.
struct Scratch {
    packed: Vec<u8>,
    inflated: Vec<u8>,
    raw: Vec<u8>,
    zlib: flate2::Decompress,
}

/// Reads the single part `header` describes (see [`handles`]) from `src`, `len` bytes long,
/// whose offset table starts at `tables_start`: its `R`, `G`, `B` channels or, when `grey`,
/// its `Y`, and `A` (1 when missing). `progress` hears the fraction of blocks decoded.
pub(crate) fn read(
    src: &dyn ReadAt,
    header: &Header,
    (tables_start, len): (u64, u64),
    grey: bool,
    path: &Path,
    progress: crate::write::OnProgress,
) -> Result<Image, IoError> {
    let size = header.layer_size;
    let (width, height) = (size.width(), size.height());
    let lines = if header.compression == x::Compression::ZIP16 {
        16
    } else {
        1
    };
    let mut plan = Vec::new();
    let mut offset = 0usize;
    for c in &header.channels.list {
        let lane = match (c.name.to_string().as_str(), grey) {
            ("R", false) => Lane::One(0),
            ("G", false) => Lane::One(1),
            ("B", false) => Lane::One(2),
            ("Y", true) => Lane::Grey,
            ("A", _) => Lane::One(3),
            _ => Lane::Skip,
        };
        let half = c.sample_type == SampleType::F16;
        plan.push(Plan { lane, offset, half });
        offset += width * if half { 2 } else { 4 };
    }
    let alpha = plan.iter().any(|p| matches!(p.lane, Lane::One(3)));
    let count = height.div_ceil(lines);
    let early = || IoError::truncated(path, "the EXR offset table ends early");
    let table_end = (count as u64)
        .checked_mul(8)
        .and_then(|n| n.checked_add(tables_start))
        .filter(|&end| end <= len)
        .ok_or_else(early)?;
    let mut table = vec![0u8; (table_end - tables_start) as usize];
    src.read_at(tables_start, &mut table)
        .map_err(|e| read_error(path, e, early))?;
    let offsets = table
        .chunks_exact(8)
        .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    let layout = Layout {
        src,
        path,
        len,
        width,
        lines,
        line_bytes: offset,
        first_line: header.own_attributes.layer_position.y() as i64,
        zip: header.compression != x::Compression::Uncompressed,
        plan,
        alpha,
        offsets,
    };
    // zeroed pages from the kernel, untouched until each block's thread writes its rows
    let mut texels: Vec<Vec4> = bytemuck::zeroed_vec(width * height);
    let done = AtomicUsize::new(0);
    let failed = texels
        .par_chunks_mut(width * lines)
        .enumerate()
        .map_init(
            || Scratch {
                packed: Vec::new(),
                inflated: Vec::new(),
                raw: Vec::new(),
                zlib: flate2::Decompress::new(true),
            },
            |scratch, (b, rows)| {
                let result = layout.block(b, rows, scratch);
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if n.is_multiple_of(64) || n == count {
                    progress(n as f64 / count as f64);
                }
                result.err().map(|e| (b, e))
            },
        )
        .flatten()
        .min_by_key(|(b, _)| *b);
    if let Some((_, e)) = failed {
        return Err(e);
    }
    Image::from_texels(width as u32, height as u32, texels)
        .ok_or_else(|| IoError::corrupt(path, "the EXR layer's size does not match its header"))
}

fn read_error(path: &Path, e: io::Error, early: impl FnOnce() -> IoError) -> IoError {
    if e.kind() == io::ErrorKind::UnexpectedEof {
        early()
    } else {
        IoError::Read {
            path: path.to_path_buf(),
            source: e,
        }
    }
}

/// `buf`'s first `n` bytes, growing it when it is shorter (a buffer kept from block to block).
pub(crate) fn first(buf: &mut Vec<u8>, n: usize) -> &mut [u8] {
    if buf.len() < n {
        buf.resize(n, 0);
    }
    &mut buf[..n]
}

impl Layout<'_> {
    /// Decodes block `b` into `rows`, its lines of the image.
    fn block(&self, b: usize, rows: &mut [Vec4], s: &mut Scratch) -> Result<(), IoError> {
        let path = self.path;
        let at = self.offsets[b];
        let first_line = self.first_line + (b * self.lines) as i64;
        let past_end = || {
            IoError::truncated(
                path,
                format!(
                    "the EXR block of line {first_line} (at byte {at}) lies past the end of the \
                     file ({} bytes)",
                    self.len
                ),
            )
        };
        let corrupt = |what: String| {
            IoError::corrupt(
                path,
                format!("corrupt EXR block of line {first_line} (at byte {at}): {what}"),
            )
        };
        if at.checked_add(8).is_none_or(|end| end > self.len) {
            return Err(past_end());
        }
        let mut head = [0u8; 8];
        self.src
            .read_at(at, &mut head)
            .map_err(|e| read_error(path, e, past_end))?;
        let stored_line = i32::from_le_bytes(head[..4].try_into().expect("4 bytes"));
        let size = i32::from_le_bytes(head[4..].try_into().expect("4 bytes"));
        if stored_line as i64 != first_line {
            return Err(corrupt(format!("it says it starts at line {stored_line}")));
        }
        let expected = rows.len() / self.width * self.line_bytes;
        let size = usize::try_from(size)
            .ok()
            .filter(|&n| n <= expected && (self.zip || n == expected))
            .ok_or_else(|| {
                corrupt(format!(
                    "it declares {size} bytes of data for lines of {expected} bytes"
                ))
            })?;
        if at + 8 + size as u64 > self.len {
            return Err(past_end());
        }
        let packed = first(&mut s.packed, size);
        self.src
            .read_at(at + 8, packed)
            .map_err(|e| read_error(path, e, past_end))?;
        let raw: &[u8] = if size == expected {
            packed
        } else {
            let inflated = first(&mut s.inflated, expected);
            s.zlib.reset(true);
            let status = s
                .zlib
                .decompress(packed, inflated, flate2::FlushDecompress::Finish)
                .map_err(|e| corrupt(format!("its ZIP data does not inflate ({e})")))?;
            if status != flate2::Status::StreamEnd || s.zlib.total_out() != expected as u64 {
                return Err(corrupt(format!(
                    "its ZIP data does not inflate to the {expected} bytes of its lines"
                )));
            }
            unpredict(inflated);
            if self.split_samples(inflated, rows) {
                return Ok(());
            }
            let raw = first(&mut s.raw, expected);
            interleave(inflated, raw);
            raw
        };
        self.samples(raw, rows);
        Ok(())
    }

    /// Where red, green, blue and alpha start in a line, when all four (or the three colours,
    /// alpha missing) have one sample type, the same as `half`.
    fn colours(&self, half: bool) -> Option<[Option<usize>; 4]> {
        let mut at = [None; 4];
        for p in &self.plan {
            if let Lane::One(k) = p.lane {
                if p.half != half {
                    return None;
                }
                at[k] = Some(p.offset);
            }
        }
        at[..3].iter().all(Option::is_some).then_some(at)
    }

    /// [`Layout::samples`] for float red, green, blue (and alpha) straight from a ZIP block's
    /// bytes `t` as OpenEXR splits them (those at even places, then those at odd places), with
    /// no pass to interleave them: a sample's bytes 0 and 2 are a pair in the first half, 1 and
    /// 3 the same pair in the second. False, and nothing set, for other files.
    fn split_samples(&self, t: &[u8], rows: &mut [Vec4]) -> bool {
        let Some([Some(r), Some(g), Some(b), a]) = self.colours(false) else {
            return false;
        };
        let w = self.width;
        let (even, odd) = t.split_at(t.len() / 2);
        // channel `at` (a place in the line, even) of line `l`: its pairs in both halves
        let pairs = |l: usize, at: usize| {
            let k = (l * self.line_bytes + at) / 2;
            (&even[k..k + 2 * w], &odd[k..k + 2 * w])
        };
        let f = |(e, o): (&[u8], &[u8]), i: usize| {
            f32::from_le_bytes([e[2 * i], o[2 * i], e[2 * i + 1], o[2 * i + 1]])
        };
        for (l, row) in rows.chunks_exact_mut(w).enumerate() {
            let (r, g, b) = (pairs(l, r), pairs(l, g), pairs(l, b));
            let a = a.map(|a| pairs(l, a));
            for (i, t) in row.iter_mut().enumerate() {
                let alpha = a.map_or(1.0, |a| f(a, i));
                *t = Vec4::new(f(r, i), f(g, i), f(b, i), alpha);
            }
        }
        true
    }

    /// Sets `rows` from the lines' samples in `raw`.
    fn samples(&self, raw: &[u8], rows: &mut [Vec4]) {
        let w = self.width;
        let lines = raw
            .chunks_exact(self.line_bytes)
            .zip(rows.chunks_exact_mut(w));
        // the usual files: every texel set in one go from its three or four samples
        if let Some([Some(r), Some(g), Some(b), a]) = self.colours(false) {
            let f32 = |s: &[u8]| f32::from_le_bytes(s.try_into().expect("4 bytes"));
            return colour_rows(lines, ([r, g, b], a), 4, f32);
        }
        if let Some([Some(r), Some(g), Some(b), a]) = self.colours(true) {
            let f16 = |s: &[u8]| f16::from_le_bytes([s[0], s[1]]).to_f32();
            return colour_rows(lines, ([r, g, b], a), 2, f16);
        }
        for (line, row) in lines {
            if !self.alpha {
                row.iter_mut().for_each(|t| t.w = 1.0);
            }
            for p in &self.plan {
                let size = if p.half { 2 } else { 4 };
                let bytes = &line[p.offset..p.offset + w * size];
                match (p.lane, p.half) {
                    (Lane::Skip, _) => {}
                    (Lane::One(k), false) => {
                        for (t, v) in row.iter_mut().zip(bytes.chunks_exact(4)) {
                            t[k] = f32::from_le_bytes(v.try_into().expect("4 bytes"));
                        }
                    }
                    (Lane::One(k), true) => {
                        for (t, v) in row.iter_mut().zip(bytes.chunks_exact(2)) {
                            t[k] = f16::from_le_bytes([v[0], v[1]]).to_f32();
                        }
                    }
                    (Lane::Grey, half) => {
                        for (t, v) in row.iter_mut().zip(bytes.chunks_exact(size)) {
                            let y = if half {
                                f16::from_le_bytes([v[0], v[1]]).to_f32()
                            } else {
                                f32::from_le_bytes(v.try_into().expect("4 bytes"))
                            };
                            *t = Vec4::new(y, y, y, t.w);
                        }
                    }
                }
            }
        }
    }
}

/// Sets each row from its line's red, green and blue samples (and alpha, 1 when there is none)
/// of `size` bytes, starting at the places `at` in the line, read by `value`.
#[inline(always)]
fn colour_rows<'a>(
    lines: impl Iterator<Item = (&'a [u8], &'a mut [Vec4])>,
    ([r, g, b], a): ([usize; 3], Option<usize>),
    size: usize,
    value: impl Fn(&[u8]) -> f32,
) {
    for (line, row) in lines {
        let channel = |at: usize| &line[at..at + size * row.len()];
        let (r, g, b, a) = (channel(r), channel(g), channel(b), a.map(channel));
        let f = |s: &[u8], i: usize| value(&s[size * i..size * (i + 1)]);
        for (i, t) in row.iter_mut().enumerate() {
            let alpha = a.map_or(1.0, |a| f(a, i));
            *t = Vec4::new(f(r, i), f(g, i), f(b, i), alpha);
        }
    }
}

/// Adds the bytes of `a` and `b` lane by lane, each modulo 256.
#[inline]
fn add_bytes(a: u64, b: u64) -> u64 {
    const HIGH: u64 = 0x8080_8080_8080_8080;
    ((a & !HIGH) + (b & !HIGH)) ^ ((a ^ b) & HIGH)
}

/// Undoes OpenEXR's predictor: each byte after the first was its difference to the one before
/// plus 128 (mod 256). The running sum is taken eight bytes at a time: within a word, the
/// bytes at even and at odd places are spread into 16-bit lanes and summed lane by lane by
/// one multiplication each (four bytes sum to at most 1,020, so no lane carries into the
/// next); the sum of the words before is carried as one byte.
fn unpredict(t: &mut [u8]) {
    const LANES: u64 = 0x00ff_00ff_00ff_00ff;
    const ONES: u64 = 0x0001_0001_0001_0001;
    let Some((&mut first, rest)) = t.split_first_mut() else {
        return;
    };
    let mut prev = first;
    let mut words = rest.chunks_exact_mut(8);
    for c in &mut words {
        // d - 128 is d + 128, which is d with its top bit flipped
        let v = u64::from_le_bytes((&*c).try_into().expect("8 bytes")) ^ 0x8080_8080_8080_8080;
        let (even, odd) = (v & LANES, (v >> 8) & LANES);
        let (se, so) = (even.wrapping_mul(ONES), odd.wrapping_mul(ONES));
        // byte 2k sums the even bytes to k and the odd ones before; byte 2k + 1 both to k
        let sums = ((se + (so << 16)) & LANES) | (((se + so) & LANES) << 8);
        let out = add_bytes(sums, prev as u64 * 0x0101_0101_0101_0101);
        c.copy_from_slice(&out.to_le_bytes());
        prev = prev.wrapping_add((sums >> 56) as u8);
    }
    for v in words.into_remainder() {
        *v = prev.wrapping_add(*v ^ 0x80);
        prev = *v;
    }
}

/// OpenEXR's byte order within a block: `t` holds the bytes at even places, then those at odd
/// places; `raw` gets them back in order.
fn interleave(t: &[u8], raw: &mut [u8]) {
    let (even, odd) = t.split_at(t.len().div_ceil(2));
    for ((pair, &a), &b) in raw.chunks_exact_mut(2).zip(even).zip(odd) {
        pair[0] = a;
        pair[1] = b;
    }
    if raw.len() % 2 == 1 {
        raw[raw.len() - 1] = even[even.len() - 1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exr::prelude::traits::WritableImage;

    #[test]
    fn the_running_sum_is_the_predictors_inverse() {
        let mut rng = mirrorball_testkit::Rng::new(0x2545_f491_4f6c_dd1d);
        for n in [0usize, 1, 2, 7, 8, 9, 17, 64, 1001] {
            let bytes = rng.bytes(n);
            let mut naive = bytes.clone();
            for i in 1..n {
                naive[i] = naive[i - 1].wrapping_add(naive[i]).wrapping_sub(128);
            }
            let mut fast = bytes.clone();
            unpredict(&mut fast);
            assert_eq!(fast, naive, "{n} bytes");
        }
    }

    #[test]
    fn interleaving_puts_the_halves_back_in_order() {
        for n in [1usize, 2, 5, 8] {
            let raw: Vec<u8> = (0..n as u8).collect();
            let t: Vec<u8> = raw
                .iter()
                .step_by(2)
                .chain(raw.iter().skip(1).step_by(2))
                .copied()
                .collect();
            let mut back = vec![0; n];
            interleave(&t, &mut back);
            assert_eq!(back, raw);
        }
    }

    /// An EXR file of 37 x 21 texels at (3, -5), written by the `exr` crate: R, G, B (or Y
    /// alone), with alpha or without, half or float samples.
    fn file(compression: x::Compression, half: bool, alpha: bool, grey: bool) -> Vec<u8> {
        let value = |p: x::Vec2<usize>, c: usize| {
            let k = (p.x() * 7 + p.y() * 13 + c * 5) as f32;
            (k * 0.173).sin() * 40.0 - (k * 0.01).cos()
        };
        let encoding = x::Encoding {
            compression,
            blocks: x::Blocks::ScanLines,
            line_order: x::LineOrder::Increasing,
        };
        let attributes = x::LayerAttributes {
            layer_position: x::Vec2(3, -5),
            ..Default::default()
        };
        let mut out = std::io::Cursor::new(Vec::new());
        let h = |v: f32| f16::from_f32(v);
        macro_rules! write {
            ($channels:expr) => {{
                let layer = x::Layer::new((37, 21), attributes, encoding, $channels);
                x::Image::from_layer(layer)
                    .write()
                    .to_buffered(&mut out)
                    .expect("written");
            }};
        }
        let one = |name: &str| x::Text::from(name);
        match (grey, half, alpha) {
            (false, false, false) => write!(x::SpecificChannels::rgb(|p| (
                value(p, 0),
                value(p, 1),
                value(p, 2)
            ))),
            (false, false, true) => write!(x::SpecificChannels::rgba(|p| (
                value(p, 0),
                value(p, 1),
                value(p, 2),
                value(p, 3)
            ))),
            (false, true, false) => write!(x::SpecificChannels::rgb(|p| (
                h(value(p, 0)),
                h(value(p, 1)),
                h(value(p, 2))
            ))),
            (false, true, true) => write!(x::SpecificChannels::rgba(|p| (
                h(value(p, 0)),
                h(value(p, 1)),
                h(value(p, 2)),
                h(value(p, 3))
            ))),
            (true, false, _) => write!(x::SpecificChannels::build()
                .with_channel(one("A"))
                .with_channel(one("Y"))
                .with_pixel_fn(|p| (value(p, 3), value(p, 0)))),
            (true, true, _) => write!(x::SpecificChannels::build()
                .with_channel(one("Y"))
                .with_pixel_fn(|p| (h(value(p, 0)),))),
        }
        out.into_inner()
    }

    fn bits(img: &Image) -> Vec<[u32; 4]> {
        img.texels()
            .iter()
            .map(|t| t.to_array().map(f32::to_bits))
            .collect()
    }

    #[test]
    fn the_texels_are_the_exr_crates() {
        let path = Path::new("t.exr");
        use x::Compression as C;
        for compression in [C::Uncompressed, C::ZIP1, C::ZIP16] {
            for (half, alpha, grey) in [
                (false, false, false),
                (false, true, false),
                (true, false, false),
                (true, true, false),
                (false, true, true),
                (true, false, true),
            ] {
                let bytes = file(compression, half, alpha, grey);
                let ours = crate::openexr::read(&bytes, path, 1 << 20).expect("read");
                let theirs = crate::openexr::read_through_exr_crate(&bytes, path).expect("read");
                assert_eq!((ours.width(), ours.height()), (37, 21));
                let what = format!("{compression:?} half {half} alpha {alpha} grey {grey}");
                assert_eq!(bits(&ours), bits(&theirs), "{what}");
                // the pixels are not all alike
                assert!(ours.texels()[5] != ours.texels()[300], "{what}");
            }
        }
    }

    #[test]
    fn a_damaged_block_is_an_error_that_names_it() {
        let path = Path::new("d.exr");
        let bytes = file(x::Compression::ZIP16, false, true, false);
        let meta = x::MetaData::read_from_buffered(&bytes[..], false).expect("header");
        let stored = crate::exr_bounds::stored_headers(&bytes[..], &meta, bytes.len() as u64, path)
            .expect("headers");
        let table = stored.tables_start() as usize;
        let first = u64::from_le_bytes(bytes[table..table + 8].try_into().unwrap()) as usize;
        // a wrong first line
        let mut wrong = bytes.clone();
        wrong[first..first + 4].copy_from_slice(&7i32.to_le_bytes());
        let e = crate::openexr::read(&wrong, path, 1 << 20)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("block of line -5") && e.contains("starts at line 7"),
            "{e}"
        );
        // zlib data that does not inflate
        let mut broken = bytes.clone();
        for b in &mut broken[first + 10..first + 40] {
            *b ^= 0x5a;
        }
        let e = crate::openexr::read(&broken, path, 1 << 20)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("d.exr: ") && e.contains("ZIP data"), "{e}");
        // a size past the lines' bytes
        let mut long = bytes.clone();
        long[first + 4..first + 8].copy_from_slice(&100_000i32.to_le_bytes());
        assert!(crate::openexr::read(&long, path, 1 << 20).is_err());
        // any byte changed: an image or an error, never a panic
        for k in (table..bytes.len()).step_by(7) {
            let mut changed = bytes.clone();
            changed[k] = changed[k].wrapping_add(101);
            let _ = crate::openexr::read(&changed, path, 1 << 20);
        }
    }
}
