//! Atomic writes, output formats and the output-is-not-an-input check.

mod common;

use glam::Vec4;
use mirrorball_core::Image;
use mirrorball_io::{check_output_not_input, read_image, write_image, IoError, WriteOptions};
use std::path::Path;

fn small() -> Image {
    common::hdr_image(8, 4, 1)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn missing_directory_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/dir/out.hdr");
    let e = common::fails(
        write_image(&small(), &path, &WriteOptions::default()),
        "missing dir",
    );
    assert!(matches!(e, IoError::Write { .. }), "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("{}: cannot write: ", path.display())),
        "{e}"
    );
    assert!(e.is_bad_input());
    assert!(common::dir_entries(dir.path()).is_empty());
}

#[test]
fn success_leaves_only_the_file() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["a.hdr", "b.exr", "c.png", "d.jpg", "e.PIC", "f.jpeg"] {
        write_image(&small(), &dir.path().join(name), &WriteOptions::default()).unwrap();
    }
    assert_eq!(
        common::dir_entries(dir.path()),
        ["a.hdr", "b.exr", "c.png", "d.jpg", "e.PIC", "f.jpeg"]
    );
}

#[test]
fn overwriting_replaces_the_whole_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("o.exr");
    std::fs::write(&path, vec![b'x'; 1 << 16]).unwrap();
    let img = Image::new(2, 1, Vec4::new(1.0, 2.0, 3.0, 1.0));
    write_image(&img, &path, &WriteOptions::default()).unwrap();
    assert_eq!(read_image(&path, 1 << 20).unwrap(), img);
    assert_eq!(common::dir_entries(dir.path()), ["o.exr"]);
}

#[test]
fn failures_leave_no_temporary_file_and_no_partial_output() {
    let dir = tempfile::tempdir().unwrap();
    // a JPEG cannot be 65536 texels wide: the encoder refuses after the temporary file exists
    let wide = Image::new(65536, 1, Vec4::ONE);
    let jpg = dir.path().join("wide.jpg");
    let e = common::fails(
        write_image(&wide, &jpg, &WriteOptions::default()),
        "wide jpeg",
    );
    assert!(matches!(e, IoError::Unsupported { .. }), "{e}");
    // the target is a directory: the final rename fails
    let sub = dir.path().join("taken.hdr");
    std::fs::create_dir(&sub).unwrap();
    let e = common::fails(
        write_image(&small(), &sub, &WriteOptions::default()),
        "dir target",
    );
    assert!(matches!(e, IoError::Write { .. }), "{e}");
    assert_eq!(common::dir_entries(dir.path()), ["taken.hdr"]);
    assert!(common::dir_entries(&sub).is_empty());
}

#[test]
fn unknown_extensions_are_refused_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.tga");
    let e = common::fails(
        write_image(&small(), &path, &WriteOptions::default()),
        "tga",
    );
    assert!(matches!(e, IoError::UnknownFormat { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("mirrorball writes .hdr, .exr, .png, .jpg"),
        "{e}"
    );
    assert!(common::dir_entries(dir.path()).is_empty());
}

#[test]
fn output_may_not_be_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = d.join("in.hdr");
    write_image(&small(), &input, &WriteOptions::default()).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();

    // the same path, and the same file spelled differently
    for out in [
        input.clone(),
        d.join(".").join("in.hdr"),
        d.join("sub").join("..").join("in.hdr"),
    ] {
        let e = common::fails(check_output_not_input(s(&out), &[s(&input)]), s(&out));
        assert!(matches!(e, IoError::SameAsInput { .. }), "{e}");
        assert_eq!(
            e.to_string(),
            format!(
                "{}: is also an input; refusing to overwrite it",
                out.display()
            )
        );
        assert!(e.is_bad_input());
    }
    // a different file, existing or not, is fine
    assert!(check_output_not_input(s(&d.join("out.hdr")), &[s(&input)]).is_ok());
    assert!(check_output_not_input(s(&d.join("sub/in.hdr")), &[s(&input)]).is_ok());
    assert!(check_output_not_input(s(&d.join("missing/in.hdr")), &[s(&input)]).is_ok());
    // a non-existing output against a non-existing input of the same name
    let ghost = d.join("ghost.hdr");
    let ghost2 = d.join("sub/../ghost.hdr");
    assert!(check_output_not_input(s(&ghost2), &[s(&ghost)]).is_err());
}

#[test]
fn face_patterns_are_expanded_on_both_sides() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let posy = d.join("sky_posy.hdr");
    write_image(&small(), &posy, &WriteOptions::default()).unwrap();
    // output pattern covers the input
    let out = d.join("sky_{face}.hdr");
    let e = common::fails(
        check_output_not_input(s(&out), &[s(&posy)]),
        "pattern output",
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}: is also an input; refusing to overwrite it",
            posy.display()
        )
    );
    // input pattern covers the output
    let e = common::fails(
        check_output_not_input(s(&posy), &[s(&out)]),
        "pattern input",
    );
    assert!(matches!(e, IoError::SameAsInput { .. }));
    // both patterns, spelled differently
    let out2 = d.join("./sky_{face}.hdr");
    assert!(check_output_not_input(s(&out2), &[s(&out)]).is_err());
    // different patterns do not overlap
    let other = d.join("cube_{face}.hdr");
    assert!(check_output_not_input(s(&other), &[s(&out)]).is_ok());
    assert!(check_output_not_input(s(&other), &[s(&posy), s(&out)]).is_ok());
}

