//! Reading images and environment maps from files.
//!
//! [`read_image`] tells the format by the file's first bytes (the EXR magic number, the PNG
//! signature, a JPEG start-of-image marker, Radiance's `#?`), and only when they say nothing by
//! the extension (`.hdr`/`.pic`, `.exr`, `.png`, `.jpg`/`.jpeg`), so a misnamed file still
//! reads. Only regular files are read (a named pipe or a device is refused before it is
//! opened). Every decoder reads the header first and checks the size the file declares against
//! the texel limit and against the file's length (a header that declares more than the file
//! can hold is truncated or corrupt) before it reads the pixel data or allocates texels.
//!
//! [`read_env`] adds the layout: a path with `{face}` reads six square cube faces
//! (posx negx posy negy posz negz); any other path is one image whose layout is the one asked
//! for or, when none is, the one its shape says ([`detect_layout`]).

use crate::error::{IoError, LayoutError};
use crate::layout::{detect_layout, image_to_env, Layout};
use crate::{hdr, ktx2, ldr, openexr};
use mirrorball_core::cube::FACE_TOKENS;
use mirrorball_core::{EnvMap, Image};
use std::fs::File;
use std::io::{self, BufReader, Cursor, Read, Seek};
use std::path::{Path, PathBuf};

/// The placeholder a path pattern names cube faces with.
pub const FACE_PLACEHOLDER: &str = "{face}";

/// Options for [`read_env`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReadOptions {
    /// The layout of the file; `None` (the default) tells it from the image's shape.
    pub layout: Option<Layout>,
    /// The most texels a file may declare (per file); larger files are refused before anything
    /// is allocated. Default `1 << 28` (a 16384 x 16384 image, 4 GiB of texels).
    pub max_texels: u64,
    /// Where a mirror ball (or an angular probe) lies in a photograph: the disc is cut out and
    /// resampled to a square before the layout reads it (default none: the image is the
    /// square).
    pub disc: Option<Disc>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            layout: None,
            max_texels: 1 << 28,
            disc: None,
        }
    }
}

/// A disc in an image, in pixels: centre `(cx, cy)` from the top-left corner (pixel `(i, j)`
/// spans `i..i + 1`, `j..j + 1`) and radius `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre, across.
    pub cx: f64,
    /// Centre, down.
    pub cy: f64,
    /// Radius.
    pub r: f64,
}

impl std::str::FromStr for Disc {
    type Err = String;
    /// `CX,CY,R` in pixels.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let v: Vec<f64> = s
            .split(',')
            .map(|p| p.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("disc '{s}': expected CX,CY,R in pixels"))?;
        match v[..] {
            [cx, cy, r] if v.iter().all(|x| x.is_finite()) && r > 0.0 => Ok(Disc { cx, cy, r }),
            _ => Err(format!("disc '{s}': expected CX,CY,R in pixels, R above 0")),
        }
    }
}

