//! A local probe's maps read from its file (`[[probe]] file`, SCENE_FORMAT.md "Probes")
//! instead of being ray traced.

use crate::{LocalProbe, SceneError};
use mirrorball_core::{EnvMap, Projection};
use mirrorball_io::ReadOptions;
use std::path::Path;

/// What a probe's file holds.
#[derive(Clone, Debug)]
pub struct ProbeFile {
    /// The cube map mirrors read: the file's cube, or level 0 of its chain.
    pub cube: EnvMap,
    /// The prefiltered chain on the linear schedule (a KTX2 file with the
    /// `mirrorball.prefilter` key), read by `pbr` objects instead of a chain baked from the
    /// cube.
    pub chain: Option<Vec<EnvMap>>,
}

impl LocalProbe {
    /// The probe's maps from its file, `None` when it has none. A `.ktx2` with the
    /// `mirrorball.prefilter` key (`mirrorball probe --all -o 'probes/{name}.ktx2'`, or
    /// `mirrorball prefilter --schedule linear`) is a chain: level 0 the cube map, the levels
    /// the lighting of rough objects. Any other cube map (six faces, a cross or strip, a KTX2
    /// cube without the key) is the cube map alone. Each level within `max_texels`; NaN or
    /// infinite texels are refused.
    pub fn read_file(&self, max_texels: u64) -> Result<Option<ProbeFile>, SceneError> {
        let Some(file) = self.file.as_deref() else {
            return Ok(None);
        };
        let wrap = |source| SceneError::Environment {
            spec: format!("of the local probe {}", self.name),
            source,
        };
        let invalid = |message: String| SceneError::Invalid {
            context: format!("local probe {}: {file}", self.name),
            message,
        };
        let is_ktx2 = Path::new(file)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ktx2"));
        let (cube, chain) = match is_ktx2 && !mirrorball_io::has_faces(file) {
            true => {
                let tex = mirrorball_io::read_ktx2(Path::new(file), max_texels).map_err(wrap)?;
                if tex.text("mirrorball.prefilter").is_some() {
                    let context = format!("local probe {}: {file}", self.name);
                    let levels = crate::lighting::chain_levels(&tex, &context)?;
                    (levels[0].clone(), Some(levels))
                } else {
                    let cube = tex
                        .to_cube()
                        .ok_or_else(|| invalid("not a cube map".into()))?;
                    (cube, None)
                }
            }
            false => {
                let opts = ReadOptions {
                    max_texels,
                    ..ReadOptions::default()
                };
                (mirrorball_io::read_env(file, &opts).map_err(wrap)?, None)
            }
        };
        if cube.projection() != Projection::Cube {
            return Err(invalid(format!(
                "holds a {} map; a probe is a cube map (six faces, a cross, a strip or a KTX2 \
                 cube)",
                cube.projection()
            )));
        }
        for level in chain.iter().flatten().chain([&cube]) {
            let (nan, inf) = level.base().count_non_finite();
            if nan + inf > 0 {
                return Err(invalid(format!(
                    "{nan} NaN and {inf} infinite texels (a probe's radiance must be finite)"
                )));
            }
        }
        Ok(Some(ProbeFile {
            cube: cube.with_mips(),
            chain,
        }))
    }
}
