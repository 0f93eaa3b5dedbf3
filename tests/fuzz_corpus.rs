//! Every input the fuzzers ever crashed on, and the hostile files kept beside them
//! (tests/data/fuzz/TARGET/*), read again by the reader its target fuzzes: each must give a
//! clean result (an error that names the file, or a value), never a panic. The fuzz targets
//! themselves are in fuzz/ (see fuzz/README.md); this test runs them on stable, in CI.

use std::path::{Path, PathBuf};

/// The files kept for `target`.
fn kept(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(target);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Runs `read` on every kept file of `target` (copied under `name` into a folder of its own)
/// and checks that an error names the file; returns how many files there were.
fn replay<T, E: std::fmt::Display>(
    target: &str,
    name: &str,
    read: impl Fn(&Path, &[u8]) -> Result<T, E>,
) -> usize {
    let files = kept(target);
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).unwrap();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read(&path, &bytes)));
        match result {
            Err(_) => panic!("{}: the {target} reader panicked", f.display()),
            Ok(Err(e)) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(name),
                    "{}: the error does not name the file: {msg}",
                    f.display()
                );
            }
            Ok(Ok(_)) => {}
        }
    }
    files.len()
}

#[test]
fn every_kept_input_gives_a_clean_result() {
    let limit = 1 << 20;
    let mut n = 0;
    for (target, name) in [
        ("hdr", "kept.hdr"),
        ("exr", "kept.exr"),
        ("png_jpeg", "kept.png"),
        ("ktx2", "kept.ktx2"),
    ] {
        n += replay(target, name, |p, b| {
            mirrorball_io::decode_image(b, p, limit)
        });
    }
    n += replay("png_jpeg", "kept.jpg", |p, b| {
        mirrorball_io::decode_image(b, p, limit)
    });
    n += replay("obj", "kept.obj", |p, _| mirrorball_scene::load_model(p));
    n += replay("gltf", "kept.gltf", |p, _| mirrorball_scene::load_model(p));
    n += replay("gltf", "kept.glb", |p, _| mirrorball_scene::load_model(p));
    n += replay("scene_toml", "kept.toml", |p, b| {
        let text = String::from_utf8_lossy(b);
        mirrorball_scene::scene_file::parse(&text, p)
    });
    println!("{n} kept inputs read cleanly");
}
