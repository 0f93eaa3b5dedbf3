//! Cube layouts, layout detection and environment map files.

mod common;

use glam::{DVec3, Vec4};
use mirrorball_core::cube::face_st_to_dir;
use mirrorball_core::{EnvMap, Image, Projection};
use mirrorball_io::{
    detect_layout, env_to_image, image_to_env, read_env, write_env, IoError, Layout, LayoutError,
    ReadOptions, WriteOptions,
};

const CUBES: [Layout; 5] = [
    Layout::Faces,
    Layout::HCross,
    Layout::VCross,
    Layout::HStrip,
    Layout::VStrip,
];

/// A cube map whose every texel is different: (face, i, j, 1).
fn numbered_cube(n: u32) -> EnvMap {
    let faces: [Image; 6] = std::array::from_fn(|k| {
        Image::from_fn(n, n, |i, j| Vec4::new(k as f32, i as f32, j as f32, 1.0))
    });
    EnvMap::from_faces(&faces).unwrap()
}

/// A cube map whose texels hold the unit direction of their centres.
fn direction_cube(n: u32) -> EnvMap {
    let faces: [Image; 6] = std::array::from_fn(|k| {
        Image::from_fn(n, n, |i, j| {
            let d = face_st_to_dir(
                k as u8,
                (i as f64 + 0.5) / n as f64,
                (j as f64 + 0.5) / n as f64,
            );
            Vec4::new(d.x as f32, d.y as f32, d.z as f32, 1.0)
        })
    });
    EnvMap::from_faces(&faces).unwrap()
}

#[test]
fn every_cube_layout_round_trips_exactly() {
    let map = numbered_cube(5);
    for layout in CUBES {
        let img = env_to_image(&map, layout);
        let expected = match layout {
            Layout::HCross => (20, 15),
            Layout::VCross => (15, 20),
            Layout::HStrip => (30, 5),
            _ => (5, 30),
        };
        assert_eq!((img.width(), img.height()), expected, "{layout}");
        assert!(detect_layout(img.width(), img.height()).unwrap().is_cube());
        let back = image_to_env(img, layout).unwrap();
        assert_eq!(back, map, "{layout}");
    }
}

#[test]
fn crosses_place_faces_as_the_conventions_say() {
    let n = 4;
    let map = numbered_cube(n);
    let h = env_to_image(&map, Layout::HCross);
    // row 0: . +Y . . ; row 1: -X +Z +X -Z ; row 2: . -Y . .
    for (face, ci, cj) in [
        (2, 1, 0),
        (1, 0, 1),
        (4, 1, 1),
        (0, 2, 1),
        (5, 3, 1),
        (3, 1, 2),
    ] {
        assert_eq!(
            h.get(ci * n + 1, cj * n + 2),
            Vec4::new(face as f32, 1.0, 2.0, 1.0)
        );
    }
    let v = env_to_image(&map, Layout::VCross);
    for (face, ci, cj) in [(2, 1, 0), (1, 0, 1), (4, 1, 1), (0, 2, 1), (3, 1, 2)] {
        assert_eq!(
            v.get(ci * n + 1, cj * n + 2),
            Vec4::new(face as f32, 1.0, 2.0, 1.0)
        );
    }
    // -Z sits in row 3, turned by 180 degrees: its texel (0, 0) is the cell's bottom right
    assert_eq!(v.get(2 * n - 1, 4 * n - 1), Vec4::new(5.0, 0.0, 0.0, 1.0));
    assert_eq!(v.get(n, 3 * n), Vec4::new(5.0, 3.0, 3.0, 1.0));
    let s = env_to_image(&map, Layout::HStrip);
    for face in 0..6 {
        assert_eq!(
            s.get(face * n + 3, 1),
            Vec4::new(face as f32, 3.0, 1.0, 1.0)
        );
    }
}

#[test]
fn empty_cross_cells_are_black_and_transparent() {
    let n = 3;
    let map = numbered_cube(n);
    for (layout, empty) in [
        (
            Layout::HCross,
            vec![(0, 0), (2, 0), (3, 0), (0, 2), (2, 2), (3, 2)],
        ),
        (
            Layout::VCross,
            vec![(0, 0), (2, 0), (0, 2), (2, 2), (0, 3), (2, 3)],
        ),
    ] {
        let img = env_to_image(&map, layout);
        for (ci, cj) in empty {
            for j in 0..n {
                for i in 0..n {
                    assert_eq!(img.get(ci * n + i, cj * n + j), Vec4::ZERO, "{layout}");
                }
            }
        }
        let opaque = img.texels().iter().filter(|t| t.w == 1.0).count();
        assert_eq!(opaque, 6 * (n * n) as usize);
    }
}

