//! PNG and JPEG files: sRGB exactness, 8 and 16 bits, alpha, tone maps, limits.

mod common;

use glam::Vec4;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageDecoder, ImageEncoder};
use mirrorball_core::srgb;
use mirrorball_core::Image;
use mirrorball_io::{read_image, write_image, IoError, Tonemap, WriteOptions};
use std::path::Path;

const LIMIT: u64 = 1 << 28;

/// The raw bytes and colour type of a PNG as the `image` crate decodes it.
fn raw_png(path: &Path) -> (Vec<u8>, image::ColorType) {
    let f = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let d = image::codecs::png::PngDecoder::new(f).unwrap();
    let ct = d.color_type();
    let mut buf = vec![0; d.total_bytes() as usize];
    d.read_image(&mut buf).unwrap();
    (buf, ct)
}

fn write_raw_png(path: &Path, bytes: &[u8], w: u32, h: u32, ct: ExtendedColorType) {
    let f = std::fs::File::create(path).unwrap();
    PngEncoder::new(f).write_image(bytes, w, h, ct).unwrap();
}

/// Round trip within half a code value in sRGB space (colour) or linear (alpha).
fn check_round_trip(sixteen: bool) {
    let dir = tempfile::tempdir().unwrap();
    let img = common::ldr_image(33, 17, if sixteen { 16 } else { 8 });
    let path = dir.path().join("r.png");
    let opts = WriteOptions {
        png_16bit: sixteen,
        ..WriteOptions::default()
    };
    write_image(&img, &path, &opts).unwrap();
    let back = read_image(&path, LIMIT).unwrap();
    let scale = if sixteen { 65535.0 } else { 255.0 };
    let mut worst = 0.0f64;
    for (a, b) in img.texels().iter().zip(back.texels()) {
        for c in 0..3 {
            let err = (srgb::encode(a[c] as f64) - srgb::encode(b[c] as f64)).abs() * scale;
            worst = worst.max(err);
        }
        worst = worst.max(((a.w - b.w) as f64).abs() * scale);
    }
    assert!(worst <= 0.5 + 1e-3, "worst error {worst} code values");
    assert!(worst > 0.1, "random values cannot all be exact ({worst})");
}

#[test]
fn png8_round_trip_within_half_a_code() {
    check_round_trip(false);
}

#[test]
fn png16_round_trip_within_half_a_code() {
    check_round_trip(true);
}

#[test]
fn srgb_known_values_through_files() {
    let dir = tempfile::tempdir().unwrap();
    // code 128 decodes to the exact curve's value, not gamma 2.2's (0.2195)
    let path = dir.path().join("g.png");
    write_raw_png(&path, &[128, 0, 255, 10], 4, 1, ExtendedColorType::L8);
    let img = read_image(&path, LIMIT).unwrap();
    assert!((img.get(0, 0).x as f64 - 0.21586050011389926).abs() < 1e-7);
    assert_eq!(
        img.get(0, 0),
        Vec4::new(img.get(0, 0).x, img.get(0, 0).x, img.get(0, 0).x, 1.0)
    );
    assert_eq!(img.get(1, 0).x, 0.0);
    assert_eq!(img.get(2, 0).x, 1.0);
    assert!((img.get(3, 0).x as f64 - 10.0 / 255.0 / 12.92).abs() < 1e-9);
    // linear 0.5 encodes to 188
    let out = dir.path().join("half.png");
    write_image(
        &Image::new(2, 2, Vec4::new(0.5, 0.0, 1.0, 1.0)),
        &out,
        &WriteOptions::default(),
    )
    .unwrap();
    let (bytes, ct) = raw_png(&out);
    assert_eq!(ct, image::ColorType::Rgb8, "opaque images drop alpha");
    assert_eq!(&bytes[..3], &[188, 0, 255]);
}

#[test]
fn grey_alpha_16_bit_reads_alpha_linearly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ga.png");
    let samples: [u16; 4] = [32768, 32768, 65535, 0];
    let bytes: Vec<u8> = samples.iter().flat_map(|v| v.to_ne_bytes()).collect();
    write_raw_png(&path, &bytes, 2, 1, ExtendedColorType::La16);
    let img = read_image(&path, LIMIT).unwrap();
    let g = srgb::decode(32768.0 / 65535.0) as f32;
    assert!((img.get(0, 0).x - g).abs() < 1e-7, "{}", img.get(0, 0));
    assert!((img.get(0, 0).w - 32768.0 / 65535.0).abs() < 1e-7);
    assert_eq!(img.get(1, 0), Vec4::new(1.0, 1.0, 1.0, 0.0));
}

