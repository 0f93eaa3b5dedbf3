//! Any bytes as a .gltf and as a .glb file: a clean error or a model, never a panic, an abort
//! or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("mirrorball-fuzz-gltf-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    for name in ["fuzz.gltf", "fuzz.glb"] {
        let path = dir.join(name);
        if std::fs::write(&path, data).is_ok() {
            let _ = mirrorball_scene::load_model(&path);
        }
    }
});
