//! Writing a map as it is computed (write_env_rows): the very files write_env_with writes of
//! the whole map, the same refusals, all files or none.

mod common;

use mirrorball_core::{Orientation, Procedural, Projection, ResampleOptions, Resampler};
use mirrorball_io::{
    write_env_rows, write_env_with, writes_rows, ExrCompression, IoError, Layout, WriteOptions,
};
use std::path::Path;

fn sky() -> mirrorball_core::EnvMap {
    Procedural::Sky.render(Projection::LatLong, 32, 1, &Orientation::default())
}

/// A folder's files, by name, with their bytes.
type Files = Vec<(String, Vec<u8>)>;

fn files(dir: &Path) -> Files {
    common::dir_entries(dir)
        .into_iter()
        .map(|name| {
            let bytes = std::fs::read(dir.join(&name)).unwrap();
            (name, bytes)
        })
        .collect()
}

/// Both writers' files of `to` at `size` in `layout` with `opts`, the pattern `name`.
fn both(
    to: Projection,
    size: u32,
    layout: Layout,
    name: &str,
    opts: &WriteOptions,
) -> (Files, Files) {
    let src = sky();
    let turned = ResampleOptions {
        orientation: Orientation::from_yaw_pitch_roll(30.0, 10.0, 0.0),
        ..Default::default()
    };
    let r = Resampler::new(&src, to, size, &turned);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let pa = a.path().join(name);
    let pb = b.path().join(name);
    assert!(writes_rows(pa.to_str().unwrap(), layout, opts), "{name}");
    let whole = write_env_with(&r.map(&|_| {}), pa.to_str().unwrap(), layout, opts, &|_| {});
    let rows = write_env_rows(&r, to, pb.to_str().unwrap(), layout, opts, &|_| {});
    assert_eq!(whole.unwrap().len(), rows.unwrap().len());
    (files(a.path()), files(b.path()))
}

#[test]
fn files_are_those_of_the_whole_map() {
    for compression in [
        ExrCompression::Zip,
        ExrCompression::Zips,
        ExrCompression::None,
    ] {
        for half in [false, true] {
            let opts = WriteOptions {
                exr_compression: compression,
                exr_half: half,
                exposure: 0.5,
                ..Default::default()
            };
            let (whole, rows) = both(Projection::Cube, 24, Layout::Faces, "{face}.exr", &opts);
            assert_eq!(whole.len(), 6);
            assert_eq!(whole, rows, "{compression:?} half {half}");
            let vstrip = both(Projection::Cube, 8, Layout::VStrip, "strip.exr", &opts);
            assert_eq!(vstrip.0, vstrip.1, "{compression:?} half {half} vstrip");
        }
    }
    // a lat-long, and a sphere map, whose alpha is 0 outside its disc: written with alpha
    for (to, layout) in [
        (Projection::LatLong, Layout::LatLong),
        (Projection::Sphere, Layout::Sphere),
    ] {
        let (whole, rows) = both(to, 20, layout, "map.exr", &WriteOptions::default());
        assert_eq!(whole, rows, "{to}");
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("t.exr");
        std::fs::write(&p, &rows[0].1).unwrap();
        let img = mirrorball_io::read_image(&p, 1 << 20).unwrap();
        let translucent = img.texels().iter().any(|t| t.w == 0.0);
        assert_eq!(translucent, to == Projection::Sphere, "{to}");
    }
}

#[test]
fn values_over_the_limit_are_refused_and_nothing_is_written() {
    let src = sky();
    let r = Resampler::new(&src, Projection::Cube, 8, &ResampleOptions::default());
    let whole = r.map(&|_| {});
    let dir = tempfile::tempdir().unwrap();
    let half_over = WriteOptions {
        exr_half: true,
        exposure: 20.0,
        ..Default::default()
    };
    let path = dir.path().join("{face}.exr");
    let path = path.to_str().unwrap();
    let a = write_env_with(&whole, path, Layout::Faces, &half_over, &|_| {});
    let b = write_env_rows(
        &r,
        Projection::Cube,
        path,
        Layout::Faces,
        &half_over,
        &|_| {},
    );
    let count = |e: Result<_, IoError>| match e {
        Err(IoError::Unrepresentable { texels, path, .. }) => (texels, path),
        other => panic!("not refused: {other:?}"),
    };
    let (a, b) = (count(a), count(b));
    assert!(a.0 > 0);
    assert_eq!(a, b);
    assert!(common::dir_entries(dir.path()).is_empty());
    // allowed, it is written
    let allowed = WriteOptions {
        allow_non_finite: true,
        ..half_over
    };
    write_env_rows(&r, Projection::Cube, path, Layout::Faces, &allowed, &|_| {}).unwrap();
    assert_eq!(common::dir_entries(dir.path()).len(), 6);
}

