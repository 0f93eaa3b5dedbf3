//! Radiance HDR (`.hdr`, `.pic`) files: reading and writing.
//!
//! A file is a text header, a resolution line and RGBE scanlines (see [`crate::rgbe`]):
//!
//! ```text
//! #?RADIANCE
//! FORMAT=32-bit_rle_rgbe
//!
//! -Y 512 +X 1024
//! <scanlines>
//! ```
//!
//! The header starts with `#?` (`#?RADIANCE`, `#?RGBE`) and ends with an empty line; `FORMAT`
//! must be `32-bit_rle_rgbe` when present (XYZE files are refused); `EXPOSURE`, `GAMMA`,
//! `PRIMARIES` and other lines are ignored, so values are read as stored. The resolution line
//! `-Y H +X W` stores rows top to bottom; `+Y` (bottom to top) and `-X` (right to left) are
//! flipped into place; orientations with X first (transposed images) are refused.
//!
//! Scanlines are run-length coded (new style) or flat, with Radiance's old-style repeat texels
//! `(1, 1, 1, n)` accepted in flat scanlines: the previous texel again `n << shift` times,
//! where `shift` grows by 8 with every repeat in a row (at most four in a row). The header is
//! read first (at most 1 MiB) and the declared size checked against the texel limit and
//! against the file's length before anything is allocated: the shortest scanline of `W`
//! texels is one texel and a repeat for every base-256 digit of `W - 1` (12 bytes for 16384
//! wide), and a file shorter than that for every line is truncated. Reading then takes no
//! more bytes than a valid image of the declared size can (20 a texel), decodes every scanline
//! into one byte buffer, and converts to floats in parallel.
//!
//! Writing uses run-length coded scanlines for widths `8..=32767` and flat scanlines
//! otherwise, and stores negative values and NaN as 0 (RGBE has no sign).

use crate::error::IoError;
use crate::rgbe::{self, RunError};
use glam::Vec4;
use mirrorball_core::{Image, ImageRef};
use rayon::prelude::*;
use std::io::{self, BufRead, Cursor, Read, Write};
use std::path::Path;

/// Widths that can be run-length coded (the count is 15 bits; Radiance codes 8 and up).
const RLE_WIDTHS: std::ops::RangeInclusive<usize> = 8..=32767;

/// The shift of the fourth old-style repeat in a row (counts in bytes 0, 8, 16, 24 reach any
/// 32-bit width); a fifth is refused.
const MAX_REPEAT_SHIFT: u32 = 24;

/// Longest header accepted before the resolution line.
const MAX_HEADER: usize = 1 << 20;

/// True when `bytes` start like a Radiance file.
pub fn sniff(bytes: &[u8]) -> bool {
    bytes.starts_with(b"#?")
}

/// Where the scanlines start and how the image lies in the file.
struct Header {
    width: usize,
    height: usize,
    /// The first scanline is the bottom row.
    bottom_up: bool,
    /// Scanlines run right to left.
    right_to_left: bool,
    /// Offset of the first scanline.
    data: usize,
}

/// Longest resolution line accepted.
const MAX_RESOLUTION_LINE: u64 = 4096;

/// How reading a header line ended.
enum LineEnd {
    /// At its `\n`.
    Newline,
    /// At the end of the file, without a `\n`.
    Eof,
    /// After the most bytes allowed, without a `\n`.
    TooLong,
}

/// Reads the next line into `line` (without its `\n` and a trailing `\r`), at most `budget`
/// bytes of it; returns how it ended and how many bytes it took from `r`.
fn next_line(
    r: &mut impl BufRead,
    line: &mut Vec<u8>,
    budget: u64,
) -> io::Result<(LineEnd, usize)> {
    line.clear();
    let n = r.by_ref().take(budget).read_until(b'\n', line)?;
    let end = if line.last() == Some(&b'\n') {
        line.pop();
        if line.last() == Some(&b'\r') {
            line.pop();
        }
        LineEnd::Newline
    } else if (n as u64) < budget {
        LineEnd::Eof
    } else {
        LineEnd::TooLong
    };
    Ok((end, n))
}

