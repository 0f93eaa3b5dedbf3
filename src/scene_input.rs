//! The scene options shared by `render`, `probe`, `view` and `demo`: what is drawn, from
//! where, in which environment, as [`Overrides`] of `mirrorball_scene::Scene::resolve`.

use crate::common;
use anyhow::Result;
use glam::Vec3;
use mirrorball_io::Layout;
use mirrorball_scene::{Blend, Overrides, RenderScene, Scene};
use std::path::PathBuf;

/// Parses `x,y,z`.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected x,y,z, got '{s}'"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("expected three finite numbers x,y,z, got '{s}'")),
    }
}

/// Parses `WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got '{s}'"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in '{s}'"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in '{s}'"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!(
            "image size '{s}' must be between 1x1 and 16384x16384"
        ));
    }
    Ok((w, h))
}

/// What is drawn and where from.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    /// Scene file: TOML (see crates/scene/SCENE_FORMAT.md), glTF (.gltf, .glb) or OBJ.
    #[arg(long, conflicts_with = "mesh")]
    pub scene: Option<String>,
    /// One mesh: a built-in (teapot, sphere[:RINGS], torus, cube, plane) or an OBJ / glTF file.
    /// Default: teapot.
    #[arg(long)]
    pub mesh: Option<String>,
    /// Environment map file or builtin:sky | builtin:smooth | builtin:grid (default: the
    /// scene's, or builtin:sky).
    #[arg(long)]
    pub env: Option<String>,
    /// Layout of the environment file when its aspect ratio does not tell (square images).
    #[arg(long, value_parser = common::parse_layout)]
    pub from: Option<Layout>,
    /// Where the mirror ball lies in the environment photograph, CX,CY,R in pixels (from the
    /// top-left corner): the disc is cut out and resampled to a square (with --from sphere or
    /// angular).
    #[arg(long)]
    pub disc: Option<mirrorball_io::Disc>,
    /// Turn the environment: yaw,pitch,roll in degrees.
    #[arg(long, value_parser = common::parse_rotation, allow_hyphen_values = true)]
    pub rotate_env: Option<[f64; 3]>,
    /// The environment was made for the opposite handedness (negate world X).
    #[arg(long)]
    pub mirror_x: bool,
    /// The tool whose orientation the environment file has: mirrorball, three, blender,
    /// cmgen, bevy, unity, mitsuba or openexr (lat-long centre and cube faces; default: the
    /// scene's, else what the file's header names, else mirrorball).
    #[arg(long)]
    pub from_convention: Option<mirrorball_core::Convention>,
    /// Camera position (default: framing the scene from the front, slightly above).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<Vec3>,
    /// Point the camera looks at.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub target: Option<Vec3>,
    /// Camera up vector.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long)]
    pub fov: Option<f32>,
    /// Blend of every object's colour with the reflection: env, add[:K], mix[:K], multiply,
    /// or pbr (the glTF metallic-roughness model, lit by the environment's prefiltered
    /// lighting; see --metallic and --roughness).
    #[arg(long)]
    pub blend: Option<Blend>,
    /// Metalness of every object for --blend pbr, 0 to 1 (default: the model's, else 1).
    #[arg(long, value_parser = parse_unit)]
    pub metallic: Option<f32>,
    /// Perceptual roughness of every object for --blend pbr, 0 (a mirror) to 1 (default: the
    /// model's, else 1); GGX alpha is its square.
    #[arg(long, value_parser = parse_unit)]
    pub roughness: Option<f32>,
    /// Face edge of the prefiltered lighting baked for pbr objects (the chain runs to 1x1;
    /// the irradiance cube is 32).
    #[arg(long, default_value_t = 256, value_parser = parse_lighting_size)]
    pub lighting_size: u32,
    /// Bake the lighting of pbr objects every time instead of keeping it in the cache
    /// ($XDG_CACHE_HOME/mirrorball, else ~/.cache/mirrorball; files named by a hash of the
    /// environment's texels, its rotation and the sizes).
    #[arg(long)]
    pub no_cache: bool,
    /// Read the specular lighting of pbr objects from this prefiltered chain (a KTX2 cube map
    /// made by `mirrorball prefilter` on the linear schedule, without --preset or --rotate)
    /// instead of baking it; the irradiance and SH9 are made from the environment.
    #[arg(long)]
    pub lighting: Option<String>,
    /// Base colour of every object, linear r,g,b.
    #[arg(long, value_parser = parse_vec3)]
    pub color: Option<Vec3>,
    /// Base colour texture of every object (PNG, JPEG, HDR or EXR), through the mesh's UVs.
    #[arg(long)]
    pub texture: Option<String>,
    /// Weigh reflections by Schlick's Fresnel term.
    #[arg(long)]
    pub fresnel: bool,
    /// The most texels an image may have: files read (refused before anything is allocated)
    /// and maps made (cube, sphere and probe maps).
    #[arg(long, default_value_t = mirrorball_core::DEFAULT_MAX_TEXELS)]
    pub max_texels: u64,
    /// Set NaN and infinite texels of the environment to 0 (and say how many) instead of
    /// refusing the file.
    #[arg(long)]
    pub replace_non_finite: bool,
    /// Let models read the buffers, images, material libraries and textures they name outside
    /// their own folder (absolute paths, '..', links leading out).
    #[arg(long)]
    pub allow_outside_paths: bool,
    /// Refuse scenes with more triangles than this (counted before anything is built).
    #[arg(long, default_value_t = mirrorball_scene::DEFAULT_MAX_TRIANGLES,
          value_parser = clap::value_parser!(u64).range(1..=mirrorball_scene::MAX_TRIANGLES as u64))]
    pub max_triangles: u64,
}