#[test]
fn alpha_is_kept_and_written_linearly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.png");
    let img = Image::new(3, 1, Vec4::new(0.5, 0.5, 0.5, 0.5));
    write_image(&img, &path, &WriteOptions::default()).unwrap();
    let (bytes, ct) = raw_png(&path);
    assert_eq!(ct, image::ColorType::Rgba8);
    assert_eq!(&bytes[..4], &[188, 188, 188, 128]);
}

#[test]
fn exposure_and_tone_maps_in_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.png");
    let img = Image::from_texels(
        4,
        1,
        vec![
            Vec4::new(1.0, 3.0, 0.25, 1.0),
            Vec4::new(f32::NAN, -1.0, 100.0, 1.0),
            Vec4::splat(1.0),
            Vec4::splat(1.0),
        ],
    )
    .unwrap();
    let code = |l: f32| srgb::encode8(l);
    // Reinhard: 1 -> 1/2, 3 -> 3/4, 0.25 -> 0.2
    let o = WriteOptions {
        tonemap: Tonemap::Reinhard,
        ..WriteOptions::default()
    };
    write_image(&img, &path, &o).unwrap();
    let (b, _) = raw_png(&path);
    assert_eq!(
        &b[..6],
        &[code(0.5), code(0.75), code(0.2), 0, 0, code(100.0 / 101.0)]
    );
    // exposure -1 first, then ACES
    let o = WriteOptions {
        exposure: -1.0,
        tonemap: Tonemap::Aces,
        ..WriteOptions::default()
    };
    write_image(&img, &path, &o).unwrap();
    let (b, _) = raw_png(&path);
    assert_eq!(b[0], code(Tonemap::Aces.apply(0.5)));
    assert_eq!(b[1], code(Tonemap::Aces.apply(1.5)));
    // no tone map clamps
    let o = WriteOptions {
        exposure: 1.0,
        ..WriteOptions::default()
    };
    write_image(&img, &path, &o).unwrap();
    let (b, _) = raw_png(&path);
    assert_eq!(&b[..3], &[255, 255, 188]);
}

#[test]
fn jpeg_drops_alpha_and_stays_close() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("j.jpg");
    let img = Image::new(16, 16, Vec4::new(0.2, 0.5, 0.8, 0.3));
    write_image(&img, &path, &WriteOptions::default()).unwrap();
    let back = read_image(&path, LIMIT).unwrap();
    for t in back.texels() {
        assert_eq!(t.w, 1.0);
        for c in 0..3 {
            let err = (srgb::encode(t[c] as f64) - srgb::encode(img.get(0, 0)[c] as f64)).abs();
            assert!(err * 255.0 <= 3.0, "{t}");
        }
    }
}

#[test]
fn declared_size_over_the_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["s.png", "s.jpg"] {
        let path = dir.path().join(name);
        write_image(
            &Image::new(20, 10, Vec4::ONE),
            &path,
            &WriteOptions::default(),
        )
        .unwrap();
        let Err(e) = read_image(&path, 199) else {
            panic!("{name} read over the limit");
        };
        assert!(
            matches!(
                e,
                IoError::TooLarge {
                    width: 20,
                    height: 10,
                    ..
                }
            ),
            "{e}"
        );
        assert!(read_image(&path, 200).is_ok());
    }
}

#[test]
fn truncated_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["t.png", "t.jpg"] {
        let path = dir.path().join(name);
        write_image(
            &common::ldr_image(64, 64, 3),
            &path,
            &WriteOptions::default(),
        )
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        // a JPEG without its end-of-image marker counts as cut short; a PNG missing only its
        // IEND chunk still holds all its pixels
        let near_end = if name.ends_with(".jpg") { 2 } else { 24 };
        for cut in [bytes.len() / 2, bytes.len() - near_end, 100] {
            std::fs::write(&path, &bytes[..cut]).unwrap();
            let Err(e) = read_image(&path, LIMIT) else {
                panic!("{name} cut at {cut} of {} read without error", bytes.len());
            };
            assert!(matches!(e, IoError::Truncated { .. }), "{e}");
            assert!(e.to_string().starts_with(&path.display().to_string()));
        }
    }
}
