//! Rasterizing reflective objects with the lecture's GLSL shaders.
//!
//! The meshes (world space) are drawn with a depth buffer into a 32-bit float target and read
//! back as a linear image. Sphere mapping reads a sphere map made for the camera, cube mapping a
//! cube map; both are uploaded with all their mip levels and read at level 0 (as the CPU
//! renderer's bilinear lookups do). Pixel centres are sampled, as by the CPU ray caster.

use crate::{Gpu, GpuError};
use glam::{Mat3, Mat4, Vec3, Vec4};
use mirrorball_core::{EnvMap, Image, Projection};
use mirrorball_scene::{Blend, Camera, Material, Mesh};
use wgpu::util::DeviceExt;

/// How reflections are looked up on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpuMapping {
    /// The eye-space reflection into a sphere map.
    Sphere,
    /// The world-space reflection into a cube map (the camera position from the view matrix).
    Cube,
    /// The reflection computed in eye space and turned to world space before the cube lookup,
    /// as the lecture's first cube-mapping shader does.
    CubeEyeSpace,
}

/// Options of [`render`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpuRenderOptions {
    /// The lookup.
    pub mapping: GpuMapping,
    /// Reflections per vertex (the seed's shaders) instead of per pixel.
    pub per_vertex: bool,
    /// What the pixels that miss every object show (linear colour); `None` leaves them
    /// transparent (alpha 0) for the caller to fill.
    pub background: Option<Vec3>,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    model_view: [[f32; 4]; 4],
    pvm: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    base_color: [f32; 4],
    params: [f32; 4],
    flags: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
}

fn map_format(gpu: &Gpu) -> wgpu::TextureFormat {
    if gpu.float32_filterable {
        wgpu::TextureFormat::Rgba32Float
    } else {
        wgpu::TextureFormat::Rgba16Float
    }
}

/// The texels of `img` in the upload format.
fn texel_bytes(gpu: &Gpu, texels: &[Vec4]) -> Vec<u8> {
    if gpu.float32_filterable {
        bytemuck::cast_slice(texels).to_vec()
    } else {
        texels
            .iter()
            .flat_map(|t| t.to_array().map(|v| half::f16::from_f32(v).to_bits()))
            .flat_map(|h| h.to_le_bytes())
            .collect()
    }
}

/// Uploads every level of `map` (a 2D map, or a cube map as six layers).
fn upload_map(gpu: &Gpu, map: &EnvMap, label: &str) -> Result<wgpu::Texture, GpuError> {
    let cube = map.projection() == Projection::Cube;
    let (w, h) = map.face_size(0);
    let max = gpu.device.limits().max_texture_dimension_2d;
    if w > max || h > max {
        return Err(GpuError::Limits(format!(
            "{label}: {w}x{h} texels is over this GPU's texture limit of {max}"
        )));
    }
    let layers = if cube { 6 } else { 1 };
    // layer major: every level of layer 0, then of layer 1, ...
    let mut data = Vec::new();
    for layer in 0..layers {
        for level in 0..map.levels().len() {
            let img = map.levels()[level].texels();
            let (lw, lh) = map.face_size(level);
            let n = (lw * lh) as usize;
            let start = layer as usize * n;
            data.extend(texel_bytes(gpu, &img[start..start + n]));
        }
    }
    Ok(gpu.device.create_texture_with_data(
        &gpu.queue,
        &wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: layers,
            },
            mip_level_count: map.levels().len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: map_format(gpu),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &data,
    ))
}

fn view(tex: &wgpu::Texture, cube: bool) -> wgpu::TextureView {
    tex.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(if cube {
            wgpu::TextureViewDimension::Cube
        } else {
            wgpu::TextureViewDimension::D2
        }),
        ..wgpu::TextureViewDescriptor::default()
    })
}

fn shader(gpu: &Gpu, src: &str, stage: wgpu::naga::ShaderStage, label: &str) -> wgpu::ShaderModule {
    gpu.device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Glsl {
                shader: src.into(),
                stage,
                defines: &[],
            },
        })
}

