//! Files written by mirrorball, validated by OpenImageIO's `iinfo -v --stats` (which decodes
//! every pixel). Skipped with a note when `iinfo` is not installed, unless `CI` is set.

mod common;

use glam::Vec4;
use mirrorball_core::Image;
use mirrorball_io::{write_image, ExrCompression, WriteOptions};
use std::path::Path;
use std::process::Command;

fn iinfo_available() -> bool {
    match Command::new("iinfo").arg("--help").output() {
        Ok(_) => true,
        Err(_) => {
            if std::env::var_os("CI").is_some() {
                panic!("iinfo (OpenImageIO) is not on PATH, and CI is set");
            }
            eprintln!("note: iinfo (OpenImageIO) is not on PATH; skipping the iinfo validation");
            false
        }
    }
}

/// Runs `iinfo -v --stats` and returns its output, failing the test when iinfo does.
fn iinfo(path: &Path) -> String {
    let out = Command::new("iinfo")
        .args(["-v", "--stats"])
        .arg(path)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "iinfo failed on {}:\n{text}",
        path.display()
    );
    assert!(
        !text.contains("ERROR"),
        "iinfo reports an error on {}:\n{text}",
        path.display()
    );
    // one space between words, whatever iinfo's column alignment
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A test image: a gradient with values above 1, and a constant column block.
fn image() -> Image {
    Image::from_fn(40, 20, |i, j| {
        if i < 20 {
            Vec4::new(0.5, 0.25, 2.0, 1.0)
        } else {
            Vec4::new(i as f32 / 8.0, j as f32 / 16.0, 0.125, 0.5)
        }
    })
}

#[test]
fn iinfo_reads_everything_mirrorball_writes() {
    if !iinfo_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let img = image();
    let mut cases: Vec<(String, WriteOptions, &str)> = vec![
        ("a.hdr".into(), WriteOptions::default(), "hdr"),
        ("p8.png".into(), WriteOptions::default(), "png"),
        (
            "p16.png".into(),
            WriteOptions {
                png_16bit: true,
                ..WriteOptions::default()
            },
            "png",
        ),
        ("j.jpg".into(), WriteOptions::default(), "jpeg"),
    ];
    for c in ExrCompression::ALL {
        for half in [false, true] {
            let name = format!("e_{c}_{}.exr", if half { "half" } else { "float" });
            let opts = WriteOptions {
                exr_half: half,
                exr_compression: c,
                ..WriteOptions::default()
            };
            cases.push((name, opts, "openexr"));
        }
    }
    // iinfo starts slowly: run the checks side by side
    std::thread::scope(|scope| {
        for (name, opts, format) in &cases {
            let (dir, img) = (dir.path(), &img);
            scope.spawn(move || {
                let path = dir.join(name);
                write_image(img, &path, opts).unwrap();
                let text = iinfo(&path);
                assert!(text.contains("40 x 20,"), "{name}: {text}");
                assert!(text.contains(format), "{name}: {text}");
                if name.ends_with(".exr") {
                    let c = opts.exr_compression.name();
                    assert!(
                        text.contains(&format!("compression: \"{c}\"")),
                        "{name}: {text}"
                    );
                    let sample = if opts.exr_half { "half" } else { "float" };
                    assert!(text.contains(sample), "{name}: {text}");
                }
            });
        }
    });
}

#[test]
fn iinfo_sees_the_values_written() {
    if !iinfo_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let img = Image::new(16, 8, Vec4::new(0.5, 0.25, 2.0, 1.0));
    // HDR and EXR are linear and these values are exact in both
    for name in ["c.hdr", "c.exr"] {
        let path = dir.path().join(name);
        write_image(&img, &path, &WriteOptions::default()).unwrap();
        let text = iinfo(&path);
        assert!(
            text.contains("Stats Min: 0.500000 0.250000 2.000000"),
            "{name}: {text}"
        );
        assert!(
            text.contains("Stats Max: 0.500000 0.250000 2.000000"),
            "{name}: {text}"
        );
    }
    // PNG holds sRGB codes: 0.5 -> 188, 0.25 -> 137, 2.0 clamps to 255
    let path = dir.path().join("c.png");
    write_image(&img, &path, &WriteOptions::default()).unwrap();
    let text = iinfo(&path);
    assert!(text.contains("Stats Min: 188 137 255 (of 255)"), "{text}");
}
