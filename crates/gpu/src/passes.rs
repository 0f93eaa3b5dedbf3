//! The passes of a frame: the cameras' uniforms in slots of one buffer (a slot a pass), the
//! objects' bind groups, the pass that draws the sky and the objects, and the passes that make
//! maps on the GPU (the dynamic cube maps of mirrors, the sphere map for a view) with their
//! read-backs.

use crate::pipelines::{Cull, PipelineKey};
use crate::renderer::{Lookup, PassOptions, SceneRenderer};
use crate::target::{read_texture, Attachments};
use crate::upload::{map_format, pass_texture, view};
use crate::{Gpu, GpuError, RenderTarget};
use glam::{Mat3, Mat4, Vec3, Vec4};
use mirrorball_core::{EnvMap, Image, Projection};
use mirrorball_scene::{Aabb, Camera};

/// What the shaders read of the camera.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct CameraUniforms {
    model_view: [[f32; 4]; 4],
    pvm: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    view_inverse: [[f32; 4]; 4],
    world_from_clip: [[f32; 4]; 4],
    eye: [f32; 4],
}

impl CameraUniforms {
    /// `camera` seeing `bounds` (for its near and far planes), its projection mirrored in x
    /// if `flip_x`.
    fn of(camera: &Camera, bounds: &Aabb, flip_x: bool) -> CameraUniforms {
        let (near, far) = camera.near_far(bounds);
        let view_m = camera.view_matrix();
        let mut proj = camera.proj_matrix(near, far);
        if flip_x {
            proj = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * proj;
        }
        let pvm = proj * view_m;
        CameraUniforms {
            model_view: view_m.to_cols_array_2d(),
            pvm: pvm.to_cols_array_2d(),
            normal: Mat4::from_mat3(Mat3::from_mat4(view_m).inverse().transpose())
                .to_cols_array_2d(),
            view: view_m.to_cols_array_2d(),
            view_inverse: view_m.inverse().to_cols_array_2d(),
            world_from_clip: pvm.inverse().to_cols_array_2d(),
            eye: camera.eye.extend(1.0).to_array(),
        }
    }

    /// The pass making a sphere map for the view turned by `world_from_eye`: the shader reads
    /// the rotation in place of the world-from-clip matrix.
    fn sphere_map(world_from_eye: Mat3) -> CameraUniforms {
        CameraUniforms {
            model_view: Mat4::IDENTITY.to_cols_array_2d(),
            pvm: Mat4::IDENTITY.to_cols_array_2d(),
            normal: Mat4::IDENTITY.to_cols_array_2d(),
            view: Mat4::IDENTITY.to_cols_array_2d(),
            view_inverse: Mat4::IDENTITY.to_cols_array_2d(),
            world_from_clip: Mat4::from_mat3(world_from_eye).to_cols_array_2d(),
            eye: [0.0; 4],
        }
    }
}

/// One uniform buffer of camera slots, a slot for each pass of a frame, bound at the slot's
/// offset.
pub(crate) struct CameraSlots {
    buffer: wgpu::Buffer,
    /// Bytes from one slot to the next (the device's uniform offset alignment).
    stride: u64,
    /// How many slots the buffer holds.
    slots: u32,
    /// The next free slot of this frame.
    next: u32,
}

impl CameraSlots {
    /// A buffer of `slots` slots.
    pub(crate) fn new(gpu: &Gpu, slots: u32) -> CameraSlots {
        let align = gpu
            .device
            .limits()
            .min_uniform_buffer_offset_alignment
            .max(256) as u64;
        let stride = (std::mem::size_of::<CameraUniforms>() as u64).div_ceil(align) * align;
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mirrorball cameras"),
            size: stride * slots as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        CameraSlots {
            buffer,
            stride,
            slots,
            next: 0,
        }
    }

    /// Writes `u` into the next free slot and returns its offset.
    fn push(&mut self, gpu: &Gpu, u: &CameraUniforms) -> Result<u32, GpuError> {
        if self.next >= self.slots {
            return Err(GpuError::TooManyPasses);
        }
        let offset = self.next as u64 * self.stride;
        gpu.queue
            .write_buffer(&self.buffer, offset, bytemuck::bytes_of(u));
        self.next += 1;
        Ok(offset as u32)
    }

