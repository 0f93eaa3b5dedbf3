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
