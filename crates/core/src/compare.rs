//! Comparing two images: error statistics and a heat map.
//!
//! The error of a texel is the largest absolute difference over its colour channels. The
//! statistics are the mean absolute error (over every channel), the root mean square error,
//! PSNR against a peak of 1, the largest error and the share of texels whose error exceeds a
//! threshold.

use crate::srgb::srgb_to_linear;
use crate::Image;
use glam::{Vec3, Vec4};

/// Error statistics of one image against another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffStats {
    /// Mean absolute difference over every colour channel of every texel.
    pub mean_abs: f64,
    /// Root mean square difference over every colour channel.
    pub rmse: f64,
    /// Peak signal to noise ratio in dB against a peak of 1 (infinite for identical images).
    pub psnr: f64,
    /// The largest per-texel error.
    pub max: f64,
    /// The threshold of `over_threshold`.
    pub threshold: f64,
    /// The fraction of texels whose error exceeds `threshold`.
    pub over_threshold: f64,
}

/// Per-texel error: the largest absolute channel difference (colour only).
#[inline]
pub fn texel_error(a: Vec4, b: Vec4) -> f32 {
    (a - b).truncate().abs().max_element()
}

/// Statistics of `b` against `a`; `None` when their sizes differ. Texels where `mask` (when
/// given) is false are left out.
pub fn diff_stats(
    a: &Image,
    b: &Image,
    threshold: f64,
    mask: Option<&[bool]>,
) -> Option<DiffStats> {
    if a.width() != b.width() || a.height() != b.height() {
        return None;
    }
    let (mut sum, mut sq, mut max, mut over, mut n) = (0f64, 0f64, 0f64, 0u64, 0u64);
    for (k, (p, q)) in a.texels().iter().zip(b.texels()).enumerate() {
        if mask.is_some_and(|m| !m[k]) {
            continue;
        }
        let d = (*p - *q).truncate();
        let d = Vec3::new(
            if d.x.is_finite() { d.x } else { f32::MAX },
            if d.y.is_finite() { d.y } else { f32::MAX },
            if d.z.is_finite() { d.z } else { f32::MAX },
        );
        let e = d.abs();
        sum += (e.x + e.y + e.z) as f64;
        sq += (d.x as f64).powi(2) + (d.y as f64).powi(2) + (d.z as f64).powi(2);
        let m = e.max_element() as f64;
        max = max.max(m);
        if m > threshold {
            over += 1;
        }
        n += 1;
    }
    let n = n.max(1) as f64;
    let mse = sq / (3.0 * n);
    Some(DiffStats {
        mean_abs: sum / (3.0 * n),
        rmse: mse.sqrt(),
        psnr: if mse > 0.0 {
            -10.0 * mse.log10()
        } else {
            f64::INFINITY
        },
        max,
        threshold,
        over_threshold: over as f64 / n,
    })
}

/// A colour ramp from black through purple, red and orange to pale yellow, for errors from 0
/// to 1 (clamped).
pub fn heat_colour(x: f32) -> Vec3 {
    const STOPS: [(f32, [f32; 3]); 6] = [
        (0.0, [0.0, 0.0, 0.0]),
        (0.2, [0.16, 0.04, 0.36]),
        (0.45, [0.58, 0.1, 0.43]),
        (0.65, [0.9, 0.25, 0.2]),
        (0.85, [0.99, 0.6, 0.05]),
        (1.0, [0.99, 0.98, 0.7]),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        1.0
    };
    for w in STOPS.windows(2) {
        let (x0, c0) = w[0];
        let (x1, c1) = w[1];
        if x <= x1 {
            let t = (x - x0) / (x1 - x0);
            return Vec3::from(c0).lerp(Vec3::from(c1), t);
        }
    }
    Vec3::from(STOPS[5].1)
}

/// The heat map of the per-texel error of `b` against `a`, `scale` mapping to the top of the
/// ramp. The ramp's colours are display (sRGB-encoded) values returned as linear light, so the
/// map shows the ramp when written to PNG. Sizes must match.
pub fn heat_map(a: &Image, b: &Image, scale: f32) -> Image {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let s = if scale > 0.0 { scale } else { 1.0 };
    Image::from_fn(a.width(), a.height(), |i, j| {
        let e = texel_error(a.get(i, j), b.get(i, j));
        srgb_to_linear(heat_colour(e / s)).extend(1.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_no_error() {
        let a = Image::from_fn(8, 4, |i, j| {
            Vec4::new(i as f32 / 8.0, j as f32 / 4.0, 0.5, 1.0)
        });
        let s = diff_stats(&a, &a, 0.01, None).unwrap();
        assert_eq!(
            (s.mean_abs, s.rmse, s.max, s.over_threshold),
            (0.0, 0.0, 0.0, 0.0)
        );
        assert!(s.psnr.is_infinite());
    }

    #[test]
    fn known_perturbations_give_known_numbers() {
        let a = Image::new(10, 10, Vec4::new(0.5, 0.5, 0.5, 1.0));
        // every texel +0.1 in red only
        let b = Image::new(10, 10, Vec4::new(0.6, 0.5, 0.5, 1.0));
        let s = diff_stats(&a, &b, 0.05, None).unwrap();
        assert!((s.mean_abs - 0.1 / 3.0).abs() < 1e-6, "{s:?}");
        assert!((s.rmse - (0.01f64 / 3.0).sqrt()).abs() < 1e-6);
        assert!((s.psnr - (-10.0 * (0.01f64 / 3.0).log10())).abs() < 1e-3);
        assert!((s.max - 0.1).abs() < 1e-6);
        assert_eq!(s.over_threshold, 1.0);
        // one texel of 100 off by 1 in all channels
        let mut c = a.clone();
        c.set(3, 3, Vec4::new(1.5, 1.5, 1.5, 1.0));
        let s = diff_stats(&a, &c, 0.5, None).unwrap();
        assert!((s.mean_abs - 0.01).abs() < 1e-9);
        assert!((s.over_threshold - 0.01).abs() < 1e-12);
        assert!((s.psnr - 20.0).abs() < 1e-9);
    }

    #[test]
    fn heat_ramp_is_monotonic_in_brightness() {
        let mut last = -1.0;
        for k in 0..=20 {
            let c = heat_colour(k as f32 / 20.0);
            let l = c.x * 0.3 + c.y * 0.6 + c.z * 0.1;
            assert!(l >= last - 1e-6, "ramp darkens at {k}");
            last = l;
        }
    }
}
