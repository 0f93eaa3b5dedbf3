//! The texel formats GPU texture containers (KTX2, KTX1, DDS) hold, and their codecs.
//!
//! - RGBA16F and RGBA32F: IEEE half and single floats, four channels.
//! - B10G11R11 (`VK_FORMAT_B10G11R11_UFLOAT_PACK32`): unsigned floats of 11, 11 and 10 bits
//!   (5 exponent bits, bias 15, and 6, 6, 5 mantissa bits), red in the low bits; no alpha.
//! - RGB9E5 (`VK_FORMAT_E5B9G9R9_UFLOAT_PACK32`): three 9-bit mantissas sharing a 5-bit exponent
//!   (bias 15), red in the low bits; no alpha.
//! - BC6H (`VK_FORMAT_BC6H_UFLOAT_BLOCK`): 16-byte blocks of 4 x 4 unsigned half-float RGB
//!   texels, compressed by Intel's ISPC kernels (the `bc6h` feature, on by default) and decoded
//!   by `bcdec_rs`; a face smaller than 4 x 4 takes one block, its edge texels repeated.
//!
//! Encoding rounds to nearest; values below 0 and NaN become 0, values above the largest
//! finite value of the format become that value (the packed formats have no infinity here).

use glam::Vec4;
use half::f16;

/// A texel format of a GPU texture file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GpuFormat {
    /// Four half floats.
    Rgba16f,
    /// Four single floats.
    Rgba32f,
    /// Packed unsigned 11-11-10-bit floats.
    B10g11r11,
    /// Packed shared-exponent 9-9-9-5.
    Rgb9e5,
    /// BC6H unsigned: 4 x 4 blocks of half-float RGB.
    Bc6h,
}

impl GpuFormat {
    /// Every format, in a fixed order.
    pub const ALL: [GpuFormat; 5] = [
        GpuFormat::Rgba16f,
        GpuFormat::Rgba32f,
        GpuFormat::B10g11r11,
        GpuFormat::Rgb9e5,
        GpuFormat::Bc6h,
    ];

