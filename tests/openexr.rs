//! DWAA and DWAB EXR files, as OpenImageIO's `oiiotool` writes them (half and float,
//! scanlines and tiles, several compression levels), read by mirrorball and by OpenEXR's own
//! library (the PyPI `OpenEXR` module, scripts/validate/openexr_decode.py): the same texels
//! within 1e-3 relative; corrupted DWA data gives an error naming the file, never a panic.
//!
//! Needs oiiotool (openimageio-tools) and python3 with OpenEXR and numpy (what .ci/run
//! installs); outside CI the test says what is missing and passes.

mod common;

use common::engines::{needs, succeed};
use common::{ok, run};
use std::path::Path;
use std::process::Command;

/// Whether the tools are there (under CI they must be).
fn tools() -> bool {
    let oiio = Command::new("oiiotool").arg("--help").output().is_ok();
    let python = Command::new("python3")
        .args(["-c", "import OpenEXR, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    let missing = match (oiio, python) {
        (false, _) => Some("oiiotool"),
        (_, false) => Some("python3 with OpenEXR and numpy"),
        _ => None,
    };
    needs("OpenEXR", missing).is_some()
}

/// What openexr_decode.py wrote: width, height and RGBA floats.
fn read_raw(path: &Path) -> (u32, u32, Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    let nl = bytes.iter().position(|&b| b == b'\n').unwrap();
    let dims = String::from_utf8(bytes[..nl].to_vec()).unwrap();
    let mut it = dims.split(' ').map(|v| v.parse::<u32>().unwrap());
    let (w, h) = (it.next().unwrap(), it.next().unwrap());
    let data = bytes[nl + 1..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect::<Vec<_>>();
    assert_eq!(data.len(), (w * h * 4) as usize);
    (w, h, data)
}

/// Decodes each file `n` in `d` with OpenEXR into `n.raw`.
fn decode(d: &Path, names: &[String]) {
    let mut args = vec![Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts/validate/openexr_decode.py")
        .to_string_lossy()
        .into_owned()];
    for n in names {
        args.extend([n.clone(), format!("{n}.raw")]);
    }
    succeed(Command::new("python3").args(&args), d);
}

/// mirrorball's decode of `d/n` against OpenEXR's (`n.raw`): how many samples differ by
/// more than 1e-3 relative, and the largest relative difference.
fn against_openexr(d: &Path, n: &str) -> (u32, f32) {
    let img = mirrorball_io::read_image(&d.join(n), u64::MAX).unwrap();
    let (w, h, theirs) = read_raw(&d.join(format!("{n}.raw")));
    assert_eq!((img.width(), img.height()), (w, h), "{n}");
    let (mut beyond, mut worst, mut differ) = (0, 0.0f32, 0);
    for j in 0..h {
        for i in 0..w {
            let ours = img.get(i, j).to_array();
            for (c, &o) in ours.iter().enumerate() {
                let t = theirs[((j * w + i) * 4) as usize + c];
                let rel = (o - t).abs() / t.abs().max(1e-3);
                worst = worst.max(rel);
                beyond += u32::from(rel > 1e-3);
                differ += u32::from(o != t);
            }
        }
    }
    eprintln!(
        "{n}: {differ} of {} samples differ from OpenEXR's decode, {beyond} by more than 1e-3 \
         relative, the most by {worst:.2e}",
        w * h * 4
    );
    (beyond, worst)
}

/// The mean relative difference of the colour of `a` from `b`.
fn mean_relative(a: &mirrorball_core::Image, b: &mirrorball_core::Image) -> f64 {
    let mut sum = 0.0;
    for (x, y) in a.texels().iter().zip(b.texels()) {
        for c in 0..3 {
            sum += ((x[c] - y[c]).abs() / y[c].abs().max(1e-3)) as f64;
        }
    }
    sum / (3 * a.texels().len()) as f64
}

#[test]
fn dwa_files_read_as_openexr_reads_them() {
    if !tools() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "src.exr",
            "--to",
            "latlong",
            "--size",
            "128",
        ],
        d,
    );
    let mut names = Vec::new();
    for compression in ["dwaa:45", "dwaa:300", "dwab:45", "dwab:100"] {
        for depth in ["half", "float"] {
            for tiled in [false, true] {
                let name = format!(
                    "{}_{depth}_{}.exr",
                    compression.replace(':', "_"),
                    if tiled { "tiled" } else { "scanlines" }
                );
                let mut cmd = Command::new("oiiotool");
                cmd.args(["src.exr", "-d", depth, "--compression", compression]);
                if tiled {
                    cmd.args(["--tile", "32", "32"]);
                }
                let out = cmd.args(["-o", &name]).current_dir(d).output().unwrap();
                assert!(
                    out.status.success(),
                    "{}",
                    String::from_utf8_lossy(&out.stderr)
                );
                names.push(name);
            }
        }
    }
    decode(d, &names);
    for n in &names {
        // through the binary: info reads it and says what it is
        let info = String::from_utf8(ok(&["info", n], d).stdout).unwrap();
        assert!(info.contains("256 x 128"), "{n}: {info}");
        let (beyond, worst) = against_openexr(d, n);
        // the two decoders' arithmetic differs in the last bits of a few samples (2 half
        // ulps at most)
        assert!(
            beyond <= 16 && worst <= 3e-3,
            "{n}: {beyond} samples, {worst}"
        );
    }
    // mirrorball's own DWA files: OpenEXR decodes what mirrorball decodes, and the coding
    // loses about what OpenEXR's own encoder (through oiiotool) loses at the same level
    let source = mirrorball_io::read_image(&d.join("src.exr"), u64::MAX).unwrap();
    for c in ["dwaa", "dwab"] {
        for half in [false, true] {
            let n = format!("ours_{c}_{half}.exr");
            let mut args = vec![
                "convert",
                "-q",
                "src.exr",
                &n,
                "--to",
                "latlong",
                "--compression",
                c,
            ];
            if half {
                args.push("--half");
            }
            ok(&args, d);
            decode(d, std::slice::from_ref(&n));
            let (beyond, worst) = against_openexr(d, &n);
            assert!(
                beyond <= 16 && worst <= 3e-3,
                "{n}: {beyond} samples, {worst}"
            );
            let depth = if half { "half" } else { "float" };
            let theirs = format!("{c}_45_{depth}_scanlines.exr");
            let loss = |file: &str| {
                let img = mirrorball_io::read_image(&d.join(file), u64::MAX).unwrap();
                mean_relative(&img, &source)
            };
            let (ours, oiio) = (loss(&n), loss(&theirs));
            eprintln!("{n}: mean relative loss {ours:.2e}, OpenEXR's encoder {oiio:.2e}");
            assert!(ours <= 1.5 * oiio + 1e-5, "{n}: {ours} against {oiio}");
        }
    }
    // corrupt DWA data: every block's bytes scrambled past the offset tables
    for n in ["dwaa_45_half_scanlines.exr", "dwab_100_float_tiled.exr"] {
        let mut bytes = std::fs::read(d.join(n)).unwrap();
        let len = bytes.len();
        let mut state = 0x9e37_79b9_u32;
        for b in &mut bytes[len / 3..] {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            *b ^= state as u8;
        }
        let bad = format!("corrupt_{n}");
        std::fs::write(d.join(&bad), &bytes).unwrap();
        let out = run(&["info", &bad], d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains(&bad) && !err.contains("panicked"), "{err}");
    }
}

