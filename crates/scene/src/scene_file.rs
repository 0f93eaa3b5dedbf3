//! The TOML scene file (the format is documented in `SCENE_FORMAT.md` beside this crate's
//! `Cargo.toml`; this module reads it).
//!
//! Every table refuses keys it does not know, so a misspelt key is an error that names it
//! and its line (`scene.toml: line 12: unknown field `colour`, expected one of ...`). Files
//! named by the scene (meshes, textures, the environment) are relative to the scene file's
//! folder unless absolute, and must be regular files. Errors in what an entry names (a
//! built-in mesh's parameter, a model, a texture) start with the scene file, the line and the
//! entry (`scene.toml: line 7: [[object]] 2 (sphere:99999999): built-in mesh ...`).
//!
//! A scene is read in two passes: the first counts the triangles of every object (built-in
//! meshes from their parameters, model files from their accessors or face lines, each model
//! read once however many objects use it) and refuses the scene when they pass the limit;
//! the second builds the meshes and reads the models' data and the textures.

use crate::files::{record, regular_len, Refusal};
use crate::load::LoadContext;
use crate::model::{open_model, OpenModel};
use crate::{
    builtin_mesh, builtin_triangles, Blend, Camera, LoadOptions, Material, Model, Object, Part,
    Scene, SceneEnvironment, SceneError, MAX_COORDINATE, MAX_IMAGE_SIDE,
};
use glam::{Mat4, Vec3, Vec4};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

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
    width: Option<Spanned<u32>>,
    height: Option<Spanned<u32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentSpec {
    file: Spanned<String>,
    from: Option<Spanned<String>>,
    rotate: Option<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    mesh: Spanned<String>,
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
    texture: Option<Spanned<String>>,
    blend: Option<String>,
    fresnel: Option<bool>,
    mirror: Option<bool>,
    metallic: Option<f32>,
    roughness: Option<f32>,
    metallic_roughness: Option<Spanned<String>>,
}

/// The line (from 1) of byte `offset` of `text`.
fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Reads a scene from `text` within the default [`LoadOptions`]; `path` is the scene file
/// (for messages and relative paths).
pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
    parse_with(text, path, &LoadOptions::default())
}

/// What an `[[object]]` draws, found in the first pass.
enum Source {
    Builtin,
    Model(PathBuf),
}

