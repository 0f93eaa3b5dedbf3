//! The TOML scene file (the format is documented in `SCENE_FORMAT.md` beside this crate's
//! `Cargo.toml`; this module reads it).
//!
//! Every table refuses keys it does not know, so a misspelt key is an error that names it
//! and its line (`scene.toml: line 12: unknown field `colour`, expected one of ...`). Files
//! named by the scene (meshes, textures, the environment) are relative to the scene file's
//! folder unless absolute.

use crate::{
    builtin_mesh, load_model, texture::load_texture, Blend, Camera, Material, Model, Object, Part,
    Scene, SceneEnvironment, SceneError,
};
use glam::{Mat4, Vec3, Vec4};
use mirrorball_core::Image;
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Default vertical field of view of a scene camera, in degrees.
pub const DEFAULT_FOV: f32 = 40.0;
/// Default image width and height of a scene camera.
pub const DEFAULT_SIZE: u32 = 1024;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneSpec {
    camera: Option<CameraSpec>,
    environment: Option<EnvironmentSpec>,
    #[serde(default)]
    object: Vec<ObjectSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraSpec {
    eye: [f32; 3],
    target: Option<[f32; 3]>,
    up: Option<[f32; 3]>,
    fov: Option<f32>,
    width: Option<u32>,
    height: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentSpec {
    file: String,
    from: Option<toml::Spanned<String>>,
    rotate: Option<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    mesh: String,
    name: Option<String>,
    translate: Option<[f32; 3]>,
    rotate: Option<[f32; 3]>,
    scale: Option<Scale>,
    material: Option<MaterialSpec>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialSpec {
    color: Option<Vec<f32>>,
    texture: Option<String>,
    blend: Option<String>,
    fresnel: Option<bool>,
    mirror: Option<bool>,
}

/// Reads a scene from `text`; `path` is the scene file (for messages and relative paths).
pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
    let spec: SceneSpec = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let message = e.message().trim().replace('\n', " ");
        SceneError::format(
            path,
            match line {
                Some(l) => format!("line {l}: {message}"),
                None => message,
            },
        )
    })?;
    let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let file = path.display().to_string();
    let mut models: HashMap<PathBuf, Model> = HashMap::new();
    let mut textures: HashMap<PathBuf, Arc<Image>> = HashMap::new();
    let mut objects = Vec::new();
    let mut file_camera = None;
    for (k, o) in spec.object.iter().enumerate() {
        let context = format!("{file}: [[object]] {} ({})", k + 1, o.mesh);
        let placement = placement(o, &context)?;
        let parts: Vec<Part> = match builtin_mesh(&o.mesh) {
            Some(mesh) => vec![Part {
                name: o.mesh.clone(),
                mesh: Arc::new(mesh?),
                transform: Mat4::IDENTITY,
                material: None,
            }],
            None => {
                let p = base.join(&o.mesh);
                if !models.contains_key(&p) {
                    let m = load_model(&p)?;
                    models.insert(p.clone(), m);
                }
                let m = &models[&p];
                if file_camera.is_none() {
                    file_camera = m.camera;
                }
                m.parts.clone()
            }
        };
        let single = parts.len() == 1;
        for (i, part) in parts.into_iter().enumerate() {
            let mut material = part.material.unwrap_or_default();
            if let Some(m) = &o.material {
                apply_material(m, &mut material, &base, &mut textures, &context)?;
            }
            let name = match (&o.name, single) {
                (Some(n), true) => n.clone(),
                (Some(n), false) => format!("{n} #{i}"),
                (None, _) => part.name,
            };
            objects.push(Object {
                name,
                mesh: part.mesh,
                transform: placement * part.transform,
                material,
            });
        }
    }
    let (camera, image_size) = match &spec.camera {
        Some(c) => {
            let cam = Camera {
                eye: Vec3::from(c.eye),
                target: Vec3::from(c.target.unwrap_or([0.0; 3])),
                up: Vec3::from(c.up.unwrap_or([0.0, 1.0, 0.0])),
                fov_y_deg: c.fov.unwrap_or(DEFAULT_FOV),
                width: c.width.unwrap_or(DEFAULT_SIZE),
                height: c.height.unwrap_or(DEFAULT_SIZE),
            };
            cam.validate(&format!("{file}: [camera]"))?;
            (Some(cam), (cam.width, cam.height))
        }
        None => match file_camera {
            Some(c) => (Some(c), (c.width, c.height)),
            None => (None, (DEFAULT_SIZE, DEFAULT_SIZE)),
        },
    };
    let mut scene = Scene {
        source: file.clone(),
        objects,
        camera,
        image_size: Some(image_size),
        environment: None,
    };
    if let Some(e) = &spec.environment {
        let rotate = e.rotate.unwrap_or([0.0; 3]);
        if rotate.iter().any(|r| !r.is_finite()) {
            return Err(invalid(
                &format!("{file}: [environment]"),
                "rotate must be finite",
            ));
        }
        let path = if e.file.starts_with("builtin:") {
            e.file.clone()
        } else {
            base.join(&e.file).to_string_lossy().into_owned()
        };
        let from = match &e.from {
            Some(f) => Some(f.get_ref().parse().map_err(|err| {
                let line = text[..f.span().start.min(text.len())].matches('\n').count() + 1;
                SceneError::format(
                    Path::new(&file),
                    format!("line {line}: [environment] from: {err}"),
                )
            })?),
            None => None,
        };
        scene.environment = Some(SceneEnvironment { path, from, rotate });
    }
    Ok(scene)
}