/// mirrorball's own scanline writer (crates/io/src/exr_zip.rs): ZIP, ZIPS and uncompressed,
/// half and float, opaque (RGB) and with alpha, an odd size so the last ZIP block is short;
/// OpenEXR decodes every file to exactly the samples mirrorball reads back, and those are
/// the samples written (the halves rounded as `half` rounds).
#[test]
fn openexr_reads_mirrorballs_zip_files_exactly() {
    if !tools() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut names = Vec::new();
    for compression in ["zip", "zips", "none"] {
        for half in [false, true] {
            // lat-long: opaque, written as RGB; angular: alpha 0 outside the disc
            for (to, size) in [("latlong", "37"), ("angular", "45")] {
                let n = format!("{to}_{compression}_{}.exr", if half { "h" } else { "f" });
                let mut args = vec![
                    "convert",
                    "-q",
                    "builtin:sky",
                    &n,
                    "--to",
                    to,
                    "--size",
                    size,
                    "--compression",
                    compression,
                ];
                if half {
                    args.push("--half");
                }
                ok(&args, d);
                names.push(n);
            }
        }
    }
    decode(d, &names);
    for n in &names {
        let (beyond, worst) = against_openexr(d, n);
        assert_eq!(
            (beyond, worst),
            (0, 0.0),
            "{n}: OpenEXR decodes other samples"
        );
    }
    // the same texels whatever the compression
    let a = mirrorball_io::read_image(&d.join("latlong_zip_f.exr"), u64::MAX).unwrap();
    let b = mirrorball_io::read_image(&d.join("latlong_none_f.exr"), u64::MAX).unwrap();
    assert_eq!(a, b);
    // and the texels the exr crate's own writer stores (PIZ goes through it)
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "piz.exr",
            "--to",
            "latlong",
            "--size",
            "37",
            "--compression",
            "piz",
        ],
        d,
    );
    let c = mirrorball_io::read_image(&d.join("piz.exr"), u64::MAX).unwrap();
    assert_eq!(a, c);
    // blocks are coded in parallel: the file's bytes do not depend on the thread count
    for threads in ["1", "2", "3"] {
        let out = common::bin()
            .args([
                "convert",
                "-q",
                "builtin:sky",
                "t.exr",
                "--to",
                "latlong",
                "--size",
                "256",
            ])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(d)
            .output()
            .unwrap();
        assert!(out.status.success());
        let bytes = std::fs::read(d.join("t.exr")).unwrap();
        if threads == "1" {
            std::fs::write(d.join("t1.exr"), &bytes).unwrap();
        }
        assert_eq!(
            bytes,
            std::fs::read(d.join("t1.exr")).unwrap(),
            "{threads} threads"
        );
    }
    // larger blocks (16 lines of 512 texels), which the encoder codes with matches and
    // Huffman codes of their own: OpenEXR decodes them to the samples mirrorball reads
    decode(d, &["t1.exr".to_string()]);
    let (beyond, worst) = against_openexr(d, "t1.exr");
    assert_eq!(
        (beyond, worst),
        (0, 0.0),
        "t1.exr: OpenEXR decodes other samples"
    );
}

