//! PNG and JPEG files through the `image` crate: 8-bit and 16-bit, sRGB on disk, linear in
//! memory.
//!
//! Reading: the size the file declares is checked against the texel limit before any pixel is
//! decoded (from the PNG `IHDR` chunk, or the JPEG frame header), and against the file's
//! length: a PNG holds its filtered scanlines deflated (at most 1032 bytes to a byte), a
//! Huffman-coded JPEG scan at least a bit for every 8 x 8 block, so a shorter file is
//! truncated, and a JPEG file far longer than its samples can take is refused before it is
//! read into memory (PNG files are streamed). The decoder runs with `image::Limits`: for PNG
//! its allocation cap covers a few scanlines and the ancillary chunks (a compressed ICC
//! profile is inflated under it), for JPEG it follows the texel limit. Grey, grey-alpha, RGB and RGBA
//! at 8 or 16 bits (palette PNGs expand to RGB or RGBA) become linear light through the exact
//! sRGB curve (tables of every code, see `mirrorball_core::srgb`); alpha is linear. Gamma and ICC
//! chunks are ignored: every file is taken as sRGB.
//!
//! Writing: colour goes through exposure, the tone map and the sRGB curve (see
//! [`crate::tonemap`]); PNG keeps alpha (and drops it when every texel is opaque), JPEG has no
//! alpha and drops it.

use crate::error::IoError;
use crate::tonemap::{self, Tonemap};
use glam::Vec4;
use image::codecs::jpeg::{JpegDecoder, JpegEncoder};
use image::codecs::png::{CompressionType, FilterType, PngDecoder, PngEncoder};
use image::{ColorType, ExtendedColorType, ImageDecoder, ImageEncoder, ImageError, Limits};
use mirrorball_core::srgb;
use mirrorball_core::{Image, ImageRef};
use rayon::prelude::*;
use std::io::{self, BufRead, Cursor, Read, Seek, Write};
use std::path::Path;

/// The PNG signature.
pub const PNG_MAGIC: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

/// True when `bytes` start with the PNG signature.
pub fn sniff_png(bytes: &[u8]) -> bool {
    bytes.starts_with(&PNG_MAGIC)
}

/// True when `bytes` start with a JPEG start-of-image marker.
pub fn sniff_jpeg(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0xff, 0xd8, 0xff])
}

/// Decoder limits for `max_texels`: room for the 16-bit RGBA output plus working memory.
fn limits(max_texels: u64) -> Limits {
    let mut limits = Limits::default();
    limits.max_alloc = Some(max_texels.saturating_mul(8).saturating_add(64 << 20));
    limits
}

/// Decoder limits for a PNG `width` texels wide: the PNG decoder allocates a few scanlines
/// (at most 8 bytes a texel) and the ancillary chunks it keeps; the image is allocated by
/// the caller.
fn png_limits(width: u32) -> Limits {
    let mut limits = Limits::default();
    limits.max_alloc = Some((width as u64).saturating_mul(32).saturating_add(64 << 20));
    limits
}

/// An `image` crate decoding error as an [`IoError`] about a `kind` file at `path`.
fn decode_error(path: &Path, kind: &str, e: ImageError) -> IoError {
    match e {
        ImageError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            IoError::truncated(path, format!("the {kind} data ends early"))
        }
        ImageError::Limits(e) => IoError::DecodeLimit {
            path: path.to_path_buf(),
            message: e.to_string(),
        },
        ImageError::Unsupported(e) => {
            IoError::unsupported(path, format!("unsupported {kind} file ({e})"))
        }
        e => {
            let text = e.to_string().trim().replace('\n', "; ");
            let lower = text.to_ascii_lowercase();
            if ["eof", "end of", "not enough bytes"]
                .iter()
                .any(|k| lower.contains(k))
            {
                IoError::truncated(path, format!("the {kind} data ends early ({text})"))
            } else {
                IoError::corrupt(path, format!("not a valid {kind} file ({text})"))
            }
        }
    }
}

/// An `image` crate encoding error as an [`IoError`] about `path`.
fn encode_error(path: &Path, kind: &str, e: ImageError) -> IoError {
    match e {
        ImageError::IoError(e) => IoError::write(path, e),
        e => IoError::unsupported(path, format!("cannot write this image as {kind} ({e})")),
    }
}

/// The smallest zlib stream holding `raw` bytes: deflate codes at most 258 bytes in 2 bits.
fn min_deflated(raw: u128) -> u128 {
    raw / 1032
}

