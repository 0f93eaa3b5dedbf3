//! OpenEXR files: round trips, compressions, tiles, grey, and malformed files.

mod common;

use glam::Vec4;
use half::f16;
use mirrorball_core::Image;
use mirrorball_io::{read_image, write_image, ExrCompression, IoError, WriteOptions};
use std::path::{Path, PathBuf};

const LIMIT: u64 = 1 << 28;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// Random values of every magnitude, negative ones too, and random alpha.
fn exr_image(w: u32, h: u32, seed: u64) -> Image {
    let mut rng = common::Rng::new(seed);
    let data = (0..w * h)
        .map(|_| {
            let mut v = [0.0f32; 4];
            for c in &mut v[..3] {
                let sign = if rng.unit() < 0.2 { -1.0 } else { 1.0 };
                *c = sign * rng.log_uniform(-20.0, 15.0);
            }
            v[3] = rng.unit();
            Vec4::from_array(v)
        })
        .collect();
    Image::from_texels(w, h, data).unwrap()
}

fn opts(compression: ExrCompression, half: bool) -> WriteOptions {
    WriteOptions {
        exr_compression: compression,
        exr_half: half,
        ..WriteOptions::default()
    }
}

#[test]
fn float_round_trip_is_exact_for_lossless_compressions() {
    let dir = tempfile::tempdir().unwrap();
    let img = exr_image(37, 21, 1);
    for c in ExrCompression::ALL.into_iter().filter(|c| c.is_lossless()) {
        let path = dir.path().join(format!("f_{c}.exr"));
        write_image(&img, &path, &opts(c, false)).unwrap();
        let back = read_image(&path, LIMIT).unwrap();
        assert_eq!(back, img, "compression {c}");
    }
}

#[test]
fn pxr24_keeps_24_bits() {
    let dir = tempfile::tempdir().unwrap();
    let img = exr_image(37, 21, 2);
    let path = dir.path().join("p.exr");
    write_image(&img, &path, &opts(ExrCompression::Pxr24, false)).unwrap();
    let back = read_image(&path, LIMIT).unwrap();
    for (a, b) in img.texels().iter().zip(back.texels()) {
        for c in 0..4 {
            assert!(
                (a[c] - b[c]).abs() <= a[c].abs() * 2f32.powi(-15),
                "{a} vs {b}"
            );
        }
    }
}

#[test]
fn half_round_trip_within_half_precision() {
    let dir = tempfile::tempdir().unwrap();
    let img = exr_image(29, 17, 3);
    for c in ExrCompression::ALL
        .into_iter()
        .filter(|c| c.is_lossless_for_half())
    {
        let path = dir.path().join(format!("h_{c}.exr"));
        write_image(&img, &path, &opts(c, true)).unwrap();
        let back = read_image(&path, LIMIT).unwrap();
        for (k, (a, b)) in img.texels().iter().zip(back.texels()).enumerate() {
            for ch in 0..4 {
                let want = f16::from_f32(a[ch]).to_f32();
                assert_eq!(b[ch], want, "{c}: texel {k} channel {ch}: {a} vs {b}");
                // and half is within 2^-11 relative of the original (normal range)
                if a[ch].abs() > 1e-4 {
                    assert!((a[ch] - b[ch]).abs() <= a[ch].abs() * 2f32.powi(-11));
                }
            }
        }
    }
}

#[test]
fn exposure_scales_colour_not_alpha() {
    let dir = tempfile::tempdir().unwrap();
    let img = Image::new(4, 2, Vec4::new(1.0, -2.0, 0.25, 0.5));
    let path = dir.path().join("e.exr");
    let o = WriteOptions {
        exposure: -1.0,
        ..WriteOptions::default()
    };
    write_image(&img, &path, &o).unwrap();
    let back = read_image(&path, LIMIT).unwrap();
    assert_eq!(back.get(3, 1), Vec4::new(0.5, -1.0, 0.125, 0.5));
}

