//! What an OpenEXR file's length allows its headers to declare, checked before decoding.
//!
//! A file (OpenEXR's "file layout") is the magic number and version, one header per part
//! (attributes: a name, a type name, a 4-byte size and the value; an empty name ends a header,
//! and an empty header ends the list of a multi-part file), one offset table per part (8 bytes
//! per block) and the blocks. A block of scanlines is a 4-byte line number, a 4-byte size and
//! the data; a tile block has 16 bytes of tile coordinates instead of the line number; in a
//! multi-part file every block starts with its 4-byte part number. Deep blocks carry three
//! 8-byte sizes after the coordinates.
//!
//! So a file of `N` bytes holds at most about `N / 16` blocks, and its pixel data is at least
//! as long as the most compact coding of the declared texels:
//!
//! - no compression: every sample as stored (2 bytes for half, 4 for float and uint);
//! - RLE: a 2-byte packet repeats a byte at most 128 times, so 1/64 of the samples' bytes;
//! - ZIP, ZIPS, PIZ: deflate codes at most 258 bytes in 2 bits (1/1032 of the input), and
//!   PIZ's Huffman stage at most 255 repeated values in 9 bits, so 1/1032 bounds both;
//!   PXR24 deflates floats cut to 3 bytes;
//! - B44, B44A: a 4 x 4 block of half samples in at least 3 bytes (3/32 of their bytes); float
//!   and uint samples are stored as they are;
//! - DWAA, DWAB: at least one 2-byte DC coefficient an 8 x 8 block (1/128 of float samples'
//!   bytes), deflated: 1/(128 x 1032).
//!
//! [`check_length`] refuses headers that declare more blocks or texels than the file has bytes
//! for, and [`check_blocks`] reads the size of every block the reader will load and refuses one
//! that reaches past the end of the file: the `exr` crate allocates a block's declared size
//! before it reads it. [`check_windows`] refuses a data window whose minimum lies above its
//! maximum, which the `exr` crate would otherwise take as a window of the distance between
//! them.

use crate::error::IoError;
use crate::openexr::compression_name;
use exr::meta::attribute::SampleType;
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude as x;
use std::io::{self, Read, Seek, SeekFrom};
use std::path::Path;

/// Longest attribute name or type name (OpenEXR's long names are at most 255 bytes).
const MAX_NAME: usize = 256;

/// The largest ratio deflate reaches: a 258-byte match coded in 2 bits.
const DEFLATE_RATIO: u64 = 1032;

/// The data windows as the headers store them, `[x_min, y_min, x_max, y_max]`, one per part,
/// and where the offset tables start.
pub struct StoredHeaders {
    windows: Vec<Option<[i32; 4]>>,
    tables_start: u64,
    /// A single-part file's `chunkCount` attribute: where its value lies and what it says.
    chunk_count: Option<(u64, i32)>,
}

impl StoredHeaders {
    /// Where the first offset table starts.
    pub fn tables_start(&self) -> u64 {
        self.tables_start
    }

    /// Where a single-part file's `chunkCount` attribute holds another number than the
    /// `count` its size and tiling give, that place and the right value. OpenEXR ignores the
    /// attribute in single-part files (exrenvmap copies it from its input, unchanged), while
    /// the `exr` crate refuses the file; reading through [`Patched`] with this shows it the
    /// right number.
    pub fn chunk_count_fix(&self, count: usize) -> Option<(u64, [u8; 4])> {
        let (at, stored) = self.chunk_count?;
        let count = i32::try_from(count).ok()?;
        (stored != count).then(|| (at, count.to_le_bytes()))
    }
}

/// A reader that shows other bytes at one place of its source (see
/// [`StoredHeaders::chunk_count_fix`]).
pub struct Patched<R> {
    inner: R,
    pos: u64,
    fix: Option<(u64, [u8; 4])>,
}