/// Reads the header and the resolution line from `r`, no further.
fn parse_header(r: &mut impl BufRead, path: &Path) -> Result<Header, IoError> {
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let early = || IoError::truncated(path, "the header ends before the resolution line");
    let mut pos = 0;
    let mut line = Vec::new();
    loop {
        let budget = (MAX_HEADER + 1 - pos) as u64;
        let (end, n) = next_line(r, &mut line, budget).map_err(read_error)?;
        if pos == 0 && !sniff(&line) {
            return Err(IoError::corrupt(
                path,
                "not a Radiance HDR file (it does not start with #?RADIANCE)",
            ));
        }
        pos += n;
        match end {
            LineEnd::Newline => {}
            LineEnd::Eof => return Err(early()),
            LineEnd::TooLong => {
                return Err(IoError::corrupt(
                    path,
                    "the HDR header is longer than 1 MiB (no empty line ends it)",
                ))
            }
        }
        if line.is_empty() {
            break;
        }
        if let Some(format) = line.strip_prefix(b"FORMAT=") {
            let format = String::from_utf8_lossy(format);
            let format = format.trim();
            if format != "32-bit_rle_rgbe" {
                return Err(IoError::unsupported(
                    path,
                    format!(
                        "unsupported HDR pixel format {format} (mirrorball reads 32-bit_rle_rgbe)"
                    ),
                ));
            }
        }
    }
    let (end, n) = next_line(r, &mut line, MAX_RESOLUTION_LINE).map_err(read_error)?;
    if matches!(end, LineEnd::Eof) {
        return Err(early());
    }
    pos += n;
    let text = String::from_utf8_lossy(&line);
    let bad = || {
        IoError::corrupt(
            path,
            format!("bad HDR resolution line \"{text}\" (expected \"-Y height +X width\")"),
        )
    };
    if matches!(end, LineEnd::TooLong) {
        return Err(bad());
    }
    let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
    if tokens.len() != 4 {
        return Err(bad());
    }
    if matches!(tokens[0], "+X" | "-X") && matches!(tokens[2], "+Y" | "-Y") {
        return Err(IoError::unsupported(
            path,
            format!(
                "unsupported HDR orientation \"{text}\" (a transposed image; mirrorball reads \
                 \"-Y height +X width\" and its flips)"
            ),
        ));
    }
    let bottom_up = match tokens[0] {
        "-Y" => false,
        "+Y" => true,
        _ => return Err(bad()),
    };
    let right_to_left = match tokens[2] {
        "+X" => false,
        "-X" => true,
        _ => return Err(bad()),
    };
    let height: u32 = tokens[1].parse().map_err(|_| bad())?;
    let width: u32 = tokens[3].parse().map_err(|_| bad())?;
    if width == 0 || height == 0 {
        return Err(IoError::corrupt(
            path,
            format!("the HDR file declares an empty {width}x{height} image"),
        ));
    }
    Ok(Header {
        width: width as usize,
        height: height as usize,
        bottom_up,
        right_to_left,
        data: pos,
    })
}

/// Why a scanline could not be decoded.
enum LineError {
    /// The data ends inside it.
    EndsEarly,
    /// It is malformed: how.
    Corrupt(&'static str),
    /// Its run-length width is not the image's.
    Width(usize),
}

impl From<RunError> for LineError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Truncated => LineError::EndsEarly,
            RunError::Overrun => LineError::Corrupt("a run overruns the scanline"),
            RunError::Empty => LineError::Corrupt("holds an empty packet"),
        }
    }
}

/// Decodes one scanline starting at `*pos` into `line`: four planes of `width` bytes
/// (all red, all green, all blue, all exponents).
fn decode_scanline(
    data: &[u8],
    pos: &mut usize,
    line: &mut [u8],
    width: usize,
) -> Result<(), LineError> {
    walk_scanline::<true>(data, pos, line, width)
}

/// The scanline at `*pos` walked, checked as [`decode_scanline`] checks it and written to
/// `line` when `WRITE` (else `line` may be empty): `*pos` is left where the next one starts.
fn walk_scanline<const WRITE: bool>(
    data: &[u8],
    pos: &mut usize,
    line: &mut [u8],
    width: usize,
) -> Result<(), LineError> {
    let head = data.get(*pos..*pos + 4);
    let is_rle = RLE_WIDTHS.contains(&width) && matches!(head, Some(&[2, 2, hi, _]) if hi < 128);
    if is_rle {
        let head = head.unwrap_or_default();
        let coded = ((head[2] as usize) << 8) | head[3] as usize;
        if coded != width {
            return Err(LineError::Width(coded));
        }
        *pos += 4;
        for c in 0..4 {
            if WRITE {
                rgbe::decode_channel(data, pos, &mut line[c * width..(c + 1) * width])?;
            } else {
                rgbe::skip_channel(data, pos, width)?;
            }
        }
        return Ok(());
    }
    // flat texels, with old-style repeats (1, 1, 1, n): the previous texel again n << shift times
    let mut shift = 0;
    let mut x = 0;
    while x < width {
        let Some(t) = data.get(*pos..*pos + 4) else {
            return Err(LineError::EndsEarly);
        };
        *pos += 4;
        if t[0] == 1 && t[1] == 1 && t[2] == 1 {
            if x == 0 {
                return Err(LineError::Corrupt("starts with a repeat"));
            }
            if shift > MAX_REPEAT_SHIFT {
                return Err(LineError::Corrupt("holds more than four repeats in a row"));
            }
            let n = (t[3] as usize) << shift;
            if x.checked_add(n).is_none_or(|end| end > width) {
                return Err(LineError::Corrupt("a run overruns the scanline"));
            }
            if WRITE {
                for c in 0..4 {
                    let plane = &mut line[c * width..(c + 1) * width];
                    let v = plane[x - 1];
                    plane[x..x + n].fill(v);
                }
            }
            x += n;
            shift += 8;
        } else {
            if WRITE {
                for c in 0..4 {
                    line[c * width + x] = t[c];
                }
            }
            x += 1;
            shift = 0;
        }
    }
    Ok(())
}