#[test]
fn texels_that_touch_in_a_cross_touch_on_the_sphere() {
    let n = 8;
    let map = direction_cube(n);
    // neighbouring texel centres are at most about 1.5 texels of the face centre apart
    let limit = 1.5 * (std::f64::consts::FRAC_PI_2 / n as f64);
    for layout in [Layout::HCross, Layout::VCross] {
        let img = env_to_image(&map, layout);
        let dir = |i: u32, j: u32| {
            let t = img.get(i, j);
            (t.w == 1.0).then(|| DVec3::new(t.x as f64, t.y as f64, t.z as f64))
        };
        let mut pairs = 0;
        for j in 0..img.height() {
            for i in 0..img.width() {
                for (di, dj) in [(1, 0), (0, 1)] {
                    if i + di >= img.width() || j + dj >= img.height() {
                        continue;
                    }
                    if let (Some(a), Some(b)) = (dir(i, j), dir(i + di, j + dj)) {
                        let angle = a.angle_between(b);
                        assert!(angle < limit, "{layout}: seam jump at ({i}, {j}): {angle}");
                        pairs += 1;
                    }
                }
            }
        }
        // every face's inner pairs plus the five seams inside the cross
        let inner = 6 * 2 * n * (n - 1);
        assert_eq!(pairs, inner + 5 * n, "{layout}");
    }
}

#[test]
fn wrong_shapes_are_refused_with_the_layout_rule() {
    let e = image_to_env(Image::new(1000, 700, Vec4::ONE), Layout::HCross).unwrap_err();
    assert_eq!(
        e.to_string(),
        "a horizontal cross must be 4:3 with a face size N (4N x 3N), got 1000x700"
    );
    // 4:3 in aspect but no whole face size
    assert!(image_to_env(Image::new(4, 3, Vec4::ONE), Layout::HCross).is_ok());
    assert!(image_to_env(Image::new(1002, 751, Vec4::ONE), Layout::HCross).is_err());
    for (layout, w, h) in [
        (Layout::VCross, 300, 300),
        (Layout::HStrip, 60, 11),
        (Layout::VStrip, 10, 61),
        (Layout::Faces, 10, 10),
        (Layout::LatLong, 100, 100),
        (Layout::Sphere, 100, 50),
        (Layout::Octahedral, 0, 0),
    ] {
        let e = image_to_env(Image::new(w, h, Vec4::ONE), layout).unwrap_err();
        assert!(
            matches!(e, LayoutError::Shape { width, height, .. } if width == w && height == h),
            "{layout}: {e}"
        );
        assert!(e.to_string().ends_with(&format!("got {w}x{h}")), "{e}");
    }
}

#[test]
fn non_cube_layouts_keep_the_image() {
    let img = common::hdr_image(8, 4, 1);
    let map = image_to_env(img.clone(), Layout::LatLong).unwrap();
    assert_eq!(map.projection(), Projection::LatLong);
    assert_eq!(env_to_image(&map, Layout::LatLong), img);
    let sq = common::hdr_image(6, 6, 2);
    for layout in [Layout::Sphere, Layout::Angular, Layout::Octahedral] {
        let map = image_to_env(sq.clone(), layout).unwrap();
        assert_eq!(map.projection(), layout.projection());
    }
}

#[test]
fn layout_detection_table() {
    let table = [
        ((2048, 1024), Some(Layout::LatLong)),
        ((2, 1), Some(Layout::LatLong)),
        ((400, 300), Some(Layout::HCross)),
        ((300, 400), Some(Layout::VCross)),
        ((600, 100), Some(Layout::HStrip)),
        ((100, 600), Some(Layout::VStrip)),
        ((512, 512), None),
        ((1000, 700), None),
        ((1002, 751), None),
        ((601, 100), None),
        ((0, 0), None),
        ((0, 5), None),
    ];
    for ((w, h), want) in table {
        assert_eq!(detect_layout(w, h), want, "{w}x{h}");
    }
}

#[test]
fn six_face_files_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let map = direction_cube(4);
    let pattern = dir.path().join("sky_{face}.exr");
    let pattern = pattern.to_str().unwrap();
    let written = write_env(&map, pattern, Layout::Faces, &WriteOptions::default()).unwrap();
    assert_eq!(written.len(), 6);
    assert!(written[3].ends_with("sky_negy.exr"));
    assert_eq!(
        common::dir_entries(dir.path()),
        [
            "sky_negx.exr",
            "sky_negy.exr",
            "sky_negz.exr",
            "sky_posx.exr",
            "sky_posy.exr",
            "sky_posz.exr"
        ]
    );
    let back = read_env(pattern, &ReadOptions::default()).unwrap();
    assert_eq!(back, map);
    // naming the layout is fine, naming another is not
    let opts = ReadOptions {
        layout: Some(Layout::Faces),
        ..ReadOptions::default()
    };
    assert_eq!(read_env(pattern, &opts).unwrap(), map);
    let opts = ReadOptions {
        layout: Some(Layout::HCross),
        ..ReadOptions::default()
    };
    let e = common::fails(read_env(pattern, &opts), "hcross pattern");
    assert!(matches!(e, IoError::Usage { .. }), "{e}");
}