#[test]
fn other_formats_and_layouts_are_refused_without_a_file() {
    let src = sky();
    let r = Resampler::new(&src, Projection::Cube, 8, &ResampleOptions::default());
    let dir = tempfile::tempdir().unwrap();
    let piz = WriteOptions {
        exr_compression: ExrCompression::Piz,
        ..Default::default()
    };
    let d = dir.path();
    let cases = [
        (d.join("{face}.png"), Layout::Faces, WriteOptions::default()),
        (d.join("{face}.exr"), Layout::Faces, piz),
        (d.join("cross.exr"), Layout::HCross, WriteOptions::default()),
        (d.join("faces.exr"), Layout::Faces, WriteOptions::default()),
        (
            d.join("{face}.exr"),
            Layout::VStrip,
            WriteOptions::default(),
        ),
    ];
    for (p, layout, opts) in cases {
        let p = p.to_str().unwrap();
        assert!(!writes_rows(p, layout, &opts), "{p}");
        let e = write_env_rows(&r, Projection::Cube, p, layout, &opts, &|_| {});
        assert!(e.is_err(), "{p}");
    }
    // a map of the wrong projection for the layout
    let e = write_env_rows(
        &r,
        Projection::Cube,
        d.join("ll.exr").to_str().unwrap(),
        Layout::LatLong,
        &WriteOptions::default(),
        &|_| {},
    );
    assert!(matches!(e, Err(IoError::Layout { .. })), "{e:?}");
    assert!(common::dir_entries(d).is_empty());
}

/// An 8 x 40 image (three ZIP blocks of 16 lines) of opaque grey, with `edit` applied.
fn blocks_image(edit: impl Fn(&mut mirrorball_core::Image)) -> mirrorball_core::Image {
    let mut img = mirrorball_core::Image::new(8, 40, glam::Vec4::new(0.5, 0.25, 2.0, 1.0));
    edit(&mut img);
    img
}

#[test]
fn alpha_found_in_the_last_block_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let img = blocks_image(|img| img.set(3, 39, glam::Vec4::new(1.0, 1.0, 1.0, 0.5)));
    let p = dir.path().join("late.exr");
    mirrorball_io::write_image(&img, &p, &WriteOptions::default()).unwrap();
    assert_eq!(mirrorball_io::read_image(&p, 1 << 20).unwrap(), img);
    // NaN alpha, allowed: kept, so alpha is written
    let nan = blocks_image(|img| img.set(0, 20, glam::Vec4::new(1.0, 1.0, 1.0, f32::NAN)));
    let allowed = WriteOptions {
        allow_non_finite: true,
        ..Default::default()
    };
    mirrorball_io::write_image(&nan, &p, &allowed).unwrap();
    let back = mirrorball_io::read_image(&p, 1 << 20).unwrap();
    assert!(back.get(0, 20).w.is_nan());
    assert_eq!(back.get(1, 20), nan.get(1, 20));
}

#[test]
fn a_value_over_the_limit_is_counted_whichever_coding_meets_it() {
    let dir = tempfile::tempdir().unwrap();
    let half = WriteOptions {
        exr_half: true,
        ..Default::default()
    };
    let bright = glam::Vec4::new(1.0e6, 1.0, 1.0, 1.0);
    // alpha in the first block stops the coding without alpha; the value over the limit in
    // the last block is found by the coding with alpha
    let cases = [
        blocks_image(|img| {
            img.set(0, 0, glam::Vec4::new(1.0, 1.0, 1.0, 0.5));
            img.set(7, 39, bright);
            img.set(6, 39, bright);
        }),
        blocks_image(|img| {
            img.set(7, 39, bright);
            img.set(2, 2, bright);
        }),
    ];
    for img in cases {
        let p = dir.path().join("over.exr");
        let e = mirrorball_io::write_image(&img, &p, &half);
        assert!(
            matches!(e, Err(IoError::Unrepresentable { texels: 2, .. })),
            "{e:?}"
        );
        assert!(common::dir_entries(dir.path()).is_empty());
    }
}
