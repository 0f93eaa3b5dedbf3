//! Golden images of `mirrorball render`: one test per case of the table below, each a render
//! through the real binary compared exactly with `tests/golden/NAME.png` (the CPU renderer is
//! deterministic whatever the thread count).
//!
//! A mismatch writes the actual image and a heat map of the difference under
//! `target/golden-mismatch/` and says how large the largest difference is, where, and how many
//! pixels differ. CONTRIBUTING.md says how to accept new images after an intended change
//! (`MIRRORBALL_BLESS=1`).

mod common;

use common::ok;
use mirrorball_core::compare::{heat_map, texel_error};
use mirrorball_core::Image;
use std::path::{Path, PathBuf};

/// Every case is rendered at this size, one sample per pixel.
const SMALL: [&str; 4] = ["--size", "96x72", "--spp", "1"];

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// Renders `name` with `args` (after [`SMALL`]) in a fresh folder and compares it with its
/// golden image.
fn check_case(name: &str, args: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    if args.contains(&"matcap.png") {
        let matcap = ["convert", "builtin:sky", "matcap.png", "--to", "sphere"];
        ok(&[&matcap[..], &["--size", "64", "-q"]].concat(), d);
    }
    let out = format!("{name}.png");
    ok(
        &[&["render", "-q", "-o", &out], &SMALL[..], args].concat(),
        d,
    );
    check_golden(&d.join(&out), &out);
}

/// Compares `actual` (a PNG just rendered) with the golden image `name`.
fn check_golden(actual: &Path, name: &str) {
    let golden = golden_dir().join(name);
    if std::env::var_os("MIRRORBALL_BLESS").is_some() {
        std::fs::copy(actual, &golden).unwrap();
        return;
    }
    let read = |p: &Path| mirrorball_io::read_image(p, 1 << 24).unwrap();
    assert!(
        golden.exists(),
        "no golden image {}; run with MIRRORBALL_BLESS=1 (see CONTRIBUTING.md)",
        golden.display()
    );
    let (a, g) = (read(actual), read(&golden));
    if (a.width(), a.height()) != (g.width(), g.height()) {
        panic!(
            "{name} is {}x{}, its golden image {}x{}",
            a.width(),
            a.height(),
            g.width(),
            g.height()
        );
    }
    if let Some(report) = mismatch(&a, &g, name) {
        panic!("{report}");
    }
}

/// `None` when `a` equals `g` texel for texel; else a report of the difference, with the
/// actual image and a heat map written for a look.
fn mismatch(a: &Image, g: &Image, name: &str) -> Option<String> {
    let mut differ = 0usize;
    let mut worst = (0.0f32, 0u32, 0u32);
    for j in 0..a.height() {
        for i in 0..a.width() {
            let (x, y) = (a.get(i, j), g.get(i, j));
            if x != y {
                differ += 1;
                let e = texel_error(x, y);
                if e >= worst.0 {
                    worst = (e, i, j);
                }
            }
        }
    }
    if differ == 0 {
        return None;
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden-mismatch");
    std::fs::create_dir_all(&dir).unwrap();
    let keep = dir.join(name);
    let heat = dir.join(name.replace(".png", ".heat.png"));
    let opts = mirrorball_io::WriteOptions::default();
    mirrorball_io::write_image(a, &keep, &opts).unwrap();
    let scale = worst.0.max(1.0 / 255.0);
    mirrorball_io::write_image(&heat_map(g, a, scale), &heat, &opts).unwrap();
    Some(format!(
        "{name} differs from its golden image in {differ} of {} pixels; the largest difference \
         is {:.4} at pixel ({}, {}); the actual image is {}, the heat map (0 to {scale:.4}) {}",
        a.width() * a.height(),
        worst.0,
        worst.1,
        worst.2,
        keep.display(),
        heat.display()
    ))
}

/// One test per golden image: `name: [extra render arguments];`.
macro_rules! golden {
    ($($name:ident: [$($arg:expr),* $(,)?];)*) => {
        $(
            #[test]
            fn $name() {
                check_case(stringify!($name), &[$($arg),*]);
            }
        )*
    };
}

golden! {
    default: [];
    mapping_sphere: ["--mapping", "sphere"];
    mapping_cube: ["--mapping", "cube"];
    mapping_direct: ["--mapping", "direct"];
    mapping_raytrace: ["--mapping", "raytrace"];
    mapping_sphere_per_vertex: ["--mapping", "sphere", "--per-vertex", "--mesh", "sphere:8"];
    mapping_cube_per_vertex: ["--mapping", "cube", "--per-vertex", "--mesh", "sphere:8"];
    blend_env: ["--blend", "env", "--color", "0.8,0.3,0.1"];
    blend_add: ["--blend", "add:0.4", "--color", "0.8,0.3,0.1"];
    blend_mix: ["--blend", "mix:0.8", "--color", "0.8,0.3,0.1"];
    blend_multiply: ["--blend", "multiply", "--color", "0.8,0.3,0.1"];
    fresnel: ["--blend", "mix:0.1", "--fresnel"];
    mapping_matcap: ["--mapping", "matcap", "--env", "matcap.png", "--from", "sphere"];
}

#[test]
fn a_mismatch_is_reported_with_its_largest_difference() {
    let g = Image::new(4, 3, glam::Vec4::new(0.5, 0.5, 0.5, 1.0));
    let mut a = g.clone();
    a.set(2, 1, glam::Vec4::new(0.5, 0.75, 0.5, 1.0));
    a.set(3, 2, glam::Vec4::new(0.5, 0.6, 0.5, 1.0));
    assert!(mismatch(&g, &g, "same.png").is_none());
    let report = mismatch(&a, &g, "self-test.png").unwrap();
    assert!(report.contains("in 2 of 12 pixels"), "{report}");
    assert!(report.contains("0.2500 at pixel (2, 1)"), "{report}");
    let heat =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden-mismatch/self-test.heat.png");
    assert!(heat.is_file());
}
