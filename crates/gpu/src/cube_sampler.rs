//! Sampling a mirrorball cube map with the GPU's cube sampler.

use crate::{Gpu, GpuError};
use glam::{Vec3, Vec4};
use mirrorball_core::{EnvMap, Projection};
use wgpu::util::DeviceExt;

const SHADER: &str = r#"
@group(0) @binding(0) var cube: texture_cube<f32>;
@group(0) @binding(1) var nearest: sampler;
@group(0) @binding(2) var<storage, read> dirs: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let k = id.x;
    if (k >= arrayLength(&dirs)) {
        return;
    }
    out[k] = textureSampleLevel(cube, nearest, dirs[k].xyz, 0.0);
}
"#;

/// Level 0 of a cube map uploaded as a cube texture, ready to sample in directions.
pub struct CubeSampler {
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl CubeSampler {
    /// Uploads level 0 of `map` (a cube map) as a 32-bit float cube texture: face `k` of
    /// mirrorball's stack is layer `k`, rows top first, exactly as stored.
    pub fn new(gpu: &Gpu, map: &EnvMap) -> Result<CubeSampler, GpuError> {
        if map.projection() != Projection::Cube {
            return Err(GpuError::WrongProjection {
                what: "a cube texture",
                want: Projection::Cube,
                got: map.projection(),
            });
        }
        let n = map.face_size(0).0;
        let max = gpu.device.limits().max_texture_dimension_2d;
        if n > max {
            return Err(GpuError::TooLarge {
                what: "a cube face".into(),
                size: format!("{n} texels a side"),
                limit: max,
            });
        }
        let texels: &[u8] = bytemuck::cast_slice(map.base().texels());
        let texture = gpu.device.create_texture_with_data(
            &gpu.queue,
            &wgpu::TextureDescriptor {
                label: Some("mirrorball cube map"),
                size: wgpu::Extent3d {
                    width: n,
                    height: n,
                    depth_or_array_layers: 6,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba32Float,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            texels,
        );
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("mirrorball cube view"),
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..wgpu::TextureViewDescriptor::default()
        });
        let sampler = gpu.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("mirrorball nearest"),
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..wgpu::SamplerDescriptor::default()
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let storage = |read_only| wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let layout = gpu
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("mirrorball cube sampling"),
                entries: &[
                    entry(
                        0,
                        wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Float { filterable: false },
                            view_dimension: wgpu::TextureViewDimension::Cube,
                            multisampled: false,
                        },
                    ),
                    entry(
                        1,
                        wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                    ),
                    entry(2, storage(true)),
                    entry(3, storage(false)),
                ],
            });
        let module = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("mirrorball cube sampling"),
                source: wgpu::ShaderSource::Wgsl(SHADER.into()),
            });
        let pipeline_layout = gpu
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("mirrorball cube sampling"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
        let pipeline = gpu
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("mirrorball cube sampling"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                cache: None,
            });
        Ok(CubeSampler {
            view,
            sampler,
            pipeline,
            layout,
        })
    }

    /// The GPU's nearest-filtered sample of the cube map in each direction.
    pub fn sample(&self, gpu: &Gpu, dirs: &[Vec3]) -> Result<Vec<Vec4>, GpuError> {
        if dirs.is_empty() {
            return Ok(Vec::new());
        }
        let input: Vec<Vec4> = dirs.iter().map(|d| d.extend(0.0)).collect();
        let size = (input.len() * 16) as u64;
        let dir_buf = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mirrorball directions"),
                contents: bytemuck::cast_slice(&input),
                usage: wgpu::BufferUsages::STORAGE,
            });
        let out_buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mirrorball samples"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let read_buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mirrorball samples read back"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball cube sampling"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&self.view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: dir_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: out_buf.as_entire_binding(),
                },
            ],
        });
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("mirrorball cube sampling"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("mirrorball cube sampling"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            let groups = (input.len() as u32).div_ceil(64);
            let max = gpu.device.limits().max_compute_workgroups_per_dimension;
            if groups > max {
                return Err(GpuError::TooLarge {
                    what: "a dispatch".into(),
                    size: format!("{groups} workgroups ({} directions)", input.len()),
                    limit: max,
                });
            }
            pass.dispatch_workgroups(groups, 1, 1);
        }
        encoder.copy_buffer_to_buffer(&out_buf, 0, &read_buf, 0, size);
        gpu.queue.submit([encoder.finish()]);
        let bytes = gpu.read_back(&read_buf)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }
}