#[test]
fn reads_files_written_by_openimageio() {
    let reference = read_image(&data("ref_float.exr"), LIMIT).unwrap();
    assert_eq!((reference.width(), reference.height()), (16, 8));
    // the pattern's corner colours (texel centres are inside, so compare loosely)
    assert!(
        (reference.get(15, 0).x - 100.0).abs() < 15.0,
        "{}",
        reference.get(15, 0)
    );
    assert_eq!(reference.get(0, 0).w, 1.0);

    let tiled = read_image(&data("tiled.exr"), LIMIT).unwrap();
    for (a, b) in reference.texels().iter().zip(tiled.texels()) {
        assert_eq!(a.truncate(), b.truncate());
        assert_eq!(b.w, 0.5);
    }

    // B44 is lossy: compare with OpenImageIO's own decoding of the same file
    let b44 = read_image(&data("b44.exr"), LIMIT).unwrap();
    let oiio = read_image(&data("b44_decoded_by_oiio.exr"), LIMIT).unwrap();
    assert_eq!(b44, oiio);

    let grey = read_image(&data("grey_y.exr"), LIMIT).unwrap();
    for (a, b) in reference.texels().iter().zip(grey.texels()) {
        let y = f16::from_f32(a.x).to_f32();
        assert_eq!(*b, Vec4::new(y, y, y, 1.0));
    }
}

#[test]
fn dwa_reads_as_openexr_decodes_it() {
    // DWAA and DWAB are lossy: compare with OpenImageIO's (OpenEXR's) decoding of the same
    // files; the decoders' arithmetic may differ in a sample's last bits
    for name in ["dwaa", "dwab"] {
        let ours = read_image(&data(&format!("{name}.exr")), LIMIT).unwrap();
        let oiio = read_image(&data(&format!("{name}_decoded_by_oiio.exr")), LIMIT).unwrap();
        assert_eq!((ours.width(), ours.height()), (oiio.width(), oiio.height()));
        for (a, b) in ours.texels().iter().zip(oiio.texels()) {
            for c in 0..4 {
                assert!(
                    (a[c] - b[c]).abs() <= 3e-3 * b[c].abs().max(1e-3),
                    "{name}: {a} {b}"
                );
            }
        }
    }
}

#[test]
fn size_limit_is_checked_from_the_header() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exr");
    write_image(&exr_image(20, 10, 4), &path, &WriteOptions::default()).unwrap();
    let e = common::fails(read_image(&path, 199), &path.display().to_string());
    assert!(
        matches!(
            e,
            IoError::TooLarge {
                width: 20,
                height: 10,
                limit: 199,
                ..
            }
        ),
        "{e}"
    );
    assert!(read_image(&path, 200).is_ok());
}

#[test]
fn truncated_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    for c in [ExrCompression::None, ExrCompression::Zip] {
        let path = dir.path().join(format!("t_{c}.exr"));
        write_image(&exr_image(64, 64, 5), &path, &opts(c, false)).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        for cut in [bytes.len() / 2, bytes.len() - 10, 40] {
            std::fs::write(&path, &bytes[..cut]).unwrap();
            let e = common::fails(read_image(&path, LIMIT), &path.display().to_string());
            let msg = e.to_string();
            assert!(
                matches!(e, IoError::Truncated { .. }),
                "cut at {cut}: {msg}"
            );
            assert!(msg.starts_with(&path.display().to_string()), "{msg}");
            assert!(msg.contains(": truncated: "), "{msg}");
            assert!(e.is_bad_input());
        }
    }
}

#[test]
fn magic_and_garbage_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("garbage.exr");
    let mut rng = common::Rng::new(11);
    for _ in 0..20 {
        let mut bytes = vec![0x76, 0x2f, 0x31, 0x01];
        bytes.extend((0..1000).map(|_| rng.next_u64() as u8));
        std::fs::write(&path, &bytes).unwrap();
        let e = common::fails(read_image(&path, LIMIT), &path.display().to_string());
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        );
        assert!(e.is_bad_input());
    }
}

#[test]
fn corrupted_pixel_data_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("ok.exr");
    let path = dir.path().join("bad.exr");
    let mut rng = common::Rng::new(12);
    for c in [
        ExrCompression::Zip,
        ExrCompression::Piz,
        ExrCompression::Rle,
    ] {
        write_image(&exr_image(32, 32, 6), &src, &opts(c, true)).unwrap();
        let good = std::fs::read(&src).unwrap();
        for _ in 0..10 {
            let mut bytes = good.clone();
            // keep the header, scramble bytes after it
            let from = bytes.len() / 3;
            for _ in 0..20 {
                let k = from + (rng.next_u64() as usize) % (bytes.len() - from);
                bytes[k] = rng.next_u64() as u8;
            }
            std::fs::write(&path, &bytes).unwrap();
            if let Err(e) = read_image(&path, LIMIT) {
                assert!(
                    e.to_string().starts_with(&path.display().to_string()),
                    "{e}"
                );
            }
        }
    }
}