#[test]
fn face_files_must_be_square_and_alike() {
    let dir = tempfile::tempdir().unwrap();
    let map = numbered_cube(4);
    let pattern = dir.path().join("{face}.exr");
    let pattern = pattern.to_str().unwrap();
    write_env(&map, pattern, Layout::Faces, &WriteOptions::default()).unwrap();
    let negy = dir.path().join("negy.exr");
    mirrorball_io::write_image(
        &Image::new(8, 8, Vec4::ONE),
        &negy,
        &WriteOptions::default(),
    )
    .unwrap();
    let e = common::fails(read_env(pattern, &ReadOptions::default()), "mixed sizes");
    assert_eq!(
        e.to_string(),
        format!(
            "{}: all six cube faces must have the same size: this one is 8x8, the first is 4x4",
            negy.display()
        )
    );
    mirrorball_io::write_image(
        &Image::new(8, 4, Vec4::ONE),
        &negy,
        &WriteOptions::default(),
    )
    .unwrap();
    let e = common::fails(read_env(pattern, &ReadOptions::default()), "not square");
    assert!(
        e.to_string()
            .ends_with("a cube face must be square, got 8x4"),
        "{e}"
    );
    std::fs::remove_file(&negy).unwrap();
    let e = common::fails(read_env(pattern, &ReadOptions::default()), "missing face");
    assert!(matches!(e, IoError::Read { .. }), "{e}");
    assert!(
        e.to_string().starts_with(&negy.display().to_string()),
        "{e}"
    );
}

#[test]
fn single_files_detect_or_take_their_layout() {
    let dir = tempfile::tempdir().unwrap();
    let map = numbered_cube(4);
    let opts = WriteOptions::default();
    for layout in [
        Layout::HCross,
        Layout::VCross,
        Layout::HStrip,
        Layout::VStrip,
    ] {
        let path = dir.path().join(format!("{layout}.exr"));
        let path = path.to_str().unwrap();
        let written = write_env(&map, path, layout, &opts).unwrap();
        assert_eq!(written, [std::path::PathBuf::from(path)]);
        assert_eq!(
            read_env(path, &ReadOptions::default()).unwrap(),
            map,
            "{layout}"
        );
    }
    // the N x 6N stack read as "cube"
    let stack = dir.path().join("vstrip.exr");
    let opts_cube = ReadOptions {
        layout: Some(Layout::Faces),
        ..ReadOptions::default()
    };
    assert_eq!(read_env(stack.to_str().unwrap(), &opts_cube).unwrap(), map);
    // a square image needs its layout named
    let sq = dir.path().join("ball.exr");
    mirrorball_io::write_image(&Image::new(8, 8, Vec4::ONE), &sq, &opts).unwrap();
    let sq = sq.to_str().unwrap();
    let e = common::fails(read_env(sq, &ReadOptions::default()), "square");
    assert!(
        matches!(
            e,
            mirrorball_io::IoError::UnknownLayout {
                width: 8,
                height: 8,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("layout must be named"), "{e}");
    assert!(e.to_string().starts_with(sq), "{e}");
    let as_sphere = ReadOptions {
        layout: Some(Layout::Sphere),
        ..ReadOptions::default()
    };
    assert_eq!(
        read_env(sq, &as_sphere).unwrap().projection(),
        Projection::Sphere
    );
    // a layout that does not fit
    let as_cross = ReadOptions {
        layout: Some(Layout::HCross),
        ..ReadOptions::default()
    };
    let e = common::fails(read_env(sq, &as_cross), "square as hcross");
    assert!(matches!(e, IoError::Layout { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        format!("{sq}: a horizontal cross must be 4:3 with a face size N (4N x 3N), got 8x8")
    );
}

#[test]
fn write_env_checks_patterns_and_projections() {
    let dir = tempfile::tempdir().unwrap();
    let cube = numbered_cube(2);
    let opts = WriteOptions::default();
    let plain = dir.path().join("faces.exr");
    let e = common::fails(
        write_env(&cube, plain.to_str().unwrap(), Layout::Faces, &opts),
        "faces without pattern",
    );
    assert!(e.to_string().contains("{face}"), "{e}");
    let pattern = dir.path().join("c_{face}.exr");
    let e = common::fails(
        write_env(&cube, pattern.to_str().unwrap(), Layout::HCross, &opts),
        "cross with pattern",
    );
    assert!(matches!(e, IoError::Usage { .. }), "{e}");
    let latlong = image_to_env(Image::new(4, 2, Vec4::ONE), Layout::LatLong).unwrap();
    let e = common::fails(
        write_env(&latlong, plain.to_str().unwrap(), Layout::HCross, &opts),
        "latlong as hcross",
    );
    assert!(
        matches!(
            e,
            IoError::Layout {
                source: LayoutError::Projection { .. },
                ..
            }
        ),
        "{e}"
    );
    assert!(common::dir_entries(dir.path()).is_empty());
}
