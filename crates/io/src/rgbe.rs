//! RGBE texels and the run-length coding of Radiance scanlines.
//!
//! Greg Ward's shared-exponent format (Graphics Gems II, 1991; Radiance `color.c`): four bytes
//! `(r, g, b, e)` stand for `(r, g, b) * 2^(e - 136)`, and `e = 0` for black. To encode, split
//! the largest channel `m = f * 2^x` with `f` in `[0.5, 1)` (C's `frexp`); then `e = x + 128`
//! and every channel is `c * 2^(8 - x)` rounded to the nearest integer (when the largest rounds
//! up to 256 the exponent grows by one). The decoder multiplies without a half-step offset, as
//! stb_image, image-rs and OpenImageIO do, so values with at most eight significant bits come
//! back exactly and every value comes back within half a step: a relative error of at most
//! 1/256 of the largest channel.
//!
//! Limits: colours below `1e-32` store as black; channels above `255 * 2^119` (about 1.7e38,
//! infinity included) are clamped to it; negative channels and NaN cannot be stored and become
//! 0. Alpha is not stored.
//!
//! A run-length coded ("new style") scanline of width `8..=32767` is `2, 2, w >> 8, w & 255`
//! followed by the four channels one after another, each as packets: a count byte `n > 128`
//! followed by one byte repeated `n - 128` times, or `n` in `1..=128` followed by `n` literal
//! bytes.

use glam::Vec4;
use std::sync::OnceLock;

/// The largest channel value RGBE stores: mantissa 255 with exponent byte 255.
pub const MAX_VALUE: f32 = 255.0 * (1u128 << 119) as f32;

/// Colours whose largest channel is below this store as black.
pub const MIN_VALUE: f32 = 1e-32;

/// Shortest run worth a run packet.
const MIN_RUN: usize = 4;

/// Longest run packet.
const MAX_RUN: usize = 127;

/// Longest literal packet.
const MAX_LITERAL: usize = 128;

/// `2^(e - 136)` for every exponent byte `e` (0 for `e = 0`).
fn exponent_factors() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| {
        std::array::from_fn(|e| {
            if e == 0 {
                0.0
            } else {
                (e as f64 - 136.0).exp2() as f32
            }
        })
    })
}

/// The colour an RGBE texel stands for, with alpha 1.
#[inline]
pub fn decode(r: u8, g: u8, b: u8, e: u8) -> Vec4 {
    let f = exponent_factors()[e as usize];
    Vec4::new(r as f32 * f, g as f32 * f, b as f32 * f, 1.0)
}

/// The RGBE texel of a colour (alpha ignored): see the module notes for rounding and clamping.
#[inline]
pub fn encode(c: Vec4) -> [u8; 4] {
    // negative and NaN to 0, infinity to the largest value
    let storable = |v: f32| if v > 0.0 { v.min(MAX_VALUE) } else { 0.0 };
    let (r, g, b) = (storable(c.x), storable(c.y), storable(c.z));
    let m = r.max(g).max(b);
    if m < MIN_VALUE {
        return [0; 4];
    }
    // m is a normal float: m = 1.mant * 2^(E - 127) = f * 2^x, f in [0.5, 1), x = E - 126.
    let mut x = ((m.to_bits() >> 23) & 0xff) as i32 - 126;
    let mut scale = pow2(8 - x);
    if m * scale + 0.5 >= 256.0 {
        x += 1;
        scale *= 0.5;
    }
    let q = |v: f32| (v * scale + 0.5) as u8;
    [q(r), q(g), q(b), (x + 128) as u8]
}

/// `2^k` for `k` in the normal exponent range.
#[inline]
fn pow2(k: i32) -> f32 {
    debug_assert!((-126..=127).contains(&k));
    f32::from_bits(((k + 127) as u32) << 23)
}

/// Why a run-length coded channel could not be decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunError {
    /// The data ends inside the channel.
    Truncated,
    /// A packet reaches past the end of the scanline.
    Overrun,
    /// A literal packet of length 0.
    Empty,
}

/// Decodes one run-length coded channel from `data[*pos..]` into all of `dst`, advancing `pos`.
#[inline]
pub fn decode_channel(data: &[u8], pos: &mut usize, dst: &mut [u8]) -> Result<(), RunError> {
    let w = dst.len();
    walk_channel::<true>(data, pos, dst, w)
}

/// Steps over one run-length coded channel of `w` bytes at `data[*pos..]`, checking it as
/// [`decode_channel`] does but writing nothing: where the next one starts.
#[inline]
pub fn skip_channel(data: &[u8], pos: &mut usize, w: usize) -> Result<(), RunError> {
    walk_channel::<false>(data, pos, &mut [], w)
}

