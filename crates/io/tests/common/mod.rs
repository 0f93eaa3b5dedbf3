//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glam::Vec4;
use mirrorball_core::Image;

/// A small deterministic generator (xorshift64*), never seeded from entropy.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Log-uniform over [2^lo, 2^hi).
    pub fn log_uniform(&mut self, lo: f32, hi: f32) -> f32 {
        (lo + (hi - lo) * self.unit()).exp2()
    }
}

/// Random HDR colours spanning 2^-30 .. 2^30, some channels zero, alpha 1.
pub fn hdr_image(w: u32, h: u32, seed: u64) -> Image {
    let mut rng = Rng::new(seed);
    let data = (0..w * h)
        .map(|_| {
            let mut c = [0.0f32; 3];
            for v in &mut c {
                *v = if rng.unit() < 0.1 {
                    0.0
                } else {
                    rng.log_uniform(-30.0, 30.0)
                };
            }
            Vec4::new(c[0], c[1], c[2], 1.0)
        })
        .collect();
    Image::from_texels(w, h, data).unwrap()
}

/// Random colours in [0, 1] with random alpha.
pub fn ldr_image(w: u32, h: u32, seed: u64) -> Image {
    let mut rng = Rng::new(seed);
    let data = (0..w * h)
        .map(|_| Vec4::new(rng.unit(), rng.unit(), rng.unit(), rng.unit()))
        .collect();
    Image::from_texels(w, h, data).unwrap()
}

/// The names of the entries of a directory, sorted.
pub fn dir_entries(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The error of a result that must fail (without printing a whole image when it does not).
pub fn fails<T>(r: Result<T, mirrorball_io::IoError>, what: &str) -> mirrorball_io::IoError {
    match r {
        Ok(_) => panic!("{what}: expected an error, got success"),
        Err(e) => e,
    }
}
