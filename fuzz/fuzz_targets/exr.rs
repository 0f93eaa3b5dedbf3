//! Any bytes as a .exr file: a clean error or an image within the texel limit, never a
//! panic, an abort or an allocation past the limit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(img) = mirrorball_io::decode_image(data, Path::new("fuzz.exr"), 1 << 20) {
        assert!(img.texels().len() as u64 <= 1 << 20);
    }
});