    /// The name the command line uses.
    pub fn name(self) -> &'static str {
        match self {
            GpuFormat::Rgba16f => "rgba16f",
            GpuFormat::Rgba32f => "rgba32f",
            GpuFormat::B10g11r11 => "b10g11r11",
            GpuFormat::Rgb9e5 => "rgb9e5",
            GpuFormat::Bc6h => "bc6h",
        }
    }

    /// Whether this build can write the format (BC6H needs the `bc6h` feature).
    pub fn can_encode(self) -> bool {
        self != GpuFormat::Bc6h || cfg!(feature = "bc6h")
    }

    /// Whether the format stores blocks of 4 x 4 texels.
    pub fn is_block(self) -> bool {
        self == GpuFormat::Bc6h
    }

    /// Bytes of a `w` x `h` image.
    pub fn image_bytes(self, w: u32, h: u32) -> u64 {
        if self.is_block() {
            (w as u64).div_ceil(4) * (h as u64).div_ceil(4) * 16
        } else {
            w as u64 * h as u64 * self.texel_bytes() as u64
        }
    }

    /// Appends `img` in this format: [`GpuFormat::encode`] for texel formats, 4 x 4 blocks
    /// row by row for BC6H. Panics for BC6H in a build without the `bc6h` feature (check
    /// [`GpuFormat::can_encode`] first).
    pub fn encode_image(self, img: &mirrorball_core::Image, out: &mut Vec<u8>) {
        if self.is_block() {
            bc6h::encode(img, out);
        } else {
            self.encode(img.texels(), out);
        }
    }

    /// Decodes a `w` x `h` image from `bytes` (exactly [`GpuFormat::image_bytes`] long).
    pub fn decode_image(self, bytes: &[u8], w: u32, h: u32) -> mirrorball_core::Image {
        let texels = if self.is_block() {
            bc6h::decode(bytes, w, h)
        } else {
            self.decode(bytes)
        };
        mirrorball_core::Image::from_texels(w, h, texels)
            .unwrap_or_else(|| unreachable!("the size follows from the bytes"))
    }

    /// Bytes of one texel.
    pub fn texel_bytes(self) -> usize {
        match self {
            GpuFormat::Rgba16f => 8,
            GpuFormat::Rgba32f => 16,
            GpuFormat::B10g11r11 | GpuFormat::Rgb9e5 => 4,
            // one block
            GpuFormat::Bc6h => 16,
        }
    }

    /// The largest value a channel can hold.
    pub fn max_value(self) -> f32 {
        match self {
            GpuFormat::Rgba16f => 65504.0,
            GpuFormat::Rgba32f => f32::MAX,
            // (2 - 2^-5) * 2^15 for the 10-bit blue channel; red and green reach 65024
            GpuFormat::B10g11r11 => 64512.0,
            GpuFormat::Rgb9e5 => 65408.0,
            GpuFormat::Bc6h => 65504.0,
        }
    }

    /// Whether the format stores alpha.
    pub fn has_alpha(self) -> bool {
        matches!(self, GpuFormat::Rgba16f | GpuFormat::Rgba32f)
    }

    /// Appends the texels of `texels` in this format (little-endian).
    pub fn encode(self, texels: &[Vec4], out: &mut Vec<u8>) {
        out.reserve(texels.len() * self.texel_bytes());
        for t in texels {
            match self {
                GpuFormat::Rgba16f => {
                    for c in t.to_array() {
                        out.extend_from_slice(&f16::from_f32(clamp_half(c)).to_le_bytes());
                    }
                }
                GpuFormat::Rgba32f => {
                    for c in t.to_array() {
                        out.extend_from_slice(&c.to_le_bytes());
                    }
                }
                GpuFormat::B10g11r11 => {
                    let v = to_ufloat(t.x, 6) | to_ufloat(t.y, 6) << 11 | to_ufloat(t.z, 5) << 22;
                    out.extend_from_slice(&v.to_le_bytes());
                }
                GpuFormat::Rgb9e5 => out.extend_from_slice(&to_rgb9e5(*t).to_le_bytes()),
                GpuFormat::Bc6h => unreachable!("BC6H is encoded by the image"),
            }
        }
    }

    /// Decodes `bytes` (a whole number of texels) into texels; alpha is 1 where the format
    /// has none.
    pub fn decode(self, bytes: &[u8]) -> Vec<Vec4> {
        let n = self.texel_bytes();
        bytes
            .chunks_exact(n)
            .map(|b| match self {
                GpuFormat::Rgba16f => {
                    let c = |k: usize| f16::from_le_bytes([b[2 * k], b[2 * k + 1]]).to_f32();
                    Vec4::new(c(0), c(1), c(2), c(3))
                }
                GpuFormat::Rgba32f => {
                    let c = |k: usize| {
                        f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]])
                    };
                    Vec4::new(c(0), c(1), c(2), c(3))
                }
                GpuFormat::B10g11r11 => {
                    let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                    Vec4::new(
                        from_ufloat(v & 0x7ff, 6),
                        from_ufloat(v >> 11 & 0x7ff, 6),
                        from_ufloat(v >> 22 & 0x3ff, 5),
                        1.0,
                    )
                }
                GpuFormat::Rgb9e5 => from_rgb9e5(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                GpuFormat::Bc6h => unreachable!("BC6H is decoded by the image"),
            })
            .collect()
    }
}

impl std::str::FromStr for GpuFormat {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        GpuFormat::ALL
            .into_iter()
            .find(|f| f.name() == s.to_ascii_lowercase())
            .ok_or_else(|| {
                format!(
                    "unknown texel format '{s}' (expected rgba16f, rgba32f, b10g11r11 or rgb9e5)"
                )
            })
    }
}

/// `v` within the finite range of a half float (NaN as 0).
fn clamp_half(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-65504.0, 65504.0)
    }
}

