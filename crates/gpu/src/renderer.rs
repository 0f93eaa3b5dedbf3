//! The scene kept on the GPU: [`SceneRenderer`] with its objects (vertex and index buffers,
//! materials, base colour textures) and maps, the setters that change them, and the options of
//! a frame.
//!
//! A [`SceneRenderer`] draws frames into a [`RenderTarget`](crate::RenderTarget) or a window's
//! surface: the meshes (world space) with a depth buffer, optionally multisampled, the
//! environment behind them as a skybox. Sphere mapping reads a sphere map made for the camera
//! (uploaded, or remade on the GPU from the cube map for every view); cube mapping reads the
//! cube map, or per object a cube map drawn from the object's centre each frame. Maps are
//! uploaded with all their mip levels and read at level 0, as the CPU renderer's bilinear
//! lookups do; pixel centres are shaded, as the CPU ray caster samples them.

use crate::bindings::{Fallbacks, Layouts, Samplers};
use crate::passes::CameraSlots;
use crate::pipelines::{Pipelines, Shading, Vertex};
use crate::upload::{expect_projection, upload_base_texture, upload_map, view};
use crate::{Gpu, GpuError};
use glam::{Mat3, Vec3};
use mirrorball_core::{EnvMap, Environment, Projection};
use mirrorball_scene::{Aabb, Blend, Mapping, Material, Mesh, RenderScene};
use wgpu::util::DeviceExt;

/// The lookup a reflect shader variant makes (see `shaders/reflect.frag`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Lookup {
    /// The eye-space reflection into a sphere map.
    Sphere,
    /// The world-space reflection into a cube map (the camera position from the view matrix).
    Cube,
    /// The reflection computed in eye space and turned to world space before the cube lookup,
    /// as the lecture's first cube-mapping shader does.
    CubeEyeSpace,
    /// The world-space reflection straight into a lat-long map (the ideal the others
    /// approximate, up to the lat-long map's own sampling).
    Direct,
    /// The eye-space normal into a matcap image: `uv = n.xy / 2 + 1/2`.
    Matcap,
}

impl Lookup {
    /// The lookup that draws `mapping` (the eye-space variant of cube mapping where
    /// `cube_eye_space`); ray tracing is not drawn on the GPU.
    pub(crate) fn of(mapping: Mapping, cube_eye_space: bool) -> Result<Lookup, GpuError> {
        Ok(match mapping {
            Mapping::Sphere => Lookup::Sphere,
            Mapping::Cube | Mapping::DynamicCube if cube_eye_space => Lookup::CubeEyeSpace,
            Mapping::Cube | Mapping::DynamicCube => Lookup::Cube,
            Mapping::Direct => Lookup::Direct,
            Mapping::Matcap => Lookup::Matcap,
            Mapping::Raytrace => return Err(GpuError::Unsupported { mapping }),
        })
    }

    /// The projection of the map the lookup reads (any square 2D map for a matcap).
    pub(crate) fn projection(self) -> Projection {
        match self {
            Lookup::Sphere | Lookup::Matcap => Projection::Sphere,
            Lookup::Cube | Lookup::CubeEyeSpace => Projection::Cube,
            Lookup::Direct => Projection::LatLong,
        }
    }

    /// Its name in messages.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Lookup::Sphere => "sphere mapping",
            Lookup::Cube => "cube mapping",
            Lookup::CubeEyeSpace => "eye-space cube mapping",
            Lookup::Direct => "direct mapping",
            Lookup::Matcap => "matcap mapping",
        }
    }
}

