//! Running the real binary in a folder, for the CLI tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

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

/// The files in `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}
