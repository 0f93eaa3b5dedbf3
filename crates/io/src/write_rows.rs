//! Writing an environment map that is computed as it is read ([`RowSource`], such as
//! [`mirrorball_core::Resampler`]): each EXR block's rows are computed while the block is
//! coded, so the map is never held whole, and the checks and the coding read them from the
//! cache. The files are those [`crate::write_env_with`] writes of the whole map, byte for
//! byte. A map with alpha other than 1 is computed again where the first coding, without
//! alpha, stopped (see [`crate::exr_zip`]), and a refused one once more for the count of
//! its texels.

use crate::error::{IoError, LayoutError};
use crate::exr_zip::{self, Coding};
use crate::layout::Layout;
use crate::read::expand_faces;
use crate::tonemap::exposure_factor;
use crate::write::{format_from_path, largest, tags, write_faces, Format, OnProgress, Staged};
use crate::WriteOptions;
use mirrorball_core::{Projection, RowBand, RowSource};
use std::path::{Path, PathBuf};

/// Whether [`write_env_rows`] writes `layout` at `path` with `opts`: EXR files with ZIP, ZIPS
/// or no compression, in a layout stored as the map itself (six faces, a vertical strip, a
/// lat-long, a disc or an octahedral map; not a cross or a horizontal strip).
pub fn writes_rows(path: &str, layout: Layout, opts: &WriteOptions) -> bool {
    let file = match layout {
        Layout::Faces => match expand_faces(path) {
            Some(paths) => paths[0].clone(),
            None => return false,
        },
        Layout::HStrip | Layout::HCross | Layout::VCross => return false,
        _ => PathBuf::from(path),
    };
    format_from_path(&file).is_ok_and(|f| f == Format::Exr)
        && exr_zip::coding(opts.exr_compression).is_some()
        && (layout == Layout::Faces || !crate::read::has_faces(path))
}

/// [`crate::write_env_with`] for a map of `projection` computed a band of rows at a time, in
/// a layout and format that [`writes_rows`] accepts (others are refused): level 0 only, the
/// faces of a cube stacked top to bottom as a map holds them, each written where the map
/// has it (a convention that stores faces elsewhere, `Convention::swaps_faces`, needs the
/// faces moved first: the caller writes such a map whole).
pub fn write_env_rows(
    map: &dyn RowSource,
    projection: Projection,
    path: &str,
    layout: Layout,
    opts: &WriteOptions,
    progress: OnProgress,
) -> Result<Vec<PathBuf>, IoError> {
    let p = Path::new(path);
    if projection != layout.projection() {
        return Err(IoError::Layout {
            path: p.to_path_buf(),
            source: LayoutError::Projection { layout, projection },
        });
    }
    let Some(coding) =
        exr_zip::coding(opts.exr_compression).filter(|_| writes_rows(path, layout, opts))
    else {
        return Err(IoError::usage(
            p,
            "is not an EXR file with ZIP, ZIPS or no compression in a layout written as it is computed",
        ));
    };
    if layout == Layout::Faces {
        let paths = expand_faces(path).expect("writes_rows checked the pattern");
        let n = map.size().0;
        write_faces(&paths, progress, |k, fp, face| {
            let rows = RowBand {
                source: map,
                y0: k as u32 * n,
                height: n,
            };
            stage(&rows, fp, coding, opts, face)
        })?;
        return Ok(paths.to_vec());
    }
    let named = WriteOptions {
        layout: Some(layout),
        ..*opts
    };
    stage(map, p, coding, &named, progress)?.commit()?;
    progress(1.0);
    Ok(vec![p.to_path_buf()])
}

/// `img` staged as the EXR file `path` (see [`crate::openexr::write_rows`]).
fn stage(
    img: &dyn RowSource,
    path: &Path,
    coding: Coding,
    opts: &WriteOptions,
    progress: OnProgress,
) -> Result<Staged, IoError> {
    let tags = tags(opts);
    let check = (!opts.allow_non_finite).then(|| largest(Format::Exr, opts));
    let factor = exposure_factor(opts.exposure);
    Staged::unsynced(path, |out| {
        crate::openexr::write_rows(
            img,
            factor,
            (opts.exr_half, coding),
            check,
            &tags,
            path,
            (&mut *out, progress),
        )?;
        std::io::Write::flush(out).map_err(|e| IoError::write(path, e))
    })
}