/// Options of [`render`](crate::render).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpuRenderOptions {
    /// The lookup: sphere, cube, direct or matcap mapping.
    pub mapping: Mapping,
    /// With cube mapping: the reflection computed in eye space and turned to world space, as
    /// the lecture's first cube-mapping shader does.
    pub cube_eye_space: bool,
    /// Reflections per vertex (the seed's shaders) instead of per pixel.
    pub per_vertex: bool,
    /// What the pixels that miss every object show (linear colour); `None` leaves them
    /// transparent (alpha 0) for the caller to fill.
    pub background: Option<Vec3>,
    /// Samples per pixel of the colour and depth targets: 1, or 4 for 4x MSAA (silhouettes
    /// antialiased, each pixel still shaded once; the picture is resolved in 16-bit float).
    pub msaa: u32,
}

impl Default for GpuRenderOptions {
    fn default() -> Self {
        GpuRenderOptions {
            mapping: Mapping::Cube,
            cube_eye_space: false,
            per_vertex: false,
            background: None,
            msaa: 1,
        }
    }
}

/// Which sphere map sphere mapping reads in a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SphereMap {
    /// Made on the GPU for the frame's camera, again whenever the camera turns (`size` texels
    /// square): sphere mapping stays right from every view.
    PerView {
        /// Edge of the sphere map.
        size: u32,
    },
    /// Made once for the first frame's camera and kept however the camera turns: shows how a
    /// sphere map goes stale.
    Frozen {
        /// Edge of the sphere map.
        size: u32,
    },
    /// Made for the view turned by `world_from_eye` (a rotation), whatever the camera.
    ForView {
        /// The view's world-from-eye rotation.
        world_from_eye: Mat3,
        /// Edge of the sphere map.
        size: u32,
    },
    /// The one given with [`SceneRenderer::set_sphere_map`].
    Given,
}

/// What one frame of [`SceneRenderer::frame`] draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOptions {
    /// The lookup: sphere, cube, dynamic-cube, direct or matcap mapping.
    pub mapping: Mapping,
    /// With cube and dynamic-cube mapping: the reflection computed in eye space and turned to
    /// world space, as the lecture's first cube-mapping shader does.
    pub cube_eye_space: bool,
    /// Reflections per vertex instead of per pixel.
    pub per_vertex: bool,
    /// Which sphere map sphere mapping reads.
    pub sphere: SphereMap,
    /// Face edge of the dynamic cube maps, drawn every frame with dynamic-cube mapping.
    pub dynamic_size: u32,
    /// `None`: the environment's cube map behind the objects (a skybox); else the target is
    /// cleared to this linear colour.
    pub background: Option<Vec3>,
}

impl FrameOptions {
    /// `Ok` when the GPU renderer draws the options' mapping.
    pub fn check(&self) -> Result<(), GpuError> {
        Lookup::of(self.mapping, self.cube_eye_space).map(|_| ())
    }
}

/// What one pass draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PassOptions {
    /// The lookup.
    pub(crate) mapping: Lookup,
    /// Reflections per vertex instead of per pixel.
    pub(crate) per_vertex: bool,
    /// Draw the environment's cube map behind the objects (needs
    /// [`SceneRenderer::set_environment`]); otherwise the target is cleared to `background`.
    pub(crate) sky: bool,
    /// The clear colour (linear); `None` clears to transparent black.
    pub(crate) background: Option<Vec3>,
}

/// What the reflect shaders read of a material.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct MaterialUniforms {
    base_color: [f32; 4],
    weight: [f32; 4],
    /// `pbr`: metallic, roughness.
    pbr: [f32; 4],
}

/// The blend itself and Fresnel are shader variants ([`Shading`]); the uniforms hold the base
/// colour, the reflection's weight and the material model's factors.
fn material_uniforms(m: &Material) -> MaterialUniforms {
    let k = match m.blend {
        Blend::Add(k) | Blend::Mix(k) => k,
        Blend::Env | Blend::Multiply | Blend::Pbr => 1.0,
    };
    MaterialUniforms {
        base_color: m.base_color.to_array(),
        weight: [k, 0.0, 0.0, 0.0],
        pbr: [m.metallic, m.roughness, 0.0, 0.0],
    }
}

