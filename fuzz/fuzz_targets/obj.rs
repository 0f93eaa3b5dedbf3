//! Any bytes as an OBJ file (its MTL references resolved in a folder of its own): a clean
//! error or a model, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("mirrorball-fuzz-obj-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("fuzz.obj");
    if std::fs::write(&path, data).is_ok() {
        let _ = mirrorball_scene::load_model(&path);
    }
});