/// The packets of a channel of `w` bytes, written to `dst` when `WRITE`.
#[inline(always)]
fn walk_channel<const WRITE: bool>(
    data: &[u8],
    pos: &mut usize,
    dst: &mut [u8],
    w: usize,
) -> Result<(), RunError> {
    let mut x = 0;
    let mut p = *pos;
    while x < w {
        let Some(&count) = data.get(p) else {
            return Err(RunError::Truncated);
        };
        p += 1;
        if count > 128 {
            let n = (count - 128) as usize;
            let Some(&value) = data.get(p) else {
                return Err(RunError::Truncated);
            };
            p += 1;
            if x + n > w {
                return Err(RunError::Overrun);
            }
            if WRITE {
                dst[x..x + n].fill(value);
            }
            x += n;
        } else {
            let n = count as usize;
            if n == 0 {
                return Err(RunError::Empty);
            }
            if x + n > w {
                return Err(RunError::Overrun);
            }
            let Some(src) = data.get(p..p + n) else {
                return Err(RunError::Truncated);
            };
            if WRITE {
                dst[x..x + n].copy_from_slice(src);
            }
            p += n;
            x += n;
        }
    }
    *pos = p;
    Ok(())
}

/// Length of the run of equal bytes starting at `src[i]`, at most `cap`.
#[inline]
fn run_length(src: &[u8], i: usize, cap: usize) -> usize {
    let v = src[i];
    src[i..].iter().take(cap).take_while(|&&b| b == v).count()
}

/// Appends the run-length coding of one channel of a scanline to `out`.
pub fn encode_channel(src: &[u8], out: &mut Vec<u8>) {
    let mut i = 0;
    while i < src.len() {
        let run = run_length(src, i, MAX_RUN);
        if run >= MIN_RUN {
            out.push(128 + run as u8);
            out.push(src[i]);
            i += run;
            continue;
        }
        // a literal packet, up to the next run worth coding
        let start = i;
        while i < src.len() && i - start < MAX_LITERAL && run_length(src, i, MIN_RUN) < MIN_RUN {
            i += 1;
        }
        out.push((i - start) as u8);
        out.extend_from_slice(&src[start..i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(c: Vec4) -> Vec4 {
        let [r, g, b, e] = encode(c);
        decode(r, g, b, e)
    }

    #[test]
    fn exact_values_round_trip_exactly() {
        for c in [
            Vec4::new(1.0, 0.5, 0.25, 1.0),
            Vec4::new(255.0, 3.0, 0.0, 1.0),
            Vec4::new(2f32.powi(-60), 0.0, 0.0, 1.0),
            Vec4::new(MAX_VALUE, 0.0, 2f32.powi(120), 1.0),
        ] {
            let [r, g, b, e] = encode(c);
            assert_eq!(decode(r, g, b, e), c, "{c} -> {:?}", [r, g, b, e]);
        }
        assert_eq!(encode(Vec4::new(1.0, 1.0, 1.0, 0.0)), [128, 128, 128, 129]);
    }

    #[test]
    fn rounding_to_nearest_and_carry() {
        // 255.6 / 256 of 1.0 rounds up to 256: the exponent grows
        let c = Vec4::new(0.999, 0.0, 0.0, 1.0);
        assert_eq!(encode(c), [128, 0, 0, 129]);
        let back = round_trip(c);
        assert!((back.x - 0.999).abs() <= 1.0 / 256.0, "{back}");
        // half a step below rounds up, just below half rounds down
        assert_eq!(encode(Vec4::new(128.5, 0.0, 0.0, 1.0))[0], 129);
        assert_eq!(encode(Vec4::new(128.49, 0.0, 0.0, 1.0))[0], 128);
    }

    #[test]
    fn unstorable_values() {
        assert_eq!(encode(Vec4::new(-1.0, f32::NAN, 0.0, 1.0)), [0; 4]);
        assert_eq!(encode(Vec4::splat(1e-33)), [0; 4]);
        let inf = round_trip(Vec4::new(f32::INFINITY, 1.0, 0.0, 1.0));
        assert_eq!(inf.x, MAX_VALUE);
        let neg = round_trip(Vec4::new(-5.0, 2.0, 0.0, 1.0));
        assert_eq!(neg, Vec4::new(0.0, 2.0, 0.0, 1.0));
    }

    #[test]
    fn channel_coding_round_trips() {
        let patterns: Vec<Vec<u8>> = vec![
            vec![7; 300],
            (0..300).map(|i| (i * 37 % 251) as u8).collect(),
            (0..300).map(|i| (i / 5) as u8).collect(),
            vec![1, 2, 3, 3, 3, 3, 3, 4, 4, 5],
            vec![9],
        ];
        for src in patterns {
            let mut coded = Vec::new();
            encode_channel(&src, &mut coded);
            let mut dst = vec![0; src.len()];
            let mut pos = 0;
            decode_channel(&coded, &mut pos, &mut dst).unwrap();
            assert_eq!(pos, coded.len());
            assert_eq!(dst, src);
        }
        let mut coded = Vec::new();
        encode_channel(&[5; 300], &mut coded);
        assert_eq!(coded, [255, 5, 255, 5, 128 + 46, 5]);
    }

    #[test]
    fn channel_decoding_errors() {
        let mut dst = [0u8; 8];
        assert_eq!(
            decode_channel(&[130, 1], &mut 0, &mut dst),
            Err(RunError::Truncated)
        );
        assert_eq!(
            decode_channel(&[137, 1], &mut 0, &mut dst),
            Err(RunError::Overrun)
        );
        assert_eq!(decode_channel(&[0], &mut 0, &mut dst), Err(RunError::Empty));
        assert_eq!(
            decode_channel(&[8, 1, 2], &mut 0, &mut dst),
            Err(RunError::Truncated)
        );
    }
}
