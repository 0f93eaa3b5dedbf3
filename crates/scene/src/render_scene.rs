//! A scene resolved for rendering: what every renderer (CPU, GPU, the viewer, probes) draws.
//!
//! [`Scene::resolve`] applies the [`Overrides`] of a command line or a viewer to a [`Scene`]
//! once: material overrides, every mesh placed in world space and checked, the BVH, the
//! camera (the scene's own, else one framing the objects for the image's aspect ratio), and
//! the environment read and placed in the world ([`Environment`]). The result,
//! [`RenderScene`], is read by every renderer the same way.

use crate::files::record;
use crate::lighting::LightingCell;
use crate::scene_file::check_environment_files;
use crate::{
    texture::load_texture, Aabb, Blend, Camera, Hit, LoadOptions, Material, Mesh, Ray, Scene,
    SceneError, SceneGeometry, DEFAULT_MAX_TRIANGLES, MAX_IMAGE_SIDE,
};
use glam::{Vec3, Vec4};
use mirrorball_core::ibl::LightingOptions;
use mirrorball_core::{EnvMap, Environment, Orientation, Procedural, Projection};
use mirrorball_io::{Layout, ReadOptions};
use std::path::PathBuf;
use std::sync::Arc;

/// The image size of a scene that names none (files other than TOML scenes).
pub const DEFAULT_IMAGE_SIZE: (u32, u32) = (1024, 768);
/// The vertical field of view of a camera that frames the scene, in degrees.
pub const FRAMING_FOV: f32 = 40.0;
/// The environment of a scene that names none.
pub const DEFAULT_ENVIRONMENT: &str = "builtin:sky";

/// What a caller changes in a scene before rendering it. Every field left at its default
/// keeps the scene's own value.
#[derive(Clone, Debug, PartialEq)]
pub struct Overrides {
    /// Every object's blend (and every object becomes a mirror).
    pub blend: Option<Blend>,
    /// Every object's base colour (linear RGB).
    pub color: Option<Vec3>,
    /// Every object's base colour texture.
    pub texture: Option<PathBuf>,
    /// Weigh every reflection by Schlick's Fresnel term.
    pub fresnel: bool,
    /// The image size (default: a scene file's, else [`DEFAULT_IMAGE_SIZE`]).
    pub size: Option<(u32, u32)>,
    /// Camera position.
    pub eye: Option<Vec3>,
    /// The point the camera looks at.
    pub target: Option<Vec3>,
    /// The camera's up vector.
    pub up: Option<Vec3>,
    /// Vertical field of view in degrees.
    pub fov: Option<f32>,
    /// The environment: a file, a `{face}` pattern or `builtin:NAME` (default: the scene's,
    /// else [`DEFAULT_ENVIRONMENT`]).
    pub env: Option<String>,
    /// The environment file's layout when its shape does not tell.
    pub from: Option<Layout>,
    /// Where the mirror ball lies in the environment photograph (with `from` sphere or
    /// angular).
    pub disc: Option<mirrorball_io::Disc>,
    /// The environment's rotation, yaw, pitch and roll in degrees (default: the scene's).
    pub rotate: Option<[f64; 3]>,
    /// The environment was made for the opposite handedness: negate world X.
    pub mirror_x: bool,
    /// The tool whose orientation the environment file has (default: the scene's, else
    /// mirrorball's).
    pub convention: Option<mirrorball_core::Convention>,
    /// The most texels an image file may declare.
    pub max_texels: u64,
    /// Set NaN and infinite texels of the environment to 0 (with a warning) instead of
    /// refusing the file.
    pub replace_non_finite: bool,
    /// The most triangles the scene may make (default [`DEFAULT_MAX_TRIANGLES`]), checked
    /// while loading ([`Overrides::load_options`]) and again by [`Scene::resolve`].
    pub max_triangles: u64,
    /// Let models read files outside their own folder ([`Overrides::load_options`]).
    pub allow_outside_paths: bool,
    /// Every object's metalness for `pbr` (0 to 1).
    pub metallic: Option<f32>,
    /// Every object's perceptual roughness for `pbr` (0 to 1).
    pub roughness: Option<f32>,
    /// The sizes of the lighting baked for `pbr` ([`RenderScene::lighting`]).
    pub lighting: LightingOptions,
    /// A folder where baked lighting is kept between runs, by the key of what it is made
    /// from (default none).
    pub lighting_cache: Option<PathBuf>,
    /// A prefiltered chain made by `mirrorball prefilter` (a KTX2 cube map on the linear
    /// schedule, in world orientation) read instead of baking the specular lighting; the
    /// irradiance and SH9 are still made from the environment.
    pub lighting_file: Option<PathBuf>,
}

