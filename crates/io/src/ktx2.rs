//! KTX 2.0 files: 2D textures and cube maps with mip chains, uncompressed or with each level
//! compressed by Zstandard, and key/value metadata.
//!
//! Written as the KTX 2.0 specification lays them out and `ktx validate` checks them: the
//! 80-byte header and index, the level index (level 0, the largest, first), the data format
//! descriptor, the key/value data (keys in byte order, `KTXwriter` and, for cube maps,
//! `KTXorientation = rd`), then the levels, the smallest first, each starting at a multiple of
//! the texel size and 4 (of 1 when supercompressed). Faces are +X, -X, +Y, -Y, +Z, -Z, rows
//! top first: mirrorball's own face table.
//!
//! Reading checks every offset and length against the file and the declared size against the
//! texel limit before anything is allocated for the texels.

use crate::gpu_format::GpuFormat;
use crate::IoError;
use mirrorball_core::{EnvMap, Image, Projection};
use std::io::Read;
use std::path::Path;

/// The first 12 bytes of every KTX 2.0 file.
pub const MAGIC: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

const HEADER: usize = 80;
const SUPERCOMPRESSION_NONE: u32 = 0;
const SUPERCOMPRESSION_ZSTD: u32 = 2;

/// A texture as a KTX2 file holds it: `levels[level][face]`, level 0 the largest.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// The texel format.
    pub format: GpuFormat,
    /// Images of each level and face (1 face, or 6 for a cube map).
    pub levels: Vec<Vec<Image>>,
    /// Key/value metadata (values as stored, string values with their final NUL).
    pub metadata: Vec<(String, Vec<u8>)>,
    /// Whether each level was (or is to be) compressed with Zstandard.
    pub zstd: bool,
}

impl Texture {
    /// A cube map of every level of `map` (a cube projection).
    pub fn from_cube(map: &EnvMap, format: GpuFormat) -> Texture {
        debug_assert_eq!(map.projection(), Projection::Cube);
        let levels = (0..map.levels().len())
            .map(|k| (0..6).map(|f| map.face(k, f)).collect())
            .collect();
        Texture {
            format,
            levels,
            metadata: Vec::new(),
            zstd: false,
        }
    }

    /// The cube map the texture holds (six faces a level), with its levels.
    pub fn to_cube(&self) -> Option<EnvMap> {
        if self.faces() != 6 {
            return None;
        }
        let images = self
            .levels
            .iter()
            .map(|faces| {
                let n = faces[0].width();
                let mut img = Image::new(n, 6 * n, glam::Vec4::ZERO);
                for (f, face) in faces.iter().enumerate() {
                    img.paste(face, 0, f as u32 * n);
                }
                img
            })
            .collect();
        EnvMap::with_levels(Projection::Cube, images)
    }

    /// Level 0 as one image: a 2D texture's as it is, a cube map's as its `N` x `6N` stack of
    /// faces.
    pub fn into_base(self) -> Image {
        if let Some(cube) = self.to_cube() {
            return cube.into_base();
        }
        self.levels
            .into_iter()
            .next()
            .and_then(|l| l.into_iter().next())
            .unwrap_or_else(|| Image::new(1, 1, glam::Vec4::ZERO))
    }

    /// The number of faces: 1 or 6.
    pub fn faces(&self) -> usize {
        self.levels.first().map_or(0, |l| l.len())
    }

    /// Width and height of level 0.
    pub fn size(&self) -> (u32, u32) {
        self.levels
            .first()
            .and_then(|l| l.first())
            .map_or((0, 0), |i| (i.width(), i.height()))
    }

    /// The value of metadata `key` as text (without its final NUL), if present and UTF-8.
    pub fn text(&self, key: &str) -> Option<&str> {
        let (_, v) = self.metadata.iter().find(|(k, _)| k == key)?;
        std::str::from_utf8(v.strip_suffix(&[0]).unwrap_or(v)).ok()
    }

    /// Sets text metadata `key` (stored with a final NUL), replacing an earlier value.
    pub fn set_text(&mut self, key: &str, value: &str) {
        self.metadata.retain(|(k, _)| k != key);
        let mut v = value.as_bytes().to_vec();
        v.push(0);
        self.metadata.push((key.to_string(), v));
    }
}

