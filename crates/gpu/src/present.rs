//! The HDR frame on a window: exposure, a tone curve and the sRGB curve, drawn over the whole
//! target (the viewer's surface) with `shaders/tonemap.frag`.

use crate::Gpu;
use wgpu::util::DeviceExt;

/// The tone curves of mirrorball's PNG writer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Curve {
    /// Clamp to `[0, 1]`.
    #[default]
    Clamp,
    /// `c / (1 + c)`.
    Reinhard,
    /// Narkowicz's ACES fit.
    Aces,
}

/// A pass that copies an HDR picture to a display target.
pub struct Present {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniforms: wgpu::Buffer,
    srgb_target: bool,
}

impl Present {
    /// A pass drawing into targets of `format` (an sRGB format encodes by itself; otherwise
    /// the shader applies the sRGB curve).
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat) -> Present {
        let dev = &gpu.device;
        let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mirrorball present"),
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
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mirrorball present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = |src: &str, stage, label| {
            dev.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Glsl {
                    shader: src.into(),
                    stage,
                    defines: &[],
                },
            })
        };
        let vs = module(
            include_str!("shaders/sky.vert"),
            wgpu::naga::ShaderStage::Vertex,
            "sky.vert",
        );
        let fs = module(
            include_str!("shaders/tonemap.frag"),
            wgpu::naga::ShaderStage::Fragment,
            "tonemap.frag",
        );
        let pipeline = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("mirrorball present"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &vs,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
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
        let uniforms = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mirrorball present settings"),
            contents: bytemuck::cast_slice(&[1.0f32, 0.0, 0.0, 0.0]),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        Present {
            pipeline,
            layout,
            uniforms,
            srgb_target: format.is_srgb(),
        }
    }

    /// Records the pass: `source` (same size as `target`) times 2^`exposure`, through `curve`,
    /// into `target`.
    pub fn draw(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        source: &wgpu::TextureView,
        target: &wgpu::TextureView,
        exposure: f32,
        curve: Curve,
    ) {
        let c = match curve {
            Curve::Clamp => 0.0,
            Curve::Reinhard => 1.0,
            Curve::Aces => 2.0,
        };
        let settings = [
            exposure.exp2(),
            c,
            if self.srgb_target { 0.0 } else { 1.0 },
            0.0,
        ];
        gpu.queue
            .write_buffer(&self.uniforms, 0, bytemuck::cast_slice(&settings));
        let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball present"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(source),
                },
            ],
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("mirrorball present"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    }
}