#[cfg(unix)]
#[test]
fn links_to_an_input_count_as_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = d.join("in.hdr");
    write_image(&small(), &input, &WriteOptions::default()).unwrap();
    let sym = d.join("sym.hdr");
    std::os::unix::fs::symlink(&input, &sym).unwrap();
    assert!(check_output_not_input(s(&sym), &[s(&input)]).is_err());
    assert!(check_output_not_input(s(&input), &[s(&sym)]).is_err());
    let hard = d.join("hard.hdr");
    std::fs::hard_link(&input, &hard).unwrap();
    assert!(check_output_not_input(s(&hard), &[s(&input)]).is_err());
}

/// A cube map whose every texel of face `k` is `k + v`.
fn labelled_cube(v: f32) -> mirrorball_core::EnvMap {
    mirrorball_core::EnvMap::from_fn(
        mirrorball_core::Projection::Cube,
        4,
        &|_| {},
        |f, _, _, _, _| Vec4::new(f as f32 + v, 0.0, 0.0, 1.0),
    )
}

#[test]
fn a_cube_set_is_written_all_or_none() {
    let dir = tempfile::tempdir().unwrap();
    let pattern = dir.path().join("c_{face}.exr");
    let pattern = pattern.to_str().unwrap();
    let opts = WriteOptions::default();
    let layout = mirrorball_io::Layout::Faces;
    mirrorball_io::write_env(&labelled_cube(0.0), pattern, layout, &opts).unwrap();
    // one face's path becomes a folder: the new set fails and the old faces stay, unchanged
    let posz = dir.path().join("c_posz.exr");
    std::fs::remove_file(&posz).unwrap();
    std::fs::create_dir(&posz).unwrap();
    let e = common::fails(
        mirrorball_io::write_env(&labelled_cube(10.0), pattern, layout, &opts),
        "a face is a folder",
    );
    assert!(e.to_string().contains("c_posz.exr"), "{e}");
    for (k, face) in ["posx", "negx", "posy", "negy"].iter().enumerate() {
        let img = read_image(&dir.path().join(format!("c_{face}.exr")), 1 << 20).unwrap();
        assert_eq!(img.get(0, 0).x, k as f32, "{face} was replaced");
    }
    let names = common::dir_entries(dir.path());
    assert!(
        names
            .iter()
            .all(|n| !n.ends_with(".tmp") && !n.ends_with(".old")),
        "{names:?}"
    );
    // with the folder gone the set is written whole
    std::fs::remove_dir(&posz).unwrap();
    mirrorball_io::write_env(&labelled_cube(10.0), pattern, layout, &opts).unwrap();
    let img = read_image(&dir.path().join("c_negz.exr"), 1 << 20).unwrap();
    assert_eq!(img.get(0, 0).x, 15.0);
}

#[test]
fn stale_temporaries_of_killed_runs_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join(".out.png.4242.7.tmp");
    let fresh = dir.path().join(".out.png.4243.0.tmp");
    let other = dir.path().join(".other.png.4242.7.tmp");
    // an old face set aside by a cube commit that was killed: it may be the only copy
    let aside = dir.path().join(".out.png.4242.8.old");
    for p in [&old, &fresh, &other, &aside] {
        std::fs::write(p, b"partial").unwrap();
    }
    let two_days = std::time::SystemTime::now() - std::time::Duration::from_secs(2 * 86400);
    for p in [&old, &other, &aside] {
        let f = std::fs::File::options().write(true).open(p).unwrap();
        f.set_modified(two_days).unwrap();
    }
    write_image(
        &small(),
        &dir.path().join("out.png"),
        &WriteOptions::default(),
    )
    .unwrap();
    assert!(!old.exists(), "a day-old temporary of out.png stays");
    assert!(
        fresh.exists(),
        "a recent temporary (a run still going) was removed"
    );
    assert!(other.exists(), "another output's temporary was removed");
    assert!(aside.exists(), "an old file set aside was removed");
}

#[test]
fn values_the_format_cannot_hold_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bright = Image::new(4, 2, Vec4::new(1.0e5, 1.0, 1.0, 1.0));
    let half = WriteOptions {
        exr_half: true,
        ..WriteOptions::default()
    };
    let p = dir.path().join("h.exr");
    let e = common::fails(write_image(&bright, &p, &half), "1e5 as half");
    assert!(
        matches!(e, IoError::Unrepresentable { texels: 8, .. }),
        "{e}"
    );
    assert!(!p.exists());
    // an exposure that overflows 32-bit floats, in EXR and HDR alike
    let one = Image::new(4, 2, Vec4::ONE);
    let over = WriteOptions {
        exposure: 200.0,
        ..WriteOptions::default()
    };
    for name in ["f.exr", "f.hdr"] {
        let p = dir.path().join(name);
        let e = common::fails(write_image(&one, &p, &over), name);
        assert!(matches!(e, IoError::Unrepresentable { .. }), "{e}");
        assert!(e.to_string().starts_with(s(&p)), "{e}");
        assert!(!p.exists());
    }
    // within range: written (alpha is not scaled by the exposure, so it cannot overflow)
    let opts = WriteOptions::default();
    write_image(&bright, &dir.path().join("ok.exr"), &opts).unwrap();
    let dim = Image::new(4, 2, Vec4::new(0.5, 0.5, 0.5, 1.0));
    let exposed = WriteOptions {
        exposure: 16.0,
        ..half
    };
    write_image(&dim, &dir.path().join("exposed.exr"), &exposed).unwrap();
}
