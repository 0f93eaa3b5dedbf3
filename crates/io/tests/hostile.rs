//! Hostile files: headers that declare more than their file holds, files that are not images,
//! paths that are not regular files. Each is refused with an error naming the file before
//! anything the size of the declared image is allocated (tests/hostile_io.rs runs the same
//! kinds of file through the binary under an address-space limit), and the most compact valid
//! files of each format still read.

mod common;

use common::hostile::{self, exr_compression, Exr};
use exr::prelude::{self as x, traits::*};
use glam::Vec4;
use mirrorball_core::{srgb, Image};
use mirrorball_io::{decode_image, read_image, write_image, ExrCompression, IoError, WriteOptions};
use std::path::{Path, PathBuf};

const LIMIT: u64 = 1 << 28;

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// The error of reading `bytes` as the file `name`, which must name the file, count as bad
/// input, and be the error of decoding the same bytes in memory.
fn refused(dir: &Path, name: &str, bytes: &[u8]) -> IoError {
    let path = write(dir, name, bytes);
    let shown = path.display().to_string();
    let e = common::fails(read_image(&path, LIMIT), &shown);
    assert!(e.to_string().starts_with(&format!("{shown}: ")), "{e}");
    assert!(e.is_bad_input(), "{e}");
    let in_memory = common::fails(decode_image(bytes, &path, LIMIT), &shown);
    assert_eq!(in_memory.to_string(), e.to_string());
    e
}

fn truncated_saying(e: &IoError, what: &str) {
    assert!(matches!(e, IoError::Truncated { .. }), "{e}");
    assert!(e.to_string().contains(what), "should say '{what}': {e}");
}

#[test]
fn inverted_exr_data_window_is_corrupt() {
    let dir = tempfile::tempdir().unwrap();
    let exr = Exr {
        window: [16_777_200, 0, 15, 15],
        ..Exr::new(1, 1, exr_compression::NONE)
    };
    let bytes = hostile::pad(exr.header(), 1536);
    let e = refused(dir.path(), "inverted.exr", &bytes);
    assert!(matches!(e, IoError::Corrupt { .. }), "{e}");
    assert!(
        e.to_string().ends_with(
            "inverted.exr: corrupt EXR header: the data window runs from (16777200, 0) to \
             (15, 15), its minimum above its maximum"
        ),
        "{e}"
    );
}

#[test]
fn exr_declaring_more_blocks_than_its_file_holds_is_truncated() {
    let dir = tempfile::tempdir().unwrap();
    // 256 x 256 tiles of 64 x 64: an offset table alone of 512 KiB
    let exr = Exr::new(16384, 16384, exr_compression::ZIP).tiled(64, 64);
    let bytes = hostile::pad(exr.header(), 1536);
    let e = refused(dir.path(), "tiles.exr", &bytes);
    truncated_saying(
        &e,
        "the file has 1536 bytes, the 65536 blocks its header declares need",
    );
}

#[test]
fn exr_declaring_more_texels_than_its_compression_fits_in_the_file_is_truncated() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        // one 16384 x 16384 tile
        (
            "tile.exr",
            Exr::new(16384, 16384, exr_compression::ZIP).tiled(16384, 16384),
            1536,
            "a 16384x16384 image with ZIP compression needs at least",
        ),
        // room for the 512 blocks, not for 3 bytes per 4 x 4 texels
        (
            "b44.exr",
            Exr::new(16384, 16384, exr_compression::B44),
            16384,
            "a 16384x16384 image with B44 compression needs at least",
        ),
        (
            "pxr24.exr",
            Exr::new(16384, 16384, exr_compression::PXR24).float(),
            32768,
            "a 16384x16384 image with PXR24 compression needs at least",
        ),
        (
            "none.exr",
            Exr::new(1024, 1024, exr_compression::NONE),
            65536,
            "a 1024x1024 image with NONE compression needs at least 6",
        ),
    ];
    for (name, exr, len, what) in cases {
        let bytes = hostile::pad(exr.header(), len);
        truncated_saying(&refused(dir.path(), name, &bytes), what);
    }
}

