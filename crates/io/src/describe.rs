//! What a file is, from its header, for `mirrorball info`: the format, its compression, the
//! channels and their sample type, whether it has alpha, how many mip levels it holds and the
//! keys mirrorball reads from it ([`crate::metadata`]).

use crate::error::IoError;
use crate::metadata::{self, HEADER_BYTES};
use crate::read::{kind_of, open_regular, Kind};
use crate::{ktx2, openexr};
use std::io::Read;
use std::path::Path;

/// A file's container, as its header describes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileInfo {
    /// The format's name (`OpenEXR`, `Radiance HDR`, `PNG`, `JPEG`, `KTX2`).
    pub format: &'static str,
    /// How the texels are stored: the compression, and for EXR scanlines or tiles.
    pub compression: String,
    /// The channels, by name (EXR) or as the format orders them.
    pub channels: Vec<String>,
    /// The sample type and depth (`half`, `float`, `8-bit`, `16-bit`, `RGBE`, ...).
    pub sample: String,
    /// Whether a channel holds alpha (or transparency).
    pub alpha: bool,
    /// The mip levels the file holds (1 for a single image).
    pub levels: u32,
    /// The keys mirrorball reads from the header, as `(key, value)`.
    pub keys: Vec<(String, String)>,
}

/// Describes the image file at `path` from its header (a KTX2 file is read whole, within
/// `max_texels`).
pub fn describe(path: &Path, max_texels: u64) -> Result<FileInfo, IoError> {
    let (file, _) = open_regular(path)?;
    let mut head = Vec::new();
    (&file)
        .take(HEADER_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|source| IoError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    let kind = kind_of(&head, path).ok_or_else(|| IoError::UnknownFormat {
        path: path.to_path_buf(),
        message: "not an HDR, EXR, PNG, JPEG or KTX2 file".to_string(),
    })?;
    let mut info = match kind {
        Kind::Exr => openexr::describe(&file, path)?,
        Kind::Png => png(&head, path)?,
        Kind::Jpeg => jpeg(&head, path)?,
        Kind::Hdr => hdr(&head),
        Kind::Ktx2 => {
            let tex = crate::read::read_ktx2(path, max_texels)?;
            let mut info = ktx2_info(&tex);
            info.keys = tex
                .metadata
                .iter()
                .map(|(k, _)| (k.clone(), String::new()))
                .collect();
            return Ok(info);
        }
    };
    if kind != Kind::Exr {
        info.keys = metadata::raw_pairs(&head);
    }
    Ok(info)
}

/// A KTX2 texture's description.
pub fn ktx2_info(tex: &ktx2::Texture) -> FileInfo {
    use crate::GpuFormat as G;
    let (channels, sample) = match tex.format {
        G::Rgba16f => ("R G B A", "half"),
        G::Rgba32f => ("R G B A", "float"),
        G::B10g11r11 => ("R G B", "11-11-10-bit unsigned float"),
        G::Rgb9e5 => ("R G B", "9-bit mantissas, shared 5-bit exponent"),
        G::Bc6h => ("R G B", "BC6H blocks (half)"),
    };
    FileInfo {
        format: "KTX2",
        compression: if tex.zstd {
            "Zstandard"
        } else {
            "uncompressed"
        }
        .to_string(),
        channels: channels.split(' ').map(String::from).collect(),
        sample: format!("{sample}, {}", tex.format.name()),
        alpha: tex.format.has_alpha(),
        levels: tex.levels.len() as u32,
        keys: Vec::new(),
    }
}

fn png(head: &[u8], path: &Path) -> Result<FileInfo, IoError> {
    let ihdr = head
        .get(16..29)
        .ok_or_else(|| IoError::truncated(path, "the PNG header ends early"))?;
    let (depth, colour) = (ihdr[8], ihdr[9]);
    let names: &[&str] = match colour {
        0 => &["grey"],
        2 => &["R", "G", "B"],
        3 => &["palette index"],
        4 => &["grey", "A"],
        6 => &["R", "G", "B", "A"],
        _ => &["unknown"],
    };
    let transparency = chunk_before_idat(head, b"tRNS");
    Ok(FileInfo {
        format: "PNG",
        compression: "deflate".to_string(),
        channels: names.iter().map(|s| s.to_string()).collect(),
        sample: format!("{depth}-bit"),
        alpha: matches!(colour, 4 | 6) || transparency,
        levels: 1,
        keys: Vec::new(),
    })
}

/// Whether a PNG chunk of `kind` comes before the first `IDAT` in `head`.
fn chunk_before_idat(head: &[u8], kind: &[u8; 4]) -> bool {
    let mut at = 8;
    while let Some(h) = head.get(at..at + 8) {
        let len = u32::from_be_bytes([h[0], h[1], h[2], h[3]]) as usize;
        match &h[4..8] {
            b"IDAT" => return false,
            k if k == kind => return true,
            _ => at = at.saturating_add(12 + len),
        }
    }
    false
}

fn jpeg(head: &[u8], path: &Path) -> Result<FileInfo, IoError> {
    // walk the markers to the frame header (SOF0..SOF15, not DHT, JPG or DAC)
    let mut at = 2;
    while let Some(&[0xff, marker, hi, lo]) = head.get(at..at + 4) {
        let len = u16::from_be_bytes([hi, lo]) as usize;
        if (0xc0..=0xcf).contains(&marker) && !matches!(marker, 0xc4 | 0xc8 | 0xcc) {
            let frame = head
                .get(at + 4..at + 10)
                .ok_or_else(|| IoError::truncated(path, "the JPEG frame header ends early"))?;
            let (precision, components) = (frame[0], frame[5]);
            let channels: &[&str] = match components {
                1 => &["grey"],
                3 => &["Y", "Cb", "Cr"],
                4 => &["C", "M", "Y", "K"],
                _ => &["unknown"],
            };
            let coding = match marker {
                0xc0 => "baseline",
                0xc2 => "progressive",
                _ => "other",
            };
            return Ok(FileInfo {
                format: "JPEG",
                compression: coding.to_string(),
                channels: channels.iter().map(|s| s.to_string()).collect(),
                sample: format!("{precision}-bit"),
                alpha: false,
                levels: 1,
                keys: Vec::new(),
            });
        }
        at += 2 + len;
    }
    Err(IoError::corrupt(
        path,
        format!("no JPEG frame header in its first {} bytes", head.len()),
    ))
}

fn hdr(head: &[u8]) -> FileInfo {
    // after the blank line, the resolution line; then the first scanline
    let end = head.windows(2).position(|w| w == b"\n\n").map(|p| p + 2);
    let scan = end.and_then(|e| {
        let nl = head[e..].iter().position(|&b| b == b'\n')?;
        head.get(e + nl + 1..e + nl + 3)
    });
    let compression = match scan {
        Some([2, 2]) => "run-length",
        _ => "uncompressed",
    };
    FileInfo {
        format: "Radiance HDR",
        compression: compression.to_string(),
        channels: ["R", "G", "B"].map(String::from).to_vec(),
        sample: "RGBE (8-bit mantissas, shared exponent)".to_string(),
        alpha: false,
        levels: 1,
        keys: Vec::new(),
    }
}
