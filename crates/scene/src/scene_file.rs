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
    #[serde(default)]
    probe: Vec<crate::probe_file::ProbeSpec>,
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
    convention: Option<Spanned<String>>,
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
        probes: crate::probe_file::probes(&spec.probe, &file, &base, &|o| line_of(text, o))?,
    };
    for f in scene.probes.iter().filter_map(|p| p.file.as_deref()) {
        match mirrorball_io::expand_faces(f) {
            Some(faces) => scene.inputs.extend(faces),
            None => scene.inputs.push(f.into()),
        }
    }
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
    let convention = match &e.convention {
        Some(c) => Some(c.get_ref().parse().map_err(|err| {
            SceneError::format(
                Path::new(file),
                format!(
                    "line {}: [environment] convention: {err}",
                    line_of(text, c.span().start)
                ),
            )
        })?),
        None => None,
    };
    Ok(SceneEnvironment {
        path,
        from,
        rotate,
        convention,
    })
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
#[path = "scene_file_tests.rs"]
mod tests;
