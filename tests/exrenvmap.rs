//! OpenEXR's environment maps, against OpenEXR's own converter (`exrenvmap`, Debian `openexr`):
//! mirrorball's lat-longs and vertical strips in the `openexr` convention carry the `envmap`
//! attribute; exrenvmap converts them, and mirrorball reads exrenvmap's files with no flags
//! (the attribute names layout and convention) to what it made itself. Each comparison is
//! against a control that gets the orientation wrong, so it shows the convention is right.
//!
//! Outside CI, a machine without exrenvmap skips with a note.

mod common;

use common::engines::{needs, succeed};
use common::{files_mean_abs, ok};
use std::path::Path;
use std::process::Command;

/// The lat-long's height and the cube's face size of every map compared.
const LL: &str = "256";
const FACE: &str = "128";

fn convert(args: &[&str], d: &Path) {
    let mut all = vec!["convert", "-q"];
    all.extend_from_slice(args);
    ok(&all, d);
}

#[test]
fn exrenvmap_reads_and_writes_what_mirrorball_does() {
    let found = Command::new("exrenvmap").output().is_ok();
    let missing = (!found).then_some("exrenvmap (Debian openexr)");
    if needs("exrenvmap", missing).is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let src = "builtin:smooth";
    // mirrorball's own lat-long, the reference every read-back is compared with
    convert(&[src, "ref.exr", "--to", "latlong", "--size", LL], d);

    // 1. a lat-long for OpenEXR, made into a cube by exrenvmap, read back with no flags
    convert(
        &[
            src,
            "ll.exr",
            "--to",
            "latlong",
            "--size",
            LL,
            "--to-convention",
            "openexr",
        ],
        d,
    );
    let header = succeed(Command::new("exrheader").arg("ll.exr"), d);
    assert!(
        header.contains("envmap (type envmap): latitude-longitude map"),
        "{header}"
    );
    succeed(
        Command::new("exrenvmap").args(["ll.exr", "exr_cube.exr", "-c", "-w", FACE]),
        d,
    );
    let info = String::from_utf8(ok(&["info", "exr_cube.exr"], d).stdout).unwrap();
    assert!(info.contains("vstrip (named in the file)"), "{info}");
    convert(
        &["exr_cube.exr", "back.exr", "--to", "latlong", "--size", LL],
        d,
    );
    convert(
        &[
            "exr_cube.exr",
            "back_wrong.exr",
            "--to",
            "latlong",
            "--size",
            LL,
            "--from-convention",
            "mirrorball",
        ],
        d,
    );
    let (right, wrong) = (
        files_mean_abs(d, "ref.exr", "back.exr"),
        files_mean_abs(d, "ref.exr", "back_wrong.exr"),
    );
    eprintln!("exrenvmap's cube read back: mean {right:.2e} (as a KTX-table strip: {wrong:.2e})");
    assert!(right < 2e-3 && wrong > 10.0 * right, "{right} {wrong}");

    // 2. mirrorball's OpenEXR strip against exrenvmap's, texel for texel
    convert(
        &[
            src,
            "mb_cube.exr",
            "--to",
            "vstrip",
            "--size",
            FACE,
            "--to-convention",
            "openexr",
        ],
        d,
    );
    let header = succeed(Command::new("exrheader").arg("mb_cube.exr"), d);
    assert!(
        header.contains("envmap (type envmap): cube-face map"),
        "{header}"
    );
    convert(&[src, "gl_cube.exr", "--to", "vstrip", "--size", FACE], d);
    let (same, gl) = (
        files_mean_abs(d, "mb_cube.exr", "exr_cube.exr"),
        files_mean_abs(d, "gl_cube.exr", "exr_cube.exr"),
    );
    eprintln!(
        "mirrorball's openexr strip against exrenvmap's: mean {same:.2e} (KTX strip: {gl:.2e})"
    );
    assert!(same < 2e-3 && gl > 10.0 * same, "{same} {gl}");

    // 3. exrenvmap's lat-long of mirrorball's strip, read back with no flags
    succeed(
        Command::new("exrenvmap").args(["mb_cube.exr", "exr_ll.exr", "-l", "-w", "512"]),
        d,
    );
    convert(
        &["exr_ll.exr", "back2.exr", "--to", "latlong", "--size", LL],
        d,
    );
    let back = files_mean_abs(d, "ref.exr", "back2.exr");
    eprintln!("exrenvmap's lat-long of mirrorball's strip read back: mean {back:.2e}");
    assert!(back < 2e-3, "{back}");
}
