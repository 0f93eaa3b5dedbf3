//! Texel statistics: per-channel range and mean, and counts of texels that cannot be trusted.

use crate::Image;
use glam::Vec4;

/// Statistics of an image's texels.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageStats {
    /// Number of texels.
    pub texels: u64,
    /// Per-channel minimum over finite values (R, G, B, A).
    pub min: [f32; 4],
    /// Per-channel maximum over finite values.
    pub max: [f32; 4],
    /// Per-channel mean over finite values.
    pub mean: [f64; 4],
    /// Texels with a NaN in any channel.
    pub nan: u64,
    /// Texels with an infinity (and no NaN) in any channel.
    pub inf: u64,
    /// Texels with a finite negative colour channel.
    pub negative: u64,
}

impl ImageStats {
    /// Texels that are NaN or infinite.
    pub fn non_finite(&self) -> u64 {
        self.nan + self.inf
    }
}

impl Image {
    /// Statistics over every texel.
    pub fn stats(&self) -> ImageStats {
        let mut min = [f32::INFINITY; 4];
        let mut max = [f32::NEG_INFINITY; 4];
        let mut sum = [0f64; 4];
        let mut count = [0u64; 4];
        let (mut nan, mut inf, mut negative) = (0, 0, 0);
        for t in self.texels() {
            let c = t.to_array();
            if c.iter().any(|v| v.is_nan()) {
                nan += 1;
            } else if c.iter().any(|v| v.is_infinite()) {
                inf += 1;
            }
            if c[..3].iter().any(|&v| v.is_finite() && v < 0.0) {
                negative += 1;
            }
            for k in 0..4 {
                if c[k].is_finite() {
                    min[k] = min[k].min(c[k]);
                    max[k] = max[k].max(c[k]);
                    sum[k] += c[k] as f64;
                    count[k] += 1;
                }
            }
        }
        let mean = std::array::from_fn(|k| {
            if count[k] > 0 {
                sum[k] / count[k] as f64
            } else {
                f64::NAN
            }
        });
        for k in 0..4 {
            if count[k] == 0 {
                min[k] = f32::NAN;
                max[k] = f32::NAN;
            }
        }
        ImageStats {
            texels: self.len() as u64,
            min,
            max,
            mean,
            nan,
            inf,
            negative,
        }
    }

    /// Counts texels with a NaN and (separately) texels with an infinity but no NaN, in
    /// parallel: the quick check made on every input before it is used.
    pub fn count_non_finite(&self) -> (u64, u64) {
        use rayon::prelude::*;
        self.texels()
            .par_chunks(1 << 16)
            .map(|chunk| {
                let mut nan = 0u64;
                let mut inf = 0u64;
                for t in chunk {
                    if !t.is_finite() {
                        if t.is_nan() {
                            nan += 1;
                        } else {
                            inf += 1;
                        }
                    }
                }
                (nan, inf)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    }

    /// Replaces every non-finite channel by `value`; returns how many texels changed.
    pub fn replace_non_finite(&mut self, value: f32) -> u64 {
        let mut n = 0;
        for t in self.texels_mut() {
            if !t.is_finite() {
                let c = t.to_array().map(|v| if v.is_finite() { v } else { value });
                *t = Vec4::from_array(c);
                n += 1;
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_bad_texels() {
        let mut img = Image::new(4, 1, Vec4::new(1.0, 2.0, 3.0, 1.0));
        img.set(0, 0, Vec4::new(f32::NAN, 0.0, 0.0, 1.0));
        img.set(1, 0, Vec4::new(f32::INFINITY, 0.0, 0.0, 1.0));
        img.set(2, 0, Vec4::new(-1.0, 0.0, 0.0, 1.0));
        let s = img.stats();
        assert_eq!((s.nan, s.inf, s.negative), (1, 1, 1));
        assert_eq!(s.min[0], -1.0);
        assert_eq!(s.max[2], 3.0);
        assert_eq!(img.count_non_finite(), (1, 1));
        assert_eq!(img.replace_non_finite(0.0), 2);
        assert_eq!(img.stats().non_finite(), 0);
    }
}