fn blend_code(b: Blend) -> (f32, f32) {
    match b {
        Blend::Env => (0.0, 1.0),
        Blend::Add(k) => (1.0, k),
        Blend::Mix(k) => (2.0, k),
        Blend::Multiply => (3.0, 1.0),
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SkyUniforms {
    world_from_clip: [[f32; 4]; 4],
    camera_position: [f32; 4],
}

/// Draws `objects` (world-space meshes and their materials) seen by `camera`, reflecting `env`:
/// an eye-space sphere map made for the camera, or a world-space cube map. Pixels no object
/// covers show `sky` (a world-space cube map of the environment) when given, else
/// `opts.background`.
pub fn render(
    gpu: &Gpu,
    objects: &[(&Mesh, &Material)],
    camera: &Camera,
    env: &EnvMap,
    sky: Option<&EnvMap>,
    opts: &GpuRenderOptions,
) -> Result<Image, GpuError> {
    let envs = vec![env; objects.len()];
    render_each(gpu, objects, camera, &envs, sky, opts)
}

/// [`render`] with each object reflecting its own map (`envs[k]` for object `k`, all of one
/// projection).
pub fn render_each(
    gpu: &Gpu,
    objects: &[(&Mesh, &Material)],
    camera: &Camera,
    envs: &[&EnvMap],
    sky: Option<&EnvMap>,
    opts: &GpuRenderOptions,
) -> Result<Image, GpuError> {
    assert_eq!(envs.len(), objects.len(), "one map per object");

    if let Some(s) = sky {
        if s.projection() != Projection::Cube {
            return Err(GpuError::Limits(format!(
                "the skybox needs a cube map, got a {} map",
                s.projection()
            )));
        }
    }
    let want = match opts.mapping {
        GpuMapping::Sphere => Projection::Sphere,
        GpuMapping::Cube | GpuMapping::CubeEyeSpace => Projection::Cube,
    };
    if let Some(env) = envs.iter().find(|e| e.projection() != want) {
        return Err(GpuError::Limits(format!(
            "{:?} mapping needs a {want} map, got a {} map",
            opts.mapping,
            env.projection()
        )));
    }
    let (w, h) = (camera.width, camera.height);
    let max = gpu.device.limits().max_texture_dimension_2d;
    if w > max || h > max {
        return Err(GpuError::Limits(format!(
            "a {w}x{h} image is over this GPU's limit of {max} pixels a side"
        )));
    }
    let dev = &gpu.device;
    let one = EnvMap::new(Projection::Sphere, Image::new(1, 1, Vec4::ONE)).expect("1x1");
    let dummy = upload_map(gpu, &one, "mirrorball white")?;
    let dummy_cube = upload_map(
        gpu,
        &EnvMap::new(Projection::Cube, Image::new(1, 6, Vec4::ONE)).expect("1x6"),
        "mirrorball white cube",
    )?;
    // every distinct map once
    let mut uploaded: Vec<(*const EnvMap, wgpu::TextureView)> = Vec::new();
    for env in envs {
        if uploaded.iter().all(|(p, _)| !std::ptr::eq(*p, *env)) {
            let tex = upload_map(gpu, env, "mirrorball environment")?;
            uploaded.push((*env as *const EnvMap, view(&tex, want == Projection::Cube)));
        }
    }
    let env_view = |k: usize| {
        &uploaded
            .iter()
            .find(|(p, _)| std::ptr::eq(*p, envs[k]))
            .expect("uploaded")
            .1
    };
    let (dummy_view, dummy_cube_view) = (view(&dummy, false), view(&dummy_cube, true));
    let sampler = dev.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("mirrorball bilinear"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..wgpu::SamplerDescriptor::default()
    });
    let repeat = dev.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("mirrorball base colour"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..wgpu::SamplerDescriptor::default()
    });
    let vs = shader(
        gpu,
        include_str!("shaders/reflect.vert"),
        wgpu::naga::ShaderStage::Vertex,
        "mirrorball reflect.vert",
    );
    let fs = shader(
        gpu,
        include_str!("shaders/reflect.frag"),
        wgpu::naga::ShaderStage::Fragment,
        "mirrorball reflect.frag",
    );
    let tex_entry = |binding, dim| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: dim,
            multisampled: false,
        },
        count: None,
    };
    let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("mirrorball frame"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            tex_entry(1, wgpu::TextureViewDimension::D2),
            tex_entry(2, wgpu::TextureViewDimension::Cube),
            tex_entry(3, wgpu::TextureViewDimension::D2),
            wgpu::BindGroupLayoutEntry {
                binding: 4,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 5,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    });
    let pipeline_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("mirrorball frame"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let target_format = wgpu::TextureFormat::Rgba32Float;
    let pipeline = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("mirrorball reflect"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &vs,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2],
            })],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &fs,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: target_format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let sky_pass = match sky {
        Some(sky_map) => Some(sky_pipeline(gpu, sky_map, camera, &sampler, target_format)?),
        None => None,
    };
    // the scene's extent sets the depth range
    let mut bounds = mirrorball_scene::Aabb::EMPTY;
    for (m, _) in objects {
        bounds = bounds.union(&m.bounds());
    }
    let (near, far) = camera.near_far(&bounds);
    let view_m = camera.view_matrix();
    let proj = camera.proj_matrix(near, far);
    let normal_m = Mat4::from_mat3(Mat3::from_mat4(view_m).inverse().transpose());
    struct Draw {
        vertices: wgpu::Buffer,
        indices: wgpu::Buffer,
        count: u32,
        bind: wgpu::BindGroup,
        _texture: wgpu::Texture,
    }
    let mut draws = Vec::new();
    for (k, (mesh, material)) in objects.iter().enumerate() {
        let (sphere_view, cube_view) = match opts.mapping {
            GpuMapping::Sphere => (env_view(k), &dummy_cube_view),
            _ => (&dummy_view, env_view(k)),
        };
        let verts: Vec<Vertex> = (0..mesh.positions.len())
            .map(|k| Vertex {
                position: mesh.positions[k].to_array(),
                normal: mesh.normals.get(k).copied().unwrap_or(Vec3::Y).to_array(),
                uv: mesh.uvs.get(k).copied().unwrap_or_default().to_array(),
            })
            .collect();
        let idx: Vec<u32> = mesh.indices.iter().flatten().copied().collect();
        if idx.is_empty() {
            continue;
        }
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
        let (blend, k) = blend_code(material.blend);
        let u = Uniforms {
            model_view: view_m.to_cols_array_2d(),
            pvm: (proj * view_m).to_cols_array_2d(),
            normal: normal_m.to_cols_array_2d(),
            view: view_m.to_cols_array_2d(),
            base_color: material.base_color.to_array(),
            params: [
                match opts.mapping {
                    GpuMapping::Sphere => 0.0,
                    GpuMapping::Cube => 1.0,
                    GpuMapping::CubeEyeSpace => 2.0,
                },
                if opts.per_vertex { 1.0 } else { 0.0 },
                blend,
                k,
            ],
            flags: [
                if material.fresnel { 1.0 } else { 0.0 },
                if material.mirror { 1.0 } else { 0.0 },
                0.0,
                0.0,
            ],
        };
        let ubuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mirrorball frame uniforms"),
            contents: bytemuck::bytes_of(&u),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let base = match &material.base_texture {
            Some(t) => EnvMap::new(Projection::Sphere, t.as_ref().clone()).ok(),
            None => None,
        };
        let texture = match &base {
            Some(b) => upload_map(gpu, b, "mirrorball base colour")?,
            None => upload_map(gpu, &one, "mirrorball white")?,
        };
        let tex_view = view(&texture, false);
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball frame"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ubuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(sphere_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(cube_view),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&tex_view),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::Sampler(&repeat),
                },
            ],
        });
        draws.push(Draw {
            vertices,
            indices,
            count: idx.len() as u32,
            bind,
            _texture: texture,
        });
    }
    let clear = opts.background.map_or(Vec4::ZERO, |c| c.extend(1.0));
    draw_and_read(gpu, w, h, target_format, clear, |pass| {
        if let Some((sky_pipeline, sky_bind, _)) = &sky_pass {
            pass.set_pipeline(sky_pipeline);
            pass.set_bind_group(0, sky_bind, &[]);
            pass.draw(0..3, 0..1);
        }
        pass.set_pipeline(&pipeline);
        for d in &draws {
            pass.set_bind_group(0, &d.bind, &[]);
            pass.set_vertex_buffer(0, d.vertices.slice(..));
            pass.set_index_buffer(d.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..d.count, 0, 0..1);
        }
    })
}