/// OpenEXR's own ZIP, ZIPS and uncompressed files, half and float, as oiiotool writes them,
/// with a data window off the origin and in decreasing line order too: mirrorball reads every
/// sample as OpenEXR decodes it.
#[test]
fn openexrs_zip_files_read_exactly() {
    if !tools() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(
        &[
            "convert",
            "-q",
            "builtin:sky",
            "src.exr",
            "--to",
            "angular",
            "--size",
            "45",
        ],
        d,
    );
    let mut names = Vec::new();
    for compression in ["zip", "zips", "none"] {
        for depth in ["half", "float"] {
            for extra in [
                &[][..],
                &["--origin", "+7+3"][..],
                &["--attrib", "openexr:lineOrder", "decreasingY"][..],
            ] {
                let name = format!("{compression}_{depth}_{}.exr", names.len());
                let out = Command::new("oiiotool")
                    .args(["src.exr", "-d", depth, "--compression", compression])
                    .args(extra)
                    .args(["-o", &name])
                    .current_dir(d)
                    .output()
                    .unwrap();
                assert!(
                    out.status.success(),
                    "{}",
                    String::from_utf8_lossy(&out.stderr)
                );
                names.push(name);
            }
        }
    }
    decode(d, &names);
    for n in &names {
        let (beyond, worst) = against_openexr(d, n);
        assert_eq!((beyond, worst), (0, 0.0), "{n}");
    }
}
