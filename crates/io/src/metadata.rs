//! What mirrorball names in the headers of the files it writes, and reads back: the layout
//! (so that its own square maps, sphere, angular and octahedral, need no `--from`) and the
//! convention a file was written in (`--to-convention`; so that it reads back turned right).
//!
//! - EXR: `string` attributes `mirrorball.layout` and `mirrorball.convention`; OpenEXR's own
//!   `envmap` attribute (latitude-longitude or cube) for files in the `openexr` convention;
//! - PNG: `tEXt` chunks with those keywords, right after `IHDR`;
//! - Radiance HDR: header lines `MIRRORBALL_LAYOUT=NAME` and `MIRRORBALL_CONVENTION=NAME`
//!   (readers skip variables they do not know).
//!
//! Values are names as the command line spells them. Reading looks only at the first
//! [`HEADER_BYTES`] of a file and takes a key only when its value is a name it knows. An EXR
//! file with an `envmap` attribute is OpenEXR's, whatever else it says: a lat-long, or a cube
//! as a vertical strip, in the `openexr` convention.

use crate::layout::{detect_layout, Layout};
use mirrorball_core::Convention;
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// The layout key's name in EXR and PNG files.
pub const KEY: &str = "mirrorball.layout";

/// The convention key's name in EXR and PNG files.
pub const CONVENTION_KEY: &str = "mirrorball.convention";

/// The layout's header variable in HDR files.
pub const HDR_VARIABLE: &str = "MIRRORBALL_LAYOUT";

/// The convention's header variable in HDR files.
pub const HDR_CONVENTION: &str = "MIRRORBALL_CONVENTION";

/// How much of a file's start is searched for the keys.
pub const HEADER_BYTES: usize = 1 << 16;

/// What a header names: a layout and a convention, each if it names one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tags {
    /// The layout.
    pub layout: Option<Layout>,
    /// The convention (`None`: the file does not say; mirrorball's own is not written).
    pub convention: Option<Convention>,
}

impl Tags {
    /// The keys and values to write, as `(key, value)` with EXR/PNG key names: the layout,
    /// and the convention unless it is mirrorball's own.
    pub fn pairs(&self) -> Vec<(&'static str, &'static str)> {
        let mut v = Vec::new();
        if let Some(l) = self.layout {
            v.push((KEY, l.name()));
        }
        if let Some(c) = self.convention.filter(|&c| c != Convention::Mirrorball) {
            v.push((CONVENTION_KEY, c.name()));
        }
        v
    }

    /// OpenEXR's `envmap` value for these tags: 0 (latitude-longitude) or 1 (cube) for a
    /// lat-long or a vertical strip in the `openexr` convention, else none (a single face of
    /// a `{face}` set is no cube).
    pub fn exr_envmap(&self) -> Option<u8> {
        if self.convention != Some(Convention::OpenExr) {
            return None;
        }
        match self.layout? {
            Layout::LatLong => Some(0),
            Layout::VStrip => Some(1),
            _ => None,
        }
    }
}

/// The layout a file's header names, if it names one (EXR, PNG or HDR).
pub fn layout_hint(head: &[u8]) -> Option<Layout> {
    header_tags(head).layout
}

/// Everything a file's header (its first bytes, `head`) names.
pub fn header_tags(head: &[u8]) -> Tags {
    let head = &head[..head.len().min(HEADER_BYTES)];
    let (layout, convention) = if head.starts_with(&crate::openexr::MAGIC) {
        let named = (
            text(exr_value(head, KEY)),
            text(exr_value(head, CONVENTION_KEY)),
        );
        // OpenEXR's own environment maps: mirrorball writes `envmap` only in their convention,
        // and a tool that copies attributes (exrenvmap) may leave mirrorball's keys of its
        // input behind, so `envmap` decides
        match exr_envmap(head) {
            Some(0) => return openexr_tags(Layout::LatLong),
            Some(1) => return openexr_tags(Layout::VStrip),
            _ => named,
        }
    } else if crate::ldr::sniff_png(head) {
        (
            text(png_value(head, KEY)),
            text(png_value(head, CONVENTION_KEY)),
        )
    } else if head.starts_with(b"#?") {
        (
            text(hdr_value(head, HDR_VARIABLE)),
            text(hdr_value(head, HDR_CONVENTION)),
        )
    } else {
        (None, None)
    };
    Tags {
        layout: layout.and_then(|l| l.parse().ok()),
        convention: convention.and_then(|c| c.parse().ok()),
    }
}

/// mirrorball's keys as a PNG or HDR header (its first bytes, `head`) holds them, values as
/// written (for `info`).
pub fn raw_pairs(head: &[u8]) -> Vec<(String, String)> {
    let head = &head[..head.len().min(HEADER_BYTES)];
    let keys: [&str; 2] = if crate::ldr::sniff_png(head) {
        [KEY, CONVENTION_KEY]
    } else {
        [HDR_VARIABLE, HDR_CONVENTION]
    };
    keys.iter()
        .filter_map(|&k| {
            let v = if crate::ldr::sniff_png(head) {
                png_value(head, k)
            } else {
                hdr_value(head, k)
            };
            Some((k.to_string(), String::from_utf8_lossy(v?).into_owned()))
        })
        .collect()
}

fn text(v: Option<&[u8]>) -> Option<&str> {
    v.and_then(|v| std::str::from_utf8(v).ok())
}

fn openexr_tags(layout: Layout) -> Tags {
    Tags {
        layout: Some(layout),
        convention: Some(Convention::OpenExr),
    }
}

