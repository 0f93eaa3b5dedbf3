//! mirrorball's layout key, written into the files it makes and read back, so that its own
//! square maps (sphere, angular, octahedral) need no `--from`.
//!
//! - EXR: a `string` attribute `mirrorball.layout` in the header;
//! - PNG: a `tEXt` chunk with the keyword `mirrorball.layout`, right after `IHDR`;
//! - Radiance HDR: a header line `MIRRORBALL_LAYOUT=NAME` (readers skip variables they do not
//!   know).
//!
//! The value is the layout's name as the command line spells it. Reading looks only at the
//! first [`HEADER_BYTES`] of a file and takes a key only when its value is a layout's name.

use crate::layout::{detect_layout, Layout};
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// The key's name in EXR and PNG files.
pub const KEY: &str = "mirrorball.layout";

/// The header line's variable in HDR files.
pub const HDR_VARIABLE: &str = "MIRRORBALL_LAYOUT";

/// How much of a file's start is searched for the key.
pub const HEADER_BYTES: usize = 1 << 16;

/// The layout a file's header names, if it names one (EXR, PNG or HDR).
pub fn layout_hint(head: &[u8]) -> Option<Layout> {
    let head = &head[..head.len().min(HEADER_BYTES)];
    let value = if head.starts_with(&crate::openexr::MAGIC) {
        exr_value(head)
    } else if crate::ldr::sniff_png(head) {
        png_value(head)
    } else if head.starts_with(b"#?") {
        hdr_value(head)
    } else {
        None
    }?;
    std::str::from_utf8(value).ok()?.parse().ok()
}

/// The layout the header of the file at `path` names, when an image of `width` x `height`
/// can be in it (a square for sphere, angular and octahedral maps, the shape
/// [`detect_layout`] tells for the others); `None` when the file names none or cannot be read.
pub fn file_layout(path: &Path, width: u32, height: u32) -> Option<Layout> {
    let mut head = Vec::new();
    File::open(path)
        .ok()?
        .take(HEADER_BYTES as u64)
        .read_to_end(&mut head)
        .ok()?;
    let hint = layout_hint(&head)?;
    let fits = match hint {
        Layout::Sphere | Layout::Angular | Layout::Octahedral => width == height,
        _ => detect_layout(width, height) == Some(hint),
    };
    fits.then_some(hint)
}

/// The value of the `string` attribute [`KEY`] in an EXR header.
fn exr_value(head: &[u8]) -> Option<&[u8]> {
    let mut pattern = KEY.as_bytes().to_vec();
    pattern.extend_from_slice(b"\0string\0");
    let at = find(head, &pattern)? + pattern.len();
    let size = u32::from_le_bytes(head.get(at..at + 4)?.try_into().ok()?) as usize;
    head.get(at + 4..at + 4 + size.min(64))
        .filter(|v| v.len() == size)
}

/// The text of the `tEXt` chunk [`KEY`] before the first `IDAT`.
fn png_value(head: &[u8]) -> Option<&[u8]> {
    let mut at = 8;
    while let Some(header) = head.get(at..at + 8) {
        let len = u32::from_be_bytes(header[..4].try_into().ok()?) as usize;
        let kind = &header[4..8];
        if kind == b"IDAT" {
            return None;
        }
        let data = head.get(at + 8..at + 8 + len)?;
        if kind == b"tEXt" {
            if let Some(value) = data
                .strip_prefix(KEY.as_bytes())
                .and_then(|v| v.strip_prefix(b"\0"))
            {
                return Some(value);
            }
        }
        at += 12 + len;
    }
    None
}

/// The value of the header line `MIRRORBALL_LAYOUT=...` before the blank line that ends an
/// HDR header.
fn hdr_value(head: &[u8]) -> Option<&[u8]> {
    let end = find(head, b"\n\n").unwrap_or(head.len());
    head[..end]
        .split(|&b| b == b'\n')
        .find_map(|line| {
            line.strip_prefix(HDR_VARIABLE.as_bytes())?
                .strip_prefix(b"=")
        })
        .map(|v| v.strip_suffix(b"\r").unwrap_or(v))
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// `png` (a whole PNG file) with a `tEXt` chunk naming `layout` inserted after `IHDR`.
pub fn png_with_layout(png: &[u8], layout: Layout) -> Vec<u8> {
    // signature (8) + IHDR chunk (4 + 4 + 13 + 4)
    let split = 33.min(png.len());
    let mut data = KEY.as_bytes().to_vec();
    data.push(0);
    data.extend_from_slice(layout.name().as_bytes());
    let mut chunk = (data.len() as u32).to_be_bytes().to_vec();
    chunk.extend_from_slice(b"tEXt");
    chunk.extend_from_slice(&data);
    let crc = crc32(&chunk[4..]);
    chunk.extend_from_slice(&crc.to_be_bytes());
    [&png[..split], &chunk[..], &png[split..]].concat()
}

/// CRC-32 (ISO 3309, as PNG chunks use it).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_iend_is_the_known_one() {
        assert_eq!(crc32(b"IEND"), 0xae42_6082);
    }

    #[test]
    fn hints_are_found_and_junk_is_not() {
        let hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nMIRRORBALL_LAYOUT=angular\n\n-Y 4 +X 4\n";
        assert_eq!(layout_hint(hdr), Some(Layout::Angular));
        let late = b"#?RADIANCE\n\nMIRRORBALL_LAYOUT=angular\n";
        assert_eq!(layout_hint(late), None);
        let bad = b"#?RADIANCE\nMIRRORBALL_LAYOUT=teapot\n\n";
        assert_eq!(layout_hint(bad), None);
        let mut exr = crate::openexr::MAGIC.to_vec();
        exr.extend_from_slice(b"\x02\0\0\0mirrorball.layout\0string\0\x06\0\0\0sphere");
        assert_eq!(layout_hint(&exr), Some(Layout::Sphere));
        exr.truncate(exr.len() - 2);
        assert_eq!(layout_hint(&exr), None);
    }
}
