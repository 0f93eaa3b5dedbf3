//! Writing images and environment maps, atomically.
//!
//! The format follows the extension ([`format_from_path`]). Every file is written to a
//! temporary file in the same directory (`.NAME.PID.N.tmp`), flushed to disk, then renamed
//! over the target, so a reader never sees a partial file and a failed write leaves nothing
//! behind: the temporary file is removed on every error. The six faces of a cube map are all
//! written first and renamed into place only when all six succeeded; if a rename then fails,
//! the faces already renamed are taken back and the files they replaced restored, so a set
//! is written all or none. Temporary files of mirrorball's own naming left in the folder by a
//! run that was killed, older than a day, are removed when the same output is written again.
//!
//! [`check_output_not_input`] refuses to overwrite an input, comparing canonical paths (and, on
//! Unix, device and inode, so hard links count too).

use crate::error::{IoError, LayoutError};
use crate::gpu_format::GpuFormat;
use crate::layout::{env_to_image, Layout};
use crate::openexr::{self, ExrCompression};
use crate::read::{expand_faces, FACE_PLACEHOLDER};
pub(crate) use crate::staged::{commit_all, Staged};
use crate::tonemap::{exposure_factor, Tonemap};
use crate::{hdr, ktx2, ldr};
use mirrorball_core::{Convention, EnvMap, Image, ImageRef, Projection, RowSource};
use rayon::prelude::*;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// Options for writing files. Defaults: exposure 0, no tone map, `f32` EXR samples, ZIP EXR
/// compression, 8-bit PNG, JPEG quality 95.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WriteOptions {
    /// Stops of exposure: colour is multiplied by `2^exposure` before writing, in every format.
    /// Default 0.
    pub exposure: f32,
    /// Tone map for PNG and JPEG (HDR and EXR keep the full range). Default [`Tonemap::None`].
    pub tonemap: Tonemap,
    /// Write EXR samples as `f16` instead of `f32`. Default `false`.
    pub exr_half: bool,
    /// EXR compression. Default [`ExrCompression::Zip`].
    pub exr_compression: ExrCompression,
    /// Write 16-bit PNG instead of 8-bit. Default `false`.
    pub png_16bit: bool,
    /// JPEG quality, 1 to 100. Default 95.
    pub jpeg_quality: u8,
    /// Write values an HDR or EXR file cannot hold as finite numbers as they come (NaN,
    /// infinities, overflows) instead of refusing the output: for making test data. Default
    /// `false`.
    pub allow_non_finite: bool,
    /// Texel format of KTX2 files. Default [`GpuFormat::Rgba16f`].
    pub gpu_format: GpuFormat,
    /// Compress each level of a KTX2 file with Zstandard. Default `false`.
    pub zstd: bool,
    /// The layout to name in an EXR, PNG or HDR file's header ([`crate::metadata`]), so that
    /// reading it back needs no `--from`. Set by [`write_env`]; default `None`.
    pub layout: Option<Layout>,
    /// The convention the output is written in (`--to-convention`), named in the header as
    /// the layout is, unless mirrorball's own; `openexr` also writes OpenEXR's `envmap`
    /// attribute on a lat-long or vertical-strip EXR. Default mirrorball's.
    pub convention: Convention,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            exposure: 0.0,
            tonemap: Tonemap::None,
            exr_half: false,
            exr_compression: ExrCompression::Zip,
            png_16bit: false,
            jpeg_quality: 95,
            allow_non_finite: false,
            gpu_format: GpuFormat::Rgba16f,
            zstd: false,
            layout: None,
            convention: Convention::Mirrorball,
        }
    }
}

/// The file formats mirrorball writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Radiance HDR (`.hdr`, `.pic`).
    Hdr,
    /// OpenEXR (`.exr`).
    Exr,
    /// PNG (`.png`).
    Png,
    /// JPEG (`.jpg`, `.jpeg`).
    Jpeg,
    /// KTX 2.0 (`.ktx2`): a 2D texture, or with every level a cube map.
    Ktx2,
    /// KTX 1.1 as Filament reads it (`.ktx`).
    Ktx1,
    /// DDS with the DX10 header (`.dds`).
    Dds,
}

impl Format {
    /// Whether the format is a GPU texture container (KTX2, KTX1, DDS): one file for a whole
    /// cube map and its levels.
    pub fn is_texture(self) -> bool {
        matches!(self, Format::Ktx2 | Format::Ktx1 | Format::Dds)
    }
}