/// What the header of the file at `path` names, the layout only when an image of `width` x
/// `height` can be in it (a square for sphere, angular and octahedral maps, the shape
/// [`detect_layout`] tells for the others); nothing when the file cannot be read or is not a
/// regular file.
pub fn file_tags(path: &Path, width: u32, height: u32) -> Tags {
    // only regular files: opening a named pipe would wait for a writer
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return Tags::default();
    }
    let mut head = Vec::new();
    let read = File::open(path).and_then(|f| f.take(HEADER_BYTES as u64).read_to_end(&mut head));
    if read.is_err() {
        return Tags::default();
    }
    let mut tags = header_tags(&head);
    tags.layout = tags.layout.filter(|&hint| match hint {
        Layout::Sphere | Layout::Angular | Layout::Octahedral => width == height,
        Layout::Faces | Layout::VStrip => height == 6 * width,
        _ => detect_layout(width, height) == Some(hint),
    });
    tags
}

/// The layout the header of the file at `path` names, when an image of `width` x `height`
/// can be in it ([`file_tags`]).
pub fn file_layout(path: &Path, width: u32, height: u32) -> Option<Layout> {
    file_tags(path, width, height).layout
}

/// The convention the header of the file at `path` names (for a `{face}` pattern, its first
/// face's): what `--to-convention` wrote, or `openexr` for OpenEXR's environment maps.
pub fn file_convention(path: &str) -> Option<Convention> {
    let first = crate::read::expand_faces(path)
        .map(|faces| faces[0].clone())
        .unwrap_or_else(|| path.into());
    file_tags(&first, 0, 0).convention
}

/// The value of OpenEXR's `envmap` attribute in an EXR header.
fn exr_envmap(head: &[u8]) -> Option<u8> {
    let pattern = b"envmap\0envmap\0\x01\0\0\0";
    let at = find(head, pattern)? + pattern.len();
    head.get(at).copied()
}

/// The value of the `string` attribute `key` in an EXR header.
fn exr_value<'a>(head: &'a [u8], key: &str) -> Option<&'a [u8]> {
    let mut pattern = key.as_bytes().to_vec();
    pattern.extend_from_slice(b"\0string\0");
    let at = find(head, &pattern)? + pattern.len();
    let size = u32::from_le_bytes(head.get(at..at + 4)?.try_into().ok()?) as usize;
    head.get(at + 4..at + 4 + size.min(64))
        .filter(|v| v.len() == size)
}

/// The text of the `tEXt` chunk `key` before the first `IDAT`.
fn png_value<'a>(head: &'a [u8], key: &str) -> Option<&'a [u8]> {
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
                .strip_prefix(key.as_bytes())
                .and_then(|v| v.strip_prefix(b"\0"))
            {
                return Some(value);
            }
        }
        at += 12 + len;
    }
    None
}

/// The value of the header line `VARIABLE=...` before the blank line that ends an HDR header.
fn hdr_value<'a>(head: &'a [u8], variable: &str) -> Option<&'a [u8]> {
    let end = find(head, b"\n\n").unwrap_or(head.len());
    head[..end]
        .split(|&b| b == b'\n')
        .find_map(|line| line.strip_prefix(variable.as_bytes())?.strip_prefix(b"="))
        .map(|v| v.strip_suffix(b"\r").unwrap_or(v))
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// `png` (a whole PNG file) with a `tEXt` chunk for each of `tags`' pairs inserted after
/// `IHDR`.
pub fn png_with_tags(png: &[u8], tags: &Tags) -> Vec<u8> {
    // signature (8) + IHDR chunk (4 + 4 + 13 + 4)
    let split = 33.min(png.len());
    let mut chunks = Vec::new();
    for (key, value) in tags.pairs() {
        let mut data = key.as_bytes().to_vec();
        data.push(0);
        data.extend_from_slice(value.as_bytes());
        let mut chunk = (data.len() as u32).to_be_bytes().to_vec();
        chunk.extend_from_slice(b"tEXt");
        chunk.extend_from_slice(&data);
        let crc = crc32(&chunk[4..]);
        chunk.extend_from_slice(&crc.to_be_bytes());
        chunks.extend_from_slice(&chunk);
    }
    [&png[..split], &chunks[..], &png[split..]].concat()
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

    #[test]
    fn openexr_envmaps_and_conventions_are_named() {
        let mut exr = crate::openexr::MAGIC.to_vec();
        exr.extend_from_slice(b"\x02\0\0\0mirrorball.layout\0string\0\x07\0\0\0latlong");
        exr.extend_from_slice(b"envmap\0envmap\0\x01\0\0\0\x01");
        // envmap decides, whatever a copied mirrorball key says
        let tags = header_tags(&exr);
        assert_eq!(tags.layout, Some(Layout::VStrip));
        assert_eq!(tags.convention, Some(Convention::OpenExr));
        let hdr = b"#?RADIANCE\nMIRRORBALL_CONVENTION=three\n\n-Y 4 +X 8\n";
        assert_eq!(header_tags(hdr).convention, Some(Convention::Three));
        let tags = Tags {
            layout: Some(Layout::LatLong),
            convention: Some(Convention::OpenExr),
        };
        assert_eq!(tags.exr_envmap(), Some(0));
        assert_eq!(tags.pairs().len(), 2);
        let own = Tags {
            layout: Some(Layout::Faces),
            convention: Some(Convention::Mirrorball),
        };
        assert_eq!((own.exr_envmap(), own.pairs().len()), (None, 1));
    }
}
