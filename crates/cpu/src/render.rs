//! The renderer: ray-cast visibility, then environment-mapped (or ray-traced) shading.
//!
//! Every pixel is computed on its own from its position and the sample seed, so the image is
//! the same whatever the number of threads. At one sample per pixel, pixel `(i, j)` is sampled at
//! its exact centre `(i + 0.5, j + 0.5)`, `j` from the top.
//!
//! Per pixel, the reflection vector is computed at the hit from the interpolated normal. Per
//! vertex (`per_vertex`), it is computed at the triangle's vertices, as the lecture's vertex
//! shaders do, and the vertex results are interpolated with the hit's barycentric weights; a
//! ray caster's barycentrics are those of the surface point, so this is exactly the
//! perspective-correct interpolation of a rasterizer. Sphere mapping interpolates the sphere
//! map's `(s, t)`; cube and direct mapping interpolate the world-space reflection vector.

#[path = "local.rs"]
mod local;
#[path = "pbr.rs"]
mod pbr;
#[path = "raster.rs"]
mod raster;

use crate::options::{Background, RenderOptions, MAX_DEPTH};
use crate::sampler::{pixel_offset, Rng};
use crate::surface::{plane_weights, surface, SurfacePoint};
use crate::RenderError;
use glam::{Mat3, Vec2, Vec3, Vec4};
pub use local::{local_probe_maps, LocalProbeMaps};
use mirrorball_core::reflect::{matcap_uv, reflect, sphere_map_st};
use mirrorball_core::{
    check_map_size, map_texels, memory, EnvMap, Environment, Filter, Image, Projection, SizeError,
    TexCoord,
};
use mirrorball_scene::{Blend, Hit, Mapping, Ray, RenderScene};
use pbr::Light;
use raster::{Projected, BAND};
use rayon::prelude::*;

/// The map a mapping reads, made once per render.
enum Lookup {
    Direct,
    Cube { map: EnvMap, texel_angle: f32 },
    Sphere { map: EnvMap },
    Matcap,
    Raytrace,
}

/// Everything fixed during one render.
struct Frame<'a> {
    scene: &'a RenderScene,
    env: &'a Environment,
    opts: &'a RenderOptions,
    lookup: Lookup,
    eye: Vec3,
    eye_from_world: Mat3,
    /// Per object, per vertex: the quantity interpolated in per-vertex mode.
    vertex_data: Vec<Vec<Vec3>>,
    /// Per object, its own cube map seen from its centre (empty unless `probe_at_centre`).
    probes: Vec<EnvMap>,
    /// The scene's local probes' maps (empty unless the mapping is a cube one and the
    /// scene has probes).
    local: LocalProbeMaps,
    /// What `pbr` objects are lit by.
    light: Light,
    /// The blurred environment of [`Background::Blur`].
    blurred: Option<EnvMap>,
}

/// One surface of the path [`Frame::trace`] follows.
#[derive(Clone, Copy)]
enum Step {
    /// A surface of the lecture's blends: object, texture coordinates, cos of the incidence.
    Blend(u32, Vec2, f32),
    /// A `pbr` surface: the path's weight for the direction it went on in.
    Scale(Vec3),
}

/// A finished render and what it cost.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The picture, linear light, alpha 1.
    pub image: Image,
    /// Seconds spent making the maps the mapping reads (sphere map, cube map, probes).
    pub prepare_seconds: f64,
    /// Seconds spent tracing and shading the pixels.
    pub trace_seconds: f64,
    /// Rays cast: primary rays and reflection rays.
    pub rays: u64,
}