/// An object on the GPU.
pub(crate) struct Object {
    /// Its vertices ([`Vertex`]).
    pub(crate) vertices: wgpu::Buffer,
    /// Its triangles' indices.
    pub(crate) indices: wgpu::Buffer,
    /// How many indices.
    pub(crate) count: u32,
    /// Its [`MaterialUniforms`].
    pub(crate) material: wgpu::Buffer,
    /// Whether it is a mirror (gets a dynamic cube map).
    pub(crate) mirror: bool,
    /// Its shader variant.
    pub(crate) shading: Shading,
    /// Its bounds (world space).
    pub(crate) bounds: Aabb,
    /// Whether its mesh is closed and wound outward (its back faces can be culled).
    pub(crate) closed: bool,
    /// Its base colour texture, or white.
    pub(crate) base: wgpu::TextureView,
    /// A map of its own (uploaded, or its dynamic cube map) instead of the shared one.
    pub(crate) own: Option<wgpu::TextureView>,
    /// Its dynamic cube map: the texture, one view per face, and its size.
    pub(crate) dynamic: Option<(wgpu::Texture, Vec<wgpu::TextureView>, u32)>,
    /// Its material, when it is shaded with the material model.
    pub(crate) pbr: Option<Material>,
    /// The lighting's level made for its roughness, when there is one.
    pub(crate) exact: Option<wgpu::TextureView>,
    /// Its metallic-roughness texture, or white.
    pub(crate) metal_rough: wgpu::TextureView,
}

impl Object {
    /// Uploads `mesh` and `material`; `None` for a mesh without faces.
    fn upload(
        gpu: &Gpu,
        mesh: &Mesh,
        material: &Material,
        white: &wgpu::TextureView,
    ) -> Result<Option<Object>, GpuError> {
        let dev = &gpu.device;
        let idx: Vec<u32> = mesh.indices.iter().flatten().copied().collect();
        if idx.is_empty() {
            return Ok(None);
        }
        let verts: Vec<Vertex> = (0..mesh.positions.len())
            .map(|k| Vertex {
                position: mesh.positions[k].to_array(),
                normal: mesh.normals.get(k).copied().unwrap_or(Vec3::Y).to_array(),
                uv: mesh.uvs.get(k).copied().unwrap_or_default().to_array(),
            })
            .collect();
        let vertices = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mirrorball vertices"),
            contents: bytemuck::cast_slice(&verts),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mirrorball indices"),
            contents: bytemuck::cast_slice(&idx),
            usage: wgpu::BufferUsages::INDEX,
        });
        let material_buffer = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mirrorball material"),
            contents: bytemuck::bytes_of(&material_uniforms(material)),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let base = match &material.base_texture {
            Some(t) => view(&upload_base_texture(gpu, t)?, false),
            None => white.clone(),
        };
        let metal_rough = match &material.metallic_roughness_texture {
            Some(t) => view(
                &upload_map(
                    gpu,
                    &EnvMap::new(Projection::Sphere, (**t).clone()).map_err(|_| {
                        GpuError::TooLarge {
                            what: "the metallic-roughness texture".into(),
                            size: format!("{}x{} texels", t.width(), t.height()),
                            limit: gpu.device.limits().max_texture_dimension_2d,
                        }
                    })?,
                    "mirrorball metallic-roughness",
                )?,
                false,
            ),
            None => white.clone(),
        };
        Ok(Some(Object {
            vertices,
            indices,
            count: idx.len() as u32,
            material: material_buffer,
            mirror: material.mirror,
            shading: Shading::of(material),
            bounds: mesh.bounds(),
            closed: mesh.is_closed_outward(),
            base,
            own: None,
            dynamic: None,
            pbr: (material.blend == Blend::Pbr).then(|| material.clone()),
            exact: None,
            metal_rough,
        }))
    }
}

