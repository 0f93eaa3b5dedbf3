//! Reading and writing a 2048 x 1024 lat-long map in every format (files in a temporary
//! directory, so the page cache serves reads).

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec4;
use mirrorball_core::{Image, Orientation, Procedural, Projection};
use mirrorball_io::{read_image, write_image, ExrCompression, WriteOptions};

fn bench(c: &mut Criterion) {
    let img = Procedural::Sky
        .render(Projection::LatLong, 1024, 1, &Orientation::default())
        .into_base();
    // photographic content barely run-length codes: hash noise over four decades
    let noise = Image::from_fn(2048, 1024, |i, j| {
        let h = |k: u32| {
            let mut x = (j * 2048 + i).wrapping_mul(0x9e37_79b9) ^ k.wrapping_mul(0x85eb_ca6b);
            x ^= x >> 15;
            x = x.wrapping_mul(0x2c1b_3c6d);
            x ^= x >> 12;
            10f32.powf((x >> 8) as f32 / (1u32 << 24) as f32 * 4.0 - 2.0)
        };
        Vec4::new(h(1), h(2), h(3), 1.0)
    });
    let dir = tempfile::tempdir().unwrap();
    let noisy = dir.path().join("noise.hdr");
    write_image(&noise, &noisy, &WriteOptions::default()).unwrap();
    let cases = [
        ("hdr", "sky.hdr", WriteOptions::default()),
        (
            "exr float none",
            "sky_none.exr",
            WriteOptions {
                exr_compression: ExrCompression::None,
                ..WriteOptions::default()
            },
        ),
        ("exr float zip", "sky_zip.exr", WriteOptions::default()),
        (
            "exr half zip",
            "sky_half.exr",
            WriteOptions {
                exr_half: true,
                ..WriteOptions::default()
            },
        ),
        (
            "exr half piz",
            "sky_piz.exr",
            WriteOptions {
                exr_half: true,
                exr_compression: ExrCompression::Piz,
                ..WriteOptions::default()
            },
        ),
        ("png 8-bit", "sky.png", WriteOptions::default()),
        (
            "png 16-bit",
            "sky16.png",
            WriteOptions {
                png_16bit: true,
                ..WriteOptions::default()
            },
        ),
        ("jpeg", "sky.jpg", WriteOptions::default()),
    ];
    let mut g = c.benchmark_group("files 2048x1024");
    g.sample_size(10);
    for (label, name, opts) in &cases {
        let path = dir.path().join(name);
        // the file exists for the read benchmark even when only reads are selected
        write_image(&img, &path, opts).unwrap();
        g.bench_function(format!("write {label}"), |b| {
            b.iter(|| write_image(&img, &path, opts).unwrap())
        });
        g.bench_function(format!("read {label}"), |b| {
            b.iter(|| read_image(&path, 1 << 28).unwrap())
        });
    }
    g.bench_function("write hdr (noise)", |b| {
        b.iter(|| write_image(&noise, &noisy, &WriteOptions::default()).unwrap())
    });
    g.bench_function("read hdr (noise)", |b| {
        b.iter(|| read_image(&noisy, 1 << 28).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