/// The fewest bytes a PNG of the size and format its `IHDR` declares can take: the signature,
/// `IHDR`, one `IDAT` chunk and the smallest zlib stream of its filtered scanlines (one
/// filter byte a row, interlacing only adds to them). `None` for a format PNG does not have.
fn png_min_bytes(width: u32, height: u32, depth: u8, colour: u8) -> Option<u64> {
    let channels: u128 = match (colour, depth) {
        (0, 1 | 2 | 4 | 8 | 16) => 1,
        (3, 1 | 2 | 4 | 8) => 1,
        (2, 8 | 16) => 3,
        (4, 8 | 16) => 2,
        (6, 8 | 16) => 4,
        _ => return None,
    };
    let row = 1 + (width as u128 * channels * depth as u128).div_ceil(8);
    let need = 8 + 25 + 12 + min_deflated(row * height as u128);
    Some(u64::try_from(need).unwrap_or(u64::MAX))
}

/// Reads a PNG file of `len` bytes from `r`, positioned at its start; `head` is its first
/// bytes (the signature and the `IHDR` chunk).
pub fn read_png(
    r: impl BufRead + Seek,
    head: &[u8],
    len: u64,
    path: &Path,
    max_texels: u64,
) -> Result<Image, IoError> {
    // IHDR is the first chunk: length, "IHDR", width, height (big-endian), depth, colour type
    let mut decoder_limits = limits(max_texels);
    if head.len() >= 26 && &head[12..16] == b"IHDR" {
        let w = u32::from_be_bytes([head[16], head[17], head[18], head[19]]);
        let h = u32::from_be_bytes([head[20], head[21], head[22], head[23]]);
        IoError::check_size(path, w as u64, h as u64, max_texels)?;
        if let Some(need) = png_min_bytes(w, h, head[24], head[25]) {
            if len < need {
                return Err(IoError::truncated(
                    path,
                    format!("the file has {len} bytes, a {w}x{h} PNG image needs at least {need}"),
                ));
            }
        }
        decoder_limits = png_limits(w);
    }
    let decoder =
        PngDecoder::with_limits(r, decoder_limits).map_err(|e| decode_error(path, "PNG", e))?;
    decode(decoder, path, "PNG", max_texels)
}

/// True when a JPEG's last scan is followed by an end-of-image marker. Markers cannot occur
/// inside entropy-coded data (`FF` is stuffed as `FF 00` there), so a file without one after
/// its last start-of-scan was cut short (the decoder would fill the rest with grey).
fn jpeg_is_complete(bytes: &[u8]) -> bool {
    let marker = |m: u8| bytes.windows(2).rposition(|w| w == [0xff, m]);
    match (marker(0xda), marker(0xd9)) {
        (Some(sos), Some(eoi)) => eoi > sos,
        _ => false,
    }
}

/// What a JPEG's frame header (start of frame) declares.
struct Frame {
    /// The coding process: the `n` of marker `SOFn`.
    process: u8,
    width: u32,
    height: u32,
    /// Blocks of 8 x 8 samples of the component with the fewest.
    min_blocks: u64,
}

/// Longest JPEG file kept for a frame's texel: more than any coding of its samples takes.
const JPEG_MAX_BYTES_PER_TEXEL: u64 = 64;

/// Room for the segments of a JPEG file that hold no samples (profiles, metadata, thumbnails).
const JPEG_METADATA_SLACK: u64 = 64 << 20;