/// Reads a scene from `text` within `opts`; `path` is the scene file (for messages and
/// relative paths).
pub fn parse_with(text: &str, path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    let spec: SceneSpec = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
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
    let entry = |k: usize, o: &ObjectSpec| Entry {
        file: file.clone(),
        line: line_of(text, o.mesh.span().start),
        what: format!("[[object]] {} ({})", k + 1, o.mesh.get_ref()),
    };
    let first = count_objects(&spec.object, &base, opts, &entry)?;
    crate::model::check_triangles(&file, first.triangles, opts)?;
    let mut inputs = vec![path.to_path_buf()];
    let (objects, file_camera) =
        build_objects(&spec.object, first, &base, opts, text, &entry, &mut inputs)?;
    let (camera, image_size) = match &spec.camera {
        Some(c) => {
            let cam = camera(c, text, &file)?;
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
        inputs,
    };
    if let Some(e) = &spec.environment {
        scene.environment = Some(environment(e, &base, text, &file)?);
    }
    Ok(scene)
}

/// What the first pass over the `[[object]]`s finds: each one's placement (checked) and what
/// it draws, the model files checked and counted, and the triangles of them all.
struct FirstPass {
    placements: Vec<Mat4>,
    sources: Vec<Source>,
    opened: HashMap<PathBuf, OpenModel>,
    triangles: u64,
}

/// The first pass: placements checked, triangles counted, model files opened (each once).
fn count_objects(
    objects: &[ObjectSpec],
    base: &Path,
    opts: &LoadOptions,
    entry: &dyn Fn(usize, &ObjectSpec) -> Entry,
) -> Result<FirstPass, SceneError> {
    let mut pass = FirstPass {
        placements: Vec::with_capacity(objects.len()),
        sources: Vec::with_capacity(objects.len()),
        opened: HashMap::new(),
        triangles: 0,
    };
    for (k, o) in objects.iter().enumerate() {
        let context = entry(k, o).to_string();
        pass.placements.push(placement(o, &context)?);
        let mesh = o.mesh.get_ref();
        let count = match builtin_triangles(mesh) {
            Some(n) => {
                pass.sources.push(Source::Builtin);
                n.map_err(|e| e.in_scene(&context))?
            }
            None => {
                let p = base.join(mesh);
                if !pass.opened.contains_key(&p) {
                    let m = open_model(&p, opts).map_err(|e| e.in_scene(&context))?;
                    pass.opened.insert(p.clone(), m);
                }
                let n = pass.opened[&p].triangles();
                pass.sources.push(Source::Model(p));
                n
            }
        };
        pass.triangles = pass.triangles.saturating_add(count);
    }
    Ok(pass)
}

/// The second pass: the meshes built, the models and textures read (their files added to
/// `inputs`); also the first camera of the models.
fn build_objects(
    objects: &[ObjectSpec],
    mut first: FirstPass,
    base: &Path,
    opts: &LoadOptions,
    text: &str,
    entry: &dyn Fn(usize, &ObjectSpec) -> Entry,
    inputs: &mut Vec<PathBuf>,
) -> Result<(Vec<Object>, Option<Camera>), SceneError> {
    let mut ctx = LoadContext::new(opts);
    let mut models: HashMap<PathBuf, Model> = HashMap::new();
    let mut out = Vec::new();
    let mut file_camera = None;
    let each = objects.iter().zip(first.sources).zip(first.placements);
    for (k, ((o, source), placement)) in each.enumerate() {
        let at = entry(k, o);
        let context = at.to_string();
        let parts: Vec<Part> = match source {
            Source::Builtin => match builtin_mesh(o.mesh.get_ref()) {
                Some(mesh) => vec![Part {
                    name: o.mesh.get_ref().clone(),
                    mesh: Arc::new(mesh.map_err(|e| e.in_scene(&context))?),
                    transform: Mat4::IDENTITY,
                    material: None,
                }],
                None => Vec::new(),
            },
            Source::Model(p) => {
                if let Some(open) = first.opened.remove(&p) {
                    let m = open.read(&p, &mut ctx).map_err(|e| e.in_scene(&context))?;
                    for i in &m.inputs {
                        record(inputs, i);
                    }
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
            let transform = placement * part.transform;
            let b = part.mesh.bounds().transformed(&transform);
            if !(b.min.is_finite() && b.max.is_finite())
                || b.min.abs().max(b.max.abs()).max_element() > MAX_COORDINATE
            {
                return Err(invalid(
                    &context,
                    &format!(
                        "placed, {} reaches from {} to {}, beyond the limit of {MAX_COORDINATE} \
                         in a coordinate",
                        part.name, b.min, b.max
                    ),
                ));
            }
            let mut material = part.material.unwrap_or_default();
            if let Some(m) = &o.material {
                apply_material(m, &mut material, base, &mut ctx, inputs, text, &at)?;
            }
            let name = match (&o.name, single) {
                (Some(n), true) => n.clone(),
                (Some(n), false) => format!("{n} #{i}"),
                (None, _) => part.name,
            };
            out.push(Object {
                name,
                mesh: part.mesh,
                transform,
                material,
            });
        }
    }
    Ok((out, file_camera))
}

/// The `[camera]` table, checked; `width` and `height` at most [`MAX_IMAGE_SIDE`].
fn camera(c: &CameraSpec, text: &str, file: &str) -> Result<Camera, SceneError> {
    let side = |v: &Option<Spanned<u32>>, key: &str| match v {
        None => Ok(DEFAULT_SIZE),
        Some(s) if (1..=MAX_IMAGE_SIDE).contains(s.get_ref()) => Ok(*s.get_ref()),
        Some(s) => Err(invalid(
            &format!(
                "{file}: line {}: [camera] {key}",
                line_of(text, s.span().start)
            ),
            &format!("{} pixels is outside 1 to {MAX_IMAGE_SIDE}", s.get_ref()),
        )),
    };
    let cam = Camera {
        eye: Vec3::from(c.eye),
        target: Vec3::from(c.target.unwrap_or([0.0; 3])),
        up: Vec3::from(c.up.unwrap_or([0.0, 1.0, 0.0])),
        fov_y_deg: c.fov.unwrap_or(DEFAULT_FOV),
        width: side(&c.width, "width")?,
        height: side(&c.height, "height")?,
    };
    cam.validate(&format!("{file}: [camera]"))?;
    Ok(cam)
}

/// The `[environment]` table: its file joined to the scene's folder (and, when it exists,
/// a regular file, or six of them for a `{face}` pattern), its layout and rotation.
fn environment(
    e: &EnvironmentSpec,
    base: &Path,
    text: &str,
    file: &str,
) -> Result<SceneEnvironment, SceneError> {
    let rotate = e.rotate.unwrap_or([0.0; 3]);
    if rotate.iter().any(|r| !r.is_finite()) {
        return Err(invalid(
            &format!("{file}: [environment]"),
            "rotate must be finite",
        ));
    }
    let name = e.file.get_ref();
    let path = if name.starts_with("builtin:") {
        name.clone()
    } else {
        let joined = base.join(name).to_string_lossy().into_owned();
        let context = format!(
            "{file}: line {}: [environment] file",
            line_of(text, e.file.span().start)
        );
        check_environment_files(&joined).map_err(|err| err.in_scene(context))?;
        joined
    };
    let from = match &e.from {
        Some(f) => Some(f.get_ref().parse().map_err(|err| {
            SceneError::format(
                Path::new(file),
                format!(
                    "line {}: [environment] from: {err}",
                    line_of(text, f.span().start)
                ),
            )
        })?),
        None => None,
    };
    Ok(SceneEnvironment { path, from, rotate })
}

/// Refuses an environment file (each face of a `{face}` pattern) that exists but is not a
/// regular file; a missing one is left for the reader to name.
pub(crate) fn check_environment_files(spec: &str) -> Result<(), SceneError> {
    let files = match mirrorball_io::expand_faces(spec) {
        Some(faces) => faces.to_vec(),
        None => vec![PathBuf::from(spec)],
    };
    for f in files {
        if let Err(Refusal::NotRegular(kind)) = regular_len(&f) {
            return Err(SceneError::format(
                &f,
                format!("not a regular file ({kind})"),
            ));
        }
    }
    Ok(())
}

/// Where in the scene file an entry is, for messages: `scene.toml: line 7: [[object]] 2
/// (cube)`.
struct Entry {
    file: String,
    line: usize,
    what: String,
}

impl Entry {
    /// A key of the entry on its own line: `scene.toml: line 9: [[object]] 2 (cube) texture`.
    fn key(&self, line: usize, key: &str) -> String {
        format!("{}: line {line}: {} {key}", self.file, self.what)
    }
}

impl std::fmt::Display for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: line {}: {}", self.file, self.line, self.what)
    }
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
    ctx: &mut LoadContext,
    inputs: &mut Vec<PathBuf>,
    text: &str,
    at: &Entry,
) -> Result<(), SceneError> {
    let context = &at.to_string();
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
        let p = base.join(t.get_ref());
        let tex = ctx
            .texture(&p)
            .map_err(|e| e.in_scene(at.key(line_of(text, t.span().start), "texture")))?;
        record(inputs, &p);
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
    if let Some(v) = spec.metallic {
        m.metallic = v;
    }
    if let Some(v) = spec.roughness {
        m.roughness = v;
    }
    m.check_factors().map_err(|e| invalid(context, &e))?;
    if let Some(t) = &spec.metallic_roughness {
        let p = base.join(t.get_ref());
        let key = "metallic_roughness";
        let tex = ctx
            .texture(&p)
            .map_err(|e| e.in_scene(at.key(line_of(text, t.span().start), key)))?;
        record(inputs, &p);
        let data = crate::texture::as_data(&tex, crate::texture::is_float_file(&p));
        m.metallic_roughness_texture = Some(Arc::new(data));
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
blend = "pbr"
roughness = 0.6
metallic = 0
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
        assert_eq!(
            (teapot.material.metallic, teapot.material.roughness),
            (1.0, 1.0)
        );
        assert_eq!(teapot.material.base_color, Vec4::new(0.8, 0.1, 0.1, 1.0));
        // rotate = [0, 30, 0]: 30 degrees about +Y takes +X towards -Z.
        let x = teapot.transform.transform_vector3(Vec3::X);
        let expect = Vec3::new(30f32.to_radians().cos(), 0.0, -30f32.to_radians().sin());
        assert!((x - expect).length() < 1e-6, "{x}");
        let floor = &s.objects[1];
        assert_eq!(floor.name, "floor");
        assert!(!floor.material.mirror);
        assert_eq!(floor.material.blend, Blend::Pbr);
        assert_eq!(
            (floor.material.metallic, floor.material.roughness),
            (0.0, 0.6)
        );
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
            "s.toml: line 2: [[object]] 1 (cube): scale must be finite and not zero"
        );
        let text = "[[object]]\nmesh = \"cube\"\n[object.material]\nblend = \"shiny\"\n";
        let e = parse(text, Path::new("s.toml")).unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml: line 2: [[object]] 1 (cube): unknown blend 'shiny'"),
            "{e}"
        );
        for (value, shown) in [("1.5", "1.5"), ("nan", "NaN"), ("-0.25", "-0.25")] {
            let text =
                format!("[[object]]\nmesh = \"cube\"\n[object.material]\nroughness = {value}\n");
            let e = parse(&text, Path::new("s.toml")).unwrap_err().to_string();
            assert_eq!(
                e,
                format!(
                    "s.toml: line 2: [[object]] 1 (cube): roughness {shown} is not a number from \
                     0 to 1"
                )
            );
        }
        let text =
            "[[object]]\nmesh = \"cube\"\n[object.material]\nmetallic_roughness = \"mr.png\"\n";
        let e = parse(text, Path::new("dir/s.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "dir/s.toml: line 4: [[object]] 1 (cube) metallic_roughness: texture dir/mr.png: the \
             file does not exist"
        );
        let text = "[[object]]\nmesh = \"cube\"\n[object.material]\ntexture = \"wood.png\"\n";
        let e = parse(text, Path::new("dir/s.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "dir/s.toml: line 4: [[object]] 1 (cube) texture: texture dir/wood.png: the file \
             does not exist"
        );
        let e = parse(
            "[[object]]\nmesh = \"bunny.obj\"\n",
            Path::new("dir/s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("dir/s.toml: line 2: [[object]] 1 (bunny.obj): dir/bunny.obj: "),
            "{e}"
        );
        let e = parse(
            "[[object]]\nmesh = \"cube\"\n\n[[object]]\nmesh = \"sphere:99999999\"\n",
            Path::new("s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "s.toml: line 5: [[object]] 2 (sphere:99999999): built-in mesh 'sphere:99999999': \
             expected a whole number from 2 to 2048 after ':'"
        );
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
