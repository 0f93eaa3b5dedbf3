//! Errors of reading and writing environment map files.
//!
//! One enum, [`IoError`], by category (as image-rs's `ImageError`). Every message starts with
//! the path of the file concerned, then says what is wrong with it:
//! `cross.png: a horizontal cross must be 4:3 ...`, `in.hdr: truncated: scanline 12 of 512
//! ends early`. [`IoError::is_bad_input`] tells errors caused by the files or the arguments
//! (which a command line reports with exit status 2) from failures of the system (status 1).

use mirrorball_core::Projection;
use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use crate::layout::Layout;

/// An image does not have the shape its layout needs, or a map cannot be stored in a layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LayoutError {
    /// The image's size does not fit the layout.
    Shape {
        /// The layout asked for.
        layout: Layout,
        /// Width of the image offered.
        width: u32,
        /// Height of the image offered.
        height: u32,
    },
    /// One of six cube face files is not square, or not the size of the first.
    Face {
        /// Width of the face.
        width: u32,
        /// Height of the face.
        height: u32,
        /// Edge of the first face, when this one differs from it.
        first: Option<u32>,
    },
    /// The map's projection is not the layout's projection (resample it first).
    Projection {
        /// The layout asked for.
        layout: Layout,
        /// The projection of the map offered.
        projection: Projection,
    },
}

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LayoutError::Shape {
                layout,
                width,
                height,
            } => {
                let need = match layout {
                    Layout::LatLong => "a lat-long map must be 2:1 (2N x N)",
                    Layout::Faces => {
                        "a cube map in one image must be six square faces stacked top to \
                         bottom (N x 6N)"
                    }
                    Layout::HCross => "a horizontal cross must be 4:3 with a face size N (4N x 3N)",
                    Layout::VCross => "a vertical cross must be 3:4 with a face size N (3N x 4N)",
                    Layout::HStrip => "a horizontal strip must be 6:1 with a face size N (6N x N)",
                    Layout::VStrip => "a vertical strip must be 1:6 with a face size N (N x 6N)",
                    Layout::Sphere => "a sphere map must be square (N x N)",
                    Layout::Angular => "an angular map must be square (N x N)",
                    Layout::Octahedral => "an octahedral map must be square (N x N)",
                };
                write!(f, "{need}, got {width}x{height}")
            }
            LayoutError::Face {
                width,
                height,
                first: None,
            } => write!(f, "a cube face must be square, got {width}x{height}"),
            LayoutError::Face {
                width,
                height,
                first: Some(n),
            } => write!(
                f,
                "all six cube faces must have the same size: this one is {width}x{height}, \
                 the first is {n}x{n}"
            ),
            LayoutError::Projection { layout, projection } => write!(
                f,
                "a {projection} map cannot be stored as {} (it needs a {} map)",
                layout.name(),
                layout.projection()
            ),
        }
    }
}

impl std::error::Error for LayoutError {}

/// A name that is not one of a closed set (a layout, a tone map, an EXR compression).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// What was being named ("layout", "tone map", "EXR compression").
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The names accepted.
    pub expected: &'static [&'static str],
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} \"{}\" (expected one of: {})",
            self.what,
            self.name,
            self.expected.join(", ")
        )
    }
}

impl std::error::Error for UnknownName {}

/// An error reading or writing a file. Every message starts with the file's path.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be opened or read (missing, no permission, not a regular file: a
    /// directory, a named pipe, a device).
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The file could not be written (missing directory, disk full, no permission).
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The file ends before its data does.
    #[error("{}: truncated: {what}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where it ends early ("scanline 12 of 512 ends early").
        what: String,
    },
    /// The file's content is malformed.
    #[error("{}: {message}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The file declares more texels than the limit allows; nothing was allocated for them.
    #[error(
        "{}: declares {width}x{height} texels ({}), over the limit of {limit}",
        path.display(),
        count(*width, *height)
    )]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Declared width.
        width: u64,
        /// Declared height.
        height: u64,
        /// The limit in texels.
        limit: u64,
    },
    /// Decoding the file would take the process over its memory budget; nothing was allocated
    /// for its texels.
    #[error("{}: {source}", path.display())]
    Memory {
        /// The file.
        path: PathBuf,
        /// The request and the budget.
        source: mirrorball_core::MemoryError,
    },
    /// The file is valid but uses a feature mirrorball does not read or write.
    #[error("{}: {message}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The feature and what is supported instead.
        message: String,
    },
    /// The format could not be told from the content or the extension.
    #[error("{}: {message}", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// What was found.
        message: String,
    },
    /// The image does not fit its cube layout or projection.
    #[error("{}: {source}", path.display())]
    Layout {
        /// The file.
        path: PathBuf,
        /// The shape problem.
        source: LayoutError,
    },
    /// A path or option does not fit what is asked (a `{face}` pattern where none is allowed,
    /// none where one is needed, a square image with no layout named).
    #[error("{}: {message}", path.display())]
    Usage {
        /// The path as given.
        path: PathBuf,
        /// What to change.
        message: String,
    },
    /// Decoding the file needs more memory than the texel limit allows.
    #[error("{}: decoding needs more memory than the limit allows ({message})", path.display())]
    DecodeLimit {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// The layout of an image cannot be told from its shape and none was named.
    #[error(
        "{}: {}",
        path.display(),
        if width == height {
            format!("a square {width}x{height} image may be a sphere, angular or octahedral map; its layout must be named")
        } else {
            format!("cannot tell the layout of a {width}x{height} image (lat-long is 2:1, crosses 4:3 or 3:4, strips 6:1 or 1:6); its layout must be named")
        }
    )]
    UnknownLayout {
        /// The file.
        path: PathBuf,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// The map holds NaN or infinite texels, which would spread into every output.
    #[error("{}: {nan} texels are NaN and {inf} are infinite", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// NaN texels.
        nan: u64,
        /// Infinite texels.
        inf: u64,
    },
    /// Values that the output format cannot hold as finite numbers (after the exposure).
    #[error(
        "{}: {texels} texels would not be finite in the file: after the exposure they exceed \
         the largest {largest}",
        path.display()
    )]
    Unrepresentable {
        /// The output file.
        path: PathBuf,
        /// How many texels have such a value.
        texels: u64,
        /// The largest value the format holds, in words.
        largest: &'static str,
    },
    /// An output would overwrite one of the inputs.
    #[error("{}: is also an input; refusing to overwrite it", path.display())]
    SameAsInput {
        /// The output path.
        path: PathBuf,
    },
}

