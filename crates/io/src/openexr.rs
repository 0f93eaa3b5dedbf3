//! OpenEXR files through the `exr` crate.
//!
//! Reading: the header is parsed first, and the texel limit, deep data and the compression are
//! checked before any pixel is decoded, and so is whether the file is long enough for what the
//! header declares (see [`crate::exr_bounds`]): a data window whose minimum lies above its
//! maximum, more blocks than the file has bytes for, fewer bytes than the most compact coding
//! of the declared texels needs, or a block that reaches past the end of the file is refused
//! before anything the size of the image is allocated. The first layer that has `R`, `G` and `B` channels (or
//! `Y`, read as grey) is read at its largest resolution level, from scanlines or tiles, with
//! half, float or unsigned-integer samples converted to `f32`; `A` is alpha (1 when missing).
//! Values are taken as linear, as OpenEXR stores them. Luminance-chroma files (`RY`, `BY`) and
//! subsampled channels are refused, as is HTJ2K compression.
//! Malformed files give errors, never panics: the decoder runs under `catch_unwind` as a last
//! resort, and a panic inside it is reported as corrupt data.
//!
//! Writing: one RGBA layer in increasing scanlines, `f32` or `f16` samples, with the chosen
//! [`ExrCompression`] (ZIP by default).

use crate::error::{IoError, UnknownName};
use crate::exr_bounds;
use crate::exr_scan::{self, ReadAt};
use crate::metadata::Tags;
use exr::meta::attribute::ChannelDescription;
use exr::prelude::traits::{ReadChannels, ReadLayers, ReadSpecificChannel, WritableImage};
use exr::prelude::{self as x, f16};
use glam::Vec4;
use mirrorball_core::{Image, ImageRef};
use std::fmt;
use std::fs::File;
use std::io::{BufReader, Cursor, Read, Seek, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::str::FromStr;

/// The EXR magic number, the first four bytes of every file.
pub const MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// True when `bytes` start with the EXR magic number.
pub fn sniff(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}

/// How EXR pixel data is compressed when writing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ExrCompression {
    /// No compression.
    None,
    /// Run-length coding (lossless).
    Rle,
    /// zlib, one scanline per block (lossless).
    Zips,
    /// zlib, 16 scanlines per block (lossless; the default).
    #[default]
    Zip,
    /// Wavelet and Huffman coding, 32 scanlines per block (lossless).
    Piz,
    /// zlib after rounding `f32` to 24 bits (lossy for float samples, lossless for half).
    Pxr24,
    /// DreamWorks' lossy DCT coding of the colour channels, 32 scanlines per block, at
    /// OpenEXR's default level 45 (alpha lossless).
    Dwaa,
    /// DWAA's coding in blocks of 256 scanlines.
    Dwab,
}

const COMPRESSION_NAMES: [&str; 8] = ["none", "rle", "zips", "zip", "piz", "pxr24", "dwaa", "dwab"];

impl ExrCompression {
    /// Every compression, in a fixed order.
    pub const ALL: [ExrCompression; 8] = [
        ExrCompression::None,
        ExrCompression::Rle,
        ExrCompression::Zips,
        ExrCompression::Zip,
        ExrCompression::Piz,
        ExrCompression::Pxr24,
        ExrCompression::Dwaa,
        ExrCompression::Dwab,
    ];

    /// The name as the command line spells it.
    pub fn name(self) -> &'static str {
        COMPRESSION_NAMES[self as usize]
    }

    /// True when `f32` samples come back exactly.
    pub fn is_lossless(self) -> bool {
        !matches!(
            self,
            ExrCompression::Pxr24 | ExrCompression::Dwaa | ExrCompression::Dwab
        )
    }

    /// True when half samples come back exactly.
    pub fn is_lossless_for_half(self) -> bool {
        !matches!(self, ExrCompression::Dwaa | ExrCompression::Dwab)
    }

    fn to_exr(self) -> x::Compression {
        match self {
            ExrCompression::None => x::Compression::Uncompressed,
            ExrCompression::Rle => x::Compression::RLE,
            ExrCompression::Zips => x::Compression::ZIP1,
            ExrCompression::Zip => x::Compression::ZIP16,
            ExrCompression::Piz => x::Compression::PIZ,
            ExrCompression::Pxr24 => x::Compression::PXR24,
            ExrCompression::Dwaa => x::Compression::DWAA(None),
            ExrCompression::Dwab => x::Compression::DWAB(None),
        }
    }
}