/// Reads the markers of a JPEG file from its start up to its frame header and parses it,
/// skipping the segments before it without keeping them. `None` when the file ends its image
/// or starts a scan before any frame header.
fn jpeg_frame(r: &mut impl Read) -> io::Result<Option<Frame>> {
    let mut b2 = [0u8; 2];
    r.read_exact(&mut b2)?;
    if b2 != [0xff, 0xd8] {
        return Ok(None);
    }
    loop {
        let mut m = [0u8];
        r.read_exact(&mut m)?;
        if m[0] != 0xff {
            continue; // bytes between segments are skipped, as decoders do
        }
        while m[0] == 0xff {
            r.read_exact(&mut m)?;
        }
        match m[0] {
            // no segment: stuffed zero, TEM, restart markers, another start of image
            0x00 | 0x01 | 0xd0..=0xd8 => continue,
            // end of image, start of scan
            0xd9 | 0xda => return Ok(None),
            _ => {}
        }
        r.read_exact(&mut b2)?;
        let length = u16::from_be_bytes(b2).saturating_sub(2) as u64;
        let is_frame = matches!(m[0], 0xc0..=0xcf) && !matches!(m[0], 0xc4 | 0xc8 | 0xcc);
        if !is_frame {
            if io::copy(&mut r.by_ref().take(length), &mut io::sink())? < length {
                return Err(io::ErrorKind::UnexpectedEof.into());
            }
            continue;
        }
        let mut seg = vec![0u8; length as usize];
        r.read_exact(&mut seg)?;
        if seg.len() < 6 {
            return Ok(None);
        }
        let height = u16::from_be_bytes([seg[1], seg[2]]) as u32;
        let width = u16::from_be_bytes([seg[3], seg[4]]) as u32;
        let sampling: Vec<(u64, u64)> = seg[6..]
            .chunks_exact(3)
            .take(seg[5] as usize)
            .map(|c| (((c[1] >> 4).max(1)) as u64, ((c[1] & 15).max(1)) as u64))
            .collect();
        let hmax = sampling.iter().map(|s| s.0).max().unwrap_or(1);
        let vmax = sampling.iter().map(|s| s.1).max().unwrap_or(1);
        let min_blocks = sampling
            .iter()
            .map(|&(h, v)| {
                let cw = (width as u64 * h).div_ceil(hmax);
                let ch = (height as u64 * v).div_ceil(vmax);
                cw.div_ceil(8) * ch.div_ceil(8)
            })
            .min()
            .unwrap_or(0);
        return Ok(Some(Frame {
            process: m[0] - 0xc0,
            width,
            height,
            min_blocks,
        }));
    }
}