impl Overrides {
    /// The options a scene is loaded with ([`Scene::open_with`]) for these overrides.
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            max_triangles: self.max_triangles,
            allow_outside_paths: self.allow_outside_paths,
        }
    }
}

impl Default for Overrides {
    fn default() -> Self {
        Overrides {
            blend: None,
            color: None,
            texture: None,
            fresnel: false,
            size: None,
            eye: None,
            target: None,
            up: None,
            fov: None,
            env: None,
            from: None,
            disc: None,
            rotate: None,
            mirror_x: false,
            convention: None,
            max_texels: ReadOptions::default().max_texels,
            replace_non_finite: false,
            max_triangles: DEFAULT_MAX_TRIANGLES,
            allow_outside_paths: false,
            metallic: None,
            roughness: None,
            lighting: LightingOptions::default(),
            lighting_cache: None,
            lighting_file: None,
        }
    }
}

/// One object of a [`RenderScene`]: its name and material (its mesh is in the geometry).
#[derive(Clone, Debug)]
pub struct RenderObject {
    /// Its name, for messages.
    pub name: String,
    /// How it is shaded.
    pub material: Material,
}

/// A scene ready to render: world-space meshes with their BVH, materials, the camera and the
/// placed environment.
#[derive(Clone, Debug)]
pub struct RenderScene {
    geometry: SceneGeometry,
    objects: Vec<RenderObject>,
    /// The camera, every override applied.
    pub camera: Camera,
    /// The environment, read and placed in the world.
    pub environment: Environment,
    /// What was changed on the way that a user should hear of (replaced non-finite texels).
    pub warnings: Vec<String>,
    /// Every file read to make the scene, in the order read, each once: the scene's
    /// ([`Scene::inputs`]), then the texture of the overrides and the environment file (or
    /// its six `{face}` files). Paths are as given, joined to the folder they are relative
    /// to; a command that writes files compares its outputs with them.
    pub inputs: Vec<PathBuf>,
    /// The environment's baked lighting, made on first use ([`RenderScene::lighting`]).
    pub(crate) lighting: Arc<LightingCell>,
    /// The scene file's local probes, each read with parallax correction (`local_probe`).
    pub probes: Vec<crate::LocalProbe>,
}

impl RenderScene {
    /// A scene of `objects` (name, world-space mesh, material), each mesh validated, seen by
    /// `camera` in `environment`.
    pub fn new(
        objects: Vec<(String, Mesh, Material)>,
        camera: Camera,
        environment: Environment,
    ) -> Result<RenderScene, SceneError> {
        let (geometry, objects) = assemble(objects)?;
        Ok(RenderScene {
            geometry,
            objects,
            camera,
            environment,
            warnings: Vec::new(),
            inputs: Vec::new(),
            lighting: LightingCell::new(
                "the environment".into(),
                LightingOptions::default(),
                None,
                None,
            ),
            probes: Vec::new(),
        })
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// True when there are no objects.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// Object `k`'s mesh, in world space.
    #[inline]
    pub fn mesh(&self, k: u32) -> &Mesh {
        &self.geometry.meshes[k as usize]
    }

    /// Whether object `k`'s mesh is closed, and which way it faces.
    #[inline]
    pub fn closure(&self, k: u32) -> crate::Closure {
        self.geometry.closures[k as usize]
    }

    /// Object `k`'s name.
    pub fn name(&self, k: u32) -> &str {
        &self.objects[k as usize].name
    }

    /// Object `k`'s material.
    #[inline]
    pub fn material(&self, k: u32) -> &Material {
        &self.objects[k as usize].material
    }

    /// Gives object `k` the material `m` (a viewer's sliders; the lighting is made again only
    /// when what it depends on changes, see [`RenderScene::lighting_key`]).
    pub fn set_material(&mut self, k: u32, m: Material) {
        self.objects[k as usize].material = m;
    }

    /// The world-space meshes and their BVH.
    pub fn geometry(&self) -> &SceneGeometry {
        &self.geometry
    }

    /// Bounds of every triangle.
    pub fn bounds(&self) -> Aabb {
        self.geometry.bounds()
    }

    /// The closest hit along `ray` beyond `t_min`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32) -> Option<Hit> {
        self.geometry.intersect(ray, t_min, f32::INFINITY)
    }

    /// Number of triangles over all objects.
    pub fn triangle_count(&self) -> usize {
        self.geometry.bvh.triangle_count()
    }

