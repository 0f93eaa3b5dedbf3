//! Radiance HDR files: round trips, run-length and flat scanlines, truncation and limits.

mod common;

use glam::Vec4;
use mirrorball_core::Image;
use mirrorball_io::{read_image, write_image, IoError, WriteOptions};
use std::path::Path;

const LIMIT: u64 = 1 << 28;

fn write_read(img: &Image, dir: &Path, name: &str, opts: &WriteOptions) -> Image {
    let path = dir.join(name);
    write_image(img, &path, opts).unwrap();
    read_image(&path, LIMIT).unwrap()
}

/// Every channel within half an RGBE step of the original: 1/256 of the largest channel
/// (1/255 where rounding carried into the exponent).
fn assert_rgbe_close(a: &Image, b: &Image) {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    for (k, (x, y)) in a.texels().iter().zip(b.texels()).enumerate() {
        let m = x.x.max(x.y).max(x.z);
        for c in 0..3 {
            let err = (x[c] - y[c]).abs();
            assert!(
                err <= m / 255.0,
                "texel {k} channel {c}: wrote {} read {} (largest {m}, error {err})",
                x[c],
                y[c]
            );
        }
        assert_eq!(y.w, 1.0, "texel {k}: alpha");
    }
}

#[test]
fn round_trip_within_rgbe_precision() {
    let dir = tempfile::tempdir().unwrap();
    // 7 and 32768 are written flat, the others run-length coded
    for (w, h) in [(7, 5), (8, 3), (37, 11), (300, 4), (32768, 1)] {
        let img = common::hdr_image(w, h, w as u64);
        let back = write_read(
            &img,
            dir.path(),
            &format!("r{w}.hdr"),
            &WriteOptions::default(),
        );
        assert_rgbe_close(&img, &back);
    }
}

#[test]
fn relative_error_is_at_most_1_in_128_of_each_largest_channel() {
    let dir = tempfile::tempdir().unwrap();
    let img = common::hdr_image(64, 32, 99);
    let back = write_read(&img, dir.path(), "p.hdr", &WriteOptions::default());
    let mut worst = 0.0f32;
    for (x, y) in img.texels().iter().zip(back.texels()) {
        let m = x.x.max(x.y).max(x.z);
        let err = (*x - *y).truncate().abs().max_element() / m;
        worst = worst.max(err);
    }
    assert!(worst <= 1.0 / 128.0, "worst relative error {worst}");
    assert!(worst > 0.0, "random values should not all be exact");
}

#[test]
fn flat_areas_compress_and_survive() {
    let dir = tempfile::tempdir().unwrap();
    let img = Image::from_fn(256, 16, |i, _| {
        if i < 128 {
            Vec4::new(1.0, 0.5, 0.25, 1.0)
        } else {
            Vec4::new(1000.0, 0.0, 8.0, 1.0)
        }
    });
    let path = dir.path().join("flat.hdr");
    write_image(&img, &path, &WriteOptions::default()).unwrap();
    let size = std::fs::metadata(&path).unwrap().len();
    assert!(
        size < 256 * 16,
        "run-length coding should shrink a flat image: {size} bytes"
    );
    let back = read_image(&path, LIMIT).unwrap();
    // both colours have at most eight significant bits: exact
    assert_eq!(back.get(0, 0), img.get(0, 0));
    assert_eq!(back.get(200, 15), img.get(200, 15));
}

#[test]
fn exposure_scales_and_negatives_become_zero() {
    let dir = tempfile::tempdir().unwrap();
    let img = Image::from_texels(
        8,
        1,
        vec![
            Vec4::new(1.0, 2.0, 0.5, 1.0),
            Vec4::new(-1.0, 4.0, 0.0, 0.3),
            Vec4::ZERO,
            Vec4::new(1e-40, 0.0, 0.0, 1.0),
            Vec4::splat(1.0),
            Vec4::splat(1.0),
            Vec4::splat(1.0),
            Vec4::splat(1.0),
        ],
    )
    .unwrap();
    let opts = WriteOptions {
        exposure: 1.0,
        ..WriteOptions::default()
    };
    let back = write_read(&img, dir.path(), "e.hdr", &opts);
    assert_eq!(back.get(0, 0), Vec4::new(2.0, 4.0, 1.0, 1.0));
    assert_eq!(back.get(1, 0), Vec4::new(0.0, 8.0, 0.0, 1.0));
    assert_eq!(back.get(2, 0), Vec4::new(0.0, 0.0, 0.0, 1.0));
    assert_eq!(back.get(3, 0), Vec4::new(0.0, 0.0, 0.0, 1.0));
}