    /// The bind group of the buffer (one slot wide, at the offset given when it is set).
    fn bind(&self, gpu: &Gpu, layout: &wgpu::BindGroupLayout) -> wgpu::BindGroup {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball camera"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &self.buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniforms>() as u64),
                }),
            }],
        })
    }
}

/// The camera looking out of `centre` through face `f` of a cube map of `size` texels a face.
fn face_camera(centre: Vec3, f: u8, size: u32) -> Camera {
    use mirrorball_core::cube::face_ab_to_dir;
    let forward = face_ab_to_dir(f, 0.0, 0.0).as_vec3();
    let down = face_ab_to_dir(f, 0.0, 1.0).as_vec3() - forward;
    Camera {
        eye: centre,
        target: centre + forward,
        up: -down,
        fov_y_deg: 90.0,
        width: size,
        height: size,
    }
}

/// A cube texture of `size` texels a face to draw into, with a view of each face.
fn dynamic_cube_texture(
    gpu: &Gpu,
    size: u32,
    format: wgpu::TextureFormat,
) -> (wgpu::Texture, Vec<wgpu::TextureView>, u32) {
    let tex = pass_texture(
        gpu,
        "mirrorball dynamic cube",
        (size, size, 6),
        format,
        1,
        wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
    );
    let faces = (0..6)
        .map(|f| {
            tex.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: f,
                array_layer_count: Some(1),
                ..wgpu::TextureViewDescriptor::default()
            })
        })
        .collect();
    (tex, faces, size)
}

/// Begins a pass into `target` that clears it to `background` (transparent black if `None`)
/// and the depth to 1.
fn begin<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    target: &Attachments<'_>,
    background: Option<Vec3>,
) -> wgpu::RenderPass<'e> {
    let clear = background.map_or(Vec4::ZERO, |c| c.extend(1.0));
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("mirrorball frame"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target.color,
            depth_slice: None,
            resolve_target: target.resolve,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: clear.x as f64,
                    g: clear.y as f64,
                    b: clear.z as f64,
                    a: clear.w as f64,
                }),
                store: if target.resolve.is_some() {
                    wgpu::StoreOp::Discard
                } else {
                    wgpu::StoreOp::Store
                },
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: target.depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

impl SceneRenderer {
    /// Starts a frame: the per-pass camera slots are reused from the first.
    pub fn begin_frame(&mut self) {
        self.cameras.next = 0;
    }