/// [`texture_bytes`], refused unless `allow_non_finite` when a value of some level is not
/// finite or over what the texel format holds.
pub(crate) fn checked_texture_bytes(
    tex: &ktx2::Texture,
    format: Format,
    allow_non_finite: bool,
    path: &Path,
) -> Result<Vec<u8>, IoError> {
    if !allow_non_finite {
        let opts = WriteOptions {
            gpu_format: tex.format,
            ..WriteOptions::default()
        };
        for img in tex.levels.iter().flatten() {
            check_representable(&img.view(), 1.0, largest(format, &opts), path)?;
        }
    }
    texture_bytes(tex, format, path)
}

/// The bytes of `tex` in the texture container `format`.
pub(crate) fn texture_bytes(
    tex: &ktx2::Texture,
    format: Format,
    path: &Path,
) -> Result<Vec<u8>, IoError> {
    if !tex.format.can_encode() {
        return Err(IoError::usage(
            path,
            "this mirrorball was built without its BC6H encoder (the bc6h feature)",
        ));
    }
    match format {
        Format::Ktx1 => crate::ktx1::encode(tex).ok_or_else(|| {
            IoError::usage(
                path,
                format!(
                    "KTX1 (Filament) has no {} encoding Filament loads; use rgba16f, rgba32f or \
                     b10g11r11, or a .ktx2 file",
                    tex.format.name()
                ),
            )
        }),
        Format::Dds => crate::dds::encode(tex).map_err(|e| IoError::usage(path, e)),
        _ => Ok(ktx2::encode(tex)),
    }
}

/// The output format named by a path's extension (case ignored).
pub fn format_from_path(path: &Path) -> Result<Format, IoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("hdr" | "pic") => Ok(Format::Hdr),
        Some("exr") => Ok(Format::Exr),
        Some("png") => Ok(Format::Png),
        Some("jpg" | "jpeg") => Ok(Format::Jpeg),
        Some("ktx2") => Ok(Format::Ktx2),
        Some("ktx") => Ok(Format::Ktx1),
        Some("dds") => Ok(Format::Dds),
        Some(other) => Err(IoError::UnknownFormat {
            path: path.to_path_buf(),
            message: format!(
                "unknown output format \".{other}\" (mirrorball writes .hdr, .exr, .png, .jpg, .ktx2, .ktx, .dds)"
            ),
        }),
        None => Err(IoError::UnknownFormat {
            path: path.to_path_buf(),
            message: "no extension to tell the output format by (use .hdr, .exr, .png, .jpg, .ktx2, .ktx or .dds)"
                .to_string(),
        }),
    }
}

/// What a writer or reader is told as it goes: the fraction of the work done, 0 to 1.
pub type OnProgress<'a> = &'a (dyn Fn(f64) + Sync);

/// Encodes `img` in `format` into `out`, telling `progress` how far it is.
fn encode(
    img: ImageRef<'_>,
    format: Format,
    opts: &WriteOptions,
    path: &Path,
    out: &mut BufWriter<File>,
    progress: OnProgress,
) -> Result<(), IoError> {
    let factor = exposure_factor(opts.exposure);
    let tags = tags(opts);
    // (a Radiance HDR file holds any finite colour: its writer counts the others as it goes;
    // the EXR writer checks its blocks as it codes them)
    let check = (!opts.allow_non_finite).then(|| largest(format, opts));
    if let (true, Some(limit)) = (format.is_texture(), check) {
        check_representable(&img, factor, limit, path)?;
    }
    match format {
        Format::Hdr => match hdr::write(img, factor, &tags, out) {
            Err(e) => Err(IoError::write(path, e)),
            Ok(texels) if texels > 0 && !opts.allow_non_finite => Err(IoError::Unrepresentable {
                path: path.to_path_buf(),
                texels,
                largest: largest(format, opts).1,
            }),
            Ok(_) => Ok(()),
        },
        Format::Exr => openexr::write(
            img,
            factor,
            (opts.exr_half, opts.exr_compression),
            check,
            &tags,
            path,
            (&mut *out, progress),
        ),
        Format::Png if tags.pairs().is_empty() => {
            ldr::write_png(img, factor, opts.tonemap, opts.png_16bit, path, &mut *out)
        }
        Format::Png => {
            let mut png = Vec::new();
            ldr::write_png(img, factor, opts.tonemap, opts.png_16bit, path, &mut png)?;
            out.write_all(&crate::metadata::png_with_tags(&png, &tags))
                .map_err(|e| IoError::write(path, e))
        }
        Format::Ktx2 | Format::Ktx1 | Format::Dds => {
            let tex = ktx2::Texture {
                format: opts.gpu_format,
                levels: vec![vec![img.scaled(factor)]],
                metadata: Vec::new(),
                zstd: opts.zstd,
            };
            out.write_all(&texture_bytes(&tex, format, path)?)
                .map_err(|e| IoError::write(path, e))
        }
        Format::Jpeg => ldr::write_jpeg(
            img,
            factor,
            opts.tonemap,
            opts.jpeg_quality,
            path,
            &mut *out,
        ),
    }?;
    out.flush().map_err(|e| IoError::write(path, e))
}