impl<R> Patched<R> {
    /// `inner`, positioned at its start, with `fix`'s bytes at its place.
    pub fn new(inner: R, fix: Option<(u64, [u8; 4])>) -> Self {
        Patched { inner, pos: 0, fix }
    }
}

impl<R: Read> Read for Patched<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        if let Some((at, bytes)) = self.fix {
            for (k, &b) in bytes.iter().enumerate() {
                let p = at + k as u64;
                if p >= self.pos && p < self.pos + n as u64 {
                    buf[(p - self.pos) as usize] = b;
                }
            }
        }
        self.pos += n as u64;
        Ok(n)
    }
}

impl<R: Seek> Seek for Patched<R> {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        self.pos = self.inner.seek(to)?;
        Ok(self.pos)
    }
}

/// A reader that counts the bytes read through it.
struct Counted<R> {
    inner: R,
    pos: u64,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.pos += n as u64;
        Ok(n)
    }
}

fn invalid(what: &str) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, what.to_string())
}

/// Reads a null-terminated name into `out`.
fn read_name(r: &mut impl Read, out: &mut Vec<u8>) -> io::Result<()> {
    out.clear();
    loop {
        let mut b = [0u8];
        r.read_exact(&mut b)?;
        if b[0] == 0 {
            return Ok(());
        }
        if out.len() >= MAX_NAME {
            return Err(invalid("an attribute name is longer than 255 bytes"));
        }
        out.push(b[0]);
    }
}

fn read_i32(r: &mut impl Read) -> io::Result<i32> {
    let mut b = [0u8; 4];
    r.read_exact(&mut b)?;
    Ok(i32::from_le_bytes(b))
}

/// Walks the headers of a file of `len` bytes (already parsed by the `exr` crate into
/// `meta`) for what that parse does not keep: the data windows as stored, and the offset of
/// the first offset table.
pub fn stored_headers(
    source: impl Read,
    meta: &MetaData,
    len: u64,
    path: &Path,
) -> Result<StoredHeaders, IoError> {
    let multipart = meta.requirements.is_multilayer();
    let walk = || -> io::Result<StoredHeaders> {
        let mut r = Counted {
            inner: source,
            pos: 0,
        };
        let mut start = [0u8; 8]; // magic number and version
        r.read_exact(&mut start)?;
        let (mut name, mut kind) = (Vec::new(), Vec::new());
        let mut windows = Vec::new();
        let mut chunk_count = None;
        loop {
            let mut window = None;
            let mut attributes = 0usize;
            loop {
                read_name(&mut r, &mut name)?;
                if name.is_empty() {
                    break;
                }
                read_name(&mut r, &mut kind)?;
                let size = u64::try_from(read_i32(&mut r)?)
                    .map_err(|_| invalid("an attribute has a negative size"))?;
                let mut rest = size;
                if name == b"dataWindow" && kind == b"box2i" && size >= 16 {
                    let mut v = [0i32; 4];
                    for c in &mut v {
                        *c = read_i32(&mut r)?;
                    }
                    window = Some(v);
                    rest -= 16;
                }
                if name == b"chunkCount" && kind == b"int" && size == 4 && !multipart {
                    let at = r.pos;
                    chunk_count = Some((at, read_i32(&mut r)?));
                    rest -= 4;
                }
                if r.pos.saturating_add(rest) > len {
                    return Err(io::ErrorKind::UnexpectedEof.into());
                }
                if io::copy(&mut (&mut r).take(rest), &mut io::sink())? < rest {
                    return Err(io::ErrorKind::UnexpectedEof.into());
                }
                attributes += 1;
            }
            if attributes == 0 && multipart {
                break;
            }
            windows.push(window);
            if !multipart {
                break;
            }
        }
        Ok(StoredHeaders {
            windows,
            tables_start: r.pos,
            chunk_count,
        })
    };
    let stored = walk().map_err(|e| match e.kind() {
        io::ErrorKind::UnexpectedEof => IoError::truncated(path, "the EXR header ends early"),
        io::ErrorKind::InvalidData => IoError::corrupt(path, format!("not a valid EXR file ({e})")),
        _ => IoError::Read {
            path: path.to_path_buf(),
            source: e,
        },
    })?;
    if stored.windows.len() != meta.headers.len() {
        return Err(IoError::corrupt(
            path,
            format!(
                "not a valid EXR file (it has {} headers, the parsed file {})",
                stored.windows.len(),
                meta.headers.len()
            ),
        ));
    }
    Ok(stored)
}

