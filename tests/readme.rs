//! Every command in the README's `sh` code blocks, run as written, block after block, in one
//! folder holding a copy of examples/: each must exit 0 without a panic or an "error" line.
//!
//! What is changed, and why: `cargo test` is skipped (it is the run this test belongs to),
//! `cargo run --release --` is the binary under test, and a `view` that would wait for a
//! person (no `--frames`, no `--script`) draws three frames and closes. GPU commands run on
//! the adapter there is (lavapipe in CI) and the viewer on an Xvfb of its own; where either is
//! missing outside CI, those commands are skipped with a note.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// The lines of each ```sh block of `readme`, with their line numbers.
fn sh_blocks(readme: &str) -> Vec<Vec<(usize, String)>> {
    let mut blocks = Vec::new();
    let mut current: Option<Vec<(usize, String)>> = None;
    for (i, line) in readme.lines().enumerate() {
        let fence = line.trim_start().starts_with("```");
        match (&mut current, fence) {
            (None, true) if line.trim() == "```sh" => current = Some(Vec::new()),
            (Some(_), true) => blocks.push(current.take().expect("open block")),
            (Some(b), false) if !line.trim().is_empty() => b.push((i + 1, line.to_string())),
            _ => {}
        }
    }
    assert!(current.is_none(), "README.md: a ```sh block is not closed");
    blocks
}

/// The command as the test runs it, or `None` for one it leaves out.
fn as_run(line: &str) -> Option<String> {
    let line = line.trim();
    if line.starts_with("cargo test") {
        return None;
    }
    let mut cmd = line.replacen("cargo run --release --", "mirrorball", 1);
    if cmd.starts_with("mirrorball view") && !cmd.contains("--frames") && !cmd.contains("--script")
    {
        cmd = cmd.replacen("mirrorball view", "mirrorball view --frames 3", 1);
    }
    Some(cmd)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("make the copy's folder");
    for entry in std::fs::read_dir(from).expect("read examples/") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy an example");
        }
    }
}

#[test]
fn every_readme_command_runs_as_written() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let blocks = sh_blocks(&readme);
    let dir = tempfile::tempdir().expect("temp dir");
    copy_dir(&root.join("examples"), &dir.path().join("examples"));
    let home = dir.path().join("home");
    std::fs::create_dir_all(&home).expect("home");

    let exe = Path::new(env!("CARGO_BIN_EXE_mirrorball"));
    let path = format!(
        "{}:{}",
        exe.parent().expect("the binary's folder").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let gpu = common::gpu().is_some();
    let x = common::xvfb::xvfb();

    let mut ran = 0;
    for block in &blocks {
        for (number, line) in block {
            let Some(cmd) = as_run(line) else { continue };
            let needs_gpu = cmd.contains("--gpu") || cmd.starts_with("mirrorball view");
            let needs_x = cmd.starts_with("mirrorball view");
            if (needs_gpu && !gpu) || (needs_x && x.is_none()) {
                eprintln!("README.md:{number}: skipped here (no GPU or no Xvfb): {cmd}");
                continue;
            }
            let mut run = Command::new("bash");
            run.args(["-c", &cmd])
                .current_dir(dir.path())
                .env("PATH", &path)
                .env("HOME", &home)
                .env("MANPAGER", "cat")
                .env_remove("WAYLAND_DISPLAY");
            match &x {
                Some(x) => run.env("DISPLAY", &x.display),
                None => run.env_remove("DISPLAY"),
            };
            let started = Instant::now();
            let out = run.output().expect("run bash");
            let err = String::from_utf8_lossy(&out.stderr);
            eprintln!(
                "README.md:{number}: {:.1} s: {cmd}",
                started.elapsed().as_secs_f64()
            );
            assert!(
                out.status.success(),
                "README.md:{number}: `{cmd}` exited {:?}:\n{err}",
                out.status.code()
            );
            assert!(
                !err.contains("panicked"),
                "README.md:{number}: panic:\n{err}"
            );
            let stray: Vec<&str> = err
                .lines()
                .filter(|l| l.to_lowercase().contains("error"))
                .collect();
            assert!(
                stray.is_empty(),
                "README.md:{number}: `{cmd}` succeeded but printed {stray:?}"
            );
            ran += 1;
        }
    }
    // the README has dozens of commands: a parse that found few would pass vacuously
    assert!(ran >= 40, "only {ran} README commands were found and run");
    // what the commands promise is there
    for made in [
        "render.png",
        "coarse.png",
        "traced.exr",
        "diff.png",
        "demo/index.html",
        "probe/posx.hdr",
        "faces/negz.hdr",
        "three/nz.hdr",
        "unity/front.png",
        "pano.exr",
        "turned.exr",
        "spec.ktx2",
        "assets/studio/specular.ktx2",
        "ibl/studio/studio_ibl.ktx",
        "public/studio/mirrorball_pmrem.js",
        "truth.exr",
        "mirrorball.bash",
    ] {
        assert!(
            dir.path().join(made).is_file(),
            "no {made} after the README's commands"
        );
    }
}
