//! KTX 1.1 files as Filament's loader reads them (the files cmgen makes): cube maps or 2D
//! textures with every level, little-endian, level 0 first, each level an `imageSize` (one
//! face's bytes for a cube map) and its faces back to back, no padding (every format here has
//! faces of a multiple of 4 bytes).
//!
//! R11F_G11F_B10F is written with glType 0x8C3A, the value cmgen writes and the only one
//! Filament's reader takes for that format (the OpenGL enum of the packed type is 0x8C3B).
//! RGB9_E5 is not written: Filament cannot load it uncompressed.

use crate::gpu_format::GpuFormat;
use crate::ktx2::Texture;

/// The first 12 bytes of every KTX 1.1 file.
pub const MAGIC: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x31, 0x31, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

/// glType, glTypeSize, glFormat, glInternalFormat, glBaseInternalFormat of `f`, or `None`
/// for a format Filament does not load.
pub fn gl_enums(f: GpuFormat) -> Option<[u32; 5]> {
    const RGBA: u32 = 0x1908;
    const RGB: u32 = 0x1907;
    match f {
        GpuFormat::Rgba16f => Some([0x140B, 2, RGBA, 0x881A, RGBA]),
        GpuFormat::Rgba32f => Some([0x1406, 4, RGBA, 0x8814, RGBA]),
        GpuFormat::B10g11r11 => Some([0x8C3A, 1, RGB, 0x8C3A, 0x8C3A]),
        GpuFormat::Rgb9e5 => None,
        // compressed: glType and glFormat 0, COMPRESSED_RGB_BPTC_UNSIGNED_FLOAT
        GpuFormat::Bc6h => Some([0, 1, 0, 0x8E8F, RGB]),
    }
}

/// Encodes `tex` as a KTX 1.1 file, or `None` when its format has no Filament encoding. The
/// metadata are written in their order, each value as stored.
pub fn encode(tex: &Texture) -> Option<Vec<u8>> {
    let gl = gl_enums(tex.format)?;
    let (w, h) = tex.size();
    let mut kvd = Vec::new();
    for (k, v) in &tex.metadata {
        let len = k.len() + 1 + v.len();
        kvd.extend_from_slice(&(len as u32).to_le_bytes());
        kvd.extend_from_slice(k.as_bytes());
        kvd.push(0);
        kvd.extend_from_slice(v);
        while kvd.len() % 4 != 0 {
            kvd.push(0);
        }
    }
    let mut out = Vec::new();
    out.extend_from_slice(&MAGIC);
    let faces = tex.faces() as u32;
    for v in [
        0x0403_0201,
        gl[0],
        gl[1],
        gl[2],
        gl[3],
        gl[4],
        w,
        h,
        0,
        0,
        faces,
        tex.levels.len() as u32,
        kvd.len() as u32,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&kvd);
    for level in &tex.levels {
        let mut data = Vec::new();
        for img in level {
            tex.format.encode_image(img, &mut data);
        }
        // a non-array cube map's imageSize is one face's
        let size = if faces == 6 {
            data.len() / 6
        } else {
            data.len()
        };
        out.extend_from_slice(&(size as u32).to_le_bytes());
        out.extend_from_slice(&data);
    }
    Some(out)
}
