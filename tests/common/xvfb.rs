//! An X server of the test's own (Xvfb) for the window tests.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// An Xvfb server on a free display, stopped when dropped.
pub struct Xvfb {
    child: Child,
    pub display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `None` (with a note) where Xvfb is missing; under CI its absence fails the test.
pub fn xvfb() -> Option<Xvfb> {
    let found = Command::new("Xvfb")
        .arg("-help")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok();
    if !found {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs Xvfb (apt-get install xvfb)"
        );
        eprintln!("skipping: no Xvfb");
        return None;
    }
    // Xvfb picks a free display itself and writes its number to the pipe
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1024x768x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start Xvfb");
    let mut line = String::new();
    let stdout = child.stdout.take().expect("piped");
    std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut line)
        .expect("read the display number");
    let n: u32 = line.trim().parse().unwrap_or_else(|_| {
        let _ = child.kill();
        panic!("Xvfb did not start (it said '{line}')")
    });
    let server = Xvfb {
        child,
        display: format!(":{n}"),
    };
    // the socket is there once the number is written; wait for it anyway
    let started = Instant::now();
    while !Path::new(&format!("/tmp/.X11-unix/X{n}")).exists()
        && started.elapsed() < Duration::from_secs(10)
    {
        std::thread::sleep(Duration::from_millis(50));
    }
    Some(server)
}