    /// The bind group of object `k`: its material, the map it reads (its own if `own` and it
    /// has one).
    fn object_bind(
        &self,
        gpu: &Gpu,
        k: usize,
        opts: &PassOptions,
        own: bool,
    ) -> Result<wgpu::BindGroup, GpuError> {
        let o = &self.objects[k];
        let own = if own { o.own.as_ref() } else { None };
        let (maps, white) = (&self.maps, &self.fallbacks);
        let missing = |user, map| GpuError::MissingMap { user, map };
        if o.pbr.is_some() && maps.pbr.is_none() {
            return Err(missing("the material model", "the lighting (set_lighting)"));
        }
        let pbr = maps.pbr.as_ref();
        let (sphere, cube) = match opts.mapping {
            Lookup::Sphere => {
                let s = own
                    .or(maps.sphere.as_ref())
                    .ok_or_else(|| missing("sphere mapping", "a sphere map"))?;
                (s, &white.white_cube)
            }
            Lookup::Cube | Lookup::CubeEyeSpace => {
                let c = own
                    .or(maps.env.as_ref())
                    .ok_or_else(|| missing("cube mapping", "a cube map"))?;
                (&white.white, c)
            }
            Lookup::Direct => {
                let s = own
                    .or(maps.latlong.as_ref())
                    .ok_or_else(|| missing("direct mapping", "a lat-long map"))?;
                (s, &white.white_cube)
            }
            Lookup::Matcap => {
                let s = own
                    .or(maps.matcap.as_ref())
                    .ok_or_else(|| missing("matcap mapping", "a matcap image"))?;
                (s, &white.white_cube)
            }
        };
        let probe_lighting = maps.local.as_ref().and_then(|l| l.lighting.as_ref());
        let entries = [
            wgpu::BindGroupEntry {
                binding: 0,
                resource: o.material.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(sphere),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(cube),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::TextureView(&o.base),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::Sampler(&self.samplers.clamp),
            },
            wgpu::BindGroupEntry {
                binding: 5,
                resource: wgpu::BindingResource::Sampler(&self.samplers.repeat),
            },
            wgpu::BindGroupEntry {
                binding: 6,
                resource: wgpu::BindingResource::Sampler(&self.samplers.wrap_u),
            },
            wgpu::BindGroupEntry {
                binding: 7,
                resource: wgpu::BindingResource::TextureView(
                    pbr.map_or(&white.white_cube_array, |p| &p.chain),
                ),
            },
            wgpu::BindGroupEntry {
                binding: 8,
                resource: wgpu::BindingResource::TextureView(pbr.map_or(&white.white, |p| &p.dfg)),
            },
            wgpu::BindGroupEntry {
                binding: 9,
                resource: wgpu::BindingResource::TextureView(
                    pbr.map_or(&white.white_cube, |p| &p.irradiance),
                ),
            },
            wgpu::BindGroupEntry {
                binding: 10,
                resource: wgpu::BindingResource::TextureView(
                    o.exact.as_ref().unwrap_or(&white.white_cube),
                ),
            },
            wgpu::BindGroupEntry {
                binding: 11,
                resource: pbr
                    .map_or(&white.no_lighting, |p| &p.uniforms)
                    .as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 12,
                resource: wgpu::BindingResource::TextureView(&o.metal_rough),
            },
            wgpu::BindGroupEntry {
                binding: 13,
                resource: wgpu::BindingResource::TextureView(
                    maps.local
                        .as_ref()
                        .map_or(&white.white_cube_array, |l| &l.cubes),
                ),
            },
            wgpu::BindGroupEntry {
                binding: 14,
                resource: maps
                    .local
                    .as_ref()
                    .map_or(&white.no_probes, |l| &l.uniforms)
                    .as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 15,
                resource: wgpu::BindingResource::TextureView(
                    probe_lighting.map_or(&white.white_cube_array, |l| &l.0),
                ),
            },
            wgpu::BindGroupEntry {
                binding: 16,
                resource: wgpu::BindingResource::TextureView(
                    probe_lighting.map_or(&white.white_cube_array, |l| &l.1),
                ),
            },
        ];
        Ok(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball object"),
            layout: &self.layouts.object,
            entries: &entries,
        }))
    }

    /// The draws of a pass seen by `camera`: every object but `skip`, its pipeline's index
    /// and its bind group.
    fn draws(
        &mut self,
        gpu: &Gpu,
        target: &Attachments<'_>,
        camera: &Camera,
        opts: &PassOptions,
        skip: Option<usize>,
    ) -> Result<Vec<(usize, usize, wgpu::BindGroup)>, GpuError> {
        let flip_x = skip.is_some();
        let mut draws = Vec::with_capacity(self.objects.len());
        for k in (0..self.objects.len()).filter(|k| Some(*k) != skip) {
            // back faces of closed meshes are hidden, unless the eye is inside
            let o = &self.objects[k];
            let inside = (camera.eye.cmpge(o.bounds.min) & camera.eye.cmple(o.bounds.max)).all();
            let cull = match (o.closed && !inside, flip_x) {
                (false, _) => Cull::None,
                (true, false) => Cull::Back,
                (true, true) => Cull::BackMirrored,
            };
            // the local probes light the mirrors of the frame's cube mapping (not the faces
            // of dynamic cube maps)
            let local = self.maps.local.is_some()
                && skip.is_none()
                && matches!(opts.mapping, Lookup::Cube | Lookup::CubeEyeSpace);
            let lit = self
                .maps
                .local
                .as_ref()
                .is_some_and(|l| l.lighting.is_some());
            let key = PipelineKey {
                format: target.format,
                samples: target.samples,
                mapping: opts.mapping,
                per_vertex: opts.per_vertex,
                shading: o.shading.with_local_probes(local, lit),
                cull,
            };
            let p = self.pipelines.reflect(gpu, &self.layouts, key);
            draws.push((k, p, self.object_bind(gpu, k, opts, skip.is_none())?));
        }
        Ok(draws)
    }

    /// One pass: clear, the sky, every object. For `cube_face_of` `Some(k)` the pass draws a
    /// face of object `k`'s dynamic cube map: `k` is left out, the projection mirrors x and the
    /// objects read the shared maps.
    fn pass(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        target: &Attachments<'_>,
        camera: &Camera,
        opts: &PassOptions,
        cube_face_of: Option<usize>,
    ) -> Result<(), GpuError> {
        let bounds = match cube_face_of {
            None => self.bounds,
            Some(s) => self
                .objects
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != s)
                .fold(Aabb::EMPTY, |b, (_, o)| b.union(&o.bounds)),
        };
        let flip_x = cube_face_of.is_some();
        let offset = self
            .cameras
            .push(gpu, &CameraUniforms::of(camera, &bounds, flip_x))?;
        // the main picture's sky from the lat-long source where there is one; a blurred
        // background and the dynamic cube maps' faces from cube maps
        let background = cube_face_of.is_none() && self.maps.background_bind.is_some();
        let latlong = self.maps.sky_latlong && !background;
        let sky_pipeline = opts.sky.then(|| {
            self.pipelines
                .sky(gpu, &self.layouts, target.format, target.samples, latlong)
        });
        let camera_bind = self.cameras.bind(gpu, &self.layouts.camera);
        let draws = self.draws(gpu, target, camera, opts, cube_face_of)?;
        let mut pass = begin(encoder, target, opts.background);
        pass.set_bind_group(0, &camera_bind, &[offset]);
        if let Some(sp) = sky_pipeline {
            let sky = match (background, &self.maps.background_bind) {
                (true, Some(b)) => b,
                _ => self.maps.sky_bind.as_ref().ok_or(GpuError::MissingMap {
                    user: "the skybox",
                    map: "the environment's cube map",
                })?,
            };
            pass.set_pipeline(self.pipelines.sky_at(sp));
            pass.set_bind_group(1, sky, &[]);
            pass.draw(0..3, 0..1);
        }
        for (k, p, bind) in &draws {
            let o = &self.objects[*k];
            pass.set_pipeline(self.pipelines.reflect_at(*p));
            pass.set_bind_group(1, bind, &[]);
            pass.set_vertex_buffer(0, o.vertices.slice(..));
            pass.set_index_buffer(o.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..o.count, 0, 0..1);
        }
        Ok(())
    }

    /// Records a pass seen by `camera` into `target`.
    pub(crate) fn draw(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        camera: &Camera,
        opts: &PassOptions,
    ) -> Result<(), GpuError> {
        self.pass(gpu, encoder, &target.attachments(), camera, opts, None)
    }

    /// Records, for every mirror, the cube map it sees from the centre of its bounds: the
    /// other objects (cube mapped with the environment, `per_vertex` as asked) in front of the
    /// sky, `size` texels a face. Face `f`'s texel `(i, j)` looks along the face table's
    /// direction for it, so the result is a cube map like any other: the lecture's "cube map
    /// rendered from the centre of the object". Each mirror then reads its own map; objects that
    /// are not mirrors keep the environment. [`Self::clear_dynamic_cubes`] goes back.
    pub fn draw_dynamic_cubes(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        size: u32,
        per_vertex: bool,
    ) -> Result<(), GpuError> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if size == 0 || size > max {
            return Err(GpuError::TooLarge {
                what: "a dynamic cube map".into(),
                size: format!("{size} texels a face"),
                limit: max,
            });
        }
        let format = map_format(gpu);
        if self.maps.dynamic_depth.as_ref().map(|d| d.1) != Some(size) {
            let depth = pass_texture(
                gpu,
                "mirrorball dynamic cube depth",
                (size, size, 1),
                wgpu::TextureFormat::Depth24Plus,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            );
            self.maps.dynamic_depth = Some((view(&depth, false), size));
        }
        let opts = PassOptions {
            mapping: Lookup::Cube,
            per_vertex,
            sky: true,
            background: None,
        };
        for k in 0..self.objects.len() {
            if !self.objects[k].mirror {
                self.objects[k].own = None;
                continue;
            }
            if self.objects[k].dynamic.as_ref().map(|d| d.2) != Some(size) {
                self.objects[k].dynamic = Some(dynamic_cube_texture(gpu, size, format));
            }
            let centre = self.objects[k].bounds.center();
            for f in 0..6u8 {
                let camera = face_camera(centre, f, size);
                let face = self.objects[k].dynamic.as_ref().expect("made").1[f as usize].clone();
                let depth = self.maps.dynamic_depth.as_ref().expect("made").0.clone();
                let target = Attachments {
                    color: &face,
                    resolve: None,
                    depth: &depth,
                    format,
                    samples: 1,
                };
                // a right-handed camera sees the face mirrored left to right (the cube is seen
                // from inside): the pass's projection flips x back to the face table's layout
                self.pass(gpu, encoder, &target, &camera, &opts, Some(k))?;
            }
            let cube = view(&self.objects[k].dynamic.as_ref().expect("made").0, true);
            self.objects[k].own = Some(cube);
        }
        Ok(())
    }

    /// Records the sphere map of the environment's cube map for the view turned by
    /// `world_from_eye` (a rotation), `size` texels square, by a pass applying the inverse of
    /// the sphere-map formula to every texel; sphere mapping then reads it.
    pub fn draw_sphere_map(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        world_from_eye: Mat3,
        size: u32,
    ) -> Result<(), GpuError> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if size == 0 || size > max {
            return Err(GpuError::TooLarge {
                what: "a sphere map".into(),
                size: format!("{size} texels a side"),
                limit: max,
            });
        }
        let sky = self.maps.sky_bind.clone().ok_or(GpuError::MissingMap {
            user: "a sphere map for the view",
            map: "the environment's cube map",
        })?;
        let format = map_format(gpu);
        let pipeline = self.pipelines.sphere(gpu, &self.layouts, format);
        if self.maps.generated_sphere.as_ref().map(|s| s.2) != Some(size) {
            let tex = pass_texture(
                gpu,
                "mirrorball sphere map for the view",
                (size, size, 1),
                format,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
            );
            let v = view(&tex, false);
            self.maps.generated_sphere = Some((tex, v, size));
        }
        let offset = self
            .cameras
            .push(gpu, &CameraUniforms::sphere_map(world_from_eye))?;
        let camera_bind = self.cameras.bind(gpu, &self.layouts.camera);
        let target = self.maps.generated_sphere.as_ref().expect("made").1.clone();
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("mirrorball sphere map"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &camera_bind, &[offset]);
            pass.set_bind_group(1, &sky, &[]);
            pass.draw(0..3, 0..1);
        }
        self.maps.sphere = Some(target);
        self.maps.sphere_for = Some((world_from_eye, size));
        Ok(())
    }

    /// Reads object `k`'s dynamic cube map back (after [`Self::draw_dynamic_cubes`] and a
    /// submit); `None` if it has none.
    pub fn read_dynamic_cube(&self, gpu: &Gpu, k: usize) -> Result<Option<EnvMap>, GpuError> {
        let Some((tex, _, size)) = self.objects.get(k).and_then(|o| o.dynamic.as_ref()) else {
            return Ok(None);
        };
        if self.objects[k].own.is_none() {
            return Ok(None);
        }
        let mut faces = Vec::with_capacity(6);
        for f in 0..6 {
            faces.push(read_texture(gpu, tex, f, *size, *size, map_format(gpu))?);
        }
        let faces: [Image; 6] = faces.try_into().expect("six faces");
        Ok(Some(EnvMap::from_faces(&faces).expect("square faces")))
    }

    /// Reads the sphere map last made by [`Self::draw_sphere_map`] back (after a submit).
    pub fn read_sphere_map(&self, gpu: &Gpu) -> Result<Option<EnvMap>, GpuError> {
        let Some((tex, _, size)) = &self.maps.generated_sphere else {
            return Ok(None);
        };
        let img = read_texture(gpu, tex, 0, *size, *size, map_format(gpu))?;
        Ok(Some(EnvMap::new(Projection::Sphere, img).expect("square")))
    }
}