#[test]
fn exr_block_reaching_past_the_end_of_its_file_is_truncated() {
    let dir = tempfile::tempdir().unwrap();
    // one 4096 x 4096 tile whose block says it holds the whole uncompressed tile (96 MiB)
    let exr = Exr::new(4096, 4096, exr_compression::ZIP).tiled(4096, 4096);
    let mut bytes = exr.header();
    let start = bytes.len() as u64 + 8;
    bytes.extend_from_slice(&start.to_le_bytes());
    bytes.extend_from_slice(&[0; 16]); // tile (0, 0), level (0, 0)
    let size: i32 = 4096 * 4096 * 6 - 1;
    bytes.extend_from_slice(&size.to_le_bytes());
    let bytes = hostile::pad(bytes, 120_000);
    let e = refused(dir.path(), "block.exr", &bytes);
    truncated_saying(
        &e,
        &format!("the EXR block at byte {start} holds {size} bytes, the file ends"),
    );

    // and a block that starts past the end
    let mut bytes = exr.header();
    bytes.extend_from_slice(&(1u64 << 40).to_le_bytes());
    let bytes = hostile::pad(bytes, 120_000);
    let e = refused(dir.path(), "far.exr", &bytes);
    truncated_saying(
        &e,
        "the EXR block at byte 1099511627776 lies past the end of the file",
    );
}

#[test]
fn the_most_compressible_exr_files_still_read() {
    let dir = tempfile::tempdir().unwrap();
    let black = Image::new(2048, 128, Vec4::new(0.0, 0.0, 0.0, 1.0));
    for c in ExrCompression::ALL {
        for half in [false, true] {
            let path = dir.path().join(format!("black_{c}_{half}.exr"));
            let o = WriteOptions {
                exr_compression: c,
                exr_half: half,
                ..WriteOptions::default()
            };
            write_image(&black, &path, &o).unwrap();
            assert_eq!(read_image(&path, LIMIT).unwrap(), black, "{c}, half {half}");
        }
    }
    for compression in [x::Compression::B44, x::Compression::B44A] {
        let path = dir.path().join(format!("black_{compression:?}.exr"));
        let zero = x::f16::from_f32(0.0);
        let channels = x::SpecificChannels::rgb(|_| (zero, zero, zero));
        let encoding = x::Encoding {
            compression,
            blocks: x::Blocks::ScanLines,
            line_order: x::LineOrder::Increasing,
        };
        let layer = x::Layer::new(
            (2048, 128),
            x::LayerAttributes::default(),
            encoding,
            channels,
        );
        x::Image::from_layer(layer).write().to_file(&path).unwrap();
        let back = read_image(&path, LIMIT).unwrap();
        assert_eq!((back.width(), back.height()), (2048, 128));
        assert!(back.texels().iter().all(|&t| t == black.get(0, 0)));
    }
}

#[test]
fn mip_mapped_and_multi_part_exr_files_read_their_first_level_and_layer() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (64usize, 32usize);
    // a level-0 value that tells the texel, -1 in every smaller level
    let samples = |level: usize, base: f32| -> x::FlatSamples {
        let (lw, lh) = ((w >> level).max(1), (h >> level).max(1));
        x::FlatSamples::F32(
            (0..lw * lh)
                .map(|i| if level == 0 { base + i as f32 } else { -1.0 })
                .collect(),
        )
    };
    let mip = |name: &str, base: f32| {
        let level_data = (0..7).map(|l| samples(l, base)).collect();
        let levels = x::Levels::Mip {
            rounding_mode: exr::math::RoundingMode::Down,
            level_data,
        };
        x::AnyChannel::new(name, levels)
    };
    let channels = x::AnyChannels::sort(x::SmallVec::from_vec(vec![
        mip("R", 0.0),
        mip("G", 10_000.0),
        mip("B", 20_000.0),
    ]));
    let encoding = x::Encoding {
        compression: x::Compression::ZIP16,
        blocks: x::Blocks::Tiles(x::Vec2(16, 16)),
        line_order: x::LineOrder::Increasing,
    };
    let path = dir.path().join("mip.exr");
    let layer = x::Layer::new((w, h), x::LayerAttributes::default(), encoding, channels);
    x::Image::from_layer(layer).write().to_file(&path).unwrap();
    let img = read_image(&path, LIMIT).unwrap();
    assert_eq!((img.width(), img.height()), (64, 32));
    let k = (5 * 64 + 7) as f32;
    assert_eq!(img.get(7, 5), Vec4::new(k, 10_000.0 + k, 20_000.0 + k, 1.0));

    // two parts, the first grey: the first part with R, G and B, or else Y, is read
    let flat = |name: &str, v: f32| x::AnyChannel::new(name, x::FlatSamples::F32(vec![v; w * h]));
    let part = |name: &str, list: Vec<x::AnyChannel<x::FlatSamples>>| {
        let encoding = x::Encoding {
            compression: x::Compression::ZIP1,
            blocks: x::Blocks::ScanLines,
            line_order: x::LineOrder::Increasing,
        };
        let attributes = x::LayerAttributes::named(name);
        x::Layer::new(
            (w, h),
            attributes,
            encoding,
            x::AnyChannels::sort(x::SmallVec::from_vec(list)),
        )
    };
    let bounds = x::IntegerBounds::from_dimensions((w, h));
    let grey = || part("grey", vec![flat("Y", 0.25)]);
    let colour = || {
        part(
            "colour",
            vec![flat("R", 1.0), flat("G", 2.0), flat("B", 3.0)],
        )
    };
    for (name, layers, want) in [
        (
            "grey_first.exr",
            vec![grey(), colour()],
            Vec4::new(0.25, 0.25, 0.25, 1.0),
        ),
        (
            "colour_first.exr",
            vec![colour(), grey()],
            Vec4::new(1.0, 2.0, 3.0, 1.0),
        ),
    ] {
        let path = dir.path().join(name);
        let image = x::Image::from_layers(x::ImageAttributes::new(bounds), layers);
        image.write().to_file(&path).unwrap();
        let img = read_image(&path, LIMIT).unwrap();
        assert_eq!((img.width(), img.height()), (64, 32), "{name}");
        assert!(
            img.texels().iter().all(|&t| t == want),
            "{name}: {}",
            img.get(0, 0)
        );
    }
}