/// Checks a JPEG's frame header, read from the start of a file of `len` bytes, against the
/// texel limit and the file's length: a Huffman-coded scan spends at least a bit on every
/// block of the component it codes, and no coding of the samples takes more than
/// [`JPEG_MAX_BYTES_PER_TEXEL`] beside [`JPEG_METADATA_SLACK`] of other segments.
fn check_jpeg_frame(
    frame: io::Result<Option<Frame>>,
    len: u64,
    path: &Path,
    max_texels: u64,
) -> Result<(), IoError> {
    let f = match frame {
        Ok(Some(f)) => f,
        Ok(None) => {
            return Err(IoError::corrupt(
                path,
                "not a valid JPEG file (no frame header before its image data)",
            ))
        }
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
            return Err(IoError::truncated(
                path,
                "the JPEG data ends before its frame header",
            ))
        }
        Err(source) => {
            return Err(IoError::Read {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    let (w, h) = (f.width as u64, f.height as u64);
    IoError::check_size(path, w, h, max_texels)?;
    // baseline, extended and progressive Huffman coding, the processes the decoder reads
    if f.process <= 2 {
        let need = f.min_blocks.div_ceil(8);
        if len < need {
            return Err(IoError::truncated(
                path,
                format!("the file has {len} bytes, a {w}x{h} JPEG image needs at least {need}"),
            ));
        }
    }
    let most = (w * h)
        .saturating_mul(JPEG_MAX_BYTES_PER_TEXEL)
        .saturating_add(JPEG_METADATA_SLACK);
    if len > most {
        return Err(IoError::corrupt(
            path,
            format!(
                "the file has {len} bytes, more than a {w}x{h} JPEG image takes (at most {most})"
            ),
        ));
    }
    Ok(())
}

/// Reads a JPEG file held in `bytes`. A file without an end-of-image marker after its last
/// scan counts as truncated.
pub fn read_jpeg(bytes: &[u8], path: &Path, max_texels: u64) -> Result<Image, IoError> {
    let frame = jpeg_frame(&mut Cursor::new(bytes));
    check_jpeg_frame(frame, bytes.len() as u64, path, max_texels)?;
    decode_jpeg(bytes, path, max_texels)
}

/// Reads a JPEG file of `len` bytes from `r`, positioned at its start: the markers up to the
/// frame header, then (once the declared size is checked) the whole file.
pub fn read_jpeg_stream(
    mut r: impl BufRead + Seek,
    len: u64,
    path: &Path,
    max_texels: u64,
) -> Result<Image, IoError> {
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let frame = jpeg_frame(&mut r);
    check_jpeg_frame(frame, len, path, max_texels)?;
    r.rewind().map_err(read_error)?;
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(len as usize)
        .map_err(|e| read_error(io::Error::new(io::ErrorKind::OutOfMemory, e.to_string())))?;
    r.take(len).read_to_end(&mut bytes).map_err(read_error)?;
    decode_jpeg(&bytes, path, max_texels)
}

/// Decodes a JPEG file whose frame header was checked.
fn decode_jpeg(bytes: &[u8], path: &Path, max_texels: u64) -> Result<Image, IoError> {
    let mut decoder =
        JpegDecoder::new(Cursor::new(bytes)).map_err(|e| decode_error(path, "JPEG", e))?;
    let (w, h) = decoder.dimensions();
    IoError::check_size(path, w as u64, h as u64, max_texels)?;
    if !jpeg_is_complete(bytes) {
        return Err(IoError::truncated(
            path,
            "the JPEG data ends early (no end-of-image marker after the last scan)",
        ));
    }
    decoder
        .set_limits(limits(max_texels))
        .map_err(|e| decode_error(path, "JPEG", e))?;
    decode(decoder, path, "JPEG", max_texels)
}

fn decode(
    decoder: impl ImageDecoder,
    path: &Path,
    kind: &str,
    max_texels: u64,
) -> Result<Image, IoError> {
    let (w, h) = decoder.dimensions();
    IoError::check_size(path, w as u64, h as u64, max_texels)?;
    let color = decoder.color_type();
    let (channels, wide) = match color {
        ColorType::L8 => (1, false),
        ColorType::La8 => (2, false),
        ColorType::Rgb8 => (3, false),
        ColorType::Rgba8 => (4, false),
        ColorType::L16 => (1, true),
        ColorType::La16 => (2, true),
        ColorType::Rgb16 => (3, true),
        ColorType::Rgba16 => (4, true),
        other => {
            return Err(IoError::unsupported(
                path,
                format!("unsupported {kind} colour type {other:?}"),
            ))
        }
    };
    // the decoder's bytes and the texels made from them
    IoError::check_memory(path, w as u64, h as u64, 16, decoder.total_bytes())?;
    let mut bytes = vec![0u8; decoder.total_bytes() as usize];
    decoder
        .read_image(&mut bytes)
        .map_err(|e| decode_error(path, kind, e))?;
    let (wu, hu) = (w as usize, h as usize);
    let mut texels = mirrorball_core::zeroed_texels(wu * hu);
    if wu == 0 {
        return Image::from_texels(w, h, texels)
            .ok_or_else(|| IoError::corrupt(path, "internal error: texel count"));
    }
    let stride = wu * channels * if wide { 2 } else { 1 };
    let (lut8, lut16) = (srgb::lut8(), srgb::lut16());
    texels
        .par_chunks_mut(wu)
        .zip(bytes.par_chunks(stride))
        .for_each(|(row, src)| {
            for (i, t) in row.iter_mut().enumerate() {
                // (colour as linear light, alpha as linear) of sample k of texel i
                let s = |k: usize| -> (f32, f32) {
                    if wide {
                        let o = 2 * (i * channels + k);
                        let v = u16::from_ne_bytes([src[o], src[o + 1]]);
                        (lut16[v as usize], v as f32 / 65535.0)
                    } else {
                        let v = src[i * channels + k];
                        (lut8[v as usize], v as f32 / 255.0)
                    }
                };
                *t = match channels {
                    1 => {
                        let g = s(0).0;
                        Vec4::new(g, g, g, 1.0)
                    }
                    2 => {
                        let g = s(0).0;
                        Vec4::new(g, g, g, s(1).1)
                    }
                    3 => Vec4::new(s(0).0, s(1).0, s(2).0, 1.0),
                    _ => Vec4::new(s(0).0, s(1).0, s(2).0, s(3).1),
                };
            }
        });
    Image::from_texels(w, h, texels)
        .ok_or_else(|| IoError::corrupt(path, "internal error: texel count"))
}

/// Display bytes of `img`: `channels` 3 (RGB) or 4 (RGBA), 8-bit, or 16-bit native-endian.
fn encode_bytes(
    img: ImageRef<'_>,
    factor: f32,
    tm: Tonemap,
    channels: usize,
    wide: bool,
) -> Vec<u8> {
    let w = img.width() as usize;
    let bytes_per = if wide { 2 } else { 1 };
    let mut out = vec![0u8; w * img.height() as usize * channels * bytes_per];
    if w == 0 {
        return out;
    }
    out.par_chunks_mut(w * channels * bytes_per)
        .zip(img.texels().par_chunks(w))
        .for_each(|(dst, row)| {
            for (i, &t) in row.iter().enumerate() {
                let d = tonemap::display(t, factor, tm);
                if wide {
                    let v = [
                        srgb::encode16(d.x),
                        srgb::encode16(d.y),
                        srgb::encode16(d.z),
                        srgb::linear16(d.w),
                    ];
                    for (k, x) in v.iter().take(channels).enumerate() {
                        let o = 2 * (i * channels + k);
                        dst[o..o + 2].copy_from_slice(&x.to_ne_bytes());
                    }
                } else {
                    let v = [
                        srgb::encode8(d.x),
                        srgb::encode8(d.y),
                        srgb::encode8(d.z),
                        srgb::linear8(d.w),
                    ];
                    dst[i * channels..(i + 1) * channels].copy_from_slice(&v[..channels]);
                }
            }
        });
    out
}

/// Writes `img` as PNG, 8 or 16 bits, with alpha unless every texel is opaque.
pub fn write_png(
    img: ImageRef<'_>,
    factor: f32,
    tm: Tonemap,
    sixteen: bool,
    path: &Path,
    out: impl Write,
) -> Result<(), IoError> {
    let opaque = img.texels().par_iter().all(|t| t.w >= 1.0);
    let channels = if opaque { 3 } else { 4 };
    let bytes = encode_bytes(img, factor, tm, channels, sixteen);
    let color = match (opaque, sixteen) {
        (true, false) => ExtendedColorType::Rgb8,
        (false, false) => ExtendedColorType::Rgba8,
        (true, true) => ExtendedColorType::Rgb16,
        (false, true) => ExtendedColorType::Rgba16,
    };
    PngEncoder::new_with_quality(out, CompressionType::Fast, FilterType::Adaptive)
        .write_image(&bytes, img.width(), img.height(), color)
        .map_err(|e| encode_error(path, "PNG", e))
}

/// Writes `img` as an 8-bit RGB JPEG of `quality` (1..=100), dropping alpha.
pub fn write_jpeg(
    img: ImageRef<'_>,
    factor: f32,
    tm: Tonemap,
    quality: u8,
    path: &Path,
    out: impl Write,
) -> Result<(), IoError> {
    if img.width() > 65535 || img.height() > 65535 {
        return Err(IoError::unsupported(
            path,
            format!(
                "a JPEG file holds at most 65535x65535 texels, this image is {}x{}",
                img.width(),
                img.height()
            ),
        ));
    }
    let bytes = encode_bytes(img, factor, tm, 3, false);
    JpegEncoder::new_with_quality(out, quality.clamp(1, 100))
        .write_image(&bytes, img.width(), img.height(), ExtendedColorType::Rgb8)
        .map_err(|e| encode_error(path, "JPEG", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_size_is_checked_before_decoding() {
        // a signature and an IHDR declaring 100000 x 100000, and nothing else
        let mut bytes = PNG_MAGIC.to_vec();
        bytes.extend_from_slice(&13u32.to_be_bytes());
        bytes.extend_from_slice(b"IHDR");
        bytes.extend_from_slice(&100_000u32.to_be_bytes());
        bytes.extend_from_slice(&100_000u32.to_be_bytes());
        bytes.extend_from_slice(&[8, 6, 0, 0, 0, 0, 0, 0, 0]);
        let len = bytes.len() as u64;
        let e = read_png(
            Cursor::new(&bytes),
            &bytes,
            len,
            Path::new("big.png"),
            1 << 28,
        )
        .unwrap_err();
        assert!(matches!(e, IoError::TooLarge { .. }), "{e}");
    }

    #[test]
    fn rgba8_bytes_follow_the_curve() {
        let img = Image::from_texels(
            2,
            1,
            vec![
                Vec4::new(0.5, 0.0, 1.0, 0.5),
                Vec4::new(2.0, f32::NAN, -1.0, 1.0),
            ],
        )
        .unwrap();
        let b = encode_bytes(img.view(), 1.0, Tonemap::None, 4, false);
        assert_eq!(b, vec![188, 0, 255, 128, 255, 0, 0, 255]);
        let b = encode_bytes(img.view(), 0.5, Tonemap::None, 3, false);
        assert_eq!(b[..3], [srgb::encode8(0.25), 0, srgb::encode8(0.5)]);
    }
}
