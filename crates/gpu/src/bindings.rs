//! What bind groups are made of: the bind group and pipeline layouts of the reflect and
//! full-frame pipelines, the samplers, and the white textures bound where a draw reads no map.

use crate::passes::CameraUniforms;
use crate::upload::{upload_map, view};
use crate::{Gpu, GpuError};
use glam::Vec4;
use mirrorball_core::{EnvMap, Image, Projection};

/// The bind group layouts (group 0: the camera; group 1: an object's material and maps, or the
/// sky's cube map) and the pipeline layouts made of them.
pub(crate) struct Layouts {
    /// The camera's uniforms, at a dynamic offset (one slot a pass).
    pub(crate) camera: wgpu::BindGroupLayout,
    /// An object's material, its 2D map, cube map and base colour texture, and the samplers.
    pub(crate) object: wgpu::BindGroupLayout,
    /// The environment's cube map and its sampler.
    pub(crate) sky: wgpu::BindGroupLayout,
    /// Camera and object: the reflect pipelines.
    pub(crate) reflect: wgpu::PipelineLayout,
    /// Camera and sky: the full-frame pipelines.
    pub(crate) fullscreen: wgpu::PipelineLayout,
}

impl Layouts {
    /// The layouts the shaders declare.
    pub(crate) fn new(gpu: &Gpu) -> Layouts {
        let dev = &gpu.device;
        let uniform = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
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
        let sampler_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        };
        let camera = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mirrorball camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<CameraUniforms>() as u64
                    ),
                },
                count: None,
            }],
        });
        let object = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mirrorball object"),
            entries: &[
                uniform(0, wgpu::ShaderStages::FRAGMENT),
                tex_entry(1, wgpu::TextureViewDimension::D2),
                tex_entry(2, wgpu::TextureViewDimension::Cube),
                tex_entry(3, wgpu::TextureViewDimension::D2),
                sampler_entry(4),
                sampler_entry(5),
                sampler_entry(6),
                // the lighting of the material model (crate::lighting)
                tex_entry(7, wgpu::TextureViewDimension::CubeArray),
                tex_entry(8, wgpu::TextureViewDimension::D2),
                tex_entry(9, wgpu::TextureViewDimension::Cube),
                tex_entry(10, wgpu::TextureViewDimension::Cube),
                uniform(11, wgpu::ShaderStages::FRAGMENT),
                tex_entry(12, wgpu::TextureViewDimension::D2),
                // the local probes (crate::local_probes)
                tex_entry(13, wgpu::TextureViewDimension::CubeArray),
                uniform(14, wgpu::ShaderStages::FRAGMENT),
                tex_entry(15, wgpu::TextureViewDimension::CubeArray),
                tex_entry(16, wgpu::TextureViewDimension::CubeArray),
            ],
        });
        let sky = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mirrorball sky"),
            entries: &[
                tex_entry(0, wgpu::TextureViewDimension::Cube),
                sampler_entry(1),
                // the lat-long source the sky is drawn from when it is one
                tex_entry(2, wgpu::TextureViewDimension::D2),
                sampler_entry(3),
            ],
        });
        let reflect = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mirrorball reflect"),
            bind_group_layouts: &[Some(&camera), Some(&object)],
            immediate_size: 0,
        });
        let fullscreen = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mirrorball sky"),
            bind_group_layouts: &[Some(&camera), Some(&sky)],
            immediate_size: 0,
        });
        Layouts {
            camera,
            object,
            sky,
            reflect,
            fullscreen,
        }
    }
}

/// The samplers, all bilinear.
pub(crate) struct Samplers {
    /// Clamped to the edge: the environment's maps.
    pub(crate) clamp: wgpu::Sampler,
    /// Repeating: base colour textures.
    pub(crate) repeat: wgpu::Sampler,
    /// Repeating across, clamped top and bottom: lat-long maps.
    pub(crate) wrap_u: wgpu::Sampler,
}

impl Samplers {
    /// Makes the samplers.
    pub(crate) fn new(gpu: &Gpu) -> Samplers {
        let bilinear = |label, u, v| {
            gpu.device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(label),
                address_mode_u: u,
                address_mode_v: v,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..wgpu::SamplerDescriptor::default()
            })
        };
        use wgpu::AddressMode::{ClampToEdge, Repeat};
        Samplers {
            clamp: bilinear("mirrorball bilinear", ClampToEdge, ClampToEdge),
            repeat: bilinear("mirrorball base colour", Repeat, Repeat),
            wrap_u: bilinear("mirrorball lat-long", Repeat, ClampToEdge),
        }
    }
}

/// One white texel as a 2D texture and as a cube, bound where a draw reads no texture.
pub(crate) struct Fallbacks {
    /// White, 2D: the base colour of untextured objects, the 2D map of cube mapping.
    pub(crate) white: wgpu::TextureView,
    /// White, a cube: the cube map of the mappings that read a 2D map.
    pub(crate) white_cube: wgpu::TextureView,
    /// White, a cube array of one cube: the chain where no lighting is uploaded.
    pub(crate) white_cube_array: wgpu::TextureView,
    /// The lighting uniforms where no lighting is uploaded.
    pub(crate) no_lighting: wgpu::Buffer,
    /// The probe uniforms where no local probes are set.
    pub(crate) no_probes: wgpu::Buffer,
}

impl Fallbacks {
    /// Uploads the white textures.
    pub(crate) fn new(gpu: &Gpu) -> Result<Fallbacks, GpuError> {
        let one = EnvMap::new(Projection::Sphere, Image::new(1, 1, Vec4::ONE)).expect("1x1");
        let white = view(&upload_map(gpu, &one, "mirrorball white")?, false);
        let white_cube = view(
            &upload_map(
                gpu,
                &EnvMap::new(Projection::Cube, Image::new(1, 6, Vec4::ONE)).expect("1x6"),
                "mirrorball white cube",
            )?,
            true,
        );
        Ok(Fallbacks {
            white,
            white_cube,
            white_cube_array: crate::lighting::white_cube_array(gpu),
            no_lighting: crate::lighting::empty_uniforms(gpu),
            no_probes: crate::local_probes::no_probes(gpu),
        })
    }
}