/// The skybox: a full-frame triangle drawn first (no depth writes), each pixel's world direction
/// looked up in `sky`.
fn sky_pipeline(
    gpu: &Gpu,
    sky: &EnvMap,
    camera: &Camera,
    sampler: &wgpu::Sampler,
    format: wgpu::TextureFormat,
) -> Result<(wgpu::RenderPipeline, wgpu::BindGroup, wgpu::Texture), GpuError> {
    let proj = camera.proj_matrix(0.1, 10.0);
    let u = SkyUniforms {
        world_from_clip: (proj * camera.view_matrix()).inverse().to_cols_array_2d(),
        camera_position: camera.eye.extend(1.0).to_array(),
    };
    fullscreen_pipeline(
        gpu,
        sky,
        u,
        include_str!("shaders/sky.frag"),
        sampler,
        format,
    )
}

/// A full-frame triangle whose fragment shader `frag` reads the cube map `sky` with uniforms `u`.
fn fullscreen_pipeline(
    gpu: &Gpu,
    sky: &EnvMap,
    u: SkyUniforms,
    frag: &str,
    sampler: &wgpu::Sampler,
    format: wgpu::TextureFormat,
) -> Result<(wgpu::RenderPipeline, wgpu::BindGroup, wgpu::Texture), GpuError> {
    let dev = &gpu.device;
    let texture = upload_map(gpu, sky, "mirrorball sky")?;
    let sky_view = view(&texture, true);
    let ubuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mirrorball sky uniforms"),
        contents: bytemuck::bytes_of(&u),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("mirrorball sky"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::Cube,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    });
    let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("mirrorball sky"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: ubuf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&sky_view),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
        ],
    });
    let vs = shader(
        gpu,
        include_str!("shaders/sky.vert"),
        wgpu::naga::ShaderStage::Vertex,
        "mirrorball sky.vert",
    );
    let fs = shader(
        gpu,
        frag,
        wgpu::naga::ShaderStage::Fragment,
        "mirrorball sky.frag",
    );
    let pipeline_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("mirrorball sky"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("mirrorball sky"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &vs,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &fs,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    Ok((pipeline, bind, texture))
}

/// Per object, the cube map it sees from the centre of its bounds, drawn on the GPU: the other
/// objects (themselves cube mapped with `env`) in front of the sky (`env`). Objects that are not
/// mirrors keep `env`. Face `f`'s texel `(i, j)` looks along the face table's direction for it,
/// so the result is a cube map like any other: the lecture's "cube map rendered from the centre
/// of the object", remade whenever the scene is drawn.
pub fn dynamic_cubes(
    gpu: &Gpu,
    objects: &[(&Mesh, &Material)],
    env: &EnvMap,
    size: u32,
    per_vertex: bool,
) -> Result<Vec<EnvMap>, GpuError> {
    use mirrorball_core::cube::face_ab_to_dir;
    let mut out = Vec::with_capacity(objects.len());
    for (k, (mesh, material)) in objects.iter().enumerate() {
        if !material.mirror {
            out.push(env.clone());
            continue;
        }
        let centre = mesh.bounds().center();
        let others: Vec<(&Mesh, &Material)> = objects
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, o)| *o)
            .collect();
        let mut faces = Vec::with_capacity(6);
        for f in 0..6u8 {
            let forward = face_ab_to_dir(f, 0.0, 0.0).as_vec3();
            let down = face_ab_to_dir(f, 0.0, 1.0).as_vec3() - forward;
            let camera = Camera {
                eye: centre,
                target: centre + forward,
                up: -down,
                fov_y_deg: 90.0,
                width: size,
                height: size,
            };
            let opts = GpuRenderOptions {
                mapping: GpuMapping::Cube,
                per_vertex,
                background: None,
            };
            let img = render(gpu, &others, &camera, env, Some(env), &opts)?;
            // a right-handed camera sees the face mirrored left to right (the cube is seen
            // from inside): turn it back to the face table's layout
            let n = size;
            faces.push(Image::from_fn(n, n, |i, j| img.get(n - 1 - i, j)));
        }
        let faces: [Image; 6] = faces.try_into().expect("six faces");
        out.push(
            EnvMap::from_faces(&faces)
                .expect("square faces")
                .with_mips(),
        );
    }
    Ok(out)
}

