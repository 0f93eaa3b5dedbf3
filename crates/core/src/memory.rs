//! One memory budget for the whole process, checked before every large allocation.
//!
//! Decoding, resampling, rendering and mesh building each ask [`reserve`] before they allocate
//! a large buffer: the bytes they are about to take, added to the bytes the process already
//! holds, must stay within the limit ([`set_max_memory`], [`DEFAULT_MAX_MEMORY`] = 4 GiB by
//! default). What the process holds is counted by an allocator that reports to [`note_alloc`]
//! and [`note_free`]; the `mirrorball` binary installs one. Without it (a library user's
//! program, the unit tests) nothing is counted as held and each request is checked on its own.

use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

/// The default memory limit: 4 GiB.
pub const DEFAULT_MAX_MEMORY: u64 = 4 << 30;

static LIMIT: AtomicU64 = AtomicU64::new(DEFAULT_MAX_MEMORY);
static LIVE: AtomicU64 = AtomicU64::new(0);
static PEAK: AtomicU64 = AtomicU64::new(0);

/// Sets the process's memory limit in bytes.
pub fn set_max_memory(bytes: u64) {
    LIMIT.store(bytes, Ordering::Relaxed);
}

/// The process's memory limit in bytes.
pub fn max_memory() -> u64 {
    LIMIT.load(Ordering::Relaxed)
}

/// Counts `bytes` allocated (called by a counting global allocator).
#[inline]
pub fn note_alloc(bytes: usize) {
    let now = LIVE.fetch_add(bytes as u64, Ordering::Relaxed) + bytes as u64;
    if now > PEAK.load(Ordering::Relaxed) {
        PEAK.fetch_max(now, Ordering::Relaxed);
    }
}

/// Counts `bytes` freed (called by a counting global allocator).
#[inline]
pub fn note_free(bytes: usize) {
    LIVE.fetch_sub(bytes as u64, Ordering::Relaxed);
}

/// The bytes the process holds now, as counted (0 without a counting allocator).
pub fn held_bytes() -> u64 {
    LIVE.load(Ordering::Relaxed)
}

/// The most bytes the process has held at once, as counted.
pub fn peak_bytes() -> u64 {
    PEAK.load(Ordering::Relaxed)
}

/// A request that would take the process over its memory limit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryError {
    /// What the memory is for ("decoding the image", "the cube map").
    pub what: String,
    /// The bytes asked for.
    pub bytes: u64,
    /// The bytes already held when they were asked for (named in the message from 1 MiB on).
    pub held: u64,
    /// The limit.
    pub limit: u64,
}

impl fmt::Display for MemoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} needs {}", self.what, format_bytes(self.bytes))?;
        if self.held >= 1 << 20 {
            write!(f, " more (with {} already in use)", format_bytes(self.held))?;
        }
        write!(f, ", over the memory limit of {}", format_bytes(self.limit))
    }
}

impl std::error::Error for MemoryError {}

/// `Ok` when `bytes` more for `what` keep the process within its memory limit.
pub fn reserve(what: &str, bytes: u64) -> Result<(), MemoryError> {
    check(what, bytes, held_bytes(), max_memory())
}

/// `Ok` when `bytes` for `what` on top of `held` stay within `limit`.
pub fn check(what: &str, bytes: u64, held: u64, limit: u64) -> Result<(), MemoryError> {
    if held.saturating_add(bytes) > limit {
        return Err(MemoryError {
            what: what.to_string(),
            bytes,
            held,
            limit,
        });
    }
    Ok(())
}

/// The bytes of `texels` texels of `bytes_per_texel` each, saturating.
pub fn texel_bytes(texels: u64, bytes_per_texel: u64) -> u64 {
    texels.saturating_mul(bytes_per_texel)
}

/// `bytes` in the largest binary unit that keeps it at or above 1, to three figures.
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut k = 0;
    while v >= 1024.0 && k + 1 < UNITS.len() {
        v /= 1024.0;
        k += 1;
    }
    if k == 0 {
        format!("{bytes} bytes")
    } else if v >= 100.0 {
        format!("{v:.0} {}", UNITS[k])
    } else if v >= 10.0 {
        format!("{v:.1} {}", UNITS[k])
    } else {
        format!("{v:.2} {}", UNITS[k])
    }
}

/// Parses a size in bytes: a number with an optional unit, `K`, `M`, `G` or `T` (binary
/// multiples, with or without `i` and `B`: `512M`, `4GiB`, `1.5G`).
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("'{text}' is not a size (a number of bytes, or with K, M, G or T)"))?;
    let shift = match unit.trim().to_ascii_uppercase().as_str() {
        "" | "B" => 0,
        "K" | "KB" | "KIB" => 10,
        "M" | "MB" | "MIB" => 20,
        "G" | "GB" | "GIB" => 30,
        "T" | "TB" | "TIB" => 40,
        other => return Err(format!("'{other}' is not a unit of size (K, M, G or T)")),
    };
    let bytes = value * (1u64 << shift) as f64;
    if !bytes.is_finite() || bytes < 1.0 || bytes > u64::MAX as f64 {
        return Err(format!("'{text}' is not a size between 1 byte and 16 EiB"));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_checked_against_what_is_held() {
        assert!(check("a", 10, 0, 10).is_ok());
        let e = check("the cube map", 3 << 30, 2 << 30, 4 << 30).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the cube map needs 3.00 GiB more (with 2.00 GiB already in use), over the memory \
             limit of 4.00 GiB"
        );
        assert!(check("x", u64::MAX, 1, u64::MAX - 1).is_err());
        let alone = check("decoding", 5 << 30, 0, 4 << 30).unwrap_err();
        assert_eq!(
            alone.to_string(),
            "decoding needs 5.00 GiB, over the memory limit of 4.00 GiB"
        );
    }

    #[test]
    fn sizes_parse_with_binary_units() {
        assert_eq!(parse_bytes("4G"), Ok(4 << 30));
        assert_eq!(parse_bytes("4GiB"), Ok(4 << 30));
        assert_eq!(parse_bytes("512m"), Ok(512 << 20));
        assert_eq!(parse_bytes("1.5G"), Ok(3 << 29));
        assert_eq!(parse_bytes("1000"), Ok(1000));
        assert!(parse_bytes("0").is_err());
        assert!(parse_bytes("4X").is_err());
        assert!(parse_bytes("G").is_err());
        assert!(parse_bytes("1e30T").is_err());
        assert_eq!(format_bytes(1536), "1.50 KiB");
        assert_eq!(format_bytes(5_637_144_576), "5.25 GiB");
        assert_eq!(format_bytes(12), "12 bytes");
    }
}