/// The square around `disc` of `img` (read from `path`), resampled bilinearly to `round(2 r)`
/// texels a side, each texel's centre mapped to its place in the image. The disc must lie in
/// the image.
pub fn crop_disc(img: &Image, disc: Disc, path: &Path) -> Result<Image, IoError> {
    let Disc { cx, cy, r } = disc;
    let (w, h) = (img.width() as f64, img.height() as f64);
    if cx - r < -0.5 || cy - r < -0.5 || cx + r > w + 0.5 || cy + r > h + 0.5 {
        return Err(IoError::usage(
            path,
            format!("the disc at ({cx}, {cy}) of radius {r} reaches outside the {w}x{h} image"),
        ));
    }
    let n = ((2.0 * r).round() as u32).max(1);
    let scale = 2.0 * r / n as f64;
    let at = |x: i64, y: i64| {
        let x = x.clamp(0, img.width() as i64 - 1) as u32;
        let y = y.clamp(0, img.height() as i64 - 1) as u32;
        img.get(x, y)
    };
    Ok(Image::from_fn(n, n, |i, j| {
        // the output texel's centre in image pixels, then bilinear between pixel centres
        let x = cx - r + (i as f64 + 0.5) * scale - 0.5;
        let y = cy - r + (j as f64 + 0.5) * scale - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = at(x0, y0).lerp(at(x0 + 1, y0), fx);
        let bottom = at(x0, y0 + 1).lerp(at(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }))
}

/// The ways a path pattern names the six faces, each with its names in face order (+X, -X,
/// +Y, -Y, +Z, -Z): `{face}` (mirrorball's, posx..negz), `{face:px}` (three.js's and cmgen's)
/// and `{face:right}` (the skybox sets of right, left, top, bottom, front, back, in the
/// OpenGL face order: front is +Z).
pub const FACE_SCHEMES: [(&str, [&str; 6]); 3] = [
    (FACE_PLACEHOLDER, FACE_TOKENS),
    ("{face:px}", ["px", "nx", "py", "ny", "pz", "nz"]),
    (
        "{face:right}",
        ["right", "left", "top", "bottom", "front", "back"],
    ),
];

/// True when `pattern` names cube faces with any of the [`FACE_SCHEMES`].
pub fn has_faces(pattern: &str) -> bool {
    FACE_SCHEMES
        .iter()
        .any(|(token, _)| pattern.contains(token))
}

/// The six paths of a face pattern, in face order (every `{face}` replaced by posx, negx,
/// posy, negy, posz, negz, every `{face:px}` by px..nz, every `{face:right}` by right..back);
/// `None` when the pattern names no faces.
pub fn expand_faces(pattern: &str) -> Option<[PathBuf; 6]> {
    has_faces(pattern).then(|| {
        std::array::from_fn(|k| {
            let path = FACE_SCHEMES
                .iter()
                .fold(pattern.to_string(), |p, (token, names)| {
                    p.replace(token, names[k])
                });
            PathBuf::from(path)
        })
    })
}

/// The file formats mirrorball reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Hdr,
    Exr,
    Png,
    Jpeg,
    Ktx2,
}

pub(crate) fn kind_of(bytes: &[u8], path: &Path) -> Option<Kind> {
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
    if ktx2::sniff(bytes) {
        return Some(Kind::Ktx2);
    }
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "hdr" | "pic" | "rgbe" => Some(Kind::Hdr),
        "exr" => Some(Kind::Exr),
        "png" => Some(Kind::Png),
        "jpg" | "jpeg" => Some(Kind::Jpeg),
        "ktx2" => Some(Kind::Ktx2),
        _ => None,
    }
}

/// Bytes read from the start of a file to tell its format by (and to find a PNG's size).
const HEAD: usize = 32;

/// What a file that is not a regular file is, for messages.
fn file_kind(t: std::fs::FileType) -> &'static str {
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "a special file"
}

/// Opens `path` after checking that it is a regular file (a named pipe would block and a
/// device may never end) and returns it with its length.
pub(crate) fn open_regular(path: &Path) -> Result<(File, u64), IoError> {
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let check = |meta: &std::fs::Metadata| {
        if meta.is_file() {
            return Ok(());
        }
        Err(read_error(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("not a regular file ({})", file_kind(meta.file_type())),
        )))
    };
    // before opening: opening a named pipe waits for a writer
    check(&std::fs::metadata(path).map_err(read_error)?)?;
    let file = File::open(path).map_err(read_error)?;
    let meta = file.metadata().map_err(read_error)?;
    check(&meta)?;
    Ok((file, meta.len()))
}