fn invalid(context: &str, message: &str) -> SceneError {
    SceneError::Invalid {
        context: context.to_string(),
        message: message.to_string(),
    }
}

/// `world_from_object = T * Rz * Ry * Rx * S` of an `[[object]]` (angles in degrees).
fn placement(o: &ObjectSpec, context: &str) -> Result<Mat4, SceneError> {
    let t = Vec3::from(o.translate.unwrap_or([0.0; 3]));
    let r = Vec3::from(o.rotate.unwrap_or([0.0; 3]));
    let s = match o.scale {
        None => Vec3::ONE,
        Some(Scale::Uniform(s)) => Vec3::splat(s),
        Some(Scale::Axes(a)) => Vec3::from(a),
    };
    if !t.is_finite() || !r.is_finite() {
        return Err(invalid(context, "translate and rotate must be finite"));
    }
    if !s.is_finite() || s.x == 0.0 || s.y == 0.0 || s.z == 0.0 {
        return Err(invalid(context, "scale must be finite and not zero"));
    }
    Ok(Mat4::from_translation(t)
        * Mat4::from_rotation_z(r.z.to_radians())
        * Mat4::from_rotation_y(r.y.to_radians())
        * Mat4::from_rotation_x(r.x.to_radians())
        * Mat4::from_scale(s))
}