/// The maps the objects and the sky read, given or drawn, and the textures drawn into to make
/// them.
#[derive(Default)]
pub(crate) struct Maps {
    /// The environment's cube map: the skybox, cube mapping, the source of the maps made on
    /// the GPU.
    pub(crate) env: Option<wgpu::TextureView>,
    /// The sky's bind group: the environment's cube map and its sampler.
    pub(crate) sky_bind: Option<wgpu::BindGroup>,
    /// What the picture shows behind the objects instead of the sky, when set
    /// ([`SceneRenderer::set_background`]); the maps drawn on the GPU still see the sky.
    pub(crate) background_bind: Option<wgpu::BindGroup>,
    /// The sky is drawn from the lat-long source (`sky_bind` holds it), not the cube map.
    pub(crate) sky_latlong: bool,
    /// The sphere map sphere mapping reads (given, or made for the view).
    pub(crate) sphere: Option<wgpu::TextureView>,
    /// The lat-long map direct mapping reads.
    pub(crate) latlong: Option<wgpu::TextureView>,
    /// The image matcap mapping reads.
    pub(crate) matcap: Option<wgpu::TextureView>,
    /// The sphere map last made for a view: texture, view and size.
    pub(crate) generated_sphere: Option<(wgpu::Texture, wgpu::TextureView, u32)>,
    /// The depth buffer of the dynamic cube maps' faces, and its size.
    pub(crate) dynamic_depth: Option<(wgpu::TextureView, u32)>,
    /// The scene's local probes, when set ([`SceneRenderer::set_local_probes`]).
    pub(crate) local: Option<crate::local_probes::LocalMaps>,
    /// The world-from-eye rotation and size the sphere map was made for (`None` for one given).
    pub(crate) sphere_for: Option<(Mat3, u32)>,
    /// The environment placed with [`SceneRenderer::place_environment`] and its cube size:
    /// what the lat-long map of direct mapping and the matcap are made from when first needed.
    pub(crate) placed: Option<(Environment, u32)>,
    /// The lighting of `pbr` objects ([`SceneRenderer::set_lighting`]).
    pub(crate) pbr: Option<crate::lighting::PbrMaps>,
}

/// A scene kept on the GPU, drawn frame after frame (see the module's documentation).
pub struct SceneRenderer {
    /// The objects with faces, in the order given.
    pub(crate) objects: Vec<Object>,
    /// The bounds of every object.
    pub(crate) bounds: Aabb,
    /// The bind group and pipeline layouts.
    pub(crate) layouts: Layouts,
    /// The samplers.
    pub(crate) samplers: Samplers,
    /// The white textures bound where no texture is read.
    pub(crate) fallbacks: Fallbacks,
    /// The maps read, given or drawn.
    pub(crate) maps: Maps,
    /// The shaders and pipelines made so far.
    pub(crate) pipelines: Pipelines,
    /// The cameras of a frame's passes.
    pub(crate) cameras: CameraSlots,
}

impl SceneRenderer {
    /// Uploads the objects of `scene` (world-space meshes and their materials) and makes the
    /// layouts and samplers; the environment comes with [`Self::place_environment`].
    pub fn new(gpu: &Gpu, scene: &RenderScene) -> Result<SceneRenderer, GpuError> {
        let objects: Vec<_> = (0..scene.len() as u32)
            .map(|k| (scene.mesh(k), scene.material(k)))
            .collect();
        Self::from_objects(gpu, &objects)
    }

    /// The objects of `scene` and its environment, with a cube map of `cube_size` texels a
    /// face, and the scene's lighting when an object is shaded with the material model
    /// (diffuse light from the irradiance cube, single scattering: see
    /// [`Self::set_lighting_options`]): ready for [`Self::frame`].
    pub fn for_scene(
        gpu: &Gpu,
        scene: &RenderScene,
        cube_size: u32,
        max_texels: u64,
    ) -> Result<SceneRenderer, GpuError> {
        let mut r = Self::new(gpu, scene)?;
        r.place_environment(gpu, &scene.environment, cube_size, max_texels)?;
        if r.uses_pbr() {
            let lighting = scene.lighting(&|_| {}).map_err(GpuError::Lighting)?;
            r.set_lighting(gpu, &lighting, Default::default(), false)?;
        }
        Ok(r)
    }