#[test]
fn hdr_declaring_more_than_its_file_holds_is_truncated() {
    let dir = tempfile::tempdir().unwrap();
    let header = hostile::hdr_header(16384, 16384);
    let bytes = hostile::pad(header.clone(), 1024);
    let e = refused(dir.path(), "lying.hdr", &bytes);
    // the shortest 16384-wide scanline is a texel and two repeats: 12 bytes
    let need = header.len() + 16384 * 12;
    truncated_saying(
        &e,
        &format!("truncated: the file has 1024 bytes, a 16384x16384 image needs at least {need}"),
    );
}

#[test]
fn hdr_of_the_shortest_length_for_its_size_reads_and_a_byte_less_is_truncated() {
    let dir = tempfile::tempdir().unwrap();
    // each line: a texel, then it repeated 255 + 3 * 256 times: 1024 texels in 12 bytes
    let line = [128, 64, 32, 130, 1, 1, 1, 255, 1, 1, 1, 3];
    let mut bytes = hostile::hdr_header(1024, 256);
    for _ in 0..256 {
        bytes.extend_from_slice(&line);
    }
    let path = write(dir.path(), "short.hdr", &bytes);
    let img = read_image(&path, LIMIT).unwrap();
    assert_eq!((img.width(), img.height()), (1024, 256));
    assert!(img
        .texels()
        .iter()
        .all(|&t| t == Vec4::new(2.0, 1.0, 0.5, 1.0)));
    bytes.pop();
    let e = refused(dir.path(), "short.hdr", &bytes);
    truncated_saying(&e, "a 1024x256 image needs at least");
}

#[test]
fn hdr_with_five_repeats_in_a_row_is_corrupt() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = hostile::hdr_header(8, 1);
    bytes.extend_from_slice(&[128, 64, 32, 130]);
    for _ in 0..5 {
        bytes.extend_from_slice(&[1, 1, 1, 0]);
    }
    for _ in 0..7 {
        bytes.extend_from_slice(&[128, 64, 32, 130]);
    }
    let e = refused(dir.path(), "repeats.hdr", &bytes);
    assert!(matches!(e, IoError::Corrupt { .. }), "{e}");
    assert!(
        e.to_string()
            .ends_with("corrupt HDR data: scanline 1 of 1 holds more than four repeats in a row"),
        "{e}"
    );
}

#[test]
fn hdr_header_without_an_end_is_corrupt() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"#?RADIANCE\n".to_vec();
    bytes.resize(3 << 20, b'a');
    let e = refused(dir.path(), "endless.hdr", &bytes);
    assert!(matches!(e, IoError::Corrupt { .. }), "{e}");
    assert!(e.to_string().contains("longer than 1 MiB"), "{e}");
}

#[test]
fn a_directory_is_not_a_regular_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("folder.hdr");
    std::fs::create_dir(&path).unwrap();
    let e = common::fails(read_image(&path, LIMIT), "a directory");
    assert!(matches!(e, IoError::Read { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        format!(
            "{}: cannot read: not a regular file (a directory)",
            path.display()
        )
    );
    assert!(e.is_bad_input());
}

#[test]
fn png_declaring_more_than_its_file_holds_is_truncated() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = hostile::png_start(16384, 16384, 16, 6);
    bytes.extend(hostile::png_chunk(b"IDAT", &hostile::zlib_zeros(1000)));
    bytes.extend(hostile::png_chunk(b"IEND", &[]));
    let e = refused(dir.path(), "lying.png", &bytes);
    truncated_saying(&e, "a 16384x16384 PNG image needs at least");
}