/// Applies an `[object.material]` table over `m` (the model file's material or the default).
fn apply_material(
    spec: &MaterialSpec,
    m: &mut Material,
    base: &Path,
    textures: &mut HashMap<PathBuf, Arc<Image>>,
    context: &str,
) -> Result<(), SceneError> {
    if let Some(c) = &spec.color {
        m.base_color = match c.as_slice() {
            [r, g, b] => Vec4::new(*r, *g, *b, 1.0),
            [r, g, b, a] => Vec4::new(*r, *g, *b, *a),
            _ => {
                return Err(invalid(
                    context,
                    &format!(
                        "color has {} numbers, expected [r, g, b] or [r, g, b, a]",
                        c.len()
                    ),
                ))
            }
        };
        if !m.base_color.is_finite() {
            return Err(invalid(context, "color must be finite"));
        }
    }
    if let Some(t) = &spec.texture {
        let p = base.join(t);
        let tex = match textures.get(&p) {
            Some(t) => t.clone(),
            None => {
                let t = Arc::new(load_texture(&p)?);
                textures.insert(p, t.clone());
                t
            }
        };
        m.base_texture = Some(tex);
    }
    if let Some(b) = &spec.blend {
        m.blend = b.parse::<Blend>().map_err(|e| invalid(context, &e))?;
    }
    if let Some(f) = spec.fresnel {
        m.fresnel = f;
    }
    if let Some(mirror) = spec.mirror {
        m.mirror = mirror;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = r#"
[camera]
eye = [0, 1, 4]
target = [0, 0, 0]
up = [0, 1, 0]
fov = 40

[environment]
file = "sky.hdr"
from = "latlong"
rotate = [90, 0, 0]

[[object]]
mesh = "teapot"
translate = [0, 0, 0]
rotate = [0, 30, 0]
scale = 1.0
[object.material]
color = [0.8, 0.1, 0.1]
blend = "mix:0.8"
fresnel = false

[[object]]
mesh = "plane"
name = "floor"
translate = [0, -0.5, 0]
scale = [4, 1, 4]
[object.material]
color = [0.5, 0.5, 0.5]
mirror = false
"#;

    #[test]
    fn the_documented_example_parses() {
        let s = parse(EXAMPLE, Path::new("scenes/demo.toml")).unwrap();
        assert_eq!(s.objects.len(), 2);
        let camera = s.camera.unwrap();
        assert_eq!(camera.eye, Vec3::new(0.0, 1.0, 4.0));
        assert_eq!(camera.fov_y_deg, 40.0);
        assert_eq!((camera.width, camera.height), (1024, 1024));
        assert_eq!(s.image_size, Some((1024, 1024)));
        let env = s.environment.as_ref().unwrap();
        assert_eq!(env.path, "scenes/sky.hdr");
        assert_eq!(env.from, Some(mirrorball_io::Layout::LatLong));
        assert_eq!(env.rotate, [90.0, 0.0, 0.0]);
        let teapot = &s.objects[0];
        assert_eq!(teapot.name, "teapot");
        assert_eq!(teapot.material.blend, Blend::Mix(0.8));
        assert_eq!(teapot.material.base_color, Vec4::new(0.8, 0.1, 0.1, 1.0));
        // rotate = [0, 30, 0]: 30 degrees about +Y takes +X towards -Z.
        let x = teapot.transform.transform_vector3(Vec3::X);
        let expect = Vec3::new(30f32.to_radians().cos(), 0.0, -30f32.to_radians().sin());
        assert!((x - expect).length() < 1e-6, "{x}");
        let floor = &s.objects[1];
        assert_eq!(floor.name, "floor");
        assert!(!floor.material.mirror);
        assert_eq!(floor.material.blend, Blend::Env);
        let b = floor.mesh.bounds().transformed(&floor.transform);
        assert_eq!(
            (b.min, b.max),
            (Vec3::new(-4.0, -0.5, -4.0), Vec3::new(4.0, -0.5, 4.0))
        );
    }

    #[test]
    fn unknown_keys_are_named_with_their_line() {
        let text = EXAMPLE.replace("color = [0.8", "colour = [0.8");
        let e = parse(&text, Path::new("scene.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("scene.toml: line 19: unknown field `colour`"),
            "{e}"
        );
        assert!(e.contains("expected one of"), "{e}");
        let e = parse("[camera]\neye = [0, 0, 1]\nzoom = 2\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.toml: line 3: unknown field `zoom`"), "{e}");
        let e = parse("[lights]\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `lights`"), "{e}");
    }

    #[test]
    fn bad_values_are_explained() {
        let e = parse("[camera]\neye = [0, 0, 0]\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "s.toml: [camera]: the eye and the target are the same point"
        );
        let e = parse(
            "[[object]]\nmesh = \"cube\"\nscale = 0\n",
            Path::new("s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "s.toml: [[object]] 1 (cube): scale must be finite and not zero"
        );
        let text = "[[object]]\nmesh = \"cube\"\n[object.material]\nblend = \"shiny\"\n";
        let e = parse(text, Path::new("s.toml")).unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml: [[object]] 1 (cube): unknown blend 'shiny'"),
            "{e}"
        );
        let text = "[[object]]\nmesh = \"cube\"\n[object.material]\ntexture = \"wood.png\"\n";
        let e = parse(text, Path::new("dir/s.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "texture dir/wood.png: the file does not exist");
        let e = parse(
            "[[object]]\nmesh = \"bunny.obj\"\n",
            Path::new("dir/s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("dir/bunny.obj: "), "{e}");
        let e = parse("[[object]]\nmesh = \"sphere:1\"\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("built-in mesh 'sphere:1'"), "{e}");
        let e = parse(
            "[environment]\nfile = \"a.hdr\"\nfrom = \"sideways\"\n",
            Path::new("s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("s.toml: line 3: [environment] from: "), "{e}");
        let e = parse("[camera\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.toml: line 1: "), "{e}");
    }

    #[test]
    fn without_a_camera_the_scene_is_framed() {
        let s = parse(
            "[[object]]\nmesh = \"sphere:8\"\ntranslate = [5, 0, 0]\n",
            Path::new("s.toml"),
        )
        .unwrap();
        assert!(s.camera.is_none());
        assert_eq!(s.image_size, Some((1024, 1024)));
        let r = s.resolve(&crate::Overrides::default()).unwrap();
        assert!((r.camera.target - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-5);
        assert_eq!((r.camera.width, r.camera.height), (1024, 1024));
        assert!(s.environment.is_none());
        let env = parse(
            "[environment]\nfile = \"builtin:sky\"\n",
            Path::new("a/s.toml"),
        )
        .unwrap();
        assert_eq!(env.environment.unwrap().path, "builtin:sky");
    }
}