/// The sphere map of `cube` (a world-space cube map) for `camera`'s orientation, `size` texels
/// square, made on the GPU by a pass applying the inverse of the sphere-map formula to every
/// texel: sphere mapping stays right when the camera turns.
pub fn sphere_map_for(
    gpu: &Gpu,
    cube: &EnvMap,
    camera: &Camera,
    size: u32,
) -> Result<EnvMap, GpuError> {
    if cube.projection() != Projection::Cube {
        return Err(GpuError::Limits(format!(
            "a sphere map is made from a cube map, got a {} map",
            cube.projection()
        )));
    }
    let dev = &gpu.device;
    let sampler = dev.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("mirrorball bilinear"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..wgpu::SamplerDescriptor::default()
    });
    let u = SkyUniforms {
        world_from_clip: camera.world_from_eye().to_cols_array_2d(),
        camera_position: [0.0; 4],
    };
    let format = wgpu::TextureFormat::Rgba32Float;
    let (pipeline, bind, _tex) = fullscreen_pipeline(
        gpu,
        cube,
        u,
        include_str!("shaders/sphere_from_cube.frag"),
        &sampler,
        format,
    )?;
    let img = draw_and_read(gpu, size, size, format, Vec4::ZERO, |pass| {
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    })?;
    Ok(EnvMap::new(Projection::Sphere, img).expect("square"))
}

