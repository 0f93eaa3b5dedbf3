//! PNG and JPEG files through the `image` crate: 8-bit and 16-bit, sRGB on disk, linear in
//! memory.
//!
//! Reading: the size the file declares is checked against the texel limit before any pixel is
//! decoded (from the PNG `IHDR` chunk, or the JPEG frame header), and the decoder runs with
//! `image::Limits` whose allocation cap follows the same limit. Grey, grey-alpha, RGB and RGBA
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
use mirrorball_core::Image;
use rayon::prelude::*;
use std::io::{Cursor, Write};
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

/// Reads a PNG file held in `bytes`.
pub fn read_png(bytes: &[u8], path: &Path, max_texels: u64) -> Result<Image, IoError> {
    // IHDR is the first chunk: length, "IHDR", width, height (big-endian)
    if bytes.len() >= 24 && &bytes[12..16] == b"IHDR" {
        let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        let h = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        IoError::check_size(path, w as u64, h as u64, max_texels)?;
    }
    let decoder = PngDecoder::with_limits(Cursor::new(bytes), limits(max_texels))
        .map_err(|e| decode_error(path, "PNG", e))?;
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

/// Reads a JPEG file held in `bytes`. A file without an end-of-image marker after its last
/// scan counts as truncated.
pub fn read_jpeg(bytes: &[u8], path: &Path, max_texels: u64) -> Result<Image, IoError> {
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
    let mut bytes = vec![0u8; decoder.total_bytes() as usize];
    decoder
        .read_image(&mut bytes)
        .map_err(|e| decode_error(path, kind, e))?;
    let (wu, hu) = (w as usize, h as usize);
    let mut texels = vec![Vec4::ZERO; wu * hu];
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
fn encode_bytes(img: &Image, factor: f32, tm: Tonemap, channels: usize, wide: bool) -> Vec<u8> {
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
    img: &Image,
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
    img: &Image,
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
        let e = read_png(&bytes, Path::new("big.png"), 1 << 28).unwrap_err();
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
        let b = encode_bytes(&img, 1.0, Tonemap::None, 4, false);
        assert_eq!(b, vec![188, 0, 255, 128, 255, 0, 0, 255]);
        let b = encode_bytes(&img, 0.5, Tonemap::None, 3, false);
        assert_eq!(b[..3], [srgb::encode8(0.25), 0, srgb::encode8(0.5)]);
    }
}