    /// Uploads `objects` (world-space meshes and their materials; meshes without faces are
    /// skipped) and makes the layouts and samplers.
    pub fn from_objects(
        gpu: &Gpu,
        objects: &[(&Mesh, &Material)],
    ) -> Result<SceneRenderer, GpuError> {
        let layouts = Layouts::new(gpu);
        let pipelines = Pipelines::new(gpu);
        // a frame: the sphere map, six faces per mirror, the picture
        let cameras = CameraSlots::new(gpu, 4 + 6 * objects.len() as u32);
        let samplers = Samplers::new(gpu);
        let fallbacks = Fallbacks::new(gpu)?;
        let mut uploaded = Vec::new();
        let mut bounds = Aabb::EMPTY;
        for (mesh, material) in objects {
            if let Some(o) = Object::upload(gpu, mesh, material, &fallbacks.white)? {
                bounds = bounds.union(&o.bounds);
                uploaded.push(o);
            }
        }
        Ok(SceneRenderer {
            objects: uploaded,
            bounds,
            layouts,
            samplers,
            fallbacks,
            maps: Maps::default(),
            pipelines,
            cameras,
        })
    }

    /// How many objects are drawn (meshes with faces).
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// Whether there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// Changes object `k`'s blend, factor, colour, Fresnel, metalness or roughness (its
    /// textures stay).
    pub fn set_material(&mut self, gpu: &Gpu, k: usize, material: &Material) {
        if let Some(o) = self.objects.get_mut(k) {
            o.mirror = material.mirror;
            o.shading = Shading::of(material);
            o.pbr = (material.blend == Blend::Pbr).then(|| material.clone());
            gpu.queue.write_buffer(
                &o.material,
                0,
                bytemuck::bytes_of(&material_uniforms(material)),
            );
            self.refresh_lighting(k);
        }
    }

    /// Whether any object is shaded with the material model (and reads the lighting).
    pub fn uses_pbr(&self) -> bool {
        self.objects.iter().any(|o| o.pbr.is_some())
    }

    /// The environment as a world-space cube map: the skybox, the map cube mapping reads, the
    /// source of sphere maps made per view and of dynamic cube maps.
    pub fn set_environment(&mut self, gpu: &Gpu, cube: &EnvMap) -> Result<(), GpuError> {
        expect_projection(cube, Projection::Cube, "the environment")?;
        let v = view(&upload_map(gpu, cube, "mirrorball environment")?, true);
        self.maps.sky_bind = Some(self.sky_group(gpu, &v, None));
        self.maps.sky_latlong = false;
        self.maps.env = Some(v);
        Ok(())
    }

    /// What the picture shows behind the objects: a world-space cube map (the environment
    /// blurred, `Lighting::background`), or `None` for the environment itself.
    pub fn set_background(&mut self, gpu: &Gpu, cube: Option<&EnvMap>) -> Result<(), GpuError> {
        self.maps.background_bind = match cube {
            Some(c) => {
                expect_projection(c, Projection::Cube, "the background")?;
                let v = view(&upload_map(gpu, c, "mirrorball background")?, true);
                Some(self.sky_group(gpu, &v, None))
            }
            None => None,
        };
        Ok(())
    }