/// `v` as an unsigned float of 5 exponent bits (bias 15) and `m` mantissa bits.
pub(crate) fn to_ufloat(v: f32, m: u32) -> u32 {
    if v.is_nan() || v <= 0.0 {
        return 0;
    }
    let max_bits = (30 << m) | ((1 << m) - 1);
    let max = from_ufloat(max_bits, m);
    if v >= max {
        return max_bits;
    }
    // the exponent of v (exact, from its bits), limited to the denormal range below 2^-14;
    // q counts steps of the format at that exponent, and a q that rounds up to the next power
    // of two carries into the exponent by the same sum
    let e = (((v.to_bits() >> 23) & 0xff) as i32 - 127).max(-14);
    let q = (v as f64 / (2.0f64).powi(e - m as i32)).round() as u32;
    ((((e + 15) as u32) << m) + q - (1 << m)).min(max_bits)
}

/// The value of an unsigned float of 5 exponent bits and `m` mantissa bits.
pub(crate) fn from_ufloat(bits: u32, m: u32) -> f32 {
    let e = bits >> m;
    let mant = (bits & ((1 << m) - 1)) as f32 / (1 << m) as f32;
    if e == 0 {
        mant * (2.0f32).powi(-14)
    } else {
        (1.0 + mant) * (2.0f32).powi(e as i32 - 15)
    }
}

/// The shared-exponent encoding of the colour of `t` (EXT_texture_shared_exponent).
pub(crate) fn to_rgb9e5(t: Vec4) -> u32 {
    const MAX: f32 = 65408.0;
    let c = |v: f32| if v.is_nan() { 0.0 } else { v.clamp(0.0, MAX) };
    let (r, g, b) = (c(t.x), c(t.y), c(t.z));
    let m = r.max(g).max(b);
    if m == 0.0 {
        return 0;
    }
    let mut e = (m.log2().floor() as i32).max(-16) + 1 + 15;
    let mut denom = (2.0f64).powi(e - 15 - 9);
    if (m as f64 / denom).round() as u32 == 512 {
        e += 1;
        denom *= 2.0;
    }
    let q = |v: f32| ((v as f64 / denom).round() as u32).min(511);
    q(r) | q(g) << 9 | q(b) << 18 | (e as u32) << 27
}

/// The colour of a shared-exponent texel (alpha 1).
pub(crate) fn from_rgb9e5(v: u32) -> Vec4 {
    let scale = (2.0f32).powi((v >> 27) as i32 - 15 - 9);
    Vec4::new(
        (v & 0x1ff) as f32 * scale,
        (v >> 9 & 0x1ff) as f32 * scale,
        (v >> 18 & 0x1ff) as f32 * scale,
        1.0,
    )
}

/// BC6H blocks.
mod bc6h {
    use glam::Vec4;
    use mirrorball_core::Image;

    /// The texels of `img` as a surface of whole blocks: RGBA half floats, edges repeated.
    #[cfg(feature = "bc6h")]
    fn padded_halves(img: &Image) -> (u32, u32, Vec<u8>) {
        let (w, h) = (img.width(), img.height());
        let (pw, ph) = (w.div_ceil(4) * 4, h.div_ceil(4) * 4);
        let mut bytes = Vec::with_capacity((pw * ph * 8) as usize);
        for j in 0..ph {
            for i in 0..pw {
                let t = img.get(i.min(w - 1), j.min(h - 1));
                for c in [t.x, t.y, t.z, 1.0] {
                    // unsigned: negatives and NaN to 0, within the half range
                    let v = if c.is_nan() {
                        0.0
                    } else {
                        c.clamp(0.0, 65504.0)
                    };
                    bytes.extend_from_slice(&half::f16::from_f32(v).to_le_bytes());
                }
            }
        }
        (pw, ph, bytes)
    }