#[test]
fn truncated_file_names_path_and_scanline() {
    let dir = tempfile::tempdir().unwrap();
    for (w, name) in [(64, "rle.hdr"), (5, "flat.hdr")] {
        let img = common::hdr_image(w, 32, 7);
        let path = dir.path().join(name);
        write_image(&img, &path, &WriteOptions::default()).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let e = common::fails(read_image(&path, LIMIT), &path.display().to_string());
        let msg = e.to_string();
        assert!(matches!(e, IoError::Truncated { .. }), "{msg}");
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        assert!(msg.contains("truncated: scanline "), "{msg}");
        assert!(msg.contains(" of 32 ends early"), "{msg}");
        assert!(e.is_bad_input());
    }
}

#[test]
fn huge_declared_size_is_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.hdr");
    std::fs::write(
        &path,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 100000\n\x02\x02",
    )
    .unwrap();
    let e = common::fails(read_image(&path, LIMIT), &path.display().to_string());
    assert!(
        matches!(
            e,
            IoError::TooLarge {
                width: 100000,
                height: 100000,
                limit: LIMIT,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}: declares 100000x100000 texels (1e10), over the limit of 268435456",
            path.display()
        )
    );
    // a lower limit applies to small files too
    let img = common::hdr_image(16, 16, 1);
    let small = dir.path().join("small.hdr");
    write_image(&img, &small, &WriteOptions::default()).unwrap();
    assert!(matches!(
        read_image(&small, 255),
        Err(IoError::TooLarge { .. })
    ));
    assert!(read_image(&small, 256).is_ok());
}

#[test]
fn garbage_scanlines_give_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = common::Rng::new(5);
    for trial in 0..50 {
        let mut bytes = b"#?RADIANCE\n\n-Y 16 +X 16\n".to_vec();
        let n = (rng.next_u64() % 2000) as usize;
        bytes.extend((0..n).map(|_| rng.next_u64() as u8));
        if trial % 2 == 0 && bytes.len() > 30 {
            // make some scanlines look run-length coded
            let at = bytes.len() - n;
            bytes[at..at + 4].copy_from_slice(&[2, 2, 0, 16]);
        }
        let path = dir.path().join("g.hdr");
        std::fs::write(&path, &bytes).unwrap();
        if let Err(e) = read_image(&path, LIMIT) {
            assert!(
                e.to_string().starts_with(&path.display().to_string()),
                "{e}"
            );
        }
    }
}

#[test]
fn reads_by_content_whatever_the_name() {
    let dir = tempfile::tempdir().unwrap();
    let img = common::hdr_image(16, 8, 3);
    let path = dir.path().join("a.hdr");
    write_image(&img, &path, &WriteOptions::default()).unwrap();
    let renamed = dir.path().join("misnamed.png");
    std::fs::rename(&path, &renamed).unwrap();
    assert_rgbe_close(&img, &read_image(&renamed, LIMIT).unwrap());
}

#[test]
fn reads_files_written_by_openimageio() {
    // the same pattern as float EXR (exact) and as HDR, both written by oiiotool
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let reference = read_image(&data.join("ref_float.exr"), LIMIT).unwrap();
    let hdr = read_image(&data.join("oiio.hdr"), LIMIT).unwrap();
    let trunc = |x: &Image| {
        Image::from_fn(x.width(), x.height(), |i, j| {
            x.get(i, j).truncate().extend(1.0)
        })
    };
    // OpenImageIO truncates when encoding, so allow a whole step
    for (k, (x, y)) in trunc(&reference)
        .texels()
        .iter()
        .zip(hdr.texels())
        .enumerate()
    {
        let m = x.x.max(x.y).max(x.z);
        for c in 0..3 {
            assert!((x[c] - y[c]).abs() <= m / 127.0, "texel {k}: {x} vs {y}");
        }
    }
}
