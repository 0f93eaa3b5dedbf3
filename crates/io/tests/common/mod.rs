//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glam::Vec4;
use mirrorball_core::Image;

pub use mirrorball_testkit::Rng;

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

pub mod hostile;
