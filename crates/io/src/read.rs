//! Reading images and environment maps from files.
//!
//! [`read_image`] tells the format by the file's first bytes (the EXR magic number, the PNG
//! signature, a JPEG start-of-image marker, Radiance's `#?`), and only when they say nothing by
//! the extension (`.hdr`/`.pic`, `.exr`, `.png`, `.jpg`/`.jpeg`), so a misnamed file still
//! reads. Every decoder checks the size the file declares against the texel limit before it
//! allocates texels.
//!
//! [`read_env`] adds the layout: a path with `{face}` reads six square cube faces
//! (posx negx posy negy posz negz); any other path is one image whose layout is the one asked
//! for or, when none is, the one its shape says ([`detect_layout`]).

use crate::error::{IoError, LayoutError};
use crate::layout::{detect_layout, image_to_env, Layout};
use crate::{hdr, ldr, openexr};
use mirrorball_core::cube::FACE_TOKENS;
use mirrorball_core::{EnvMap, Image};
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The placeholder a path pattern names cube faces with.
pub const FACE_PLACEHOLDER: &str = "{face}";

/// Options for [`read_env`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadOptions {
    /// The layout of the file; `None` (the default) tells it from the image's shape.
    pub layout: Option<Layout>,
    /// The most texels a file may declare (per file); larger files are refused before anything
    /// is allocated. Default `1 << 28` (a 16384 x 16384 image, 4 GiB of texels).
    pub max_texels: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            layout: None,
            max_texels: 1 << 28,
        }
    }
}

/// The six paths of a `{face}` pattern, in face order (every `{face}` replaced by posx, negx,
/// posy, negy, posz, negz); `None` when the pattern has no `{face}`.
pub fn expand_faces(pattern: &str) -> Option<[PathBuf; 6]> {
    pattern.contains(FACE_PLACEHOLDER).then(|| {
        std::array::from_fn(|k| PathBuf::from(pattern.replace(FACE_PLACEHOLDER, FACE_TOKENS[k])))
    })
}

/// The file formats mirrorball reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Hdr,
    Exr,
    Png,
    Jpeg,
}

fn kind_of(bytes: &[u8], path: &Path) -> Option<Kind> {
    if openexr::sniff(bytes) {
        return Some(Kind::Exr);
    }
    if ldr::sniff_png(bytes) {
        return Some(Kind::Png);
    }
    if ldr::sniff_jpeg(bytes) {
        return Some(Kind::Jpeg);
    }
    if hdr::sniff(bytes) {
        return Some(Kind::Hdr);
    }
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "hdr" | "pic" | "rgbe" => Some(Kind::Hdr),
        "exr" => Some(Kind::Exr),
        "png" => Some(Kind::Png),
        "jpg" | "jpeg" => Some(Kind::Jpeg),
        _ => None,
    }
}

/// Reads an image file (Radiance HDR, OpenEXR, PNG or JPEG) as linear light, refusing files
/// that declare more than `max_texels` texels.
pub fn read_image(path: &Path, max_texels: u64) -> Result<Image, IoError> {
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut file = File::open(path).map_err(read_error)?;
    // enough of the start to tell the format by
    let mut head = Vec::with_capacity(16);
    (&mut file)
        .take(16)
        .read_to_end(&mut head)
        .map_err(read_error)?;
    if head.is_empty() {
        return Err(IoError::corrupt(path, "the file is empty"));
    }
    let kind = match kind_of(&head, path) {
        // EXR files are large and read in blocks: stream them
        Some(Kind::Exr) => {
            let len = file.metadata().map_err(read_error)?.len();
            return openexr::read_file(&file, len, path, max_texels);
        }
        Some(kind) => kind,
        None => {
            return Err(IoError::UnknownFormat {
                path: path.to_path_buf(),
                message: "not an HDR, EXR, PNG or JPEG file (neither its content nor its \
                          extension says which)"
                    .to_string(),
            })
        }
    };
    let mut bytes = head;
    file.read_to_end(&mut bytes).map_err(read_error)?;
    decode_kind(kind, &bytes, path, max_texels)
}

fn decode_kind(kind: Kind, bytes: &[u8], path: &Path, max_texels: u64) -> Result<Image, IoError> {
    match kind {
        Kind::Hdr => hdr::read(bytes, path, max_texels),
        Kind::Png => ldr::read_png(bytes, path, max_texels),
        Kind::Jpeg => ldr::read_jpeg(bytes, path, max_texels),
        Kind::Exr => openexr::read(bytes, path, max_texels),
    }
}

