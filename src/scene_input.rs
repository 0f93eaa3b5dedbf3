//! The scene options shared by `render`, `probe` and `demo`: what is drawn, from where, in
//! which environment.

use crate::common::{self, usage, EnvSource};
use anyhow::{Context, Result};
use glam::{Vec3, Vec4};
use mirrorball_core::{Orientation, Procedural, Projection};
use mirrorball_cpu::{Environment, Geometry, Object};
use mirrorball_io::Layout;
use mirrorball_scene::{Blend, Camera, Material, Scene};
use std::path::Path;
use std::sync::Arc;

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
    /// Turn the environment: yaw,pitch,roll in degrees.
    #[arg(long, value_parser = common::parse_rotation, allow_hyphen_values = true)]
    pub rotate_env: Option<[f64; 3]>,
    /// The environment was made for the opposite handedness (negate world X).
    #[arg(long)]
    pub mirror_x: bool,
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
    /// Blend of every object's colour with the reflection: env, add[:K], mix[:K], multiply.
    #[arg(long)]
    pub blend: Option<Blend>,
    /// Base colour of every object, linear r,g,b.
    #[arg(long, value_parser = parse_vec3)]
    pub color: Option<Vec3>,
    /// Base colour texture of every object (PNG, JPEG, HDR or EXR), through the mesh's UVs.
    #[arg(long)]
    pub texture: Option<String>,
    /// Weigh reflections by Schlick's Fresnel term.
    #[arg(long)]
    pub fresnel: bool,
    /// Refuse input images with more texels than this.
    #[arg(long, default_value_t = 1 << 28)]
    pub max_texels: u64,
}

/// A scene ready to render.
pub struct Loaded {
    /// World-space objects and their BVH.
    pub geometry: Geometry,
    /// The camera, with every override applied.
    pub camera: Camera,
    /// The environment, placed.
    pub environment: Environment,
}

/// Loads the environment named by `spec` (a file or a built-in) in its orientation.
pub fn load_environment(
    spec: &str,
    from: Option<Layout>,
    orientation: Orientation,
    max_texels: u64,
) -> Result<Environment> {
    let map = match common::load_env(spec, from, max_texels, false)? {
        EnvSource::Builtin(p) => builtin_map(p),
        EnvSource::Map(m) => m,
    };
    Ok(Environment::new(map, orientation))
}

/// A built-in environment as a 2048 x 1024 lat-long, sampled at the texel centres (the
/// built-ins' edges are soft enough for that).
pub fn builtin_map(p: Procedural) -> mirrorball_core::EnvMap {
    p.render(Projection::LatLong, 1024, 1, &Orientation::default())
}

/// Loads everything `args` names.
/// `size` is the image size (default: a scene file's, else 1024 x 768).
pub fn load(args: &SceneArgs, size: Option<(u32, u32)>) -> Result<Loaded> {
    let scene = match (&args.scene, &args.mesh) {
        (Some(path), _) if path.to_ascii_lowercase().ends_with(".toml") => {
            Scene::load(Path::new(path))?
        }
        (Some(path), _) => Scene::from_mesh(path, Path::new("."), &Material::default())?,
        (None, m) => Scene::from_mesh(
            m.as_deref().unwrap_or("teapot"),
            Path::new("."),
            &Material::default(),
        )?,
    };
    // material overrides
    let texture = match &args.texture {
        Some(t) => Some(Arc::new(mirrorball_scene::texture::load_texture(
            Path::new(t),
        )?)),
        None => None,
    };
    let mut objects = Vec::with_capacity(scene.objects.len());
    let mut names = Vec::with_capacity(scene.objects.len());
    for (o, mesh) in scene.objects.iter().zip(scene.world_meshes()) {
        let mut material = o.material.clone();
        if let Some(b) = args.blend {
            material.blend = b;
            material.mirror = true;
        }
        if let Some(c) = args.color {
            material.base_color = Vec4::new(c.x, c.y, c.z, 1.0);
        }
        if texture.is_some() {
            material.base_texture = texture.clone();
        }
        if args.fresnel {
            material.fresnel = true;
        }
        objects.push(Object { mesh, material });
        names.push(o.name.clone());
    }
    if objects.iter().all(|o| o.mesh.triangle_count() == 0) {
        return usage(format!(
            "{}: the scene has no faces to draw",
            args.scene
                .as_deref()
                .or(args.mesh.as_deref())
                .unwrap_or("scene")
        ));
    }
    let geometry = Geometry::new(objects, |k| names[k].clone())?;
    let is_toml = args
        .scene
        .as_deref()
        .is_some_and(|p| p.to_ascii_lowercase().ends_with(".toml"));
    let (w, h) = size.unwrap_or(if is_toml {
        (scene.camera.width, scene.camera.height)
    } else {
        (1024, 768)
    });
    let framed = Camera::framing(
        &scene.bounds(),
        40.0,
        scene.camera.width,
        scene.camera.height,
    );
    let mut camera = if scene.camera == framed {
        // no camera in the files: frame the scene for the image's own aspect ratio
        Camera::framing(&geometry.bounds(), args.fov.unwrap_or(40.0), w, h)
    } else {
        scene.camera
    };
    camera.width = w;
    camera.height = h;
    if let Some(e) = args.eye {
        camera.eye = e;
    }
    if let Some(t) = args.target {
        camera.target = t;
    }
    if let Some(u) = args.up {
        camera.up = u;
    }
    if let Some(f) = args.fov {
        camera.fov_y_deg = f;
    }
    camera.validate("camera")?;
    let scene_env = scene.environment.clone();
    let (spec, from, rotate) = match (&args.env, &scene_env) {
        (Some(e), _) => (e.clone(), args.from, args.rotate_env),
        (None, Some(se)) => {
            let from = match (&args.from, &se.from) {
                (Some(f), _) => Some(*f),
                (None, Some(f)) => {
                    Some(common::parse_layout(f).map_err(crate::common::UsageError)?)
                }
                (None, None) => None,
            };
            let r = se.rotate.map(|v| v as f64);
            (se.path.clone(), from, args.rotate_env.or(Some(r)))
        }
        (None, None) => ("builtin:sky".to_string(), args.from, args.rotate_env),
    };
    let orientation = common::orientation(rotate, args.mirror_x);
    let environment = load_environment(&spec, from, orientation, args.max_texels)
        .with_context(|| format!("loading the environment {spec}"))?;
    Ok(Loaded {
        geometry,
        camera,
        environment,
    })
}
