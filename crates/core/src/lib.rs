//! mirrorball-core: the mathematics of environment mapping.
//!
//! - [`Projection`]: lat-long, cube, sphere map, angular probe and octahedral equal-area, each
//!   with direction to coordinate, coordinate to direction, validity and texel solid angle.
//! - [`Image`] and [`EnvMap`]: linear-light RGBA texels and mip chains.
//! - sampling ([`Filter`]): nearest, bilinear and trilinear, seamless across every edge;
//! - [`resample()`]: any projection to any other at any size, area-integrating when shrinking,
//!   with rotation and mirroring; [`Resampler`] gives the same texels a band of rows at a time
//!   ([`RowSource`]), for a writer that codes the output as it is computed;
//! - [`Environment`]: a map placed in the world (its orientation), looked up in world
//!   directions, with the sphere map of a view and the world-space cube and lat-long maps made
//!   from it;
//! - [`reflect`]: reflection vectors and the lookups of the lecture notes (sphere-map `(s, t)`,
//!   cube face and `(s, t)`, camera position from a view matrix).
//!
//! A built-in environment resampled into a cube map, and the same radiance read through
//! either map:
//!
//! ```
//! use mirrorball_core::{resample, Filter, Orientation, Procedural, Projection, ResampleOptions};
//! let sky = Procedural::Sky.render(Projection::LatLong, 128, 1, &Orientation::default());
//! let cube = resample(&sky, Projection::Cube, 64, &ResampleOptions::default(), &|_| {});
//! assert_eq!(cube.face_size(0), (64, 64));
//! let d = glam::DVec3::new(0.3, 0.5, -0.8).normalize();
//! let (a, b) = (sky.sample(d, Filter::Bilinear), cube.sample(d, Filter::Bilinear));
//! assert!((a - b).length() < 0.05 * a.length());
//! ```
//!
//! Conventions: world space is right-handed with +Y up; a camera with no rotation looks down
//! -Z with +X to its right. Images are stored top row first and texel centres sit at
//! half-integers. Pixel values are linear-light `f32`.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod angular;
pub mod compare;
pub mod convention;
pub mod cube;
mod environment;
mod envmap;
pub mod ibl;
mod image;
pub mod latlong;
mod limits;
pub mod memory;
pub mod octahedral;
mod procedural;
mod projection;
pub mod reflect;
mod resample;
mod rotation;
mod sample;
pub mod sphere;
pub mod srgb;
mod stats;

pub use convention::Convention;
pub use environment::Environment;
pub use envmap::{EnvMap, Hasher64, NotAMatcap, ShapeError};
pub use image::{set_zeroed_texels, zeroed_texels, Image, ImageRef, RowBand, RowSource};
pub use limits::{check_map_size, map_texels, SizeError, DEFAULT_MAX_TEXELS};
pub use memory::{MemoryError, DEFAULT_MAX_MEMORY};
pub use procedural::{sun_direction, Procedural};
pub use projection::{Projection, TexCoord, UnknownProjection};
pub use resample::{mip_levels_needed, resample, ResampleOptions, Resampler};
pub use rotation::Orientation;
pub use sample::{BilinearTaps, Filter};
pub use stats::ImageStats;
