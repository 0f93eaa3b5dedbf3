//! Any text as a TOML scene file (meshes and textures it names resolved beside it): a clean
//! error or a scene, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = mirrorball_scene::scene_file::parse(text, Path::new("/nonexistent/fuzz.toml"));
    }
});