/// The fewest bytes `height` scanlines of `width` texels can take: one texel and the old-style
/// repeats that copy it over the rest of the line, one per base-256 digit of `width - 1` (a
/// run-length coded line is never shorter: 4 bytes and at least 2 per channel).
fn min_data_bytes(width: u64, height: u64) -> u64 {
    let mut digits = 0;
    let mut rest = width.saturating_sub(1);
    while rest > 0 {
        digits += 1;
        rest >>= 8;
    }
    height.saturating_mul(4 + 4 * digits)
}

/// The most bytes `height` scanlines of `width` texels can take: 20 a texel when every flat
/// texel is followed by four repeats (the most in a row), more than a run-length coded line
/// takes (4 bytes and at most 2 a byte of each channel).
fn max_data_bytes(width: u64, height: u64) -> u64 {
    height.saturating_mul(width.saturating_mul(20))
}

/// Checks the declared size against the texel limit, the memory the decoder needs and the
/// length of the file (`len` bytes).
fn check_header(h: &Header, len: u64, path: &Path, max_texels: u64) -> Result<(), IoError> {
    let (w, ht) = (h.width as u64, h.height as u64);
    IoError::check_size(path, w, ht, max_texels)?;
    let addressable = h
        .width
        .checked_mul(h.height)
        .and_then(|n| n.checked_mul(std::mem::size_of::<Vec4>()));
    if addressable.is_none() {
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            width: w,
            height: ht,
            limit: max_texels,
        });
    }
    let need = (h.data as u64).saturating_add(min_data_bytes(w, ht));
    if len < need {
        return Err(IoError::truncated(
            path,
            format!("the file has {len} bytes, a {w}x{ht} image needs at least {need}"),
        ));
    }
    // the texels, one scanline and the scanline data read from the file
    let data = len.min(max_data_bytes(w, ht));
    IoError::check_memory(path, w, ht, 16, data.saturating_add(4 * w))
}

/// Reads a Radiance HDR file held in `bytes`. Alpha is 1.
pub fn read(bytes: &[u8], path: &Path, max_texels: u64) -> Result<Image, IoError> {
    let h = parse_header(&mut Cursor::new(bytes), path)?;
    check_header(&h, bytes.len() as u64, path, max_texels)?;
    let most = max_data_bytes(h.width as u64, h.height as u64);
    let end = (h.data as u64).saturating_add(most).min(bytes.len() as u64) as usize;
    decode(&h, &bytes[h.data..end], path)
}

