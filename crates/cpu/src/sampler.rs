//! Reproducible sample positions: seeded from (pixel, sample, seed), never from entropy.

/// A 64-bit mix (SplitMix64's finaliser).
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Two uniform numbers in `[0, 1)` for one pixel sample.
#[inline]
pub fn uniform2(i: u32, j: u32, sample: u32, seed: u64) -> (f32, f32) {
    let key = ((j as u64) << 32 | i as u64) ^ mix(seed ^ (sample as u64) << 40);
    let h = mix(key.wrapping_add(0x9E37_79B9_7F4A_7C15));
    let a = (h >> 40) as f32 / (1u64 << 24) as f32;
    let b = ((h >> 16) & 0xFF_FFFF) as f32 / (1u64 << 24) as f32;
    (a, b)
}

/// The offset inside the pixel (in `[0, 1)^2`) of sample `s` of `n`: the exact centre for one
/// sample, otherwise jittered in a stratified grid (`ceil(sqrt(n))` strata per axis).
#[inline]
pub fn pixel_offset(i: u32, j: u32, s: u32, n: u32, seed: u64) -> (f32, f32) {
    if n <= 1 {
        return (0.5, 0.5);
    }
    let m = (n as f32).sqrt().ceil() as u32;
    let (sx, sy) = (s % m, (s / m) % m);
    let (a, b) = uniform2(i, j, s, seed);
    ((sx as f32 + a) / m as f32, (sy as f32 + b) / m as f32)
}

/// A stream of uniform numbers for one pixel sample (the directions a Monte Carlo path
/// takes), seeded like [`uniform2`] so that the picture is the same whatever the thread count.
#[derive(Clone, Copy, Debug)]
pub struct Rng(u64);

impl Rng {
    /// The stream of sample `sample` of pixel `(i, j)` under `seed`.
    pub fn new(i: u32, j: u32, sample: u32, seed: u64) -> Rng {
        let key = ((j as u64) << 32 | i as u64) ^ mix(seed ^ 0x5851_F42D_4C95_7F2D);
        Rng(mix(key ^ mix(sample as u64 ^ 0xD1B5_4A32_D192_ED03)))
    }

    /// A uniform number in `[0, 1)`.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        (mix(self.0) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Two uniform numbers in `[0, 1)`.
    #[inline]
    pub fn next2(&mut self) -> glam::Vec2 {
        glam::Vec2::new(self.next_f32(), self.next_f32())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre_and_more_are_spread() {
        assert_eq!(pixel_offset(3, 4, 0, 1, 9), (0.5, 0.5));
        let pts: Vec<_> = (0..16).map(|s| pixel_offset(3, 4, s, 16, 9)).collect();
        for (k, p) in pts.iter().enumerate() {
            let (sx, sy) = (k % 4, k / 4);
            assert!(
                p.0 >= sx as f32 / 4.0 && p.0 < (sx + 1) as f32 / 4.0,
                "{p:?}"
            );
            assert!(
                p.1 >= sy as f32 / 4.0 && p.1 < (sy + 1) as f32 / 4.0,
                "{p:?}"
            );
        }
        assert_eq!(pixel_offset(3, 4, 5, 16, 9), pixel_offset(3, 4, 5, 16, 9));
        assert_ne!(pixel_offset(3, 4, 5, 16, 9), pixel_offset(3, 4, 5, 16, 10));
    }
}
