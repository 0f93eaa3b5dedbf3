//! Any bytes as a PNG and as a JPEG file: a clean error or an image within the texel limit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    for name in ["fuzz.png", "fuzz.jpg"] {
        if let Ok(img) = mirrorball_io::decode_image(data, Path::new(name), 1 << 20) {
            assert!(img.texels().len() as u64 <= 1 << 20);
        }
    }
});
