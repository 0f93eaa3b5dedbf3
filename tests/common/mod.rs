//! Running the real binary in a folder, for the CLI tests.

#![allow(dead_code)]

pub mod engines;
pub mod xvfb;

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The GPU, or `None` (with a note) where there is none; under CI its absence fails the test.
pub fn gpu() -> Option<mirrorball_gpu::Gpu> {
    match mirrorball_gpu::Gpu::new() {
        Ok(g) => Some(g),
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping the GPU test: {e}");
            None
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    }
}

/// The binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mirrorball"))
}

/// Runs `mirrorball ARGS` in `dir`.
pub fn run(args: &[&str], dir: &Path) -> Output {
    bin()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run mirrorball")
}

/// Runs a command that must succeed.
pub fn ok(args: &[&str], dir: &Path) -> Output {
    let out = run(args, dir);
    assert!(
        out.status.success(),
        "mirrorball {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs a command that must fail with exit code 2, a message naming `name` and saying `what`,
/// and no panic; returns the message.
pub fn bad(args: &[&str], dir: &Path, name: &str, what: &str) -> String {
    let out = run(args, dir);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "mirrorball {args:?}: {err}");
    assert!(err.contains(name), "message should name {name}: {err}");
    assert!(
        err.to_lowercase().contains(&what.to_lowercase()),
        "message should say '{what}': {err}"
    );
    assert!(!err.contains("panicked"), "panic: {err}");
    err
}

/// The mean absolute RGB difference of the images `a` and `b` in `dir`.
pub fn files_mean_abs(dir: &Path, a: &str, b: &str) -> f64 {
    let read = |n: &str| mirrorball_io::read_image(&dir.join(n), 1 << 26).expect("an image");
    mirrorball_testkit::rgb_mean_abs(&read(a), &read(b))
}

/// The files in `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// The address space a hostile-input run gets: 4 GiB, less than the allocations the hostile
/// cases would make if they were followed.
pub const ADDRESS_SPACE: u64 = 1 << 32;

/// How long a hostile-input run may take before it counts as hanging.
pub const HANG: Duration = Duration::from_secs(15);

/// Runs `mirrorball ARGS` in `dir` under `prlimit --as=ADDRESS_SPACE_BYTES` (unlimited, with
/// a note, where prlimit is missing outside CI), killing it and failing the test after
/// [`HANG`]; returns its exit code and what it wrote to stderr.
pub fn run_limited(args: &[&str], dir: &Path, address_space: u64) -> (Option<i32>, String) {
    let bin = env!("CARGO_BIN_EXE_mirrorball");
    let prlimit = Command::new("prlimit")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let mut cmd = if prlimit {
        let mut c = Command::new("prlimit");
        c.arg(format!("--as={address_space}")).arg("--").arg(bin);
        c
    } else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs prlimit (util-linux)"
        );
        eprintln!("prlimit not found: running without an address-space limit");
        Command::new(bin)
    };
    let logs = tempfile::tempdir().unwrap();
    let log = logs.path().join("stderr");
    let mut child = cmd
        .args(args)
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", "2")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(File::create(&log).unwrap())
        .spawn()
        .expect("run mirrorball");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > HANG {
            child.kill().ok();
            child.wait().ok();
            panic!("mirrorball {args:?} ran for more than {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (status.code(), std::fs::read_to_string(&log).unwrap())
}