    /// Appends the blocks of `img`, row of blocks by row, at the encoder's slow setting.
    #[cfg(feature = "bc6h")]
    pub fn encode(img: &Image, out: &mut Vec<u8>) {
        let (pw, ph, bytes) = padded_halves(img);
        let surface = intel_tex_2::RgbaSurface {
            width: pw,
            height: ph,
            stride: pw * 8,
            data: &bytes,
        };
        out.extend(intel_tex_2::bc6h::compress_blocks(
            &intel_tex_2::bc6h::slow_settings(),
            &surface,
        ));
    }

    #[cfg(not(feature = "bc6h"))]
    pub fn encode(_: &Image, _: &mut Vec<u8>) {
        unreachable!("callers check GpuFormat::can_encode")
    }

    /// The `w` x `h` texels of BC6H blocks (alpha 1).
    pub fn decode(bytes: &[u8], w: u32, h: u32) -> Vec<Vec4> {
        let bw = w.div_ceil(4) as usize;
        let mut texels = vec![Vec4::ONE; w as usize * h as usize];
        let mut rgb = [0f32; 48];
        for (k, block) in bytes.chunks_exact(16).enumerate() {
            let (bx, by) = (k % bw * 4, k / bw * 4);
            bcdec_rs::bc6h_float(block, &mut rgb, 12, false);
            for y in 0..4 {
                for x in 0..4 {
                    let (i, j) = (bx + x, by + y);
                    if i < w as usize && j < h as usize {
                        let o = y * 12 + x * 3;
                        texels[j * w as usize + i] = Vec4::new(rgb[o], rgb[o + 1], rgb[o + 2], 1.0);
                    }
                }
            }
        }
        texels
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_floats_round_trip_within_their_precision() {
        // relative precision: 2^-7 (6 mantissa bits), 2^-6 (5 bits), 2^-9 for the largest
        // channel of a shared exponent
        let mut v = 1e-4f32;
        while v < 6e4 {
            for (m, tol) in [(6, 1.0 / 128.0), (5, 1.0 / 64.0)] {
                let back = from_ufloat(to_ufloat(v, m), m);
                assert!((back - v).abs() <= tol * v + 1e-7, "{v} m{m}: {back}");
            }
            let t = Vec4::new(v, v * 0.5, v * 0.25, 1.0);
            let back = from_rgb9e5(to_rgb9e5(t));
            assert!((back.x - v).abs() <= v / 512.0 * 1.01, "{v}: {back}");
            v *= 1.37;
        }
        assert_eq!(to_ufloat(-1.0, 6), 0);
        assert_eq!(to_ufloat(f32::NAN, 6), 0);
        assert_eq!(from_ufloat(to_ufloat(1e9, 6), 6), 65024.0);
        assert_eq!(from_ufloat(to_ufloat(1e9, 5), 5), 64512.0);
        assert_eq!(from_ufloat(to_ufloat(1.0, 6), 6), 1.0);
        assert_eq!(from_rgb9e5(to_rgb9e5(Vec4::splat(1e9))).x, 65408.0);
        assert_eq!(from_rgb9e5(to_rgb9e5(Vec4::new(1.0, 0.5, 0.0, 1.0))).y, 0.5);
    }

    #[test]
    fn every_format_decodes_what_it_encodes() {
        let texels = [
            Vec4::new(0.25, 1.5, 300.0, 0.5),
            Vec4::new(0.0, 2.0, 1e-3, 1.0),
        ];
        for f in GpuFormat::ALL.into_iter().filter(|f| !f.is_block()) {
            let mut bytes = Vec::new();
            f.encode(&texels, &mut bytes);
            assert_eq!(bytes.len(), 2 * f.texel_bytes());
            let back = f.decode(&bytes);
            for (a, b) in texels.iter().zip(&back) {
                // a shared exponent keeps the precision of the largest channel
                let scale = a.truncate().max_element().max(1e-2);
                let d = (*a - *b).truncate().abs().max_element() / scale;
                assert!(d < 0.02, "{f:?}: {a} -> {b}");
            }
            assert_eq!(f.name().parse::<GpuFormat>(), Ok(f));
        }
    }
}