/// The Vulkan format number of a texel format.
pub fn vk_format(f: GpuFormat) -> u32 {
    match f {
        GpuFormat::Rgba16f => 97,
        GpuFormat::Rgba32f => 109,
        GpuFormat::B10g11r11 => 122,
        GpuFormat::Rgb9e5 => 123,
        GpuFormat::Bc6h => 131,
    }
}

fn format_of_vk(vk: u32) -> Option<GpuFormat> {
    GpuFormat::ALL.into_iter().find(|&f| vk_format(f) == vk)
}

/// The `typeSize` field: the size of the format's component type.
fn type_size(f: GpuFormat) -> u32 {
    match f {
        GpuFormat::Rgba16f => 2,
        GpuFormat::Rgba32f | GpuFormat::B10g11r11 | GpuFormat::Rgb9e5 => 4,
        GpuFormat::Bc6h => 1,
    }
}

/// The data format descriptor of `f`: its total size, then the basic descriptor block.
fn dfd(f: GpuFormat) -> Vec<u8> {
    // one sample: bit offset, bit length, channel and qualifiers, lower and upper values
    let sample = |offset: u32, bits: u32, channel: u32, qualifiers: u32, lower: u32, upper: u32| {
        [
            offset | (bits - 1) << 16 | (channel | qualifiers) << 24,
            0,
            lower,
            upper,
        ]
    };
    const FLOAT: u32 = 0x80;
    const SIGNED: u32 = 0x40;
    const EXPONENT: u32 = 0x20;
    const ONE: u32 = 0x3F80_0000;
    const MINUS_ONE: u32 = 0xBF80_0000;
    let rgba = |bits: u32| -> Vec<[u32; 4]> {
        [0u32, 1, 2, 15]
            .iter()
            .enumerate()
            .map(|(k, &c)| sample(k as u32 * bits, bits, c, FLOAT | SIGNED, MINUS_ONE, ONE))
            .collect()
    };
    let samples: Vec<[u32; 4]> = match f {
        GpuFormat::Rgba16f => rgba(16),
        GpuFormat::Rgba32f => rgba(32),
        GpuFormat::B10g11r11 => vec![
            sample(0, 11, 0, FLOAT, 0, ONE),
            sample(11, 11, 1, FLOAT, 0, ONE),
            sample(22, 10, 2, FLOAT, 0, ONE),
        ],
        GpuFormat::Rgb9e5 => (0..3)
            .flat_map(|c| {
                [
                    sample(9 * c, 9, c, 0, 0, 8448),
                    sample(27, 5, c, EXPONENT, 15, 31),
                ]
            })
            .collect(),
        // one 128-bit sample of the BC6H colour channel
        GpuFormat::Bc6h => vec![sample(0, 128, 0, FLOAT, 0, ONE)],
    };
    let block = 24 + 16 * samples.len() as u32;
    // colour model RGBSDA (1) or BC6H (133); BT.709 primaries, linear, straight alpha; the
    // texel block 1 x 1 or 4 x 4 (dimensions stored minus one)
    let (model, dims) = if f.is_block() { (133, 0x0303) } else { (1, 0) };
    let mut words = vec![
        4 + block,
        0,               // vendor Khronos, descriptor type basic
        2 | block << 16, // version 2 (KDF 1.3), block size
        model | 1 << 8 | 1 << 16,
        dims,
        f.texel_bytes() as u32,
        0,
    ];
    for s in samples {
        words.extend_from_slice(&s);
    }
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// The key/value data of `metadata` plus `KTXwriter` (and `KTXorientation` for a cube map),
/// keys in byte order, each entry padded to 4 bytes.
fn kvd(tex: &Texture) -> Vec<u8> {
    let mut entries: Vec<(String, Vec<u8>)> = tex.metadata.clone();
    let mut set = |k: &str, v: &str| {
        if !entries.iter().any(|(key, _)| key == k) {
            let mut b = v.as_bytes().to_vec();
            b.push(0);
            entries.push((k.to_string(), b));
        }
    };
    set(
        "KTXwriter",
        concat!("mirrorball ", env!("CARGO_PKG_VERSION")),
    );
    if tex.faces() == 6 {
        set("KTXorientation", "rd");
    }
    entries.sort_by(|a, b| a.0.as_bytes().cmp(b.0.as_bytes()));
    let mut out = Vec::new();
    for (k, v) in entries {
        let len = k.len() + 1 + v.len();
        out.extend_from_slice(&(len as u32).to_le_bytes());
        out.extend_from_slice(k.as_bytes());
        out.push(0);
        out.extend_from_slice(&v);
        while out.len() % 4 != 0 {
            out.push(0);
        }
    }
    out
}

fn align(n: usize, a: usize) -> usize {
    n.div_ceil(a) * a
}

/// The raw bytes of one level: every face, rows top first.
fn level_bytes(format: GpuFormat, faces: &[Image]) -> Vec<u8> {
    let mut out = Vec::new();
    for img in faces {
        format.encode_image(img, &mut out);
    }
    out
}

/// Encodes `tex` as a KTX2 file. The levels must halve (rounding down, at least 1) from
/// level 0, with 1 or 6 square faces each.
pub fn encode(tex: &Texture) -> Vec<u8> {
    let (w, h) = tex.size();
    let nlevels = tex.levels.len();
    let dfd = dfd(tex.format);
    let kvd = kvd(tex);
    let dfd_offset = HEADER + 24 * nlevels;
    let kvd_offset = dfd_offset + dfd.len();
    let end = kvd_offset + kvd.len();
    let level_align = if tex.zstd {
        1
    } else {
        // lcm(texel size, 4): every texel size here is 4, 8 or 16
        tex.format.texel_bytes().max(4)
    };
    let data: Vec<(Vec<u8>, usize)> = tex
        .levels
        .iter()
        .map(|faces| {
            let raw = level_bytes(tex.format, faces);
            let n = raw.len();
            if tex.zstd {
                let packed = ruzstd::encoding::compress_to_vec(
                    &raw[..],
                    ruzstd::encoding::CompressionLevel::Fastest,
                );
                (packed, n)
            } else {
                (raw, n)
            }
        })
        .collect();
    // the smallest level first in the file
    let mut offsets = vec![0usize; nlevels];
    let mut at = end;
    for k in (0..nlevels).rev() {
        at = align(at, level_align);
        offsets[k] = at;
        at += data[k].0.len();
    }
    let mut out = Vec::with_capacity(at);
    out.extend_from_slice(&MAGIC);
    let kvd_offset_field = if kvd.is_empty() { 0 } else { kvd_offset };
    let faces = tex.faces() as u32;
    for v in [
        vk_format(tex.format),
        type_size(tex.format),
        w,
        if faces == 6 { w } else { h },
        0,
        0,
        faces,
        nlevels as u32,
        if tex.zstd {
            SUPERCOMPRESSION_ZSTD
        } else {
            SUPERCOMPRESSION_NONE
        },
        dfd_offset as u32,
        dfd.len() as u32,
        kvd_offset_field as u32,
        kvd.len() as u32,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&0u64.to_le_bytes());
    out.extend_from_slice(&0u64.to_le_bytes());
    for k in 0..nlevels {
        for v in [offsets[k], data[k].0.len(), data[k].1] {
            out.extend_from_slice(&(v as u64).to_le_bytes());
        }
    }
    out.extend_from_slice(&dfd);
    out.extend_from_slice(&kvd);
    for k in (0..nlevels).rev() {
        out.resize(offsets[k], 0);
        out.extend_from_slice(&data[k].0);
    }
    out
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(std::array::from_fn(|k| b[at + k]))
}

/// Whether `bytes` start like a KTX2 file.
pub fn sniff(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}

/// The header fields a reader checks before it allocates.
struct Header {
    format: GpuFormat,
    width: u32,
    height: u32,
    faces: u32,
    levels: usize,
    zstd: bool,
    kvd: (usize, usize),
    /// The most bytes a file with this header can take.
    most_bytes: u64,
}

/// Checks the 80-byte header at the start of `b` of a file of `len` bytes.
fn read_header(b: &[u8], len: u64, path: &Path, max_texels: u64) -> Result<Header, IoError> {
    let corrupt = |m: String| IoError::corrupt(path, m);
    if b.len() < HEADER || len < HEADER as u64 {
        return Err(IoError::truncated(
            path,
            format!("the file has {len} bytes, a KTX2 header takes {HEADER}"),
        ));
    }
    if !sniff(b) {
        return Err(corrupt("not a KTX 2.0 file (wrong identifier)".into()));
    }
    let vk = u32_at(b, 12);
    let format = format_of_vk(vk).ok_or_else(|| {
        IoError::unsupported(
            path,
            format!(
                "KTX2 texel format {vk} is not read (mirrorball reads VK_FORMAT \
                 R16G16B16A16_SFLOAT 97, R32G32B32A32_SFLOAT 109, B10G11R11_UFLOAT_PACK32 122, \
                 E5B9G9R9_UFLOAT_PACK32 123, BC6H_UFLOAT_BLOCK 131)"
            ),
        )
    })?;
    let (width, height, depth, layers, faces) = (
        u32_at(b, 20),
        u32_at(b, 24),
        u32_at(b, 28),
        u32_at(b, 32),
        u32_at(b, 36),
    );
    let levels = u32_at(b, 40).max(1) as usize;
    let scheme = u32_at(b, 44);
    if u32_at(b, 16) != type_size(format) {
        return Err(corrupt(format!(
            "typeSize {} does not match the texel format (expected {})",
            u32_at(b, 16),
            type_size(format)
        )));
    }
    if depth != 0 || layers != 0 {
        return Err(IoError::unsupported(
            path,
            "KTX2 3D textures and texture arrays are not read",
        ));
    }
    if !(faces == 1 || faces == 6) || width == 0 || height == 0 {
        return Err(corrupt(format!(
            "a {width}x{height} texture with {faces} faces is not valid"
        )));
    }
    if faces == 6 && width != height {
        return Err(corrupt(format!(
            "a cube map's faces must be square, not {width}x{height}"
        )));
    }
    let most = 32 - width.max(height).leading_zeros() as usize;
    if levels > most {
        return Err(corrupt(format!(
            "{levels} levels, more than a {width}x{height} texture has ({most})"
        )));
    }
    if scheme != SUPERCOMPRESSION_NONE && scheme != SUPERCOMPRESSION_ZSTD {
        return Err(IoError::unsupported(
            path,
            format!("KTX2 supercompression scheme {scheme} is not read (none and Zstandard are)"),
        ));
    }
    let texels: u64 = (0..levels)
        .map(|k| ((width >> k).max(1) as u64) * ((height >> k).max(1) as u64) * faces as u64)
        .sum();
    IoError::check_size(path, texels, 1, max_texels)?;
    IoError::check_memory(path, texels, 1, 16 + format.texel_bytes().min(8) as u64, 0)?;
    let index_end = HEADER + 24 * levels;
    if len < index_end as u64 {
        return Err(IoError::truncated(
            path,
            format!("the file ends inside the index of its {levels} levels"),
        ));
    }
    let (kvd_offset, kvd_len) = (u32_at(b, 56) as usize, u32_at(b, 60) as usize);
    if kvd_offset
        .checked_add(kvd_len)
        .is_none_or(|e| e as u64 > len)
    {
        return Err(IoError::truncated(
            path,
            "the key/value data lie past the end of the file",
        ));
    }
    // the index, descriptor and key/value data, and every level raw (a Zstandard frame of
    // incompressible data is a little longer than its data)
    let raw: u64 = (0..levels)
        .map(|k| format.image_bytes((width >> k).max(1), (height >> k).max(1)) * faces as u64)
        .sum();
    let most_bytes = (index_end as u64)
        .saturating_add(u32_at(b, 52) as u64)
        .saturating_add(kvd_len as u64)
        .saturating_add(raw + raw / 64 + 1024 * levels as u64 + 4096);
    Ok(Header {
        format,
        width,
        height,
        faces,
        levels,
        zstd: scheme == SUPERCOMPRESSION_ZSTD,
        kvd: (kvd_offset, kvd_len),
        most_bytes,
    })
}

/// The key/value entries of `data`.
fn read_kvd(data: &[u8], path: &Path) -> Result<Vec<(String, Vec<u8>)>, IoError> {
    let mut out = Vec::new();
    let mut at = 0;
    while at + 4 <= data.len() {
        let len = u32_at(data, at) as usize;
        let start = at + 4;
        let Some(end) = start.checked_add(len).filter(|&e| e <= data.len()) else {
            return Err(IoError::corrupt(
                path,
                "a key/value entry runs past its data",
            ));
        };
        let entry = &data[start..end];
        let nul = entry
            .iter()
            .position(|&c| c == 0)
            .ok_or_else(|| IoError::corrupt(path, "a key/value entry has no NUL after its key"))?;
        let key = String::from_utf8_lossy(&entry[..nul]).into_owned();
        out.push((key, entry[nul + 1..].to_vec()));
        at = align(end, 4);
    }
    Ok(out)
}

/// Inflates one Zstandard frame to exactly `expect` bytes.
fn inflate(packed: &[u8], expect: usize, path: &Path, level: usize) -> Result<Vec<u8>, IoError> {
    let bad = |m: String| IoError::corrupt(path, format!("level {level}: {m}"));
    let run = || -> Result<Vec<u8>, IoError> {
        let mut dec = ruzstd::decoding::StreamingDecoder::new(packed)
            .map_err(|e| bad(format!("not a Zstandard frame ({e})")))?;
        let mut out = Vec::new();
        out.try_reserve_exact(expect)
            .map_err(|e| bad(format!("cannot allocate {expect} bytes ({e})")))?;
        (&mut dec)
            .take(expect as u64 + 1)
            .read_to_end(&mut out)
            .map_err(|e| bad(format!("corrupt Zstandard data ({e})")))?;
        if out.len() != expect {
            return Err(bad(format!(
                "inflates to {} bytes, its index says {expect}",
                out.len()
            )));
        }
        Ok(out)
    };
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(run))
        .unwrap_or_else(|_| Err(bad("the Zstandard decoder failed on malformed data".into())))
}