thread_local! {
    /// The surfaces of the path [`Frame::trace`] follows, kept from ray to ray so that no ray
    /// allocates or clears more than its own bounces.
    static PATH: std::cell::RefCell<Vec<Step>> =
        std::cell::RefCell::new(Vec::with_capacity(MAX_DEPTH as usize + 1));
    /// Reflection rays cast by this thread since its last row was counted.
    static REFLECTION_RAYS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// Renders `scene` seen by its camera reflecting its environment. `progress` receives
/// finished rows.
pub fn render(
    scene: &RenderScene,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered, RenderError> {
    let camera = &scene.camera;
    camera.validate("camera")?;
    if opts.spp == 0 {
        return Err(RenderError::ZeroSpp);
    }
    let pixels = camera.width as u64 * camera.height as u64;
    memory::reserve("the rendered image", memory::texel_bytes(pixels, 16))
        .map_err(|e| RenderError::Size(SizeError::Memory(e)))?;
    let start = std::time::Instant::now();
    let frame = Frame::new(scene, opts)?;
    let prepared = std::time::Instant::now();
    let reflections = std::sync::atomic::AtomicU64::new(0);
    let differentials =
        opts.trilinear && matches!(opts.mapping, Mapping::Cube | Mapping::DynamicCube);
    let rays = camera.primary_rays();
    let (w, h) = (camera.width, camera.height);
    let offset = |i: u32, j: u32, s: u32| {
        if opts.centred {
            (0.5, 0.5)
        } else {
            pixel_offset(i, j, s, opts.spp, opts.seed)
        }
    };
    // primary visibility rasterized (the ray caster's hits, bit for bit: crate::raster)
    let projected = Projected::new(scene, &rays, w, h);
    let spp = opts.spp as usize;
    let mut data = mirrorball_core::zeroed_texels(w as usize * h as usize);
    data.par_chunks_mut(w as usize * BAND as usize)
        .enumerate()
        .for_each(|(band, rows)| {
            let band = band as u32;
            let seen = projected
                .as_ref()
                .map(|p| (p, p.band(band, (w, h, opts.spp), &offset)));
            for (r, row) in rows.chunks_mut(w as usize).enumerate() {
                let j = band * BAND + r as u32;
                for (i, out) in row.iter_mut().enumerate() {
                    let mut sum = Vec3::ZERO;
                    for s in 0..opts.spp {
                        let (ox, oy) = offset(i as u32, j, s);
                        let (px, py) = (i as f32 + ox, j as f32 + oy);
                        let ray = rays.ray(px, py);
                        let hit = match &seen {
                            Some((p, seen)) => {
                                let at = (r * w as usize + i) * spp + s as usize;
                                p.hit(scene, &ray, seen[at])
                            }
                            None => scene.intersect(&ray, 0.0),
                        };
                        // the neighbours' rays, for the footprint of trilinear lookups only
                        let diff =
                            differentials.then(|| [rays.ray(px + 1.0, py), rays.ray(px, py + 1.0)]);
                        let mut rng = Rng::new(i as u32, j, s, opts.seed);
                        sum += frame.primary(&ray, hit, diff.as_ref(), &mut rng);
                    }
                    *out = (sum / opts.spp as f32).extend(1.0);
                }
                progress(1);
            }
            let n = REFLECTION_RAYS.with(|c| c.replace(0));
            reflections.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
        });
    let done = std::time::Instant::now();
    Ok(Rendered {
        image: Image::from_texels(w, h, data).expect("size matches"),
        prepare_seconds: (prepared - start).as_secs_f64(),
        trace_seconds: (done - prepared).as_secs_f64(),
        rays: w as u64 * h as u64 * opts.spp as u64 + reflections.into_inner(),
    })
}

/// What [`probe`] makes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeSpec {
    /// Where the probe sits.
    pub at: Vec3,
    /// Its projection.
    pub projection: Projection,
    /// Its size (face edge, lat-long height, square edge).
    pub size: u32,
    /// Stratified rays per texel (1: each texel's exact centre).
    pub spp: u32,
    /// Reflection bounces of the rays (at most [`MAX_DEPTH`]).
    pub max_depth: u32,
    /// The most texels the probe may have.
    pub max_texels: u64,
}

/// An environment map seen from `spec.at` in the scene, each texel ray traced from there: the
/// lecture's "cube map rendered from the centre of the object", in any projection. Texels
/// outside a disc map's disc are black with alpha 0. Fails when the size is zero or over
/// the limit, or the bounces over [`MAX_DEPTH`].
pub fn probe(
    scene: &RenderScene,
    spec: &ProbeSpec,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<EnvMap, RenderError> {
    let ProbeSpec {
        at,
        projection: to,
        size,
        spp,
        max_depth,
        max_texels,
    } = *spec;
    if max_depth > MAX_DEPTH {
        return Err(RenderError::TooDeep { depth: max_depth });
    }
    check_map_size("the probe", to, size, max_texels)?;
    let opts = RenderOptions {
        mapping: Mapping::Raytrace,
        max_depth,
        max_texels,
        ..RenderOptions::default()
    };
    let env = &scene.environment;
    let frame = Frame {
        scene,
        env,
        opts: &opts,
        lookup: Lookup::Raytrace,
        eye: at,
        eye_from_world: Mat3::IDENTITY,
        vertex_data: Vec::new(),
        probes: Vec::new(),
        local: LocalProbeMaps::default(),
        light: Light::Traced,
        blurred: None,
    };
    let spp = spp.max(1);
    Ok(EnvMap::from_fn(to, size, progress, |face, i, j, w, h| {
        let centre = TexCoord::centre(face, i, j, w, h);
        if to.coord_to_dir(centre).is_none() {
            return Vec4::ZERO;
        }
        // the sample pattern is seeded by the row of the whole image
        let row = face as u32 * h + j;
        let mut sum = Vec3::ZERO;
        let mut n = 0u32;
        for s in 0..spp {
            let (ox, oy) = pixel_offset(i, row, s, spp, 0);
            let c = TexCoord {
                face,
                u: (i as f64 + ox as f64) / w as f64,
                v: (j as f64 + oy as f64) / h as f64,
            };
            if let Some(d) = to.coord_to_dir(c) {
                let ray = Ray::new(at, d.as_vec3());
                let mut rng = Rng::new(i, row, s, 0);
                sum += match scene.intersect(&ray, 0.0) {
                    None => env.lookup(ray.dir).truncate(),
                    Some(hit) => frame.shade(&ray, &hit, None, &mut rng),
                };
                n += 1;
            }
        }
        (sum / n.max(1) as f32).extend(1.0)
    }))
}

/// One cube map per object, seen from the centre of its bounds with the object itself left
/// out: reflections of the other objects at the cost of environment mapping.
fn object_probes(scene: &RenderScene, opts: &RenderOptions) -> Result<Vec<EnvMap>, RenderError> {
    (0..scene.len() as u32)
        .map(|k| {
            let sub = scene.without(k);
            let centre = scene.mesh(k).bounds().center();
            let size = opts.cube_size;
            let spec = ProbeSpec {
                at: centre,
                projection: Projection::Cube,
                size,
                spp: 1,
                max_depth: opts.max_depth,
                max_texels: opts.max_texels,
            };
            probe(&sub, &spec, &|_| {}).map(EnvMap::with_mips)
        })
        .collect()
}

impl<'a> Frame<'a> {
    fn new(scene: &'a RenderScene, opts: &'a RenderOptions) -> Result<Self, RenderError> {
        let (camera, env) = (&scene.camera, &scene.environment);
        if opts.per_vertex && opts.mapping == Mapping::Raytrace {
            return Err(RenderError::PerVertexRaytrace);
        }
        if opts.max_depth > MAX_DEPTH {
            return Err(RenderError::TooDeep {
                depth: opts.max_depth,
            });
        }
        let cube = matches!(opts.mapping, Mapping::Cube | Mapping::DynamicCube);
        if cube || opts.probe_at_centre {
            check_map_size(
                "the cube map",
                Projection::Cube,
                opts.cube_size,
                opts.max_texels,
            )?;
        }
        if opts.probe_at_centre || opts.mapping == Mapping::DynamicCube {
            // one cube map with its mip chain (a third more) per object, all held at once
            let one = map_texels(Projection::Cube, opts.cube_size);
            let texels = (one + one / 3).saturating_mul(scene.len() as u64);
            if texels > opts.max_texels {
                return Err(RenderError::Size(SizeError::TooLarge {
                    what: format!("the cube maps of {} objects", scene.len()),
                    size: opts.cube_size,
                    texels,
                    limit: opts.max_texels,
                }));
            }
            let what = format!("the cube maps of {} objects", scene.len());
            memory::reserve(&what, memory::texel_bytes(texels, 16))
                .map_err(|e| RenderError::Size(SizeError::Memory(e)))?;
        }
        if opts.mapping == Mapping::Sphere {
            let (size, limit) = (opts.sphere_size, opts.max_texels);
            check_map_size("the sphere map", Projection::Sphere, size, limit)?;
        }
        if opts.probe_at_centre && !cube {
            return Err(RenderError::ProbesNeedCube {
                mapping: opts.mapping,
            });
        }
        let eye_from_world = Mat3::from_mat4(camera.eye_from_world());
        let lookup = match opts.mapping {
            Mapping::Direct => Lookup::Direct,
            Mapping::Raytrace => Lookup::Raytrace,
            Mapping::Cube | Mapping::DynamicCube => {
                let map = env.cube_map(opts.cube_size);
                let n = map.face_size(0).0;
                Lookup::Cube {
                    map,
                    texel_angle: 2.0 / n as f32,
                }
            }
            Mapping::Sphere => {
                let from = opts.sphere_from_view.as_ref().unwrap_or(camera);
                let world_from_eye = Mat3::from_mat4(from.world_from_eye());
                Lookup::Sphere {
                    map: env.sphere_map(world_from_eye, opts.sphere_size),
                }
            }
            Mapping::Matcap => {
                env.map().check_matcap()?;
                Lookup::Matcap
            }
        };
        let probes = if opts.probe_at_centre || opts.mapping == Mapping::DynamicCube {
            object_probes(scene, opts)?
        } else {
            Vec::new()
        };
        let local = if opts.mapping == Mapping::Cube && probes.is_empty() {
            local_probe_maps(scene, opts)?
        } else {
            LocalProbeMaps::default()
        };
        let mut frame = Frame {
            scene,
            env,
            opts,
            lookup,
            eye: camera.eye,
            eye_from_world,
            vertex_data: Vec::new(),
            probes,
            local,
            light: Light::for_render(scene, opts)?,
            blurred: match opts.background {
                Background::Blur(r) => Some(scene.lighting(&|_| {})?.background(r)),
                _ => None,
            },
        };
        if opts.per_vertex {
            frame.vertex_data = frame.per_vertex_data();
        }
        Ok(frame)
    }

    fn per_vertex_data(&self) -> Vec<Vec<Vec3>> {
        let efw = self.eye_from_world;
        (0..self.scene.len() as u32)
            .into_par_iter()
            .map(|k| {
                let m = self.scene.mesh(k);
                m.positions
                    .iter()
                    .zip(&m.normals)
                    .map(|(&p, &n)| {
                        let e = (p - self.eye).normalize_or_zero();
                        let n = n.normalize_or_zero();
                        match self.opts.mapping {
                            Mapping::Sphere => {
                                // the seed's vertex shader: everything in eye space
                                let r_eye = reflect(efw * e, efw * n);
                                sphere_map_st(r_eye).extend(0.0)
                            }
                            Mapping::Matcap => efw * n,
                            _ if self.cube_eye_space() => self.world_reflection_via_eye(e, n),
                            _ => reflect(e, n),
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The interpolated per-vertex quantity of the hit triangle at barycentric weights `w`.
    #[inline]
    fn vertex_value(&self, hit: &Hit, w: [f32; 3]) -> Vec3 {
        let mesh = self.scene.mesh(hit.object);
        let [a, b, c] = mesh.indices[hit.triangle as usize].map(|i| i as usize);
        let d = &self.vertex_data[hit.object as usize];
        d[a] * w[0] + d[b] * w[1] + d[c] * w[2]
    }

    fn background(&self, dir: Vec3) -> Vec3 {
        match (self.opts.background, &self.blurred) {
            (Background::Color(c), _) => c,
            (Background::Blur(_), Some(map)) => {
                map.sample(dir.as_dvec3(), Filter::Bilinear).truncate()
            }
            _ => self.env.lookup(dir).truncate(),
        }
    }

    /// The colour of a camera sample whose ray finds `hit` first.
    fn primary(&self, ray: &Ray, hit: Option<Hit>, diff: Option<&[Ray; 2]>, rng: &mut Rng) -> Vec3 {
        match hit {
            None => self.background(ray.dir),
            Some(hit) => self.shade(ray, &hit, diff, rng),
        }
    }

    /// The reflection vector used for the lookup at the surface point: per pixel from the
    /// shading normal, per vertex interpolated (sphere mapping returns `(s, t, 0)`, matcap the
    /// eye-space normal).
    #[inline]
    fn reflection_at(&self, ray: &Ray, hit: &Hit, sp: &SurfacePoint, w: [f32; 3]) -> Vec3 {
        if self.opts.per_vertex {
            let v = self.vertex_value(hit, w);
            return if sp.flipped && self.opts.mapping != Mapping::Sphere {
                -v
            } else {
                v
            };
        }
        match self.opts.mapping {
            Mapping::Matcap => self.eye_from_world * sp.normal,
            _ if self.cube_eye_space() => self.world_reflection_via_eye(ray.dir, sp.normal),
            _ => reflect(ray.dir, sp.normal),
        }
    }

    /// Whether cube lookups take the reflection computed in eye space.
    fn cube_eye_space(&self) -> bool {
        self.opts.cube_eye_space
            && matches!(self.opts.mapping, Mapping::Cube | Mapping::DynamicCube)
    }

    /// The reflection of `e` about `n` computed in eye space and turned back to world space,
    /// as the lecture's first cube-mapping shader does.
    fn world_reflection_via_eye(&self, e: Vec3, n: Vec3) -> Vec3 {
        let efw = self.eye_from_world;
        efw.transpose() * reflect(efw * e, efw * n)
    }

    /// The environment's colour for one surface point.
    fn env_colour(&self, ray: &Ray, hit: &Hit, sp: &SurfacePoint, diff: Option<&[Ray; 2]>) -> Vec3 {
        let q = self.reflection_at(ray, hit, sp, sp.weights);
        match &self.lookup {
            Lookup::Direct => self.env.lookup(q).truncate(),
            Lookup::Cube { map, .. } if !self.local.cubes.is_empty() => {
                self.local_colour(sp.position, q.normalize_or_zero(), map)
            }
            Lookup::Cube { map, texel_angle } => {
                let map = self.probes.get(hit.object as usize).unwrap_or(map);
                let lod = match (self.opts.trilinear, diff) {
                    (true, Some(diff)) => self.footprint_lod(hit, sp, diff, q, *texel_angle),
                    _ => 0.0,
                };
                map.sample_lod(q.as_dvec3(), Filter::Bilinear, lod)
                    .truncate()
            }
            Lookup::Sphere { map } => {
                let st = if self.opts.per_vertex {
                    Vec2::new(q.x, q.y)
                } else {
                    sphere_map_st(self.eye_from_world * q)
                };
                let c = TexCoord::new(st.x as f64, 1.0 - st.y as f64);
                map.sample_coord(c, 0, Filter::Bilinear).truncate()
            }
            Lookup::Matcap => {
                let uv = if self.opts.per_vertex {
                    Vec2::new(q.x * 0.5 + 0.5, q.y * 0.5 + 0.5)
                } else {
                    matcap_uv(q.normalize_or_zero())
                };
                let c = TexCoord::new(uv.x as f64, 1.0 - uv.y as f64);
                self.env
                    .map()
                    .sample_coord(c, 0, Filter::Bilinear)
                    .truncate()
            }
            Lookup::Raytrace => unreachable!("ray-traced hits are shaded by Frame::trace"),
        }
    }

    /// Ray-traced shading of `hit`, without recursion: the path is followed bounce by
    /// bounce to what ends it (a matte surface, a miss, or the last bounce allowed), then
    /// each surface's shading is applied from the last back to the first, exactly as a
    /// recursive tracer unwinds, with no stack frame per bounce.
    fn trace(&self, ray: &Ray, hit: &Hit, rng: &mut Rng) -> Vec3 {
        PATH.with(|path| {
            let mut path = path.borrow_mut();
            path.clear();
            let (mut ray, mut hit, mut depth) = (*ray, *hit, 0);
            let end = loop {
                let sp = surface(self.scene, &ray, &hit);
                let material = self.scene.material(hit.object);
                let q = if material.blend == Blend::Pbr {
                    let Some((l, w)) = self.scatter_pbr(&ray, &sp, material, rng) else {
                        break Vec3::ZERO;
                    };
                    path.push(Step::Scale(w));
                    l
                } else {
                    path.push(Step::Blend(hit.object, sp.uv, sp.normal.dot(-ray.dir)));
                    if !material.mirror {
                        break Vec3::ZERO;
                    }
                    self.reflection_at(&ray, &hit, &sp, sp.weights)
                };
                if depth >= self.opts.max_depth {
                    break self.env.lookup(q).truncate();
                }
                let next = sp.spawn(q.normalize_or_zero());
                REFLECTION_RAYS.with(|c| c.set(c.get() + 1));
                match self.next_hit(&next, &sp, &hit) {
                    None => break self.env.lookup(next.dir).truncate(),
                    Some(h2) => (ray, hit, depth) = (next, h2, depth + 1),
                }
            };
            path.iter().rev().fold(end, |env, step| match *step {
                Step::Blend(object, uv, cos) => {
                    let material = self.scene.material(object);
                    material.shade(uv, env.extend(1.0), cos).truncate()
                }
                Step::Scale(w) => env * w,
            })
        })
    }

    /// The closest hit of `ray`, spawned at `sp` (the surface of `from`): a ray leaving a
    /// triangle's plane cannot meet that triangle again, so a hit on it (the rounding of the
    /// triangle test, at a distance about the origin's own offset) is passed over; a ray
    /// heading under the facet does meet it.
    fn next_hit(&self, ray: &Ray, sp: &SurfacePoint, from: &Hit) -> Option<Hit> {
        let leaves = ray.dir.dot(sp.geometric) > 0.0;
        let mut t_min = 0.0;
        loop {
            let h = self.scene.intersect(ray, t_min)?;
            if !leaves || (h.object, h.triangle) != (from.object, from.triangle) {
                return Some(h);
            }
            t_min = h.t;
        }
    }

    /// The mip level of a cube lookup from the spread of the reflected rays of the
    /// neighbouring pixels (ray differentials on the hit triangle's plane).
    fn footprint_lod(
        &self,
        hit: &Hit,
        sp: &SurfacePoint,
        diff: &[Ray; 2],
        r: Vec3,
        texel_angle: f32,
    ) -> f32 {
        let r = r.normalize_or_zero();
        let mut spread: f32 = 0.0;
        for d in diff {
            let Some(w) = plane_weights(self.scene, hit.object, hit.triangle, d) else {
                continue;
            };
            let r2 = if self.opts.per_vertex {
                self.vertex_value(hit, w)
            } else {
                let mesh = self.scene.mesh(hit.object);
                let [a, b, c] = mesh.indices[hit.triangle as usize].map(|i| i as usize);
                let mut n =
                    (mesh.normals[a] * w[0] + mesh.normals[b] * w[1] + mesh.normals[c] * w[2])
                        .normalize_or_zero();
                if sp.flipped {
                    n = -n;
                }
                reflect(d.dir, n)
            };
            spread = spread.max(r.angle_between(r2.normalize_or_zero()));
        }
        if spread > 0.0 {
            (spread / texel_angle).log2().max(0.0)
        } else {
            0.0
        }
    }

    fn shade(&self, ray: &Ray, hit: &Hit, diff: Option<&[Ray; 2]>, rng: &mut Rng) -> Vec3 {
        if matches!(self.lookup, Lookup::Raytrace) {
            return self.trace(ray, hit, rng);
        }
        let sp = surface(self.scene, ray, hit);
        let material = self.scene.material(hit.object);
        if material.blend == Blend::Pbr {
            // the material model reads the world-space reflection per pixel, whatever the
            // mapping
            return self.shade_pbr(ray, &sp, reflect(ray.dir, sp.normal), material);
        }
        let env = if material.mirror {
            self.env_colour(ray, hit, &sp, diff)
        } else {
            Vec3::ZERO
        };
        let cos = sp.normal.dot(-ray.dir);
        material.shade(sp.uv, env.extend(1.0), cos).truncate()
    }
}
