//! Other tools run against mirrorball's files: three.js in headless Chromium through the node
//! scripts of scripts/validate, and what they need.

use super::ok;
use mirrorball_core::Image;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `Some(())` when `missing` is `None`; otherwise a note and `None`, or under CI a failure.
pub fn needs(test: &str, missing: Option<&str>) -> Option<()> {
    match missing {
        None => Some(()),
        Some(what) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping the {test} test: {what} is missing");
            None
        }
        Some(what) => panic!("CI runs the {test} checks: {what} is missing"),
    }
}

/// Whether `cmd --version` runs.
pub fn has(cmd: &str) -> bool {
    Command::new(cmd)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// scripts/validate, when node, Chromium and the npm packages are all there.
pub fn validate_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/validate");
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let missing = if !has("node") {
        Some("node")
    } else if !has(&chromium) {
        Some("chromium")
    } else if !dir.join("node_modules/three/package.json").exists() {
        Some("three (npm install in scripts/validate)")
    } else {
        None
    };
    needs("three.js", missing).map(|()| dir)
}

/// Runs `cmd` in `cwd`; panics with what it printed when it fails, else returns its
/// standard output and error together.
pub fn succeed(cmd: &mut Command, cwd: &Path) -> String {
    let out = cmd.current_dir(cwd).output().expect("run the tool");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{cmd:?} failed:\n{text}");
    text
}

/// Runs a node script of scripts/validate; panics with its output when it fails.
pub fn node(dir: &Path, script: &str, args: &[&str], cwd: &Path) -> String {
    succeed(Command::new("node").arg(dir.join(script)).args(args), cwd)
}

/// A PFM of RGBA floats (rows bottom to top) as an image with its first row at the top.
pub fn read_pfm(path: &Path) -> Image {
    let bytes = std::fs::read(path).unwrap();
    let mut lines = bytes.splitn(4, |&b| b == b'\n');
    assert_eq!(lines.next().unwrap(), b"PF4");
    let dims = String::from_utf8(lines.next().unwrap().to_vec()).unwrap();
    let (w, h): (u32, u32) = {
        let mut it = dims.split(' ').map(|v| v.parse().unwrap());
        (it.next().unwrap(), it.next().unwrap())
    };
    lines.next().unwrap();
    let data = lines.next().unwrap();
    assert_eq!(data.len(), (w * h * 16) as usize);
    let f = |k: usize| f32::from_le_bytes(data[4 * k..4 * k + 4].try_into().unwrap());
    Image::from_fn(w, h, |i, j| {
        let k = 4 * ((h - 1 - j) * w + i) as usize;
        glam::Vec4::new(f(k), f(k + 1), f(k + 2), f(k + 3))
    })
}

/// Relative luminance errors of `b` against `a` over the sphere (three.js's covered pixels,
/// less a one-pixel rim): (mean, 99th percentile, bias of the summed luminance).
pub fn sphere_errors(three: &Image, reference: &Image) -> (f64, f64, f64) {
    let (w, h) = (three.width(), three.height());
    let covered = |i: u32, j: u32| three.get(i, j).w > 0.5;
    let lum = |v: glam::Vec4| (0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z) as f64;
    let (mut rel, mut sums) = (Vec::new(), (0.0, 0.0));
    for j in 1..h - 1 {
        for i in 1..w - 1 {
            let inside = covered(i, j)
                && covered(i - 1, j)
                && covered(i + 1, j)
                && covered(i, j - 1)
                && covered(i, j + 1);
            if !inside {
                continue;
            }
            let (t, r) = (lum(three.get(i, j)), lum(reference.get(i, j)));
            rel.push((t - r).abs() / r.max(1e-3));
            sums.0 += t;
            sums.1 += r;
        }
    }
    assert!(rel.len() > 40_000, "the sphere covers {} pixels", rel.len());
    rel.sort_by(f64::total_cmp);
    let mean = rel.iter().sum::<f64>() / rel.len() as f64;
    (mean, rel[rel.len() * 99 / 100], sums.0 / sums.1 - 1.0)
}

/// mirrorball's render, into `dir/out`, of a unit sphere seen as three_render.mjs and
/// mitsuba_render.py see it (eye (0, 0, 3) looking at the origin, 40 degrees, 256 x 256, a
/// black background), the source looked up at every pixel (direct); `args` add the
/// environment and the material.
pub fn render_sphere(args: &[&str], out: &str, dir: &Path) -> Image {
    let camera = [
        "render",
        "-q",
        "--mesh",
        "sphere:512",
        "--mapping",
        "direct",
        "--eye",
        "0,0,3",
        "--target",
        "0,0,0",
        "--up",
        "0,1,0",
        "--fov",
        "40",
        "--size",
        "256x256",
        "--background",
        "0,0,0",
        "-o",
        out,
    ];
    ok(&[&camera[..], args].concat(), dir);
    mirrorball_io::read_image(&dir.join(out), u64::MAX).unwrap()
}

/// mirrorball's render of the sphere three.js draws: white metal of `roughness` from
/// builtin:sky (split sum with multiscattering, as three.js's MeshStandardMaterial).
pub fn mirrorball_render(roughness: &str, out: &str, dir: &Path) -> Image {
    let material = [
        "--env",
        "builtin:sky",
        "--blend",
        "pbr",
        "--metallic",
        "1",
        "--roughness",
        roughness,
        "--color",
        "1,1,1",
        "--multiscatter",
    ];
    render_sphere(&material, out, dir)
}