/// `10000000000` as `1e10`, `3000` as `3e3`: the texel count in scientific notation.
fn count(width: u64, height: u64) -> String {
    let n = width as f64 * height as f64;
    format!("{n:e}")
}

impl IoError {
    /// True for errors caused by the input files or the arguments (exit status 2 on the
    /// command line): everything except failures of the system while writing (a full disk, no
    /// permission). A missing output directory counts as bad input.
    pub fn is_bad_input(&self) -> bool {
        match self {
            IoError::Write { source, .. } => source.kind() == io::ErrorKind::NotFound,
            _ => true,
        }
    }

    /// The path of the file concerned.
    pub fn path(&self) -> &Path {
        match self {
            IoError::Read { path, .. }
            | IoError::Write { path, .. }
            | IoError::Truncated { path, .. }
            | IoError::Corrupt { path, .. }
            | IoError::TooLarge { path, .. }
            | IoError::Memory { path, .. }
            | IoError::Unsupported { path, .. }
            | IoError::UnknownFormat { path, .. }
            | IoError::Layout { path, .. }
            | IoError::Usage { path, .. }
            | IoError::DecodeLimit { path, .. }
            | IoError::UnknownLayout { path, .. }
            | IoError::NonFinite { path, .. }
            | IoError::Unrepresentable { path, .. }
            | IoError::SameAsInput { path } => path,
        }
    }

    pub(crate) fn corrupt(path: &Path, message: impl Into<String>) -> Self {
        IoError::Corrupt {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    pub(crate) fn truncated(path: &Path, what: impl Into<String>) -> Self {
        IoError::Truncated {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }

    pub(crate) fn unsupported(path: &Path, message: impl Into<String>) -> Self {
        IoError::Unsupported {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    pub(crate) fn usage(path: &Path, message: impl Into<String>) -> Self {
        IoError::Usage {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    pub(crate) fn write(path: &Path, source: io::Error) -> Self {
        IoError::Write {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Fails with [`IoError::TooLarge`] when `width * height` exceeds `limit`.
    pub(crate) fn check_size(path: &Path, width: u64, height: u64, limit: u64) -> Result<(), Self> {
        if width.saturating_mul(height) > limit {
            return Err(IoError::TooLarge {
                path: path.to_path_buf(),
                width,
                height,
                limit,
            });
        }
        Ok(())
    }

    /// Fails with [`IoError::Memory`] when decoding a `width` x `height` image that takes
    /// `bytes_per_texel` bytes a texel at its peak, plus `extra` bytes, does not fit in the
    /// memory budget.
    pub(crate) fn check_memory(
        path: &Path,
        width: u64,
        height: u64,
        bytes_per_texel: u64,
        extra: u64,
    ) -> Result<(), Self> {
        use mirrorball_core::memory;
        let what = format!("decoding its {width}x{height} texels");
        let bytes = memory::texel_bytes(width.saturating_mul(height), bytes_per_texel);
        memory::reserve(&what, bytes.saturating_add(extra)).map_err(|source| IoError::Memory {
            path: path.to_path_buf(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_large_message_names_path_count_and_limit() {
        let e = IoError::check_size(Path::new("big.exr"), 100_000, 100_000, 1 << 28).unwrap_err();
        assert_eq!(
            e.to_string(),
            "big.exr: declares 100000x100000 texels (1e10), over the limit of 268435456"
        );
        assert!(e.is_bad_input());
        assert!(IoError::check_size(Path::new("a"), 1 << 14, 1 << 14, 1 << 28).is_ok());
    }

    #[test]
    fn write_failures_are_not_bad_input_unless_the_directory_is_missing() {
        let full = IoError::write(Path::new("o.hdr"), io::Error::other("disk full"));
        assert!(!full.is_bad_input());
        let missing = IoError::write(Path::new("o.hdr"), io::ErrorKind::NotFound.into());
        assert!(missing.is_bad_input());
        assert!(missing.to_string().starts_with("o.hdr: cannot write: "));
    }

    #[test]
    fn layout_messages() {
        let e = LayoutError::Shape {
            layout: Layout::HCross,
            width: 1000,
            height: 700,
        };
        assert_eq!(
            e.to_string(),
            "a horizontal cross must be 4:3 with a face size N (4N x 3N), got 1000x700"
        );
        let e = LayoutError::Projection {
            layout: Layout::VCross,
            projection: Projection::LatLong,
        };
        assert_eq!(
            e.to_string(),
            "a latlong map cannot be stored as vcross (it needs a cube map)"
        );
    }
}
