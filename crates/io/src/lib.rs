//! mirrorball-io: environment map files.
//!
//! - Formats: Radiance HDR (own RGBE codec, run-length and flat scanlines), OpenEXR (through
//!   the `exr` crate), PNG and JPEG (through the `image` crate), 8 and 16 bits with the exact
//!   sRGB curve (`mirrorball_core::srgb`). Pixel values in memory are linear-light `f32`; HDR and EXR files are linear,
//!   PNG and JPEG files sRGB-encoded.
//! - Layouts ([`Layout`]): lat-long, cube faces (six files through a `{face}` pattern, or the
//!   `N` x `6N` stack), horizontal and vertical crosses and strips, sphere, angular and
//!   octahedral maps; [`detect_layout`] tells the unambiguous ones from the image's shape.
//! - Safety: only regular files are read, header first; the sizes a file declares are checked
//!   against a texel limit and against the file's length (a header that declares more than
//!   the file can hold is truncated or corrupt) before anything is allocated for them,
//!   malformed files give errors (never panics), writes are atomic (temporary file and
//!   rename) and [`check_output_not_input`] refuses to overwrite an input.
//!
//! Errors ([`IoError`]) start with the file's path and say what is wrong; [`IoError::is_bad_input`]
//! separates problems with the files or arguments from failures of the system.
//!
//! Reading a map, resampling it and writing it as six cube faces (all six or none):
//!
//! ```
//! use mirrorball_core::{resample, Orientation, Procedural, Projection, ResampleOptions};
//! use mirrorball_io::{read_env, write_env, write_image, Layout, ReadOptions, WriteOptions};
//! let dir = tempfile::tempdir()?;
//! let sky = Procedural::Sky.render(Projection::LatLong, 64, 1, &Orientation::default());
//! let path = dir.path().join("sky.exr");
//! write_image(sky.base(), &path, &WriteOptions::default())?;
//! let map = read_env(path.to_str().unwrap(), &ReadOptions::default())?;
//! assert_eq!(map.projection(), Projection::LatLong); // 2:1 tells the layout
//! let cube = resample(&map, Projection::Cube, 32, &ResampleOptions::default(), &|_| {});
//! let faces = dir.path().join("{face}.hdr");
//! let written = write_env(&cube, faces.to_str().unwrap(), Layout::Faces, &WriteOptions::default())?;
//! assert_eq!(written.len(), 6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Cube faces follow the OpenGL / Vulkan / D3D / KTX face table (faces +X -X +Y -Y +Z -Z,
//! file tokens posx negx posy negy posz negz), every face unrotated except -Z in the vertical
//! cross, which is turned by 180 degrees.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod dds;
mod deflate;
mod describe;
mod error;
mod exr_bounds;
mod exr_scan;
mod exr_zip;
mod gpu_format;
mod hdr;
pub mod ktx1;
pub mod ktx2;
mod layout;
mod ldr;
mod lighting_file;
pub mod metadata;
mod openexr;
mod output_set;
mod read;
mod rgbe;
mod staged;
mod tonemap;
mod write;
mod write_rows;

pub use describe::{describe, ktx2_info, FileInfo};
pub use error::{IoError, LayoutError, UnknownName};
pub use gpu_format::GpuFormat;
pub use layout::{detect_layout, env_to_image, image_to_env, Layout};
pub use lighting_file::{decode_lighting, encode_lighting};
pub use openexr::ExrCompression;
pub use output_set::OutputSet;
pub use read::{
    check_finite, crop_disc, decode_image, expand_faces, has_faces, read_env, read_env_with,
    read_image, read_image_with, read_ktx2, Disc, ReadOptions, FACE_SCHEMES,
};
pub use tonemap::Tonemap;
pub use write::{
    check_output_not_files, check_output_not_input, format_from_path, make_output_folders,
    write_env, write_env_with, write_image, Format, MadeFolders, OnProgress, WriteOptions,
};
pub use write_rows::{write_env_rows, writes_rows};