/// Reads a Radiance HDR file of `len` bytes from `r`: the header, then (once its size is
/// checked) no more of the scanlines than a valid image of that size can take.
pub fn read_stream(
    mut r: impl BufRead,
    len: u64,
    path: &Path,
    max_texels: u64,
) -> Result<Image, IoError> {
    let h = parse_header(&mut r, path)?;
    check_header(&h, len, path, max_texels)?;
    let most = max_data_bytes(h.width as u64, h.height as u64);
    let n = (len - h.data as u64).min(most);
    let mut data = Vec::new();
    data.try_reserve_exact(n as usize)
        .map_err(|e| IoError::Read {
            path: path.to_path_buf(),
            source: io::Error::new(io::ErrorKind::OutOfMemory, e.to_string()),
        })?;
    r.take(n)
        .read_to_end(&mut data)
        .map_err(|source| IoError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    decode(&h, &data, path)
}

/// Decodes the scanlines in `data` (the bytes after the header): one pass finds where each
/// line starts, checking every packet (no bytes written), then the lines are decoded straight
/// into their rows of texels in parallel, each through a line buffer of its thread (no plane
/// buffer of the whole image).
fn decode(h: &Header, data: &[u8], path: &Path) -> Result<Image, IoError> {
    let (w, ht) = (h.width, h.height);
    let mut starts = Vec::with_capacity(ht);
    let mut pos = 0;
    for j in 0..ht {
        starts.push(pos);
        walk_scanline::<false>(data, &mut pos, &mut [], w).map_err(|e| {
            let at = format!("scanline {} of {ht}", j + 1);
            match e {
                LineError::EndsEarly => IoError::truncated(path, format!("{at} ends early")),
                LineError::Corrupt(what) => {
                    IoError::corrupt(path, format!("corrupt HDR data: {at} {what}"))
                }
                LineError::Width(coded) => IoError::corrupt(
                    path,
                    format!("corrupt HDR data: {at} has run-length width {coded}, expected {w}"),
                ),
            }
        })?;
    }
    let mut texels = mirrorball_core::zeroed_texels(w * ht);
    const ROWS: usize = 16;
    let decoded = texels
        .par_chunks_mut(w * ROWS)
        .enumerate()
        .try_for_each(|(band, rows)| {
            let mut line = vec![0u8; 4 * w];
            for (r, row) in rows.chunks_exact_mut(w).enumerate() {
                let row_index = band * ROWS + r;
                let j = if h.bottom_up {
                    ht - 1 - row_index
                } else {
                    row_index
                };
                decode_scanline(data, &mut starts[j].clone(), &mut line, w).map_err(|_| ())?;
                let (r, rest) = line.split_at(w);
                let (g, rest) = rest.split_at(w);
                let (b, e) = rest.split_at(w);
                for (i, t) in row.iter_mut().enumerate() {
                    let k = if h.right_to_left { w - 1 - i } else { i };
                    *t = rgbe::decode(r[k], g[k], b[k], e[k]);
                }
            }
            Ok::<(), ()>(())
        });
    decoded.map_err(|()| IoError::corrupt(path, "internal error: a checked scanline failed"))?;
    Image::from_texels(w as u32, ht as u32, texels)
        .ok_or_else(|| IoError::corrupt(path, "internal error: texel count"))
}

/// Encodes one row (colours multiplied by `factor`) as a scanline, and counts the texels whose
/// colour times `factor` is not finite.
fn encode_row(row: &[Vec4], factor: f32) -> (Vec<u8>, u64) {
    let w = row.len();
    let mut bad = 0u64;
    let texels: Vec<[u8; 4]> = row
        .iter()
        .map(|&t| {
            let c = t * factor;
            bad += !c.truncate().is_finite() as u64;
            rgbe::encode(c)
        })
        .collect();
    if !RLE_WIDTHS.contains(&w) {
        return (texels.concat(), bad);
    }
    let mut out = Vec::with_capacity(4 * w + 4);
    out.extend_from_slice(&[2, 2, (w >> 8) as u8, (w & 0xff) as u8]);
    let mut plane = vec![0u8; w];
    for c in 0..4 {
        for (p, t) in plane.iter_mut().zip(&texels) {
            *p = t[c];
        }
        rgbe::encode_channel(&plane, &mut out);
    }
    (out, bad)
}

/// Writes `img` as a Radiance HDR file, colours multiplied by `factor` (alpha dropped), the
/// layout and convention of `tags` named in header lines. Returns the number of texels whose
/// colour times `factor` is not finite (written as 0, or the largest value for infinities):
/// the caller refuses the file when there are any, unless told to keep them.
pub fn write(
    img: ImageRef<'_>,
    factor: f32,
    tags: &crate::metadata::Tags,
    out: &mut impl Write,
) -> io::Result<u64> {
    write!(
        out,
        "#?RADIANCE\n# written by mirrorball\nFORMAT=32-bit_rle_rgbe\n"
    )?;
    for (key, value) in tags.pairs() {
        let variable = if key == crate::metadata::KEY {
            crate::metadata::HDR_VARIABLE
        } else {
            crate::metadata::HDR_CONVENTION
        };
        writeln!(out, "{variable}={value}")?;
    }
    write!(out, "\n-Y {} +X {}\n", img.height(), img.width())?;
    let w = img.width() as usize;
    if w == 0 {
        return Ok(0);
    }
    // encode bands of rows in parallel, write them in order
    const BAND: usize = 64;
    let mut bad = 0;
    for band in img.texels().chunks(w * BAND) {
        let coded: Vec<(Vec<u8>, u64)> = band
            .par_chunks(w)
            .map(|row| encode_row(row, factor))
            .collect();
        for (line, n) in coded {
            out.write_all(&line)?;
            bad += n;
        }
    }
    Ok(bad)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(header: &str, data: &[u8]) -> Vec<u8> {
        let mut v = header.as_bytes().to_vec();
        v.extend_from_slice(data);
        v
    }

    #[test]
    fn reads_flat_and_flips() {
        // 2x2, flat, bottom-up and right-to-left: the file's first texel is the bottom right
        let data = [
            128, 0, 0, 129, 0, 128, 0, 129, // bottom row, right to left
            0, 0, 128, 129, 128, 128, 128, 129, // top row, right to left
        ];
        let bytes = file("#?RGBE\nEXPOSURE=2\n\n+Y 2 -X 2\n", &data);
        let img = read(&bytes, Path::new("t.hdr"), 100).unwrap();
        assert_eq!(img.get(1, 1), Vec4::new(1.0, 0.0, 0.0, 1.0));
        assert_eq!(img.get(0, 1), Vec4::new(0.0, 1.0, 0.0, 1.0));
        assert_eq!(img.get(1, 0), Vec4::new(0.0, 0.0, 1.0, 1.0));
        assert_eq!(img.get(0, 0), Vec4::ONE);
    }

    #[test]
    fn reads_old_style_repeats() {
        let data = [128, 0, 0, 129, 1, 1, 1, 3];
        let bytes = file("#?RADIANCE\n\n-Y 1 +X 4\n", &data);
        let img = read(&bytes, Path::new("t.hdr"), 100).unwrap();
        for i in 0..4 {
            assert_eq!(img.get(i, 0), Vec4::new(1.0, 0.0, 0.0, 1.0));
        }
    }

    #[test]
    fn header_errors() {
        let p = Path::new("h.hdr");
        let e = read(b"P6\n", p, 100).unwrap_err().to_string();
        assert!(e.starts_with("h.hdr: not a Radiance HDR file"), "{e}");
        let e = read(b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n", p, 100)
            .unwrap_err()
            .to_string();
        assert!(e.contains("32-bit_rle_xyze"), "{e}");
        let e = read(b"#?RADIANCE\n\n+X 2 -Y 2\n", p, 100).unwrap_err();
        assert!(matches!(e, IoError::Unsupported { .. }), "{e}");
        let e = read(b"#?RADIANCE\n\n-Y two +X 2\n", p, 100).unwrap_err();
        assert!(e.to_string().contains("bad HDR resolution line"), "{e}");
        let e = read(b"#?RADIANCE\n\n-Y 5000000000 +X 2\n", p, 100).unwrap_err();
        assert!(e.to_string().contains("bad HDR resolution line"), "{e}");
        // no limit, but more bytes than memory can address
        let e = read(b"#?RADIANCE\n\n-Y 4000000000 +X 4000000000\n", p, u64::MAX).unwrap_err();
        assert!(matches!(e, IoError::TooLarge { .. }), "{e}");
        let e = read(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n", p, 100).unwrap_err();
        assert!(matches!(e, IoError::Truncated { .. }), "{e}");
    }

    #[test]
    fn corrupt_runs_are_reported() {
        // an RLE scanline of width 8 whose red run is 9 long (padded to the shortest length
        // a line of 8 texels can have)
        let data = [2, 2, 0, 8, 137, 1, 0, 0];
        let bytes = file("#?RADIANCE\n\n-Y 1 +X 8\n", &data);
        let e = read(&bytes, Path::new("c.hdr"), 100)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "c.hdr: corrupt HDR data: scanline 1 of 1 a run overruns the scanline"
        );
        let data = [2, 2, 0, 9, 136, 1, 0, 0];
        let bytes = file("#?RADIANCE\n\n-Y 1 +X 8\n", &data);
        let e = read(&bytes, Path::new("c.hdr"), 100)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("scanline 1 of 1 has run-length width 9, expected 8"),
            "{e}"
        );
    }

    #[test]
    fn writes_rle_only_where_it_fits() {
        for (w, rle) in [(7, false), (8, true), (40, true)] {
            let img = Image::new(w, 1, Vec4::ONE);
            let mut out = Vec::new();
            write(img.view(), 1.0, &Default::default(), &mut out).unwrap();
            let text = format!("\n-Y 1 +X {w}\n");
            let at = out
                .windows(text.len())
                .position(|x| x == text.as_bytes())
                .unwrap()
                + text.len();
            assert_eq!(out[at..].starts_with(&[2, 2]), rle, "width {w}");
            let back = read(&out, Path::new("w.hdr"), 1000).unwrap();
            assert_eq!(back, img);
        }
    }
}