#[test]
fn compact_png_files_still_read() {
    let dir = tempfile::tempdir().unwrap();
    // 1-bit grey, 4096 x 1024, all black
    let raw = 1024 * (1 + 4096 / 8);
    let mut bytes = hostile::png_start(4096, 1024, 1, 0);
    bytes.extend(hostile::png_chunk(b"IDAT", &hostile::zlib_zeros(raw)));
    bytes.extend(hostile::png_chunk(b"IEND", &[]));
    let path = write(dir.path(), "bits.png", &bytes);
    let img = read_image(&path, LIMIT).unwrap();
    assert_eq!((img.width(), img.height()), (4096, 1024));
    assert!(img
        .texels()
        .iter()
        .all(|&t| t == Vec4::new(0.0, 0.0, 0.0, 1.0)));
}

#[test]
fn png_with_a_profile_that_inflates_past_the_decoders_cap_reads() {
    let dir = tempfile::tempdir().unwrap();
    // a 1 x 1 black RGB image whose ICC profile inflates to 256 MiB (ignored, as every
    // profile is)
    let mut bytes = hostile::png_start(1, 1, 8, 2);
    let mut iccp = b"p\0\0".to_vec();
    iccp.extend(hostile::zlib_zeros(256 << 20));
    bytes.extend(hostile::png_chunk(b"iCCP", &iccp));
    bytes.extend(hostile::png_chunk(b"IDAT", &hostile::zlib_zeros(4)));
    bytes.extend(hostile::png_chunk(b"IEND", &[]));
    let path = write(dir.path(), "profile.png", &bytes);
    let img = read_image(&path, LIMIT).unwrap();
    assert_eq!(img.get(0, 0), Vec4::new(0.0, 0.0, 0.0, 1.0));
}

#[test]
fn jpeg_declaring_more_blocks_than_its_file_holds_is_truncated() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = hostile::jpeg_grey(16384, 16384, &[0; 100]);
    let e = refused(dir.path(), "lying.jpg", &bytes);
    // a bit for each of its 2048 x 2048 blocks
    truncated_saying(
        &e,
        &format!(
            "the file has {} bytes, a 16384x16384 JPEG image needs at least 524288",
            bytes.len()
        ),
    );
}

#[test]
fn the_shortest_complete_jpeg_reads() {
    let dir = tempfile::tempdir().unwrap();
    // 2048 x 1024: 32768 blocks of two bits each
    let bytes = hostile::jpeg_grey(2048, 1024, &[0; 32768 / 4]);
    let path = write(dir.path(), "short.jpg", &bytes);
    let img = read_image(&path, LIMIT).unwrap();
    assert_eq!((img.width(), img.height()), (2048, 1024));
    let grey = srgb::lut8()[128];
    assert!(img
        .texels()
        .iter()
        .all(|&t| t == Vec4::new(grey, grey, grey, 1.0)));
}

#[test]
fn jpeg_far_longer_than_its_samples_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tail.jpg");
    write_image(
        &Image::new(8, 8, Vec4::ONE),
        &path,
        &WriteOptions::default(),
    )
    .unwrap();
    // 65 MiB of nothing after the image (a sparse file)
    let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    file.set_len(65 << 20).unwrap();
    let e = common::fails(read_image(&path, LIMIT), "tail.jpg");
    assert!(matches!(e, IoError::Corrupt { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("bytes, more than a 8x8 JPEG image takes (at most 67112960)"),
        "{e}"
    );
}

#[test]
fn jpeg_without_a_frame_header_is_corrupt() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = [0xff, 0xd8, 0xff, 0xda, 0, 2, 0, 0, 0xff, 0xd9];
    let e = refused(dir.path(), "noframe.jpg", &bytes);
    assert!(matches!(e, IoError::Corrupt { .. }), "{e}");
    assert!(e.to_string().contains("no frame header"), "{e}");
}

#[test]
fn files_that_are_not_images_are_refused_from_their_first_bytes() {
    let dir = tempfile::tempdir().unwrap();
    for (name, what) in [
        ("zeros.hdr", "not a Radiance HDR file"),
        ("zeros.png", "not a valid PNG file"),
        ("zeros.jpg", "no frame header"),
        ("zeros.exr", "not a valid EXR file"),
    ] {
        let e = refused(dir.path(), name, &[0; 4096]);
        assert!(e.to_string().contains(what), "{name}: {e}");
    }
}