impl SceneArgs {
    /// What the scene or mesh is: `--scene`, else `--mesh`, else the teapot.
    pub fn source(&self) -> &str {
        self.scene
            .as_deref()
            .or(self.mesh.as_deref())
            .unwrap_or("teapot")
    }

    /// The options as scene overrides, with the image size `size` (default: the scene's).
    pub fn overrides(&self, size: Option<(u32, u32)>) -> Overrides {
        Overrides {
            blend: self.blend,
            color: self.color,
            texture: self.texture.as_ref().map(PathBuf::from),
            fresnel: self.fresnel,
            size,
            eye: self.eye,
            target: self.target,
            up: self.up,
            fov: self.fov,
            env: self.env.clone(),
            from: self.from,
            disc: self.disc,
            rotate: self.rotate_env,
            mirror_x: self.mirror_x,
            convention: self.from_convention,
            max_texels: self.max_texels,
            replace_non_finite: self.replace_non_finite,
            allow_outside_paths: self.allow_outside_paths,
            max_triangles: self.max_triangles,
            metallic: self.metallic,
            roughness: self.roughness,
            lighting: mirrorball_core::ibl::LightingOptions {
                size: self.lighting_size,
                ..Default::default()
            },
            lighting_file: self.lighting.as_ref().map(PathBuf::from),
            lighting_cache: if self.no_cache { None } else { cache_dir() },
        }
    }
}

/// The user's cache folder for mirrorball: `$XDG_CACHE_HOME/mirrorball`, else
/// `$HOME/.cache/mirrorball` (none when neither is set to an absolute path).
pub fn cache_dir() -> Option<PathBuf> {
    let abs = |v: std::ffi::OsString| Some(PathBuf::from(v)).filter(|p| p.is_absolute());
    let base = std::env::var_os("XDG_CACHE_HOME")
        .and_then(abs)
        .or_else(|| {
            std::env::var_os("HOME")
                .and_then(abs)
                .map(|h| h.join(".cache"))
        })?;
    Some(base.join("mirrorball"))
}

/// A number from 0 to 1.
pub fn parse_unit(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("'{s}' is not a number from 0 to 1")),
    }
}

/// A power of two from 4 to 4096.
fn parse_lighting_size(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if v.is_power_of_two() && (4..=4096).contains(&v) => Ok(v),
        _ => Err(format!("'{s}' is not a power of two from 4 to 4096")),
    }
}

/// Reads the scene `args` name and resolves it with their overrides (image size `size`,
/// default the scene's); prints what was changed on the way.
pub fn load(args: &SceneArgs, size: Option<(u32, u32)>, quiet: bool) -> Result<RenderScene> {
    let overrides = args.overrides(size);
    let scene = Scene::open_with(args.source(), &overrides.load_options())?.resolve(&overrides)?;
    if !quiet {
        for w in &scene.warnings {
            eprintln!("mirrorball: {w}");
        }
    }
    Ok(scene)
}

impl SceneArgs {
    /// The files named on the command line that a scene will read (the scene or mesh file,
    /// the environment, the texture), for checking outputs before any work.
    pub fn named_inputs(&self) -> Vec<&str> {
        let mut v: Vec<&str> = Vec::new();
        v.extend(self.scene.as_deref());
        v.extend(self.mesh.as_deref());
        v.extend(self.env.as_deref().filter(|e| !e.starts_with("builtin:")));
        v.extend(self.texture.as_deref());
        v.extend(self.lighting.as_deref());
        v
    }
}

/// Refuses `output` (a file or a `{face}` pattern) when it is one of the files `scene` was
/// read from: its scene and model files, their buffers, materials and textures, the
/// environment.
pub fn check_output(output: &str, scene: &RenderScene) -> Result<()> {
    mirrorball_io::check_output_not_files(output, &scene.inputs)?;
    Ok(())
}