/// " of part K" in a multi-part file, "" otherwise.
fn part(meta: &MetaData, k: usize) -> String {
    if meta.requirements.is_multilayer() {
        format!(" of part {k}")
    } else {
        String::new()
    }
}

/// Refuses a data window whose minimum lies above its maximum.
pub fn check_windows(stored: &StoredHeaders, meta: &MetaData, path: &Path) -> Result<(), IoError> {
    for (k, w) in stored.windows.iter().enumerate() {
        if let Some([x0, y0, x1, y1]) = *w {
            if x0 > x1 || y0 > y1 {
                return Err(IoError::corrupt(
                    path,
                    format!(
                        "corrupt EXR header: the data window{} runs from ({x0}, {y0}) to \
                         ({x1}, {y1}), its minimum above its maximum",
                        part(meta, k)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Bytes of a block before its data: part number, coordinates, sizes.
fn block_head(header: &Header, multipart: bool) -> u64 {
    let coordinates = match header.blocks {
        BlockDescription::ScanLines => 4,
        BlockDescription::Tiles(_) => 16,
    };
    let sizes = if header.deep { 24 } else { 4 };
    let part = if multipart { 4 } else { 0 };
    part + coordinates + sizes
}

/// The fewest bytes the pixel data of the largest level of `header` can be coded in.
fn min_pixel_bytes(header: &Header) -> u64 {
    let size = header.layer_size;
    let (w, h) = (size.width() as u64, size.height() as u64);
    let (mut half, mut float, mut uint) = (0u64, 0u64, 0u64);
    for c in &header.channels.list {
        let sx = c.sampling.x().max(1) as u64;
        let sy = c.sampling.y().max(1) as u64;
        let samples = (w / sx).saturating_mul(h / sy);
        match c.sample_type {
            SampleType::F16 => half = half.saturating_add(samples.saturating_mul(2)),
            SampleType::F32 => float = float.saturating_add(samples.saturating_mul(4)),
            SampleType::U32 => uint = uint.saturating_add(samples.saturating_mul(4)),
        }
    }
    let all = half.saturating_add(float).saturating_add(uint);
    use x::Compression as C;
    match header.compression {
        C::Uncompressed => all,
        C::RLE => all / 64,
        C::ZIP1 | C::ZIP16 | C::PIZ => all / DEFLATE_RATIO,
        C::PXR24 => half.saturating_add(float / 4 * 3).saturating_add(uint) / DEFLATE_RATIO,
        C::B44 | C::B44A => (half / 32 * 3).saturating_add(float).saturating_add(uint),
        // one 2-byte DC coefficient an 8 x 8 block of any sample type, deflated
        C::DWAA(_) | C::DWAB(_) => all / (128 * DEFLATE_RATIO),
        // refused before the pixels are read
        _ => 0,
    }
}

/// Refuses headers that declare more blocks than a file of `len` bytes can hold, or more
/// texels in part `chosen` (the one read) than its compression can fit in it.
pub fn check_length(
    meta: &MetaData,
    chosen: usize,
    stored: &StoredHeaders,
    len: u64,
    path: &Path,
) -> Result<(), IoError> {
    let multipart = meta.requirements.is_multilayer();
    let mut need = stored.tables_start;
    let mut blocks = 0u64;
    for h in &meta.headers {
        let count = h.chunk_count as u64;
        blocks = blocks.saturating_add(count);
        // an offset table entry and the block's head
        let each = 8 + block_head(h, multipart);
        need = need.saturating_add(count.saturating_mul(each));
    }
    if len < need {
        return Err(IoError::truncated(
            path,
            format!(
                "the file has {len} bytes, the {blocks} blocks its header{} declare{} need at \
                 least {need}",
                if meta.headers.len() > 1 { "s" } else { "" },
                if meta.headers.len() > 1 { "" } else { "s" },
            ),
        ));
    }
    let header = &meta.headers[chosen];
    let need = need.saturating_add(min_pixel_bytes(header));
    if len < need {
        let size = header.layer_size;
        return Err(IoError::truncated(
            path,
            format!(
                "the file has {len} bytes, a {}x{} image with {} compression needs at least \
                 {need}",
                size.width(),
                size.height(),
                compression_name(header.compression).0
            ),
        ));
    }
    Ok(())
}

/// Reads the offset table of part `chosen` and the head of every block of its largest level
/// (the blocks the reader loads), and refuses a block that starts or ends past the end of the
/// file.
pub fn check_blocks<R: Read + Seek>(
    mut r: R,
    meta: &MetaData,
    chosen: usize,
    stored: &StoredHeaders,
    len: u64,
    path: &Path,
) -> Result<(), IoError> {
    let multipart = meta.requirements.is_multilayer();
    let header = &meta.headers[chosen];
    let before: u64 = meta.headers[..chosen]
        .iter()
        .map(|h| h.chunk_count as u64)
        .sum();
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let early = || IoError::truncated(path, "the EXR offset table ends early");
    r.seek(SeekFrom::Start(stored.tables_start + 8 * before))
        .map_err(read_error)?;
    let mut offsets = Vec::new();
    for tile in header.blocks_increasing_y_order() {
        let mut b = [0u8; 8];
        r.read_exact(&mut b).map_err(|e| match e.kind() {
            io::ErrorKind::UnexpectedEof => early(),
            _ => read_error(e),
        })?;
        if tile.location.is_largest_resolution_level() {
            offsets.push(u64::from_le_bytes(b));
        }
    }
    offsets.sort_unstable();
    for start in offsets {
        let past_end = || {
            IoError::truncated(
                path,
                format!(
                    "the EXR block at byte {start} lies past the end of the file ({len} bytes)"
                ),
            )
        };
        if start >= len {
            return Err(past_end());
        }
        r.seek(SeekFrom::Start(start)).map_err(read_error)?;
        let mut head = [0u8; 24];
        let in_file = (len - start).min(head.len() as u64) as usize;
        r.read_exact(&mut head[..in_file]).map_err(read_error)?;
        let field = |at: usize| -> Result<i32, IoError> {
            head.get(at..at + 4)
                .filter(|_| at + 4 <= in_file)
                .map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .ok_or_else(past_end)
        };
        let block_header = if multipart {
            let p = field(0)?;
            match usize::try_from(p).ok().and_then(|p| meta.headers.get(p)) {
                Some(h) => h,
                None => {
                    return Err(IoError::corrupt(
                        path,
                        format!(
                            "corrupt EXR data: the block at byte {start} names part {p}, the \
                             file has {}",
                            meta.headers.len()
                        ),
                    ))
                }
            }
        } else {
            header
        };
        if block_header.deep {
            // deep blocks are read in pieces as their bytes arrive
            continue;
        }
        let head_len = block_head(block_header, multipart);
        let size = field(head_len as usize - 4)?;
        let Ok(size) = u64::try_from(size) else {
            return Err(IoError::corrupt(
                path,
                format!("corrupt EXR data: the block at byte {start} has a negative size"),
            ));
        };
        let end = start.saturating_add(head_len).saturating_add(size);
        if end > len {
            return Err(IoError::truncated(
                path,
                format!(
                    "the EXR block at byte {start} holds {size} bytes, the file ends {} bytes \
                     after its start",
                    len - start
                ),
            ));
        }
    }
    Ok(())
}
