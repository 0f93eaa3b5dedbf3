//! Files whose headers declare more than the files hold, built byte by byte (shared by the io
//! crate's tests and the command-line tests).
#![allow(dead_code)]

/// `bytes` padded with zeros to `len` bytes.
pub fn pad(mut bytes: Vec<u8>, len: usize) -> Vec<u8> {
    if bytes.len() < len {
        bytes.resize(len, 0);
    }
    bytes
}

/// OpenEXR compression codes.
pub mod exr_compression {
    pub const NONE: u8 = 0;
    pub const ZIP: u8 = 3;
    pub const PXR24: u8 = 5;
    pub const B44: u8 = 6;
}

fn exr_attribute(name: &str, kind: &str, value: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    v.extend_from_slice(name.as_bytes());
    v.push(0);
    v.extend_from_slice(kind.as_bytes());
    v.push(0);
    v.extend_from_slice(&(value.len() as i32).to_le_bytes());
    v.extend_from_slice(value);
    v
}

/// The header of a single-part OpenEXR file with channels B, G, R.
#[derive(Clone, Copy, Debug)]
pub struct Exr {
    /// `[x_min, y_min, x_max, y_max]` as stored.
    pub window: [i32; 4],
    pub compression: u8,
    /// Tile width and height (one level), or scanlines.
    pub tiles: Option<(u32, u32)>,
    /// 1 for half samples, 2 for float.
    pub sample: i32,
}

impl Exr {
    /// A `width` x `height` scanline image of half samples.
    pub fn new(width: i32, height: i32, compression: u8) -> Self {
        Exr {
            window: [0, 0, width - 1, height - 1],
            compression,
            tiles: None,
            sample: 1,
        }
    }

    pub fn tiled(self, width: u32, height: u32) -> Self {
        Exr {
            tiles: Some((width, height)),
            ..self
        }
    }

    pub fn float(self) -> Self {
        Exr { sample: 2, ..self }
    }

    /// Magic number, version and header, up to the offset table.
    pub fn header(&self) -> Vec<u8> {
        let mut channels = Vec::new();
        for name in ["B", "G", "R"] {
            channels.extend_from_slice(name.as_bytes());
            channels.push(0);
            channels.extend_from_slice(&self.sample.to_le_bytes());
            channels.extend_from_slice(&[0, 0, 0, 0]);
            channels.extend_from_slice(&1i32.to_le_bytes());
            channels.extend_from_slice(&1i32.to_le_bytes());
        }
        channels.push(0);
        let window: Vec<u8> = self.window.iter().flat_map(|v| v.to_le_bytes()).collect();
        let mut version = 2u32;
        let mut v = vec![0x76, 0x2f, 0x31, 0x01];
        let mut attributes = Vec::new();
        attributes.extend(exr_attribute("channels", "chlist", &channels));
        attributes.extend(exr_attribute(
            "compression",
            "compression",
            &[self.compression],
        ));
        attributes.extend(exr_attribute("dataWindow", "box2i", &window));
        attributes.extend(exr_attribute("displayWindow", "box2i", &window));
        attributes.extend(exr_attribute("lineOrder", "lineOrder", &[0]));
        attributes.extend(exr_attribute(
            "pixelAspectRatio",
            "float",
            &1f32.to_le_bytes(),
        ));
        attributes.extend(exr_attribute("screenWindowCenter", "v2f", &[0; 8]));
        attributes.extend(exr_attribute(
            "screenWindowWidth",
            "float",
            &1f32.to_le_bytes(),
        ));
        if let Some((w, h)) = self.tiles {
            let mut tiles = Vec::new();
            tiles.extend_from_slice(&w.to_le_bytes());
            tiles.extend_from_slice(&h.to_le_bytes());
            tiles.push(0); // one level
            attributes.extend(exr_attribute("tiles", "tiledesc", &tiles));
            version |= 0x200;
        }
        v.extend_from_slice(&version.to_le_bytes());
        v.extend(attributes);
        v.push(0);
        v
    }
}

/// A Radiance header and resolution line for `width` x `height`.
pub fn hdr_header(width: u32, height: u32) -> Vec<u8> {
    format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n").into_bytes()
}