    /// Every object but `k`, in the same camera and environment.
    pub fn without(&self, k: u32) -> RenderScene {
        self.subset(|i| i != k)
    }

    /// The objects that do not reflect (`mirror = false`): what a local probe captures of the
    /// scene, since it lights the reflective ones.
    pub fn without_mirrors(&self) -> RenderScene {
        self.subset(|i| !self.objects[i as usize].material.mirror)
    }

    /// Object `k` alone, in the same camera and environment.
    pub fn only(&self, k: u32) -> RenderScene {
        self.subset(|i| i == k)
    }

    fn subset(&self, keep: impl Fn(u32) -> bool) -> RenderScene {
        let (meshes, objects) = (0..self.len() as u32)
            .filter(|&i| keep(i))
            .map(|i| (self.mesh(i).clone(), self.objects[i as usize].clone()))
            .unzip();
        RenderScene {
            geometry: SceneGeometry::new(meshes),
            objects,
            camera: self.camera,
            environment: self.environment.clone(),
            warnings: Vec::new(),
            inputs: self.inputs.clone(),
            lighting: self.lighting.clone(),
            probes: self.probes.clone(),
        }
    }
}

/// Validates every mesh (named by its object) and builds the BVH over them.
fn assemble(
    objects: Vec<(String, Mesh, Material)>,
) -> Result<(SceneGeometry, Vec<RenderObject>), SceneError> {
    for (name, mesh, _) in &objects {
        mesh.validate(name)?;
    }
    let (meshes, objects): (Vec<Mesh>, Vec<RenderObject>) = objects
        .into_iter()
        .map(|(name, mesh, material)| (mesh, RenderObject { name, material }))
        .unzip();
    Ok((SceneGeometry::new(meshes), objects))
}

impl Scene {
    /// Resolves the scene for rendering (see the module docs): `overrides` applied, meshes in
    /// world space and validated, the camera made and checked, the environment read. More
    /// triangles than `overrides.max_triangles` are refused before any mesh is placed.
    pub fn resolve(&self, overrides: &Overrides) -> Result<RenderScene, SceneError> {
        let o = overrides;
        let mut inputs = self.inputs.clone();
        let triangles = self.triangle_count() as u64;
        crate::model::check_triangle_limit(&self.source, triangles, o.max_triangles)?;
        let texture = match &o.texture {
            Some(t) => {
                let image = Arc::new(load_texture(t)?);
                record(&mut inputs, t);
                Some(image)
            }
            None => None,
        };
        if self.objects.iter().all(|x| x.mesh.triangle_count() == 0) {
            return Err(SceneError::EmptyScene {
                name: self.source.clone(),
            });
        }
        let mut objects = Vec::with_capacity(self.objects.len());
        for (x, mesh) in self.objects.iter().zip(self.world_meshes()) {
            let mut material = x.material.clone();
            if let Some(b) = o.blend {
                material.blend = b;
                material.mirror = true;
            }
            if let Some(c) = o.color {
                material.base_color = Vec4::new(c.x, c.y, c.z, 1.0);
            }
            if texture.is_some() {
                material.base_texture = texture.clone();
            }
            if o.fresnel {
                material.fresnel = true;
            }
            if let Some(v) = o.metallic {
                material.metallic = v;
            }
            if let Some(v) = o.roughness {
                material.roughness = v;
            }
            material
                .check_factors()
                .map_err(|message| SceneError::Invalid {
                    context: format!("{}: object {}", self.source, x.name),
                    message,
                })?;
            objects.push((x.name.clone(), mesh, material));
        }
        // the geometry (its BVH) and the environment are made side by side; an error in the
        // geometry is reported first, as when they were made one after the other
        let (assembled, environment) = rayon::join(
            || assemble(objects),
            || self.environment_for(o, &mut inputs),
        );
        let (geometry, objects) = assembled?;
        let camera = self.camera_for(&geometry.bounds(), o)?;
        let (environment, warnings, spec) = environment?;
        if let Some(f) = &o.lighting_file {
            record(&mut inputs, f);
        }
        Ok(RenderScene {
            geometry,
            objects,
            camera,
            environment,
            warnings,
            inputs,
            lighting: LightingCell::new(
                spec,
                o.lighting,
                o.lighting_cache.clone(),
                o.lighting_file.clone(),
            ),
            probes: self.probes.clone(),
        })
    }