/// Decodes an image held in memory (HDR, EXR, PNG or JPEG, told by its content; `name` is
/// where it came from, for messages and as the extension to fall back on), exactly as
/// [`read_image`] decodes a file.
pub fn decode_image(bytes: &[u8], name: &Path, max_texels: u64) -> Result<Image, IoError> {
    if bytes.is_empty() {
        return Err(IoError::corrupt(name, "the image is empty"));
    }
    let kind = kind_of(bytes, name).ok_or_else(|| IoError::UnknownFormat {
        path: name.to_path_buf(),
        message: "not an HDR, EXR, PNG or JPEG image".to_string(),
    })?;
    decode_kind(kind, bytes, name, max_texels)
}

/// Reads an environment map: six cube faces through a `{face}` pattern, or one image in
/// `opts.layout` (told from its shape when `None`: 2:1 lat-long, 4:3 and 3:4 crosses, 6:1 and
/// 1:6 strips; a square image needs its layout named). [`Layout::Faces`] for one file reads the
/// `N` x `6N` face stack.
pub fn read_env(path: &str, opts: &ReadOptions) -> Result<EnvMap, IoError> {
    if let Some(paths) = expand_faces(path) {
        if let Some(layout) = opts.layout.filter(|&l| l != Layout::Faces) {
            return Err(IoError::usage(
                Path::new(path),
                format!(
                    "a {FACE_PLACEHOLDER} pattern names six cube faces; it cannot be read as {}",
                    layout.name()
                ),
            ));
        }
        return read_faces(&paths, opts.max_texels);
    }
    let p = Path::new(path);
    let img = read_image(p, opts.max_texels)?;
    let (w, h) = (img.width(), img.height());
    let layout = match opts.layout.or_else(|| detect_layout(w, h)) {
        Some(l) => l,
        None => {
            return Err(IoError::UnknownLayout {
                path: p.to_path_buf(),
                width: w,
                height: h,
            })
        }
    };
    image_to_env(img, layout).map_err(|source| IoError::Layout {
        path: p.to_path_buf(),
        source,
    })
}

/// Counts the NaN and infinite texels of `map` (read from `path`): none gives the map back;
/// some are refused ([`IoError::NonFinite`]) unless `replace`, which sets them to 0 and returns
/// how many it replaced.
pub fn check_finite(map: EnvMap, path: &str, replace: bool) -> Result<(EnvMap, u64), IoError> {
    let (nan, inf) = map.base().count_non_finite();
    if nan + inf == 0 {
        return Ok((map, 0));
    }
    if !replace {
        return Err(IoError::NonFinite {
            path: PathBuf::from(path),
            nan,
            inf,
        });
    }
    let projection = map.projection();
    let mut base = map.into_base();
    let n = base.replace_non_finite(0.0);
    let map = EnvMap::new(projection, base)
        .map_err(|e| IoError::corrupt(Path::new(path), e.to_string()))?;
    Ok((map, n))
}

/// Reads six square faces of one size, in face order, as a cube map.
fn read_faces(paths: &[PathBuf; 6], max_texels: u64) -> Result<EnvMap, IoError> {
    let mut faces = Vec::with_capacity(6);
    for p in paths {
        let face = read_image(p, max_texels)?;
        let (w, h) = (face.width(), face.height());
        let first = faces.first().map(|f: &Image| f.width());
        if w != h || w == 0 || first.is_some_and(|n| n != w) {
            return Err(IoError::Layout {
                path: p.clone(),
                source: LayoutError::Face {
                    width: w,
                    height: h,
                    first: first.filter(|_| w == h && w > 0),
                },
            });
        }
        faces.push(face);
    }
    let faces: [Image; 6] = faces
        .try_into()
        .unwrap_or_else(|_| unreachable!("six paths give six faces"));
    EnvMap::from_faces(&faces).map_err(|e| IoError::corrupt(&paths[0], e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expands_every_placeholder() {
        let p = expand_faces("sky/{face}/sky_{face}.hdr").unwrap();
        assert_eq!(p[0], PathBuf::from("sky/posx/sky_posx.hdr"));
        assert_eq!(p[5], PathBuf::from("sky/negz/sky_negz.hdr"));
        assert!(expand_faces("sky.hdr").is_none());
    }

    #[test]
    fn kind_by_content_then_extension() {
        let p = Path::new("x.png");
        assert_eq!(kind_of(&openexr::MAGIC, p), Some(Kind::Exr));
        assert_eq!(kind_of(b"#?RADIANCE\n", p), Some(Kind::Hdr));
        assert_eq!(
            kind_of(&[0xff, 0xd8, 0xff, 0xe0], Path::new("a.exr")),
            Some(Kind::Jpeg)
        );
        assert_eq!(kind_of(b"junk", p), Some(Kind::Png));
        assert_eq!(kind_of(b"junk", Path::new("a.PIC")), Some(Kind::Hdr));
        assert_eq!(kind_of(b"junk", Path::new("a.tga")), None);
        assert_eq!(kind_of(b"junk", Path::new("noext")), None);
    }
}
