//! Any bytes as a .ktx2 file: a clean error or a texture within the texel limit, never a
//! panic, an abort or an allocation past the limit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(tex) = mirrorball_io::ktx2::decode(data, Path::new("fuzz.ktx2"), 1 << 20) {
        let texels: usize = tex.levels.iter().flatten().map(|i| i.texels().len()).sum();
        assert!(texels as u64 <= 1 << 20);
    }
    let _ = mirrorball_io::decode_image(data, Path::new("fuzz.ktx2"), 1 << 20);
});