    /// The camera: the scene's own, else one framing `bounds` for the image's aspect ratio;
    /// then the overrides.
    fn camera_for(&self, bounds: &Aabb, o: &Overrides) -> Result<Camera, SceneError> {
        let (w, h) = o.size.or(self.image_size).unwrap_or(DEFAULT_IMAGE_SIZE);
        let mut camera = match self.camera {
            Some(c) => c,
            None => Camera::framing(bounds, o.fov.unwrap_or(FRAMING_FOV), w, h),
        };
        if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
            return Err(SceneError::Invalid {
                context: "camera".into(),
                message: format!(
                    "a {w} x {h} image is larger than the limit of {MAX_IMAGE_SIDE} pixels a side"
                ),
            });
        }
        camera.width = w;
        camera.height = h;
        if let Some(e) = o.eye {
            camera.eye = e;
        }
        if let Some(t) = o.target {
            camera.target = t;
        }
        if let Some(u) = o.up {
            camera.up = u;
        }
        if let Some(f) = o.fov {
            camera.fov_y_deg = f;
        }
        camera.validate("camera")?;
        Ok(camera)
    }

    /// The environment the overrides or the scene name, read and placed; its files are added
    /// to `inputs`.
    fn environment_for(
        &self,
        o: &Overrides,
        inputs: &mut Vec<PathBuf>,
    ) -> Result<(Environment, Vec<String>, String), SceneError> {
        let (spec, from, rotate, convention) = match (&o.env, &self.environment) {
            (Some(e), _) => (e.clone(), o.from, o.rotate, o.convention),
            (None, Some(se)) => (
                se.path.clone(),
                o.from.or(se.from),
                o.rotate.or(Some(se.rotate.map(|v| v as f64))),
                o.convention.or(se.convention),
            ),
            (None, None) => (
                DEFAULT_ENVIRONMENT.to_string(),
                o.from,
                o.rotate,
                o.convention,
            ),
        };
        let [y, p, r] = rotate.unwrap_or([0.0; 3]);
        let user = Orientation::from_yaw_pitch_roll(y, p, r).with_mirror_x(o.mirror_x);
        let opts = ReadOptions {
            layout: from,
            max_texels: o.max_texels,
            disc: o.disc,
        };
        // what the file's header names (`--to-convention`, OpenEXR's envmap) when nobody said
        let convention = convention
            .or_else(|| {
                (!spec.starts_with("builtin:"))
                    .then(|| mirrorball_io::metadata::file_convention(&spec))
                    .flatten()
            })
            .unwrap_or_default();
        if spec.starts_with("builtin:") && convention != mirrorball_core::Convention::Mirrorball {
            return Err(SceneError::Invalid {
                context: spec.clone(),
                message: format!(
                    "a built-in environment is mirrorball's own: it has no {convention} convention"
                ),
            });
        }
        let (map, warnings) = load_environment(&spec, &opts, o.replace_non_finite)?;
        let map = convention.stored_faces(map);
        let orientation = user.followed_by(&convention.world_from_file(map.projection()));
        if !spec.starts_with("builtin:") {
            match mirrorball_io::expand_faces(&spec) {
                Some(faces) => faces.iter().for_each(|f| record(inputs, f)),
                None => record(inputs, std::path::Path::new(&spec)),
            }
        }
        Ok((Environment::new(map, orientation), warnings, spec))
    }
}

/// A built-in environment as a 2048 x 1024 lat-long, sampled at the texel centres (the
/// built-ins' edges are soft enough for that).
pub fn builtin_map(p: Procedural) -> EnvMap {
    p.render(Projection::LatLong, 1024, 1, &Orientation::default())
}

/// Reads the environment `spec` names: `builtin:NAME`, a file or a `{face}` pattern (only
/// regular files are read). NaN and infinite texels are refused unless `replace_non_finite`,
/// which sets them to 0 and says so in the returned warnings.
pub fn load_environment(
    spec: &str,
    opts: &ReadOptions,
    replace_non_finite: bool,
) -> Result<(EnvMap, Vec<String>), SceneError> {
    let wrap = |source| SceneError::Environment {
        spec: spec.to_string(),
        source,
    };
    if spec.starts_with("builtin:") {
        let p: Procedural = spec.parse().map_err(|message| SceneError::Invalid {
            context: "environment".into(),
            message,
        })?;
        return Ok((builtin_map(p), Vec::new()));
    }
    check_environment_files(spec)?;
    let map = mirrorball_io::read_env(spec, opts).map_err(wrap)?;
    let (map, replaced) =
        mirrorball_io::check_finite(map, spec, replace_non_finite).map_err(wrap)?;
    let warnings = if replaced > 0 {
        vec![format!(
            "{spec}: replaced {replaced} non-finite texels with 0"
        )]
    } else {
        Vec::new()
    };
    Ok((map, warnings))
}