/// The largest finite value of an IEEE half float.
const HALF_MAX: f32 = 65504.0;

/// The largest value `format` holds with `opts` (its name for messages) and whether it keeps
/// alpha.
pub(crate) fn largest(format: Format, opts: &WriteOptions) -> (f32, &'static str, bool) {
    match format {
        Format::Exr if opts.exr_half => (HALF_MAX, "16-bit float (65504)", true),
        Format::Ktx2 | Format::Ktx1 | Format::Dds => {
            let f = opts.gpu_format;
            let name = match f {
                GpuFormat::Rgba16f => "16-bit float (65504)",
                GpuFormat::Rgba32f => "32-bit float",
                GpuFormat::B10g11r11 => "b10g11r11 (64512)",
                GpuFormat::Rgb9e5 => "rgb9e5 (65408)",
                GpuFormat::Bc6h => "bc6h (65504)",
            };
            (f.max_value(), name, f.has_alpha())
        }
        Format::Exr => (f32::MAX, "32-bit float", true),
        _ => (f32::MAX, "32-bit float", false),
    }
}

/// Refuses an output in which some colour value times `factor` (the exposure), or an alpha
/// value where the format keeps alpha, would not be finite in the file or would exceed the
/// largest value the format holds (`(largest, its name, alpha kept)`). Such a file would hold
/// infinities or clamped values that mirrorball itself refuses or misreads.
pub(crate) fn check_representable(
    img: &dyn RowSource,
    factor: f32,
    (limit, name, alpha): (f32, &'static str, bool),
    path: &Path,
) -> Result<(), IoError> {
    let count = count_unrepresentable(img, factor, (limit, alpha));
    if count > 0 {
        return Err(IoError::Unrepresentable {
            path: path.to_path_buf(),
            texels: count,
            largest: name,
        });
    }
    Ok(())
}

/// How many texels of `img` [`check_representable`] refuses, bands of rows in parallel.
pub(crate) fn count_unrepresentable(
    img: &dyn RowSource,
    factor: f32,
    (limit, alpha): (f32, bool),
) -> u64 {
    let (w, h) = img.size();
    let band = ((1u32 << 16) / w.max(1)).max(1);
    (0..h.div_ceil(band))
        .into_par_iter()
        .map_init(Vec::new, |scratch, b| {
            let y0 = b * band;
            let rows = img.rows(y0, band.min(h - y0), scratch);
            let bad = rows
                .iter()
                .filter(|t| unrepresentable(t, factor, (limit, alpha)));
            bad.count() as u64
        })
        .sum()
}

/// Whether texel `t` has a colour value times `factor`, or (where the format keeps alpha) an
/// alpha value, that is not finite or is over `limit`; alpha is written as it is.
#[inline]
pub(crate) fn unrepresentable(t: &glam::Vec4, factor: f32, (limit, alpha): (f32, bool)) -> bool {
    let over = |x: f32| !x.is_finite() || x.abs() > limit;
    let c = t.truncate() * factor;
    over(c.x) || over(c.y) || over(c.z) || (alpha && over(t.w))
}

pub(crate) fn stage_image(
    img: ImageRef<'_>,
    path: &Path,
    opts: &WriteOptions,
    progress: OnProgress,
) -> Result<Staged, IoError> {
    let format = format_from_path(path)?;
    Staged::unsynced(path, |out| encode(img, format, opts, path, out, progress))
}

/// Writes `img` to `path` in the format its extension names, atomically (see the module notes).
/// Exposure applies to every format, the tone map to PNG and JPEG; HDR stores negative values
/// and NaN as 0.
pub fn write_image(img: &Image, path: &Path, opts: &WriteOptions) -> Result<(), IoError> {
    stage_image(img.view(), path, opts, &|_| {})?.commit()
}

/// Writes level 0 of `map` in `layout` and returns the paths written. [`Layout::Faces`] needs a
/// `{face}` pattern and writes six files (all or none); every other layout writes one file at
/// `path`, which must not hold `{face}`. The map's projection must be the layout's.
pub fn write_env(
    map: &EnvMap,
    path: &str,
    layout: Layout,
    opts: &WriteOptions,
) -> Result<Vec<PathBuf>, IoError> {
    write_env_with(map, path, layout, opts, &|_| {})
}

/// [`write_env`], telling `progress` how much of the output is written (EXR files as their
/// blocks are compressed, other formats file by file).
pub fn write_env_with(
    map: &EnvMap,
    path: &str,
    layout: Layout,
    opts: &WriteOptions,
    progress: OnProgress,
) -> Result<Vec<PathBuf>, IoError> {
    let p = Path::new(path);
    if map.projection() != layout.projection() {
        return Err(IoError::Layout {
            path: p.to_path_buf(),
            source: LayoutError::Projection {
                layout,
                projection: map.projection(),
            },
        });
    }
    let container = format_from_path(p).ok().filter(|f| f.is_texture());
    if let (Layout::Faces, Some(container)) = (layout, container) {
        // one file holding every face and level, the exposure applied
        let factor = exposure_factor(opts.exposure);
        let mut tex = ktx2::Texture::from_cube(map, opts.gpu_format);
        tex.zstd = opts.zstd;
        for face in tex.levels.iter_mut().flatten() {
            *face = face.scaled(factor);
        }
        let bytes = checked_texture_bytes(&tex, container, opts.allow_non_finite, p)?;
        Staged::new(p, |out| {
            out.write_all(&bytes).map_err(|e| IoError::write(p, e))
        })?
        .commit()?;
        return Ok(vec![p.to_path_buf()]);
    }
    if layout == Layout::Faces {
        debug_assert_eq!(map.projection(), Projection::Cube);
        let paths = expand_faces(path).ok_or_else(|| {
            IoError::usage(
                p,
                format!(
                    "writing six cube faces needs a {FACE_PLACEHOLDER} pattern in the path \
                     (e.g. sky_{FACE_PLACEHOLDER}.png)"
                ),
            )
        })?;
        format_from_path(&paths[0])?;
        write_faces(&paths, progress, |k, fp, face| {
            stage_image(map.face_view(0, k as u8), fp, opts, face)
        })?;
        return Ok(paths.to_vec());
    }
    if crate::read::has_faces(path) {
        return Err(IoError::usage(
            p,
            format!(
                "a {FACE_PLACEHOLDER} pattern names six cube face files; the {} layout writes \
                 one file",
                layout.name()
            ),
        ));
    }
    let named = WriteOptions {
        layout: Some(layout),
        ..*opts
    };
    let format = format_from_path(p)?;
    let img = env_to_image(map, layout);
    Staged::new(p, |out| {
        encode(img.view(), format, &named, p, out, progress)
    })?
    .commit()?;
    progress(1.0);
    Ok(vec![p.to_path_buf()])
}

/// The six faces at `paths`, each staged by `stage(k, path, its progress)`, side by side,
/// then committed all or none. `progress` hears the mean of the faces' fractions; an error is
/// the first failing face's, whichever thread met its own first.
pub(crate) fn write_faces(
    paths: &[PathBuf; 6],
    progress: OnProgress,
    stage: impl Fn(usize, &Path, OnProgress) -> Result<Staged, IoError> + Sync,
) -> Result<(), IoError> {
    let done: [AtomicU32; 6] = Default::default();
    let staged: Vec<Staged> = paths
        .par_iter()
        .enumerate()
        .map(|(k, fp)| {
            let face = |f: f64| {
                done[k].store((f.clamp(0.0, 1.0) * 1e6) as u32, Ordering::Relaxed);
                let sum: u64 = done.iter().map(|d| d.load(Ordering::Relaxed) as u64).sum();
                progress(sum as f64 / 6e6);
            };
            let staged = stage(k, fp, &face)?;
            face(1.0);
            Ok(staged)
        })
        .collect::<Vec<Result<_, IoError>>>()
        .into_iter()
        .collect::<Result<_, IoError>>()?;
    commit_all(staged)
}

/// The metadata a file written with `opts` carries.
pub(crate) fn tags(opts: &WriteOptions) -> crate::metadata::Tags {
    crate::metadata::Tags {
        layout: opts.layout,
        convention: Some(opts.convention),
    }
}

/// `path` made absolute with `.` and `..` resolved lexically.
fn lexical_absolute(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The canonical form of a path that may not exist yet: the file itself when it exists, else
/// its canonical directory joined with its name.
fn canonical(path: &Path) -> PathBuf {
    if let Ok(c) = fs::canonicalize(path) {
        return c;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (fs::canonicalize(dir), path.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => lexical_absolute(path),
    }
}

/// True when two existing files are the same file (hard links included).
#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &Path, _: &Path) -> bool {
    false
}

fn expand(pattern: &str) -> Vec<PathBuf> {
    match expand_faces(pattern) {
        Some(p) => p.to_vec(),
        None => vec![PathBuf::from(pattern)],
    }
}

/// Makes the folders `output` (a file, or every face of a `{face}` pattern) is written into,
/// so that a command stops before its work, not after, when a folder cannot be made. The
/// folders made are removed again, if still empty, when the guard is dropped without
/// [`MadeFolders::keep`]: a command that fails leaves nothing behind.
pub fn make_output_folders(output: &str) -> Result<MadeFolders, IoError> {
    let mut made = MadeFolders(Vec::new());
    for out in expand(output) {
        let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) else {
            continue;
        };
        // the folders that do not exist yet, outermost first
        let missing: Vec<PathBuf> = dir
            .ancestors()
            .filter(|a| !a.as_os_str().is_empty() && !a.exists())
            .map(Path::to_path_buf)
            .collect();
        std::fs::create_dir_all(dir).map_err(|e| IoError::write(&out, e))?;
        made.0.extend(missing.into_iter().rev());
    }
    Ok(made)
}

/// The folders [`make_output_folders`] made (see there).
#[derive(Debug)]
#[must_use = "the folders are removed when the guard is dropped without keep()"]
pub struct MadeFolders(Vec<PathBuf>);

impl MadeFolders {
    /// Keeps the folders (the command wrote its outputs).
    pub fn keep(mut self) {
        self.0.clear();
    }
}

impl Drop for MadeFolders {
    fn drop(&mut self) {
        // innermost first; a folder something was written into stays
        for dir in self.0.iter().rev() {
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// Refuses when `output` (every face of a `{face}` pattern) is the same file as one of
/// `inputs` (patterns expanded too), so a conversion never overwrites what it reads.
pub fn check_output_not_input(output: &str, inputs: &[&str]) -> Result<(), IoError> {
    let files: Vec<PathBuf> = inputs.iter().flat_map(|i| expand(i)).collect();
    check_output_not_files(output, &files)
}

/// [`check_output_not_input`] against files already named one by one (no `{face}` pattern
/// expanded in them, whatever they are called): the files a scene was read from, say.
pub fn check_output_not_files(output: &str, files: &[PathBuf]) -> Result<(), IoError> {
    let ins: Vec<(PathBuf, &PathBuf)> = files.iter().map(|p| (canonical(p), p)).collect();
    for out in expand(output) {
        let c = canonical(&out);
        if ins.iter().any(|(ci, raw)| *ci == c || same_file(raw, &out)) {
            return Err(IoError::SameAsInput { path: out });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_extension() {
        assert_eq!(format_from_path(Path::new("a.HDR")).unwrap(), Format::Hdr);
        assert_eq!(format_from_path(Path::new("a.pic")).unwrap(), Format::Hdr);
        assert_eq!(format_from_path(Path::new("d/a.exr")).unwrap(), Format::Exr);
        assert_eq!(format_from_path(Path::new("a.jpeg")).unwrap(), Format::Jpeg);
        assert_eq!(
            format_from_path(Path::new("s_{face}.png")).unwrap(),
            Format::Png
        );
        let e = format_from_path(Path::new("a.tga")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.tga: unknown output format \".tga\" (mirrorball writes .hdr, .exr, .png, .jpg, .ktx2, .ktx, .dds)"
        );
        assert!(e.is_bad_input());
        assert!(format_from_path(Path::new("noext")).is_err());
    }

    #[test]
    fn lexical_paths() {
        let a = lexical_absolute(Path::new("x/./y/../z.png"));
        assert!(a.is_absolute());
        assert!(a.ends_with("x/z.png"), "{}", a.display());
    }
}
