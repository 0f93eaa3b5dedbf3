//! Upper bounds on the maps mirrorball makes, checked before anything is allocated.
//!
//! A map's size is counted in texels (every face, level 0; a mip chain adds a third). The
//! default limit, [`DEFAULT_MAX_TEXELS`] = 2^28, is a 16384 x 16384 image: 4 GiB of `f32`
//! RGBA texels, the most one map may take on a machine of a few times that.

use crate::memory::{self, MemoryError};
use crate::Projection;
use std::fmt;

/// The default limit on the texels of one map: 2^28, a 16384 x 16384 image.
pub const DEFAULT_MAX_TEXELS: u64 = 1 << 28;

/// A map size that cannot be made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SizeError {
    /// A size of zero.
    Zero {
        /// What the size is of ("the cube map", "the sphere map").
        what: String,
    },
    /// More texels than the limit allows.
    TooLarge {
        /// What the size is of.
        what: String,
        /// The size asked for, as [`Projection::image_size`] takes it.
        size: u32,
        /// The texels a map of that size holds.
        texels: u64,
        /// The limit.
        limit: u64,
    },
    /// More memory than the process's budget has left ([`crate::memory`]).
    Memory(MemoryError),
}

impl fmt::Display for SizeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SizeError::Zero { what } => write!(f, "{what} needs a size of at least 1"),
            SizeError::TooLarge {
                what,
                size,
                texels,
                limit,
            } => write!(
                f,
                "{what} of size {size} would have {texels} texels, over the limit of {limit}"
            ),
            SizeError::Memory(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for SizeError {}

/// The texels of a `projection` map of `size` (every face), saturating at `u64::MAX`.
pub fn map_texels(projection: Projection, size: u32) -> u64 {
    let s = size as u128;
    let n = match projection {
        Projection::LatLong => 2 * s * s,
        Projection::Cube => 6 * s * s,
        _ => s * s,
    };
    n.min(u64::MAX as u128) as u64
}

/// Whether the image of a `projection` map of `size` has sides that fit in `u32` (a cube map
/// is `size` x `6 size`, a lat-long map `2 size` x `size`).
fn sides_fit(projection: Projection, size: u32) -> bool {
    let k = match projection {
        Projection::Cube => 6,
        Projection::LatLong => 2,
        _ => 1,
    };
    size as u64 * k <= u32::MAX as u64
}

/// `Ok` when a `projection` map of `size` (what it is of: `what`) is at least 1, holds at
/// most `limit` texels, and its `f32` RGBA texels fit in the process's memory budget.
pub fn check_map_size(
    what: &str,
    projection: Projection,
    size: u32,
    limit: u64,
) -> Result<(), SizeError> {
    if size == 0 {
        return Err(SizeError::Zero { what: what.into() });
    }
    let texels = map_texels(projection, size);
    if texels > limit || !sides_fit(projection, size) {
        return Err(SizeError::TooLarge {
            what: what.into(),
            size,
            texels,
            limit,
        });
    }
    memory::reserve(what, memory::texel_bytes(texels, 16)).map_err(SizeError::Memory)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_counted_without_overflow_and_checked() {
        assert_eq!(
            map_texels(Projection::Sphere, u32::MAX),
            (u32::MAX as u64).pow(2)
        );
        assert_eq!(map_texels(Projection::LatLong, 3_037_000_500), u64::MAX);
        // a lat-long of 3037000500 rows: 2 N^2 wraps in u64 arithmetic, its 2N wide rows do
        // not fit in 32 bits
        let huge = check_map_size("l", Projection::LatLong, 3_037_000_500, u64::MAX);
        assert!(huge.is_err());
        assert_eq!(map_texels(Projection::LatLong, 1024), 2 * 1024 * 1024);
        assert!(check_map_size("c", Projection::Cube, 6688, DEFAULT_MAX_TEXELS).is_ok());
        let e = check_map_size("the cube map", Projection::Cube, 32768, DEFAULT_MAX_TEXELS);
        assert_eq!(
            e.unwrap_err().to_string(),
            "the cube map of size 32768 would have 6442450944 texels, over the limit of 268435456"
        );
        let zero = check_map_size("the sphere map", Projection::Sphere, 0, DEFAULT_MAX_TEXELS);
        assert_eq!(
            zero.unwrap_err().to_string(),
            "the sphere map needs a size of at least 1"
        );
    }
}
