//! mirrorball's layout key in the files it writes (EXR attribute, PNG tEXt chunk, HDR header
//! line): its square maps read back with no `--from`, as if it had been given; files without
//! the key still need it.

mod common;

use common::{bad, ok};

#[test]
fn square_maps_read_back_without_from() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for ext in ["exr", "png", "hdr"] {
        for layout in ["sphere", "angular", "octahedral"] {
            let map = format!("{layout}.{ext}");
            ok(
                &[
                    "convert",
                    "-q",
                    "builtin:sky",
                    &map,
                    "--to",
                    layout,
                    "--size",
                    "32",
                ],
                d,
            );
            let info = String::from_utf8(ok(&["info", &map], d).stdout).unwrap();
            assert!(
                info.contains(&format!("layout:    {layout} (named in the file)")),
                "{info}"
            );
            let (named, given) = (
                format!("n_{layout}_{ext}.exr"),
                format!("g_{layout}_{ext}.exr"),
            );
            ok(
                &[
                    "convert", "-q", &map, &named, "--to", "latlong", "--size", "16",
                ],
                d,
            );
            ok(
                &[
                    "convert", "-q", &map, &given, "--to", "latlong", "--size", "16", "--from",
                    layout,
                ],
                d,
            );
            let read = |p: &str| mirrorball_io::read_image(&d.join(p), u64::MAX).unwrap();
            assert_eq!(read(&named), read(&given), "{map}");
        }
    }
    // the same square image without the key (a plain copy of the texels) needs --from
    let img = mirrorball_io::read_image(&d.join("sphere.png"), u64::MAX).unwrap();
    mirrorball_io::write_image(&img, &d.join("plain.png"), &Default::default()).unwrap();
    bad(
        &["convert", "-q", "plain.png", "x.exr", "--to", "latlong"],
        d,
        "plain.png",
        "--from",
    );
    // an explicit --from wins over the key
    ok(
        &[
            "convert",
            "-q",
            "sphere.exr",
            "as_angular.exr",
            "--to",
            "latlong",
            "--size",
            "16",
            "--from",
            "angular",
        ],
        d,
    );
    let read = |p: &str| mirrorball_io::read_image(&d.join(p), u64::MAX).unwrap();
    assert_ne!(read("as_angular.exr"), read("n_sphere_exr.exr"));
}

#[test]
fn a_convention_written_is_read_back_without_from_convention() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (out, conv) in [
        ("three/{face:px}.hdr", "three"),
        ("cm.png", "cmgen"),
        ("u.exr", "unity"),
    ] {
        let to = if out.contains("{face") {
            "cube"
        } else {
            "latlong"
        };
        ok(
            &[
                "convert",
                "-q",
                "builtin:sky",
                out,
                "--to",
                to,
                "--size",
                "16",
                "--to-convention",
                conv,
            ],
            d,
        );
        let read = |name: &str, extra: &[&str]| {
            let mut args = vec![
                "convert", "-q", out, name, "--to", "latlong", "--size", "16",
            ];
            args.extend_from_slice(extra);
            ok(&args, d);
            std::fs::read(d.join(name)).unwrap()
        };
        let named = read("named.exr", &[]);
        let given = read("given.exr", &["--from-convention", conv]);
        let unturned = read("unturned.exr", &["--from-convention", "mirrorball"]);
        assert_eq!(
            named, given,
            "{out}: the header's convention is not the one given"
        );
        assert_ne!(
            named, unturned,
            "{out}: --from-convention mirrorball must win"
        );
    }
}

/// `info`'s lines on the container, for one file written by `convert ARGS`.
fn info_of(args: &[&str], file: &str, d: &std::path::Path) -> String {
    let mut all = vec!["convert", "-q", "builtin:sky", file];
    all.extend_from_slice(args);
    ok(&all, d);
    String::from_utf8(ok(&["info", file], d).stdout).unwrap()
}

#[test]
fn info_names_format_compression_channels_and_levels() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let exr = info_of(
        &[
            "--to",
            "latlong",
            "--size",
            "16",
            "--half",
            "--compression",
            "piz",
        ],
        "a.exr",
        d,
    );
    for want in [
        "format:    OpenEXR, PIZ, scanlines",
        "channels:  B G R (half, no alpha)",
        "levels:    1",
        "keys:      mirrorball.layout=latlong",
    ] {
        assert!(exr.contains(want), "no '{want}' in:\n{exr}");
    }
    // an opaque map is written without alpha; an angular probe keeps it (0 outside the disc)
    assert!(!exr.contains("alpha "), "{exr}");
    let probe = info_of(&["--to", "angular", "--size", "16"], "p.exr", d);
    assert!(probe.contains("channels:  A B G R (float)"), "{probe}");
    assert!(probe.contains("alpha "), "{probe}");
    let hdr = info_of(&["--to", "latlong", "--size", "16"], "a.hdr", d);
    for want in [
        "format:    Radiance HDR, run-length",
        "channels:  R G B (RGBE (8-bit mantissas, shared exponent), no alpha)",
        "keys:      MIRRORBALL_LAYOUT=latlong",
    ] {
        assert!(hdr.contains(want), "no '{want}' in:\n{hdr}");
    }
    assert!(
        !hdr.contains("alpha "),
        "an alpha line for an RGB file:\n{hdr}"
    );
    let png = info_of(
        &["--to", "octahedral", "--size", "16", "--png16"],
        "a.png",
        d,
    );
    assert!(png.contains("channels:  R G B (16-bit, no alpha)"), "{png}");
    assert!(
        png.contains("keys:      mirrorball.layout=octahedral"),
        "{png}"
    );
    assert!(!png.contains("alpha "), "{png}");
    let jpg = info_of(&["--to", "latlong", "--size", "16"], "a.jpg", d);
    assert!(jpg.contains("format:    JPEG, baseline"), "{jpg}");
    let ktx = info_of(
        &["--to", "cube", "--size", "16", "--mips", "--zstd"],
        "a.ktx2",
        d,
    );
    assert!(ktx.contains("format:    KTX2, Zstandard"), "{ktx}");
    assert!(ktx.contains("levels:    5"), "{ktx}");
    let three = info_of(
        &[
            "--to",
            "latlong",
            "--size",
            "16",
            "--to-convention",
            "three",
        ],
        "t.exr",
        d,
    );
    assert!(three.contains("mirrorball.convention=three"), "{three}");
    let json = String::from_utf8(ok(&["info", "a.hdr", "--json"], d).stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["file_format"]["alpha"], false, "{json}");
    assert_eq!(v["file_format"]["levels"], 1, "{json}");
    // tiles and mip levels, as OpenImageIO writes them
    if std::process::Command::new("oiiotool")
        .arg("--help")
        .output()
        .is_ok()
    {
        ok(
            &[
                "convert",
                "-q",
                "builtin:sky",
                "big.exr",
                "--to",
                "latlong",
                "--size",
                "64",
            ],
            d,
        );
        let made = std::process::Command::new("oiiotool")
            .args(["big.exr", "-otex", "tex.exr"])
            .current_dir(d)
            .status()
            .unwrap();
        assert!(made.success());
        let tex = String::from_utf8(ok(&["info", "tex.exr"], d).stdout).unwrap();
        assert!(tex.contains("tiles, mip-mapped"), "{tex}");
        assert!(
            tex.contains("levels:    8"),
            "128 x 64 has 8 levels:\n{tex}"
        );
    }
}
