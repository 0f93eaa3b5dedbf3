//! The viewer's scripts: camera moves, key presses, settings, dropped files and screenshots,
//! one command a frame, so tests and demos drive the window without a person.
//!
//! ```text
//! # comments and blank lines are skipped
//! orbit 30 -10        # turn the camera around its target: yaw and pitch in degrees
//! zoom 0.8            # the distance to the target times 0.8
//! pan 0.1 0           # move the target by a share of the distance, right and up
//! key 2               # as if the key were pressed (see `mirrorball view --help`)
//! set blend mix:0.8   # mapping, per-vertex, blend, fresnel, roughness, metallic,
//!                     # background-blur, freeze, exposure, tonemap, env-yaw, panel
//! drop studio.hdr     # as if the file were dropped on the window
//! resize 320 240      # ask for a new window size (0 0 is allowed)
//! wait 3              # draw 3 frames doing nothing else
//! screenshot out.png  # write the picture without the panel (as `render` would)
//! grab window.png     # write the window as shown, panel included
//! quit
//! ```

use anyhow::{bail, Context, Result};
use std::path::Path;

/// One step of a script.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Yaw and pitch in degrees.
    Orbit(f32, f32),
    /// Distance factor.
    Zoom(f32),
    /// Target moved right and up, in units of the distance.
    Pan(f32, f32),
    /// A key by name.
    Key(String),
    /// A setting and its value.
    Set(String, String),
    /// A file dropped on the window.
    Drop(String),
    /// A window size request.
    Resize(u32, u32),
    /// Frames to draw.
    Wait(u32),
    /// A screenshot's path.
    Screenshot(String),
    /// A grab of the window's path.
    Grab(String),
    /// Close the window.
    Quit,
}

/// The settings `set` knows.
pub const SETTINGS: [&str; 14] = [
    "mapping",
    "per-vertex",
    "blend",
    "fresnel",
    "roughness",
    "metallic",
    "background-blur",
    "freeze",
    "parallax",
    "wireframes",
    "exposure",
    "tonemap",
    "env-yaw",
    "panel",
];

fn num<T: std::str::FromStr>(s: Option<&str>, what: &str) -> Result<T> {
    let s = s.with_context(|| format!("missing {what}"))?;
    s.parse()
        .map_err(|_| anyhow::anyhow!("{what} '{s}' is not a number"))
}

fn finite(v: f32, what: &str) -> Result<f32> {
    if v.is_finite() {
        Ok(v)
    } else {
        bail!("{what} must be finite")
    }
}

/// Parses one line (`None` for blank lines and comments).
pub fn parse_line(line: &str) -> Result<Option<Command>> {
    let line = line.split('#').next().unwrap_or("").trim();
    if line.is_empty() {
        return Ok(None);
    }
    let mut words = line.split_whitespace();
    let verb = words.next().unwrap_or("");
    let rest: Vec<&str> = words.collect();
    let arg = |k: usize| rest.get(k).copied();
    let cmd = match verb {
        "orbit" => Command::Orbit(
            finite(num(arg(0), "yaw")?, "yaw")?,
            finite(num(arg(1), "pitch")?, "pitch")?,
        ),
        "zoom" => {
            let f: f32 = num(arg(0), "zoom factor")?;
            if !(f.is_finite() && f > 0.0) {
                bail!("the zoom factor must be above 0");
            }
            Command::Zoom(f)
        }
        "pan" => Command::Pan(
            finite(num(arg(0), "right")?, "right")?,
            finite(num(arg(1), "up")?, "up")?,
        ),
        "key" => Command::Key(arg(0).context("missing the key")?.to_string()),
        "set" => {
            let name = arg(0).context("missing the setting")?;
            if !SETTINGS.contains(&name) {
                bail!("unknown setting '{name}' (one of {})", SETTINGS.join(", "));
            }
            let value = arg(1).with_context(|| format!("missing the value of {name}"))?;
            Command::Set(name.to_string(), value.to_string())
        }
        "drop" => Command::Drop(rest.join(" ")).validate_path()?,
        "resize" => Command::Resize(num(arg(0), "width")?, num(arg(1), "height")?),
        "wait" => Command::Wait(num(arg(0), "frames")?),
        "screenshot" => Command::Screenshot(rest.join(" ")).validate_path()?,
        "grab" => Command::Grab(rest.join(" ")).validate_path()?,
        "quit" => Command::Quit,
        v => bail!(
            "unknown command '{v}' (orbit, zoom, pan, key, set, drop, resize, wait, screenshot, \
             grab, quit)"
        ),
    };
    let expected = match &cmd {
        Command::Orbit(..) | Command::Pan(..) | Command::Resize(..) => 2,
        Command::Set(..) => 2,
        Command::Quit => 0,
        Command::Drop(_) | Command::Screenshot(_) | Command::Grab(_) => rest.len(),
        _ => 1,
    };
    if rest.len() != expected {
        bail!(
            "'{verb}' takes {expected} argument{}, got {}",
            if expected == 1 { "" } else { "s" },
            rest.len()
        );
    }
    Ok(Some(cmd))
}

impl Command {
    fn validate_path(self) -> Result<Command> {
        match &self {
            Command::Drop(p) | Command::Screenshot(p) | Command::Grab(p) if p.is_empty() => {
                bail!("missing the path")
            }
            _ => Ok(self),
        }
    }
}

/// Reads a script file; errors name the file and the line.
pub fn load(path: &Path) -> Result<Vec<Command>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the script", path.display()))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        match parse_line(line) {
            Ok(Some(c)) => out.push(c),
            Ok(None) => {}
            Err(e) => {
                return Err(
                    crate::common::UsageError(format!("{}:{}: {e}", path.display(), k + 1)).into(),
                )
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_parse_and_bad_ones_say_why() {
        assert_eq!(parse_line("  # nothing").unwrap(), None);
        assert_eq!(
            parse_line("orbit 30 -10 # turn").unwrap(),
            Some(Command::Orbit(30.0, -10.0))
        );
        assert_eq!(
            parse_line("set blend mix:0.8").unwrap(),
            Some(Command::Set("blend".into(), "mix:0.8".into()))
        );
        assert_eq!(
            parse_line("screenshot a b.png").unwrap(),
            Some(Command::Screenshot("a b.png".into()))
        );
        assert_eq!(parse_line("quit").unwrap(), Some(Command::Quit));
        for (bad, why) in [
            ("orbit 30", "pitch"),
            ("orbit 30 x", "not a number"),
            ("zoom 0", "above 0"),
            ("zoom nan", "above 0"),
            ("set colour red", "unknown setting"),
            ("fly 1", "unknown command"),
            ("wait 1 2", "takes 1 argument"),
            ("screenshot", "missing the path"),
            ("quit now", "takes 0 arguments"),
        ] {
            let e = parse_line(bad).unwrap_err().to_string();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }
}
