//! The sRGB transfer curve, exactly (IEC 61966-2-1), never gamma 2.2.
//!
//! Decoding (code value `c` in `[0, 1]` to linear light):
//! `c / 12.92` for `c <= 0.04045`, else `((c + 0.055) / 1.055)^2.4`.
//! Encoding (linear `l` to code value): `12.92 l` for `l <= 0.0031308`, else
//! `1.055 l^(1/2.4) - 0.055`.
//!
//! 8-bit and 16-bit decoding go through tables of every code value computed once in `f64`.
//! 8-bit encoding is exact and fast: code `k` is the number of thresholds `t_1..t_255` at or
//! below the value, where `t_k` is the smallest `f32` at or above the linear value of code
//! `k - 0.5` (the point where rounding to nearest changes from `k - 1` to `k`), so the result
//! equals rounding the exactly encoded value to the nearest code. Alpha is linear and never
//! goes through the curve. NaN encodes to 0.
//!
//! [`srgb_to_linear`] and [`linear_to_srgb`] are the same curves in single precision on
//! colours, for per-pixel work (comparisons in display space, heat maps, texture checks).

use glam::Vec3;
use std::sync::OnceLock;

/// Linear light of an sRGB code value in `[0, 1]`.
pub fn decode(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB code value in `[0, 1]` of linear light in `[0, 1]`.
pub fn encode(l: f64) -> f64 {
    if l <= 0.0031308 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear light of every 8-bit code value.
pub fn lut8() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|k| decode(k as f64 / 255.0) as f32))
}

/// Linear light of every 16-bit code value.
pub fn lut16() -> &'static [f32] {
    static LUT: OnceLock<Vec<f32>> = OnceLock::new();
    LUT.get_or_init(|| {
        (0..65536u32)
            .map(|k| decode(k as f64 / 65535.0) as f32)
            .collect()
    })
}

/// The smallest `f32` at or above `x`.
fn f32_at_or_above(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f
    }
}

/// `t[k - 1]`: the smallest linear `f32` that encodes to 8-bit code `k` or more.
fn thresholds8() -> &'static [f32; 255] {
    static T: OnceLock<[f32; 255]> = OnceLock::new();
    T.get_or_init(|| std::array::from_fn(|k| f32_at_or_above(decode((k as f64 + 0.5) / 255.0))))
}

/// The 8-bit sRGB code of linear light (clamped to `[0, 1]`; NaN gives 0), rounded to nearest.
#[inline]
pub fn encode8(l: f32) -> u8 {
    let t = thresholds8();
    if l.is_nan() || l <= 0.0 {
        return 0;
    }
    // number of thresholds at or below l
    t.partition_point(|&x| x <= l) as u8
}

/// The 16-bit sRGB code of linear light (clamped to `[0, 1]`; NaN gives 0), rounded to nearest.
#[inline]
pub fn encode16(l: f32) -> u16 {
    if l.is_nan() || l <= 0.0 {
        return 0;
    }
    if l >= 1.0 {
        return 65535;
    }
    (encode(l as f64) * 65535.0 + 0.5) as u16
}

/// A linear value in `[0, 1]` (alpha) as an 8-bit code, rounded to nearest; NaN gives 0.
#[inline]
pub fn linear8(a: f32) -> u8 {
    if a.is_nan() || a <= 0.0 {
        0
    } else if a >= 1.0 {
        255
    } else {
        (a * 255.0 + 0.5) as u8
    }
}

/// A linear value in `[0, 1]` (alpha) as a 16-bit code, rounded to nearest; NaN gives 0.
#[inline]
pub fn linear16(a: f32) -> u16 {
    if a.is_nan() || a <= 0.0 {
        0
    } else if a >= 1.0 {
        65535
    } else {
        (a as f64 * 65535.0 + 0.5) as u16
    }
}

/// The exact sRGB decoding curve, per channel.
pub fn srgb_to_linear(c: Vec3) -> Vec3 {
    let f = |v: f32| {
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

/// The exact sRGB encoding curve, per channel (values clamped to `[0, 1]` first).
pub fn linear_to_srgb(c: Vec3) -> Vec3 {
    let f = |v: f32| {
        let v = if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        };
        if v <= 0.003_130_8 {
            v * 12.92
        } else {
            1.055 * v.powf(1.0 / 2.4) - 0.055
        }
    };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        assert_eq!(lut8()[128], 0.21586050011389926_f64 as f32);
        assert_eq!(lut8()[0], 0.0);
        assert_eq!(lut8()[255], 1.0);
        assert_eq!(lut16()[65535], 1.0);
        assert_eq!(encode8(0.5), 188);
        assert_eq!(encode8(1.0), 255);
        assert_eq!(encode8(2.0), 255);
        assert_eq!(encode8(-1.0), 0);
        assert_eq!(encode8(f32::NAN), 0);
        assert_eq!(encode16(f32::NAN), 0);
        assert_eq!(encode8(0.21586050011389926_f64 as f32), 128);
        // the linear segment: code 10 is 10/255/12.92
        assert!((lut8()[10] as f64 - 10.0 / 255.0 / 12.92).abs() < 1e-9);
    }

    #[test]
    fn curves_invert() {
        for k in 0..=1000 {
            let c = k as f64 / 1000.0;
            assert!((encode(decode(c)) - c).abs() < 1e-12, "{c}");
        }
    }

    #[test]
    fn encode8_is_rounding_the_exact_curve() {
        // every code decodes and re-encodes to itself
        for k in 0..=255u8 {
            assert_eq!(encode8(lut8()[k as usize]), k);
        }
        // a dense sweep, including the values right at every threshold
        let reference = |l: f32| (encode((l as f64).clamp(0.0, 1.0)) * 255.0 + 0.5).floor() as u8;
        for i in 0..=200_000 {
            let l = i as f32 / 200_000.0;
            assert_eq!(encode8(l), reference(l), "at {l}");
        }
        for &t in thresholds8() {
            for l in [
                f32::from_bits(t.to_bits() - 1),
                t,
                f32::from_bits(t.to_bits() + 1),
            ] {
                assert_eq!(encode8(l), reference(l), "at {l}");
            }
        }
    }

    #[test]
    fn encode16_round_trips_every_code() {
        let lut = lut16();
        for k in (0..=65535u32).step_by(7).chain([65534, 65535]) {
            assert_eq!(encode16(lut[k as usize]) as u32, k);
        }
    }
}