/// A valid Radiance HDR file of `width` x `height` flat grey texels, every scanline run-length
/// coded (a few bytes a line, whatever the size it declares).
pub fn hdr_flat(width: u32, height: u32) -> Vec<u8> {
    let w = width as usize;
    let mut out = hdr_header(width, height);
    let mut line = vec![2, 2, (w >> 8) as u8, (w & 0xff) as u8];
    for _ in 0..4 {
        let mut n = w;
        while n > 0 {
            let k = n.min(127);
            line.extend_from_slice(&[128 + k as u8, 128]);
            n -= k;
        }
    }
    for _ in 0..height {
        out.extend_from_slice(&line);
    }
    out
}

/// CRC-32 (ISO 3309, as PNG uses it).
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A PNG chunk: length, type, data, CRC.
pub fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut v = (data.len() as u32).to_be_bytes().to_vec();
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    v.extend_from_slice(&body);
    v.extend_from_slice(&crc32(&body).to_be_bytes());
    v
}

/// The PNG signature and an `IHDR` chunk.
pub fn png_start(width: u32, height: u32, depth: u8, colour: u8) -> Vec<u8> {
    let mut v = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[depth, colour, 0, 0, 0]);
    v.extend(png_chunk(b"IHDR", &ihdr));
    v
}

/// Writes bits least significant first, as deflate does.
struct Bits {
    out: Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits {
    fn put(&mut self, value: u64, count: u32) {
        self.acc |= value << self.n;
        self.n += count;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }

    /// A Huffman code, sent most significant bit first.
    fn code(&mut self, code: u32, len: u32) {
        let reversed = code.reverse_bits() >> (32 - len);
        self.put(reversed as u64, len);
    }
}

/// A zlib stream of `n` zero bytes: one fixed-Huffman deflate block of a literal and
/// 258-byte matches at distance 1 (13 bits each).
pub fn zlib_zeros(n: u64) -> Vec<u8> {
    let mut b = Bits {
        out: vec![0x78, 0x01],
        acc: 0,
        n: 0,
    };
    b.put(1, 1); // final block
    b.put(1, 2); // fixed codes
    let mut left = n;
    let literal = |b: &mut Bits| b.code(0x30, 8); // literal 0
    if left > 0 {
        literal(&mut b);
        left -= 1;
    }
    while left >= 258 {
        b.code(0xc5, 8); // length 258 (code 285)
        b.code(0, 5); // distance 1
        left -= 258;
    }
    for _ in 0..left {
        literal(&mut b);
    }
    b.code(0, 7); // end of block
    if b.n > 0 {
        b.put(0, 8 - b.n);
    }
    let mut out = b.out;
    let adler = ((n % 65521) << 16) | 1;
    out.extend_from_slice(&(adler as u32).to_be_bytes());
    out
}

/// A baseline JPEG of one grey component, `width` x `height`, whose Huffman tables hold one
/// 1-bit code each (DC difference 0, end of block), with `scan` as its entropy-coded data: a
/// zero bit pair codes a block, so `blocks / 4` zero bytes code the whole image.
pub fn jpeg_grey(width: u16, height: u16, scan: &[u8]) -> Vec<u8> {
    let mut v = vec![0xff, 0xd8];
    v.extend_from_slice(&[0xff, 0xdb, 0, 67, 0]);
    v.extend_from_slice(&[1; 64]);
    v.extend_from_slice(&[0xff, 0xc0, 0, 11, 8]);
    v.extend_from_slice(&height.to_be_bytes());
    v.extend_from_slice(&width.to_be_bytes());
    v.extend_from_slice(&[1, 1, 0x11, 0]);
    for class in [0x00, 0x10] {
        v.extend_from_slice(&[0xff, 0xc4, 0, 20, class, 1]);
        v.extend_from_slice(&[0; 15]);
        v.push(0);
    }
    v.extend_from_slice(&[0xff, 0xda, 0, 8, 1, 1, 0x00, 0, 63, 0]);
    v.extend_from_slice(scan);
    v.extend_from_slice(&[0xff, 0xd9]);
    v
}