/// Reads up to `buf.len()` bytes from the start of `file`; returns how many it read.
fn read_head(file: &mut File, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// Reads an image file (Radiance HDR, OpenEXR, PNG or JPEG) as linear light, refusing files
/// that declare more than `max_texels` texels.
///
/// Only regular files are read. The first bytes tell the format; each decoder then reads the
/// header, checks the declared size against the limit and against the file's length, and only
/// then reads the pixel data, so neither a file that is not an image nor one whose header
/// declares more than its length can hold is read whole.
pub fn read_image(path: &Path, max_texels: u64) -> Result<Image, IoError> {
    read_image_with(path, max_texels, &|_| {})
}

/// [`read_image`], telling `progress` how far it is (EXR files block by block, other formats
/// when done).
pub fn read_image_with(
    path: &Path,
    max_texels: u64,
    progress: crate::write::OnProgress,
) -> Result<Image, IoError> {
    let read_error = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let (mut file, len) = open_regular(path)?;
    let mut head = [0u8; HEAD];
    let n = read_head(&mut file, &mut head).map_err(read_error)?;
    let head = &head[..n];
    if head.is_empty() {
        return Err(IoError::corrupt(path, "the file is empty"));
    }
    let Some(kind) = kind_of(head, path) else {
        return Err(IoError::UnknownFormat {
            path: path.to_path_buf(),
            message: "not an HDR, EXR, PNG, JPEG or KTX2 file (neither its content nor its \
                      extension says which)"
                .to_string(),
        });
    };
    file.rewind().map_err(read_error)?;
    let buffered = |file| BufReader::with_capacity(1 << 16, file);
    match kind {
        Kind::Exr => openexr::read_file(&file, len, path, max_texels, progress),
        Kind::Hdr => hdr::read_stream(buffered(file), len, path, max_texels),
        Kind::Png => ldr::read_png(buffered(file), head, len, path, max_texels),
        Kind::Jpeg => ldr::read_jpeg_stream(buffered(file), len, path, max_texels),
        Kind::Ktx2 => Ok(ktx2::read(buffered(file), len, path, max_texels)?.into_base()),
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
    let len = bytes.len() as u64;
    match kind {
        Kind::Hdr => hdr::read(bytes, name, max_texels),
        Kind::Png => ldr::read_png(Cursor::new(bytes), bytes, len, name, max_texels),
        Kind::Jpeg => ldr::read_jpeg(bytes, name, max_texels),
        Kind::Exr => openexr::read(bytes, name, max_texels),
        Kind::Ktx2 => Ok(ktx2::decode(bytes, name, max_texels)?.into_base()),
    }
}

/// Reads a KTX2 file whole: the texture with every level and its metadata.
pub fn read_ktx2(path: &Path, max_texels: u64) -> Result<ktx2::Texture, IoError> {
    let (file, len) = open_regular(path)?;
    ktx2::read(
        BufReader::with_capacity(1 << 16, file),
        len,
        path,
        max_texels,
    )
}

/// Reads an environment map: six cube faces through a `{face}` pattern, or one image in
/// `opts.layout` (told from its shape when `None`: 2:1 lat-long, 4:3 and 3:4 crosses, 6:1 and
/// 1:6 strips; a square image needs its layout named). [`Layout::Faces`] for one file reads the
/// `N` x `6N` face stack.
pub fn read_env(path: &str, opts: &ReadOptions) -> Result<EnvMap, IoError> {
    read_env_with(path, opts, &|_| {})
}

/// [`read_env`], telling `progress` how much is read.
pub fn read_env_with(
    path: &str,
    opts: &ReadOptions,
    progress: crate::write::OnProgress,
) -> Result<EnvMap, IoError> {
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
        return read_faces(&paths, opts.max_texels, progress);
    }
    let p = Path::new(path);
    let img = if p
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ktx2"))
    {
        // a cube map with its levels, or a 2D texture's level 0 read as any image
        let tex = read_ktx2(p, opts.max_texels)?;
        if let Some(cube) = tex.to_cube() {
            return Ok(cube);
        }
        tex.into_base()
    } else {
        read_image_with(p, opts.max_texels, progress)?
    };
    let img = match opts.disc {
        Some(disc) => {
            if !matches!(opts.layout, Some(Layout::Sphere | Layout::Angular)) {
                return Err(IoError::usage(
                    p,
                    "a disc is cut out of a mirror-ball photograph: name its layout, sphere or \
                     angular",
                ));
            }
            crop_disc(&img, disc, p)?
        }
        None => img,
    };
    let (w, h) = (img.width(), img.height());
    // a layout the file's header names (mirrorball's own files) when its shape allows it
    let named = || crate::metadata::file_layout(p, w, h);
    let layout = match opts.layout.or_else(named).or_else(|| detect_layout(w, h)) {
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
fn read_faces(
    paths: &[PathBuf; 6],
    max_texels: u64,
    progress: crate::write::OnProgress,
) -> Result<EnvMap, IoError> {
    let mut faces = Vec::with_capacity(6);
    for (k, p) in paths.iter().enumerate() {
        let face = read_image_with(p, max_texels, &|f| progress((k as f64 + f) / 6.0))?;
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
