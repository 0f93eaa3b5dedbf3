//! `prefilter --preset`: what each engine loads, with its conventions built in.
//!
//! | preset | files in `-o DIR` | levels | orientation of the faces |
//! |---|---|---|---|
//! | bevy | specular.ktx2, diffuse.ktx2 (RGBA16F) | linear, down to 1 x 1 | z flipped (Bevy samples cube maps at (x, y, -z)) |
//! | gltf | specular.ktx2, lambertian.ktx2 (RGBA16F), lut_ggx.png (16-bit) | linear, down to 1 x 1 | mirrorball's (the KTX face table) |
//! | filament | DIR_ibl.ktx (with the `sh` key), DIR_skybox.ktx (R11F_G11F_B10F), sh.txt | filament, 256 to 16 | turned 180 degrees about +Y, as cmgen makes them |
//!
//! | three | specular.ktx2 (RGBA16F or RGBA32F), mirrorball_pmrem.js | filament, size to 8 | mirrored in x (three.js samples cube textures at (-x, y, z)) |
//!
//! three.js filters every environment again (PMREM) unless the texture says it is already
//! prefiltered (`isPMREMTexture`); its KTX2Loader reads a six-face float KTX2 as a 2D texture.
//! The three preset therefore writes the chain three.js's own PMREM would hold (faces from the
//! size down to 8 x 8, roughness `1 - sqrt(1 - k / (n - 1))`, which three.js reads back with
//! `mip = (n - 1) r (2 - r)`), and a small ES module that builds the cube texture from it. Its
//! diffuse light is pi times the last level, as with three.js's own PMREM.

use crate::common::usage;
use crate::prefilter::Args;
use anyhow::Result;
use mirrorball_core::ibl::Schedule;
use mirrorball_core::Orientation;
use mirrorball_io::GpuFormat;
use std::path::PathBuf;

/// An engine's set of files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// Bevy's EnvironmentMapLight.
    Bevy,
    /// The glTF Sample Viewer (KHR_materials, its IBL).
    Gltf,
    /// Filament's IndirectLight and Skybox (cmgen --deploy).
    Filament,
    /// three.js's scene.environment, used without its PMREM pass.
    Three,
}

/// The ES module that loads the three preset's chain.
pub const THREE_LOADER: &str = include_str!("three_pmrem.js");

/// Parses a preset name for clap.
pub fn parse(s: &str) -> Result<Preset, String> {
    match s {
        "bevy" => Ok(Preset::Bevy),
        "gltf" => Ok(Preset::Gltf),
        "filament" => Ok(Preset::Filament),
        "three" => Ok(Preset::Three),
        _ => Err(format!(
            "unknown preset '{s}' (expected bevy, gltf, filament or three)"
        )),
    }
}

/// What a preset adds beyond the ordinary outputs.
#[derive(Clone, Debug, Default)]
pub struct Extras {
    /// The turn from the engine's face directions to mirrorball's world.
    pub orientation: Orientation,
    /// Filament: the skybox file.
    pub skybox: Option<PathBuf>,
    /// Filament: sh.txt, and the `sh` key in the specular file.
    pub filament_sh: Option<PathBuf>,
    /// three.js: the loader module.
    pub three_loader: Option<PathBuf>,
}

/// Sets `a`'s outputs and options for `preset` (into the folder `a.output`) and returns what
/// else it writes.
pub fn apply(preset: Preset, a: &mut Args) -> Result<Extras> {
    let Some(dir) = a.output.clone() else {
        return usage("--preset writes a set of files: give the folder with -o DIR");
    };
    if a.diffuse.is_some() || a.sh.is_some() || a.lut.is_some() {
        return usage("--preset chooses every output; leave out --diffuse, --sh and --lut");
    }
    let dir = PathBuf::from(dir);
    let file = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let mut extras = Extras::default();
    match preset {
        Preset::Bevy | Preset::Gltf => {
            a.output = Some(file("specular.ktx2"));
            let diffuse = if preset == Preset::Bevy {
                "diffuse.ktx2"
            } else {
                "lambertian.ktx2"
            };
            a.diffuse = Some(file(diffuse));
            a.schedule = Schedule::Linear;
            a.levels = None;
            if a.format == GpuFormat::Rgb9e5 && preset == Preset::Gltf {
                return usage("the glTF Sample Viewer loads rgba16f or rgba32f KTX2");
            }
            if preset == Preset::Gltf {
                a.lut = Some(dir.join("lut_ggx.png"));
                a.lut_size = a.lut_size.max(256);
            } else {
                // Bevy samples cube maps at (x, y, -z): yaw 180 then mirror x flips z
                extras.orientation =
                    Orientation::from_yaw_pitch_roll(180.0, 0.0, 0.0).with_mirror_x(true);
            }
        }
        Preset::Filament => {
            let name = dir
                .canonicalize()
                .unwrap_or_else(|_| dir.clone())
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "ibl".into());
            a.output = Some(file(&format!("{name}_ibl.ktx")));
            a.schedule = Schedule::Filament;
            // cmgen's chain: 256 down to 16
            a.levels = Some(
                mirrorball_core::ibl::full_chain(a.size)
                    .saturating_sub(4)
                    .max(1),
            );
            if a.format == GpuFormat::Rgb9e5 {
                return usage("Filament cannot load rgb9e5 KTX1 files");
            }
            a.format = GpuFormat::B10g11r11;
            extras.skybox = Some(dir.join(format!("{name}_skybox.ktx")));
            extras.filament_sh = Some(dir.join("sh.txt"));
            // cmgen's faces are mirrorball's of the map turned 180 degrees about +Y
            extras.orientation = Orientation::from_yaw_pitch_roll(180.0, 0.0, 0.0);
        }
        Preset::Three => {
            if a.size < 16 {
                return usage(
                    "three.js's environment chain ends at 8 x 8 faces: --size must be 16 or more",
                );
            }
            if !matches!(a.format, GpuFormat::Rgba16f | GpuFormat::Rgba32f) || a.zstd {
                return usage(
                    "the three preset writes rgba16f or rgba32f without --zstd (what its loader reads)",
                );
            }
            a.output = Some(file("specular.ktx2"));
            a.schedule = Schedule::Filament;
            // three.js's PMREM: faces from the size down to 8 x 8
            a.levels = Some(a.size.trailing_zeros() - 2);
            extras.three_loader = Some(dir.join("mirrorball_pmrem.js"));
            // three.js samples every cube texture it did not render at (-x, y, z)
            extras.orientation = Orientation::default().with_mirror_x(true);
        }
    }
    Ok(extras)
}

/// The nine irradiance coefficients as Filament's shader takes them (each times its basis
/// constant, the polynomials 1, y, z, x, yx, yz, 3z^2 - 1, zx, x^2 - y^2), as `sh` metadata
/// ("r g b" lines) and as sh.txt.
pub fn filament_sh(sh: &mirrorball_core::ibl::Sh9) -> (String, String) {
    const NAMES: [&str; 9] = [
        "L00", "L1-1", "L10", "L11", "L2-2", "L2-1", "L20", "L21", "L22",
    ];
    let e = sh.irradiance();
    let mut key = String::new();
    let mut txt = String::new();
    for k in 0..9 {
        let v = e[k] * mirrorball_core::ibl::SH_CONSTANTS[k];
        key.push_str(&format!("{} {} {}\n", v.x as f32, v.y as f32, v.z as f32));
        txt.push_str(&format!(
            "({:>18.15}, {:>18.15}, {:>18.15}); // {}, irradiance, pre-scaled base\n",
            v.x, v.y, v.z, NAMES[k]
        ));
    }
    (key, txt)
}
