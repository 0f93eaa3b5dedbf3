//! Exposure and tone mapping: from linear radiance to display values for 8-bit and 16-bit files.
//!
//! Writing PNG or JPEG runs, per colour channel: negative values and NaN become 0; multiply by
//! `2^exposure`; apply the tone map; clamp to `[0, 1]`; encode with the exact sRGB curve and
//! round to the nearest code. Alpha is linear, clamped and quantised directly.
//!
//! - [`Tonemap::None`]: clamp only.
//! - [`Tonemap::Reinhard`]: `c / (1 + c)` per channel (Reinhard et al. 2002, the simple form).
//! - [`Tonemap::Aces`]: Krzysztof Narkowicz's fit of the ACES film curve (2016),
//!   `c (2.51 c + 0.03) / (c (2.43 c + 0.59) + 0.14)`, applied to the value as it is (no
//!   pre-scale by 0.6; lower the exposure by 0.74 stops to match renderers that use one).
//!
//! Exposure applies to every output format; HDR and EXR keep their full range and are never
//! tone mapped.

use crate::error::UnknownName;
use glam::Vec4;
use std::fmt;
use std::str::FromStr;

/// A tone map from linear radiance to `[0, 1]`, for 8-bit and 16-bit outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Tonemap {
    /// Clamp to `[0, 1]` (the default).
    #[default]
    None,
    /// `c / (1 + c)` per channel.
    Reinhard,
    /// Narkowicz's ACES film curve fit.
    Aces,
}

const NAMES: [&str; 3] = ["none", "reinhard", "aces"];

impl Tonemap {
    /// The name as the command line spells it.
    pub fn name(self) -> &'static str {
        NAMES[self as usize]
    }

    /// The tone-mapped value of one non-negative channel, in `[0, 1]`.
    #[inline]
    pub fn apply(self, c: f32) -> f32 {
        let c = if c > 0.0 { c } else { 0.0 };
        let t = match self {
            Tonemap::None => c,
            Tonemap::Reinhard => {
                if c.is_infinite() {
                    1.0
                } else {
                    c / (1.0 + c)
                }
            }
            Tonemap::Aces => {
                if c > 1e6 {
                    1.0
                } else {
                    (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)
                }
            }
        };
        t.clamp(0.0, 1.0)
    }
}

impl fmt::Display for Tonemap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Tonemap {
    type Err = UnknownName;

    /// Parses `none`, `reinhard` or `aces` (ASCII case ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "none" => Ok(Tonemap::None),
            "reinhard" => Ok(Tonemap::Reinhard),
            "aces" => Ok(Tonemap::Aces),
            _ => Err(UnknownName {
                what: "tone map",
                name: s.to_string(),
                expected: &NAMES,
            }),
        }
    }
}

/// `2^stops` as the factor exposure multiplies colour by.
pub(crate) fn exposure_factor(stops: f32) -> f32 {
    (stops as f64).exp2() as f32
}

/// A texel as display values in `[0, 1]`: exposure, tone map, clamp (colour); clamp (alpha).
/// NaN colour channels become 0.
#[inline]
pub(crate) fn display(t: Vec4, factor: f32, tonemap: Tonemap) -> Vec4 {
    let ch = |c: f32| tonemap.apply(if c > 0.0 { c * factor } else { 0.0 });
    let a = if t.w > 0.0 { t.w.min(1.0) } else { 0.0 };
    Vec4::new(ch(t.x), ch(t.y), ch(t.z), a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_names() {
        for t in [Tonemap::None, Tonemap::Reinhard, Tonemap::Aces] {
            assert_eq!(t.name().parse::<Tonemap>().unwrap(), t);
        }
        let e = "filmic".parse::<Tonemap>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown tone map \"filmic\" (expected one of: none, reinhard, aces)"
        );
    }

    #[test]
    fn curve_values() {
        assert_eq!(Tonemap::None.apply(0.25), 0.25);
        assert_eq!(Tonemap::None.apply(3.0), 1.0);
        assert_eq!(Tonemap::Reinhard.apply(1.0), 0.5);
        assert_eq!(Tonemap::Reinhard.apply(3.0), 0.75);
        assert_eq!(Tonemap::Reinhard.apply(f32::INFINITY), 1.0);
        // ACES fit: f(1) = 2.54 / 3.16
        assert!((Tonemap::Aces.apply(1.0) - 2.54 / 3.16).abs() < 1e-6);
        assert!((Tonemap::Aces.apply(0.18) - 0.086724 / 0.324932).abs() < 1e-6);
        assert_eq!(Tonemap::Aces.apply(0.0), 0.0);
        assert_eq!(Tonemap::Aces.apply(1e9), 1.0);
        assert!(Tonemap::Aces.apply(100.0) > 0.99 && Tonemap::Aces.apply(100.0) <= 1.0);
        for t in [Tonemap::None, Tonemap::Reinhard, Tonemap::Aces] {
            assert_eq!(t.apply(-2.0), 0.0);
            assert_eq!(t.apply(f32::NAN), 0.0);
        }
    }

    #[test]
    fn exposure_then_tonemap() {
        let d = display(
            Vec4::new(0.5, -1.0, f32::NAN, 2.0),
            exposure_factor(1.0),
            Tonemap::Reinhard,
        );
        assert_eq!(d, Vec4::new(0.5, 0.0, 0.0, 1.0));
        assert_eq!(exposure_factor(-2.0), 0.25);
    }
}