/// Decodes a KTX2 file held in `bytes` (from `path`, for messages), refusing more than
/// `max_texels` texels over all its levels and faces.
pub fn decode(bytes: &[u8], path: &Path, max_texels: u64) -> Result<Texture, IoError> {
    let h = read_header(bytes, bytes.len() as u64, path, max_texels)?;
    let metadata = read_kvd(&bytes[h.kvd.0..h.kvd.0 + h.kvd.1], path)?;
    let mut levels = Vec::with_capacity(h.levels);
    for k in 0..h.levels {
        let at = HEADER + 24 * k;
        let (offset, length, raw) = (
            u64_at(bytes, at),
            u64_at(bytes, at + 8),
            u64_at(bytes, at + 16),
        );
        let (w, ht) = ((h.width >> k).max(1), (h.height >> k).max(1));
        let expect = h.format.image_bytes(w, ht) * h.faces as u64;
        if raw != expect || (!h.zstd && length != expect) {
            return Err(IoError::corrupt(
                path,
                format!(
                    "level {k} holds {length} bytes ({raw} uncompressed); a {w}x{ht} level of \
                     {} faces in {} takes {expect}",
                    h.faces,
                    h.format.name()
                ),
            ));
        }
        let Some(end) = offset
            .checked_add(length)
            .filter(|&e| e <= bytes.len() as u64)
        else {
            return Err(IoError::truncated(
                path,
                format!(
                    "level {k} lies past the end of the file ({} bytes)",
                    bytes.len()
                ),
            ));
        };
        let data = &bytes[offset as usize..end as usize];
        let raw_bytes;
        let data = if h.zstd {
            raw_bytes = inflate(data, expect as usize, path, k)?;
            &raw_bytes[..]
        } else {
            data
        };
        let face_bytes = data.len() / h.faces as usize;
        let faces = data
            .chunks_exact(face_bytes)
            .map(|f| h.format.decode_image(f, w, ht))
            .collect();
        levels.push(faces);
    }
    Ok(Texture {
        format: h.format,
        levels,
        metadata,
        zstd: h.zstd,
    })
}

/// Reads a KTX2 file of `len` bytes from `r`: its header first, and the rest only when the
/// header is valid, within the limit, and the file no longer than such a texture can be.
pub fn read(mut r: impl Read, len: u64, path: &Path, max_texels: u64) -> Result<Texture, IoError> {
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut head = Vec::with_capacity(HEADER);
    (&mut r)
        .take(HEADER as u64)
        .read_to_end(&mut head)
        .map_err(read_error)?;
    let got = head.len();
    let h = read_header(&head, len, path, max_texels)?;
    if len > h.most_bytes {
        return Err(IoError::corrupt(
            path,
            format!(
                "the file has {len} bytes, more than its header's texture can take ({})",
                h.most_bytes
            ),
        ));
    }
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(len as usize).map_err(|e| {
        read_error(std::io::Error::new(
            std::io::ErrorKind::OutOfMemory,
            e.to_string(),
        ))
    })?;
    bytes.extend_from_slice(&head);
    r.take(len - got as u64)
        .read_to_end(&mut bytes)
        .map_err(read_error)?;
    decode(&bytes, path, max_texels)
}
