//! Hostile input files through the real binary: `info` and `convert` refuse each with exit code
//! 2 and a message naming the file, without a panic, an output file or a hang, and within an
//! address-space limit (prlimit) that allocating the image a header declares would break.

mod common;
#[path = "../crates/io/tests/common/hostile.rs"]
mod hostile;

use common::{run_limited, ADDRESS_SPACE};
use hostile::{exr_compression, Exr};
use std::path::Path;
use std::process::{Command, Stdio};

/// A tool from outside, when installed; under CI a missing one fails the test.
fn have(tool: &str) -> bool {
    let found = Command::new(tool)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !found {
        assert!(
            std::env::var_os("CI").is_none(),
            "{tool} is needed for this test under CI"
        );
        eprintln!("{tool} not found: skipping");
    }
    found
}

/// `info NAME` and `convert NAME ...` (to one file and to six cube faces) fail with exit code
/// 2, a message naming NAME and saying `what`, no panic, and nothing written into `dir`.
fn assert_refused(dir: &Path, name: &str, what: &str) {
    let before = common::files_in(dir);
    let commands: [&[&str]; 3] = [
        &["info", name],
        &["convert", name, "out.exr", "--to", "latlong"],
        &["convert", name, "cube_{face}.exr", "--to", "cube"],
    ];
    for args in commands {
        let (code, err) = run_limited(args, dir, ADDRESS_SPACE);
        assert_eq!(code, Some(2), "mirrorball {args:?}: {err}");
        assert!(err.contains(name), "message should name {name}: {err}");
        assert!(err.contains(what), "message should say '{what}': {err}");
        assert!(!err.contains("panicked"), "panic: {err}");
        assert_eq!(
            common::files_in(dir),
            before,
            "mirrorball {args:?} wrote files"
        );
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::write(dir.join(name), bytes).unwrap();
}

/// Extends the file `name` to `len` bytes without writing them (a sparse file).
fn extend(dir: &Path, name: &str, len: u64) {
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join(name))
        .unwrap();
    file.set_len(len).unwrap();
}

#[test]
fn exr_headers_declaring_more_than_their_file_holds_are_refused_before_allocating() {
    if !have("prlimit") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let inverted = Exr {
        window: [16_777_200, 0, 15, 15],
        ..Exr::new(1, 1, exr_compression::NONE)
    };
    write(d, "inverted.exr", &hostile::pad(inverted.header(), 1536));
    let tiles = Exr::new(16384, 16384, exr_compression::ZIP).tiled(64, 64);
    write(d, "tiles.exr", &hostile::pad(tiles.header(), 1536));
    let tile = Exr::new(16384, 16384, exr_compression::ZIP).tiled(16384, 16384);
    write(d, "tile.exr", &hostile::pad(tile.header(), 1536));
    let b44 = Exr::new(16384, 16384, exr_compression::B44);
    write(d, "b44.exr", &hostile::pad(b44.header(), 16384));
    let pxr24 = Exr::new(16384, 16384, exr_compression::PXR24).float();
    write(d, "pxr24.exr", &hostile::pad(pxr24.header(), 32768));
    // a 16384 x 16384 tile whose block says it holds 1.5 GiB, in a file long enough for the
    // tile's smallest zlib stream
    let mut block = tile.header();
    let start = block.len() as u64 + 8;
    block.extend_from_slice(&start.to_le_bytes());
    block.extend_from_slice(&[0; 16]);
    block.extend_from_slice(&(16384 * 16384 * 6 - 1i32).to_le_bytes());
    write(d, "block.exr", &hostile::pad(block, 1_600_000));

    assert_refused(d, "inverted.exr", "its minimum above its maximum");
    assert_refused(
        d,
        "tiles.exr",
        "truncated: the file has 1536 bytes, the 65536 blocks",
    );
    assert_refused(
        d,
        "tile.exr",
        "a 16384x16384 image with ZIP compression needs",
    );
    assert_refused(
        d,
        "b44.exr",
        "a 16384x16384 image with B44 compression needs",
    );
    assert_refused(
        d,
        "pxr24.exr",
        "a 16384x16384 image with PXR24 compression needs",
    );
    assert_refused(
        d,
        "block.exr",
        &format!("the EXR block at byte {start} holds"),
    );
}

#[test]
fn hdr_png_and_jpeg_headers_declaring_more_than_their_file_holds_are_refused() {
    if !have("prlimit") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "lying.hdr",
        &hostile::pad(hostile::hdr_header(16384, 16384), 1024),
    );
    let mut png = hostile::png_start(16384, 16384, 16, 6);
    png.extend(hostile::png_chunk(b"IDAT", &hostile::zlib_zeros(1000)));
    png.extend(hostile::png_chunk(b"IEND", &[]));
    write(d, "lying.png", &png);
    write(d, "lying.jpg", &hostile::jpeg_grey(16384, 16384, &[0; 100]));

    assert_refused(
        d,
        "lying.hdr",
        "truncated: the file has 1024 bytes, a 16384x16384 image",
    );
    assert_refused(d, "lying.png", "a 16384x16384 PNG image needs at least");
    assert_refused(d, "lying.jpg", "a 16384x16384 JPEG image needs at least");
}

#[test]
fn large_files_that_are_not_images_are_refused_without_reading_them() {
    if !have("prlimit") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 6 GiB each, more than the address space: reading one whole fails
    let big = 6u64 << 30;
    for name in ["zeros.hdr", "zeros.png", "zeros.jpg", "zeros.exr"] {
        extend(d, name, big);
    }
    // a valid 8 x 8 JPEG followed by 6 GiB of nothing
    write(d, "tail.jpg", &hostile::jpeg_grey(8, 8, &[0]));
    extend(d, "tail.jpg", big);

    assert_refused(d, "zeros.hdr", "not a Radiance HDR file");
    assert_refused(d, "zeros.png", "not a valid PNG file");
    assert_refused(d, "zeros.jpg", "no frame header");
    assert_refused(d, "zeros.exr", "not a valid EXR file");
    assert_refused(d, "tail.jpg", "more than a 8x8 JPEG image takes");
}

#[test]
fn paths_that_are_not_regular_files_are_refused_without_waiting_or_reading() {
    if !have("prlimit") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.hdr")).unwrap();
    std::fs::create_dir(d.join("folder.exr")).unwrap();
    assert_refused(d, "zero.hdr", "cannot read: not a regular file (a device)");
    assert_refused(
        d,
        "folder.exr",
        "cannot read: not a regular file (a directory)",
    );
    if have("mkfifo") {
        let made = Command::new("mkfifo")
            .arg(d.join("pipe.hdr"))
            .status()
            .unwrap();
        assert!(made.success());
        assert_refused(
            d,
            "pipe.hdr",
            "cannot read: not a regular file (a named pipe)",
        );
    }
}

#[test]
fn png_profile_inflating_to_a_gigabyte_stays_within_a_small_address_space() {
    if !have("prlimit") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1 x 1 black, with an ICC profile that inflates to 1 GiB (profiles are ignored)
    let mut png = hostile::png_start(1, 1, 8, 2);
    let mut iccp = b"p\0\0".to_vec();
    iccp.extend(hostile::zlib_zeros(1 << 30));
    png.extend(hostile::png_chunk(b"iCCP", &iccp));
    png.extend(hostile::png_chunk(b"IDAT", &hostile::zlib_zeros(4)));
    png.extend(hostile::png_chunk(b"IEND", &[]));
    write(d, "profile.png", &png);
    let (code, err) = run_limited(&["info", "profile.png"], d, 1 << 30);
    assert_eq!(code, Some(0), "{err}");
}