impl fmt::Display for ExrCompression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ExrCompression {
    type Err = UnknownName;

    /// Parses `none`, `rle`, `zips`, `zip`, `piz`, `pxr24`, `dwaa` or `dwab` (ASCII case
    /// ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase();
        COMPRESSION_NAMES
            .iter()
            .position(|&n| n == lower)
            .map(|k| ExrCompression::ALL[k])
            .ok_or_else(|| UnknownName {
                what: "EXR compression",
                name: s.to_string(),
                expected: &COMPRESSION_NAMES,
            })
    }
}

/// The name of a compression as OpenEXR spells it, and whether mirrorball reads it.
pub(crate) fn compression_name(c: x::Compression) -> (&'static str, bool) {
    use x::Compression as C;
    match c {
        C::Uncompressed => ("NONE", true),
        C::RLE => ("RLE", true),
        C::ZIP1 => ("ZIPS", true),
        C::ZIP16 => ("ZIP", true),
        C::PIZ => ("PIZ", true),
        C::PXR24 => ("PXR24", true),
        C::B44 => ("B44", true),
        C::B44A => ("B44A", true),
        C::DWAA(_) => ("DWAA", true),
        C::DWAB(_) => ("DWAB", true),
        C::HTJ2K32 => ("HTJ2K32", false),
        C::HTJ2K256 => ("HTJ2K256", false),
    }
}

/// An `exr` crate error as an [`IoError`] about `path`.
fn convert_error(path: &Path, e: x::Error) -> IoError {
    match e {
        x::Error::Invalid(m) if m.contains("missing bytes") => {
            IoError::truncated(path, "the EXR data ends early")
        }
        x::Error::Invalid(m) => IoError::corrupt(path, format!("not a valid EXR file ({m})")),
        x::Error::NotSupported(m) => {
            IoError::unsupported(path, format!("unsupported EXR feature ({m})"))
        }
        x::Error::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            IoError::truncated(path, "the EXR data ends early")
        }
        x::Error::Io(e) => IoError::corrupt(path, format!("EXR read failed ({e})")),
        x::Error::Aborted => IoError::corrupt(path, "EXR read aborted"),
    }
}

/// Runs `f`, turning a panic into a corrupt-data error.
fn guarded<T>(path: &Path, f: impl FnOnce() -> Result<T, x::Error>) -> Result<T, IoError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(|e| convert_error(path, e)),
        Err(_) => Err(IoError::corrupt(
            path,
            "not a valid EXR file (the decoder failed on malformed data)",
        )),
    }
}

/// Which channels a layer is read from.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Channels {
    Rgb,
    Grey,
}

fn find<'a>(list: &'a [ChannelDescription], name: &str) -> Option<&'a ChannelDescription> {
    list.iter().find(|c| c.name == *name)
}

/// Reads an EXR file held in `bytes`.
pub fn read(bytes: &[u8], path: &Path, max_texels: u64) -> Result<Image, IoError> {
    read_from(
        |_| Ok(Cursor::new(bytes)),
        (bytes.len() as u64, Some(&bytes)),
        path,
        (max_texels, &|_| {}),
    )
}

/// [`read`] through the `exr` crate alone: the reference the tests hold [`exr_scan`] to.
#[cfg(test)]
pub(crate) fn read_through_exr_crate(bytes: &[u8], path: &Path) -> Result<Image, IoError> {
    let len = bytes.len() as u64;
    read_from(
        |_| Ok(Cursor::new(bytes)),
        (len, None),
        path,
        (1 << 30, &|_| {}),
    )
}