    /// The sky's bind group: the cube map `v`, and the lat-long map the sky is drawn from
    /// instead where there is one.
    fn sky_group(
        &self,
        gpu: &Gpu,
        v: &wgpu::TextureView,
        latlong: Option<&wgpu::TextureView>,
    ) -> wgpu::BindGroup {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball sky"),
            layout: &self.layouts.sky,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(v),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.samplers.clamp),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(
                        latlong.unwrap_or(&self.fallbacks.white),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(&self.samplers.wrap_u),
                },
            ],
        })
    }

    /// Places `env` in the scene: its world-space cube map of `cube_size` texels a face
    /// (within the device's limit and `max_texels` texels) becomes the environment
    /// ([`Self::set_environment`]); a lat-long source (within the device's limit) is the
    /// skybox itself; the lat-long map of direct mapping and the matcap are made from it when
    /// a frame first needs them.
    pub fn place_environment(
        &mut self,
        gpu: &Gpu,
        env: &Environment,
        cube_size: u32,
        max_texels: u64,
    ) -> Result<(), GpuError> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if cube_size == 0 || cube_size > max {
            return Err(GpuError::TooLarge {
                what: "the environment's cube map".into(),
                size: format!("{cube_size} texels a face"),
                limit: max,
            });
        }
        let what = "the environment's cube map";
        mirrorball_core::check_map_size(what, Projection::Cube, cube_size, max_texels)?;
        self.set_environment(gpu, &env.cube_map(cube_size))?;
        self.maps.latlong = None;
        self.maps.matcap = None;
        self.maps.placed = Some((env.clone(), cube_size));
        // a lat-long source is the sky itself, read as the CPU renderer reads it (a cube map
        // made from it would soften its sharp edges)
        let source = env.map();
        let (w, h) = source.face_size(0);
        if source.projection() == Projection::LatLong && w <= max && h <= max {
            let latlong = env.latlong_map(source.size());
            let v = view(&upload_map(gpu, &latlong, "mirrorball sky")?, false);
            let cube = self.maps.env.as_ref().expect("set above");
            self.maps.sky_bind = Some(self.sky_group(gpu, cube, Some(&v)));
            self.maps.sky_latlong = true;
        }
        Ok(())
    }

    /// A sphere map for sphere mapping, made elsewhere (it is used as it is whatever the view).
    pub fn set_sphere_map(&mut self, gpu: &Gpu, sphere: &EnvMap) -> Result<(), GpuError> {
        expect_projection(sphere, Projection::Sphere, "sphere mapping")?;
        self.maps.sphere = Some(view(
            &upload_map(gpu, sphere, "mirrorball sphere map")?,
            false,
        ));
        self.maps.sphere_for = None;
        Ok(())
    }

    /// The image that matcap mapping reads (any square 2D map, top row first).
    pub fn set_matcap(&mut self, gpu: &Gpu, matcap: &EnvMap) -> Result<(), GpuError> {
        matcap.check_matcap()?;
        self.maps.matcap = Some(view(&upload_map(gpu, matcap, "mirrorball matcap")?, false));
        Ok(())
    }

    /// Gives every object a map of its own (`maps[k]` for object `k`, sphere or cube maps)
    /// in place of the shared one; an empty slice goes back to the shared maps.
    pub fn set_object_maps(&mut self, gpu: &Gpu, maps: &[&EnvMap]) -> Result<(), GpuError> {
        if maps.is_empty() {
            for o in &mut self.objects {
                o.own = None;
            }
            return Ok(());
        }
        if maps.len() != self.objects.len() {
            return Err(GpuError::WrongMapCount {
                maps: maps.len(),
                objects: self.objects.len(),
            });
        }
        let mut views: Vec<(*const EnvMap, wgpu::TextureView)> = Vec::new();
        for (k, map) in maps.iter().enumerate() {
            let v = match views.iter().find(|(p, _)| std::ptr::eq(*p, *map)) {
                Some((_, v)) => v.clone(),
                None => {
                    let cube = map.projection() == Projection::Cube;
                    let v = view(&upload_map(gpu, map, "mirrorball object map")?, cube);
                    views.push((*map as *const EnvMap, v.clone()));
                    v
                }
            };
            self.objects[k].own = Some(v);
        }
        Ok(())
    }

    /// Every object back on the shared maps.
    pub fn clear_dynamic_cubes(&mut self) {
        for o in &mut self.objects {
            o.own = None;
        }
    }
}