/// Runs one render pass (cleared to `clear`, with a depth buffer) into a `w` x `h` target and
/// reads the picture back.
fn draw_and_read(
    gpu: &Gpu,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
    clear: Vec4,
    draw: impl FnOnce(&mut wgpu::RenderPass<'_>),
) -> Result<Image, GpuError> {
    let dev = &gpu.device;
    let color = dev.create_texture(&wgpu::TextureDescriptor {
        label: Some("mirrorball pass colour"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let depth = dev.create_texture(&wgpu::TextureDescriptor {
        label: Some("mirrorball pass depth"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let (cv, dv) = (view(&color, false), view(&depth, false));
    let row_bytes = w * 16;
    let padded = row_bytes.div_ceil(256) * 256;
    let readback = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("mirrorball pass read back"),
        size: padded as u64 * h as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("mirrorball pass"),
    });
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("mirrorball pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &cv,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: clear.x as f64,
                        g: clear.y as f64,
                        b: clear.z as f64,
                        a: clear.w as f64,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &dv,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        draw(&mut pass);
    }
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &color,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([encoder.finish()]);
    let data = gpu.read_back(&readback)?;
    let mut texels = Vec::with_capacity((w * h) as usize);
    for j in 0..h as usize {
        let row = &data[j * padded as usize..j * padded as usize + row_bytes as usize];
        texels.extend(bytemuck::pod_collect_to_vec::<u8, Vec4>(row));
    }
    Ok(Image::from_texels(w, h, texels).expect("size matches"))
}