/// Reads an EXR file from disk, `len` bytes long, streaming it (no copy of the whole file in
/// memory), telling `progress` how far it is.
pub fn read_file(
    file: &File,
    len: u64,
    path: &Path,
    max_texels: u64,
    progress: crate::write::OnProgress,
) -> Result<Image, IoError> {
    let open = |buffer: usize| {
        let read_error = |source| IoError::Read {
            path: path.to_path_buf(),
            source,
        };
        let mut f = file.try_clone().map_err(read_error)?;
        f.rewind().map_err(read_error)?;
        Ok(BufReader::with_capacity(buffer, f))
    };
    #[cfg(unix)]
    let at: Option<&dyn ReadAt> = Some(file);
    #[cfg(not(unix))]
    let at: Option<&dyn ReadAt> = None;
    read_from(open, (len, at), path, (max_texels, progress))
}

/// The description of an EXR file (its header only): the layer mirrorball
/// reads (the first with R, G and B, or Y; else the first).
pub fn describe(file: &File, path: &Path) -> Result<crate::FileInfo, IoError> {
    use exr::meta::attribute::{EnvironmentMap, LevelMode, SampleType};
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut f = file.try_clone().map_err(read_error)?;
    f.rewind().map_err(read_error)?;
    let meta = guarded(path, || {
        x::MetaData::read_from_buffered(BufReader::with_capacity(1 << 16, f), false)
    })?;
    let header = meta
        .headers
        .iter()
        .find(|h| {
            let list = &h.channels.list[..];
            ["R", "G", "B"].iter().all(|n| find(list, n).is_some()) || find(list, "Y").is_some()
        })
        .or(meta.headers.first())
        .ok_or_else(|| IoError::corrupt(path, "the EXR file has no header"))?;
    let list = &header.channels.list;
    let kind = |t: SampleType| match t {
        SampleType::F16 => "half",
        SampleType::F32 => "float",
        SampleType::U32 => "uint",
    };
    let first = list.first().map(|c| c.sample_type);
    let sample = if list.iter().all(|c| Some(c.sample_type) == first) {
        first.map_or("none", kind).to_string()
    } else {
        list.iter()
            .map(|c| format!("{} {}", c.name, kind(c.sample_type)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let size = header.layer_size;
    let (blocks, levels) = match header.blocks {
        exr::meta::BlockDescription::ScanLines => ("scanlines".to_string(), 1),
        exr::meta::BlockDescription::Tiles(t) => {
            let full = size.width().max(size.height());
            let levels = match t.level_mode {
                LevelMode::Singular => 1,
                _ => exr::meta::compute_level_count(t.rounding_mode, full),
            };
            let mode = match t.level_mode {
                LevelMode::Singular => "one level",
                LevelMode::MipMap => "mip-mapped",
                LevelMode::RipMap => "rip-mapped",
            };
            let (w, h) = (t.tile_size.width(), t.tile_size.height());
            (format!("{w}x{h} tiles, {mode}"), levels as u32)
        }
    };
    let mut keys = Vec::new();
    if let Some(e) = header.own_attributes.environment_map {
        let v = match e {
            EnvironmentMap::LatitudeLongitude => "latlong",
            EnvironmentMap::Cube => "cube",
        };
        keys.push(("envmap".to_string(), v.to_string()));
    }
    for (name, value) in &header.own_attributes.other {
        if let exr::meta::attribute::AttributeValue::Text(t) = value {
            if name.to_string().starts_with("mirrorball.") {
                keys.push((name.to_string(), t.to_string()));
            }
        }
    }
    keys.sort();
    Ok(crate::FileInfo {
        format: "OpenEXR",
        compression: format!("{}, {blocks}", compression_name(header.compression).0),
        channels: list.iter().map(|c| c.name.to_string()).collect(),
        sample,
        alpha: find(list, "A").is_some(),
        levels,
        keys,
    })
}

/// Refuses what the reader does not handle in the chosen layer: deep data, sizes over the
/// limit, compressions it cannot decode, luminance-chroma and subsampled channels.
fn check_header(
    header: &exr::meta::header::Header,
    channels: Channels,
    path: &Path,
    max_texels: u64,
) -> Result<(), IoError> {
    if header.deep {
        return Err(IoError::unsupported(
            path,
            "deep EXR images are not supported",
        ));
    }
    let size = header.layer_size;
    IoError::check_size(path, size.width() as u64, size.height() as u64, max_texels)?;
    let (name, readable) = compression_name(header.compression);
    if !readable {
        return Err(IoError::unsupported(
            path,
            format!(
                "unsupported compression {name} (mirrorball reads EXR files with no, RLE, \
                 ZIPS, ZIP, PIZ, PXR24, B44, B44A, DWAA or DWAB compression)"
            ),
        ));
    }
    let list = &header.channels.list[..];
    if channels == Channels::Grey && (find(list, "RY").is_some() || find(list, "BY").is_some()) {
        return Err(IoError::unsupported(
            path,
            "luminance-chroma EXR images (Y, RY, BY) are not supported",
        ));
    }
    let used: &[&str] = match channels {
        Channels::Rgb => &["R", "G", "B", "A"],
        Channels::Grey => &["Y", "A"],
    };
    for c in used.iter().filter_map(|n| find(list, n)) {
        if c.sampling != x::Vec2(1, 1) {
            return Err(IoError::unsupported(
                path,
                format!("subsampled EXR channel {} is not supported", c.name),
            ));
        }
    }
    Ok(())
}

/// Reads an EXR file of `len` bytes, opening it through `open` (with a buffer of the size
/// asked for) for each pass: the header, the checks of its blocks, the pixels. The pixels of
/// the files [`exr_scan`] handles are read from `at` where there is one.
fn read_from<R: Read + Seek>(
    open: impl Fn(usize) -> Result<R, IoError>,
    (len, at): (u64, Option<&dyn ReadAt>),
    path: &Path,
    (max_texels, progress): (u64, crate::write::OnProgress),
) -> Result<Image, IoError> {
    let source = open(1 << 16)?;
    let meta = guarded(path, || x::MetaData::read_from_buffered(source, false))?;
    let stored = exr_bounds::stored_headers(open(1 << 16)?, &meta, len, path)?;
    exr_bounds::check_windows(&stored, &meta, path)?;
    // the pixels are read with a wrong single-part chunkCount put right (exrenvmap's files)
    let fix = meta
        .headers
        .first()
        .and_then(|h| stored.chunk_count_fix(h.chunk_count));
    let open = |buffer: usize| open(buffer).map(|r| exr_bounds::Patched::new(r, fix));
    let chosen = meta.headers.iter().enumerate().find_map(|(k, h)| {
        let list = &h.channels.list[..];
        if ["R", "G", "B"].iter().all(|n| find(list, n).is_some()) {
            Some((k, h, Channels::Rgb))
        } else if find(list, "Y").is_some() {
            Some((k, h, Channels::Grey))
        } else {
            None
        }
    });
    let Some((index, header, channels)) = chosen else {
        let names: Vec<String> = meta
            .headers
            .iter()
            .flat_map(|h| h.channels.list.iter().map(|c| c.name.to_string()))
            .collect();
        return Err(IoError::unsupported(
            path,
            format!(
                "no layer of this EXR file has R, G and B (or Y) channels (it has {})",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ));
    };
    check_header(header, channels, path, max_texels)?;
    exr_bounds::check_length(&meta, index, &stored, len, path)?;
    exr_bounds::check_blocks(open(4096)?, &meta, index, &stored, len, path)?;
    let size = header.layer_size;
    IoError::check_memory(path, size.width() as u64, size.height() as u64, 16, 0)?;
    if let Some(src) = at.filter(|_| exr_scan::handles(&meta)) {
        let place = (stored.tables_start(), len);
        let grey = channels == Channels::Grey;
        return exr_scan::read(src, header, place, grey, path, progress);
    }
    // the pixels with the size of the layer actually read: (width, height, texels)
    type Pixels = (usize, usize, Vec<Vec4>);
    let create = |res: x::Vec2<usize>| -> Pixels {
        (
            res.width(),
            res.height(),
            mirrorball_core::zeroed_texels(res.area()),
        )
    };
    let (w, h, texels) = match channels {
        Channels::Rgb => {
            let source = open(1 << 20)?;
            guarded(path, || {
                x::read()
                    .no_deep_data()
                    .largest_resolution_level()
                    .specific_channels()
                    .required("R")
                    .required("G")
                    .required("B")
                    .optional("A", 1.0f32)
                    .collect_pixels(
                        |res, _| create(res),
                        |px: &mut Pixels, p, (r, g, b, a): (f32, f32, f32, f32)| {
                            px.2[p.y() * px.0 + p.x()] = Vec4::new(r, g, b, a)
                        },
                    )
                    .first_valid_layer()
                    .all_attributes()
                    .on_progress(progress)
                    .from_buffered(source)
                    .map(|img| img.layer_data.channel_data.pixels)
            })?
        }
        Channels::Grey => {
            let source = open(1 << 20)?;
            guarded(path, || {
                x::read()
                    .no_deep_data()
                    .largest_resolution_level()
                    .specific_channels()
                    .required("Y")
                    .optional("A", 1.0f32)
                    .collect_pixels(
                        |res, _| create(res),
                        |px: &mut Pixels, p, (y, a): (f32, f32)| {
                            px.2[p.y() * px.0 + p.x()] = Vec4::new(y, y, y, a)
                        },
                    )
                    .first_valid_layer()
                    .all_attributes()
                    .on_progress(progress)
                    .from_buffered(source)
                    .map(|img| img.layer_data.channel_data.pixels)
            })?
        }
    };
    Image::from_texels(w as u32, h as u32, texels)
        .ok_or_else(|| IoError::corrupt(path, "the EXR layer's size does not match its header"))
}

/// What [`write`] refuses to write: with `Some((largest, its name, _))`, a file in which a
/// colour value times the exposure, or an alpha value, would not be finite or would be over
/// `largest` (see [`crate::write::check_representable`]).
pub type Check = Option<(f32, &'static str, bool)>;

/// Writes `img` as an EXR file, colours multiplied by `factor`, `f16` samples when `half`,
/// with `tags` as attributes (and OpenEXR's `envmap` where [`Tags::exr_envmap`] says): RGB, or
/// RGBA where some alpha is not 1 within 1e-5 (resampling leaves alpha within rounding of 1
/// where the source was opaque).
pub fn write(
    img: ImageRef<'_>,
    factor: f32,
    (half, compression): (bool, ExrCompression),
    check: Check,
    tags: &Tags,
    path: &Path,
    (mut out, progress): (impl Write + Seek, crate::write::OnProgress),
) -> Result<(), IoError> {
    if let Some(coding) = crate::exr_zip::coding(compression) {
        return write_rows(
            &img,
            factor,
            (half, coding),
            check,
            tags,
            path,
            (&mut out, progress),
        );
    }
    if let Some(limit) = check {
        crate::write::check_representable(&img, factor, limit, path)?;
    }
    encode(img, factor, (half, compression), tags, out, progress).map_err(|e| match e {
        x::Error::Io(e) => IoError::write(path, e),
        e => IoError::unsupported(path, format!("cannot write this image as EXR ({e})")),
    })
}

/// [`write`] for a scanline ZIP, ZIPS or uncompressed file (mirrorball's own writer,
/// [`crate::exr_zip`]) of an image read a band of rows at a time, as each block is coded.
#[allow(clippy::too_many_arguments)]
pub fn write_rows(
    img: &dyn mirrorball_core::RowSource,
    factor: f32,
    (half, coding): (bool, crate::exr_zip::Coding),
    check: Check,
    tags: &Tags,
    path: &Path,
    (out, progress): (&mut impl Write, crate::write::OnProgress),
) -> Result<(), IoError> {
    use crate::exr_zip::Refusal;
    let limit = check.map(|(limit, _, alpha)| (limit, alpha));
    match crate::exr_zip::write(img, factor, (half, coding), limit, tags, out, progress) {
        Ok(()) => Ok(()),
        Err(Refusal::Io(e)) => Err(IoError::write(path, e)),
        Err(Refusal::Unrepresentable) => {
            // (only a checked write is refused) the texels counted for the message
            let (limit, name, alpha) = check.unwrap_or((f32::MAX, "32-bit float", true));
            let texels = crate::write::count_unrepresentable(img, factor, (limit, alpha));
            Err(IoError::Unrepresentable {
                path: path.to_path_buf(),
                texels: texels.max(1),
                largest: name,
            })
        }
    }
}

/// Whether every alpha of `img` is 1 within 1e-5: such maps are written without alpha.
fn is_opaque(img: ImageRef<'_>) -> bool {
    img.texels().iter().all(|t| (t.w - 1.0).abs() <= 1e-5)
}

/// Writes RGB without alpha when every alpha is 1 within 1e-5 (cube faces, lat-longs; read
/// back as 1): a quarter less
/// to compress, and no alpha channel for files that have none to give.
fn encode(
    img: ImageRef<'_>,
    factor: f32,
    (half, compression): (bool, ExrCompression),
    tags: &Tags,
    out: impl Write + Seek,
    progress: crate::write::OnProgress,
) -> Result<(), x::Error> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let texels = img.texels();
    let at = move |p: x::Vec2<usize>| {
        let t = texels[p.y() * w + p.x()];
        (t.x * factor, t.y * factor, t.z * factor, t.w)
    };
    let encoding = x::Encoding {
        compression: compression.to_exr(),
        blocks: x::Blocks::ScanLines,
        line_order: x::LineOrder::Increasing,
    };
    let mut attributes = x::LayerAttributes {
        software_name: Some(x::Text::from("mirrorball")),
        ..Default::default()
    };
    for (key, value) in tags.pairs() {
        attributes.other.insert(
            x::Text::from(key),
            exr::meta::attribute::AttributeValue::Text(x::Text::from(value)),
        );
    }
    attributes.environment_map = match tags.exr_envmap() {
        Some(0) => Some(exr::meta::attribute::EnvironmentMap::LatitudeLongitude),
        Some(_) => Some(exr::meta::attribute::EnvironmentMap::Cube),
        None => None,
    };
    let opaque = is_opaque(img);
    let h16 = f16::from_f32;
    let size = (w, h);
    match (half, opaque) {
        (true, true) => {
            let channels = x::SpecificChannels::rgb(move |p| {
                let (r, g, b, _) = at(p);
                (h16(r), h16(g), h16(b))
            });
            let layer = x::Layer::new(size, attributes, encoding, channels);
            x::Image::from_layer(layer)
                .write()
                .on_progress(progress)
                .to_buffered(out)
        }
        (true, false) => {
            let channels = x::SpecificChannels::rgba(move |p| {
                let (r, g, b, a) = at(p);
                (h16(r), h16(g), h16(b), h16(a))
            });
            let layer = x::Layer::new(size, attributes, encoding, channels);
            x::Image::from_layer(layer)
                .write()
                .on_progress(progress)
                .to_buffered(out)
        }
        (false, true) => {
            let channels = x::SpecificChannels::rgb(move |p| {
                let (r, g, b, _) = at(p);
                (r, g, b)
            });
            let layer = x::Layer::new(size, attributes, encoding, channels);
            x::Image::from_layer(layer)
                .write()
                .on_progress(progress)
                .to_buffered(out)
        }
        (false, false) => {
            let channels = x::SpecificChannels::rgba(at);
            let layer = x::Layer::new(size, attributes, encoding, channels);
            x::Image::from_layer(layer)
                .write()
                .on_progress(progress)
                .to_buffered(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compression_names() {
        for c in ExrCompression::ALL {
            assert_eq!(c.name().parse::<ExrCompression>().unwrap(), c);
        }
        assert_eq!(ExrCompression::default(), ExrCompression::Zip);
        let e = "b44".parse::<ExrCompression>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown EXR compression \"b44\" (expected one of: none, rle, zips, zip, piz, pxr24, dwaa, dwab)"
        );
    }

    #[test]
    fn garbage_after_magic_is_an_error() {
        let mut bytes = MAGIC.to_vec();
        bytes.extend((0..1000u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8));
        let e = read(&bytes, Path::new("g.exr"), 1 << 20).unwrap_err();
        assert!(e.to_string().starts_with("g.exr: "), "{e}");
        assert!(e.is_bad_input());
    }
}
