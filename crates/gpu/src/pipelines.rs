//! The render pipelines and their cache: the variants of the reflect shaders (mapping, per
//! vertex, [`Shading`], 16-bit target) compiled from the GLSL with preprocessor defines, the
//! reflect pipelines per [`PipelineKey`], and the full-frame pipelines (the skybox, the sphere
//! map made from the cube map), each made on first use.

use crate::bindings::Layouts;
use crate::renderer::Lookup;
use crate::Gpu;
use mirrorball_scene::{Blend, Material};

/// How an object's colour is made, fixed per shader variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Shading {
    /// 0: its base colour alone (not a mirror); 1: env; 2: add; 3: mix; 4: multiply; 5: the
    /// material model; 6: the material model without a specular layer (matte).
    blend: u8,
    fresnel: bool,
    /// A base colour texture is read.
    textured: bool,
    /// A metallic-roughness texture is read (the material model).
    textured_mr: bool,
    /// The material model reads the level made for the object's roughness, not the chain.
    pub(crate) exact: bool,
    /// The material model reads diffuse light from SH9, not the irradiance cube.
    pub(crate) sh: bool,
    /// The material model has no diffuse layer (metallic 1, no texture).
    metal: bool,
    /// The object reads the scene's local probes (cube mapping).
    local: bool,
}

impl Shading {
    /// The shading of `m`.
    pub(crate) fn of(m: &Material) -> Shading {
        let pbr = m.blend == Blend::Pbr;
        Shading {
            blend: match (pbr, m.mirror) {
                (true, true) => 5,
                (true, false) => 6,
                (false, false) => 0,
                (false, true) => match m.blend {
                    Blend::Env | Blend::Pbr => 1,
                    Blend::Add(_) => 2,
                    Blend::Mix(_) => 3,
                    Blend::Multiply => 4,
                },
            },
            fresnel: m.fresnel && m.mirror && !pbr,
            textured: m.base_texture.is_some(),
            textured_mr: pbr && m.metallic_roughness_texture.is_some(),
            exact: false,
            sh: false,
            metal: pbr && m.metallic >= 1.0 && m.metallic_roughness_texture.is_none(),
            local: false,
        }
    }

    /// The same shading reading the scene's local probes where `on` and it is a mirror of
    /// the blends, or the material model when `lit` (the probes' lighting is set); matte
    /// surfaces do not read them.
    pub(crate) fn with_local_probes(self, on: bool, lit: bool) -> Shading {
        Shading {
            local: on && ((1..=4).contains(&self.blend) || (self.blend >= 5 && lit)),
            ..self
        }
    }

    fn defines(self) -> Vec<(&'static str, &'static str)> {
        let mut d = vec![match self.blend {
            0 => ("MATTE", "1"),
            1 => ("BLEND_ENV", "1"),
            2 => ("BLEND_ADD", "1"),
            3 => ("BLEND_MIX", "1"),
            4 => ("BLEND_MULTIPLY", "1"),
            5 => ("PBR", "1"),
            _ => ("PBR_MATTE", "1"),
        }];
        if self.textured_mr {
            d.push(("TEXTURED_MR", "1"));
        }
        if self.blend >= 5 {
            // the lighting's choices, fixed per variant: a software rasterizer runs both
            // sides of a branch on a uniform
            if self.exact {
                d.push(("EXACT_LEVEL", "1"));
            }
            if self.sh {
                d.push(("DIFFUSE_SH", "1"));
            }
            if self.metal {
                d.push(("METAL", "1"));
            }
        }
        if self.fresnel {
            d.push(("FRESNEL", "1"));
        }
        if self.local {
            d.push(("LOCAL_PROBES", "1"));
        }
        if self.textured {
            d.push(("TEXTURED", "1"));
        }
        d
    }
}

impl Lookup {
    /// The shader variant's preprocessor defines.
    fn defines(self, per_vertex: bool) -> Vec<(&'static str, &'static str)> {
        let mut d = match self {
            Lookup::Sphere => vec![("SPHERE", "1")],
            Lookup::Cube => vec![],
            Lookup::CubeEyeSpace => vec![("CUBE_EYE", "1")],
            Lookup::Direct => vec![("DIRECT", "1")],
            Lookup::Matcap => vec![("MATCAP", "1")],
        };
        if per_vertex {
            d.push(("PER_VERTEX", "1"));
        }
        d
    }
}

/// Which faces a draw skips.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Cull {
    /// None: open meshes, or the eye inside the object's bounds.
    None,
    /// Back faces of a closed mesh wound counter-clockwise seen from outside.
    Back,
    /// The same seen through a projection that mirrors x (the faces of dynamic cube maps).
    BackMirrored,
}

/// A vertex as the reflect shaders read it (world space).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Vertex {
    /// Position.
    pub(crate) position: [f32; 3],
    /// Normal.
    pub(crate) normal: [f32; 3],
    /// Texture coordinates of the base colour texture.
    pub(crate) uv: [f32; 2],
}

/// A compiled pair of reflect shaders: mapping, per vertex, shading, 16-bit target.
type ShaderVariant = (Lookup, bool, Shading, bool);

/// What a reflect pipeline is made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PipelineKey {
    /// The colour target's format.
    pub(crate) format: wgpu::TextureFormat,
    /// Its samples per pixel.
    pub(crate) samples: u32,
    /// The lookup.
    pub(crate) mapping: Lookup,
    /// Reflections per vertex.
    pub(crate) per_vertex: bool,
    /// The object's colour.
    pub(crate) shading: Shading,
    /// The faces skipped.
    pub(crate) cull: Cull,
}

const MODULE_SKY_VS: usize = 0;
const MODULE_SKY_FS: usize = 1;
const MODULE_SKY_LATLONG_FS: usize = 3;
const MODULE_SPHERE_FS: usize = 2;

/// Compiles the GLSL `src` for `stage` with the preprocessor `defines`.
fn shader(
    gpu: &Gpu,
    src: &str,
    stage: wgpu::naga::ShaderStage,
    label: &str,
    defines: &[(&str, &str)],
) -> wgpu::ShaderModule {
    gpu.device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Glsl {
                shader: src.into(),
                stage,
                defines,
            },
        })
}

/// The shader modules and pipelines a scene has needed so far.
pub(crate) struct Pipelines {
    /// The full-frame shaders: [`MODULE_SKY_VS`], [`MODULE_SKY_FS`], [`MODULE_SPHERE_FS`],
    /// [`MODULE_SKY_LATLONG_FS`].
    modules: [wgpu::ShaderModule; 4],
    /// The reflect shader pairs compiled so far (vertex, fragment).
    reflect_modules: Vec<(ShaderVariant, wgpu::ShaderModule, wgpu::ShaderModule)>,
    /// The reflect pipelines made so far.
    reflect: Vec<(PipelineKey, wgpu::RenderPipeline)>,
    /// The skybox pipelines made so far, per target format, samples and source (lat-long or
    /// cube).
    sky: Vec<(wgpu::TextureFormat, u32, bool, wgpu::RenderPipeline)>,
    /// The pipeline making a sphere map from the cube map, for its format.
    sphere: Option<(wgpu::TextureFormat, wgpu::RenderPipeline)>,
}

impl Pipelines {
    /// Compiles the full-frame shaders; the rest is made on first use.
    pub(crate) fn new(gpu: &Gpu) -> Pipelines {
        use wgpu::naga::ShaderStage::{Fragment, Vertex as VertexStage};
        let modules = [
            shader(
                gpu,
                include_str!("shaders/sky.vert"),
                VertexStage,
                "sky.vert",
                &[],
            ),
            shader(
                gpu,
                include_str!("shaders/sky.frag"),
                Fragment,
                "sky.frag",
                &[],
            ),
            shader(
                gpu,
                include_str!("shaders/sphere_from_cube.frag"),
                Fragment,
                "sphere_from_cube.frag",
                &[],
            ),
            shader(
                gpu,
                include_str!("shaders/sky.frag"),
                Fragment,
                "sky.frag (lat-long)",
                &[("SKY_LATLONG", "1")],
            ),
        ];
        Pipelines {
            modules,
            reflect_modules: Vec::new(),
            reflect: Vec::new(),
            sky: Vec::new(),
            sphere: None,
        }
    }

    /// The index of the reflect pipeline for `key` (made on first use), for
    /// [`Self::reflect_at`].
    pub(crate) fn reflect(&mut self, gpu: &Gpu, layouts: &Layouts, key: PipelineKey) -> usize {
        if let Some(k) = self.reflect.iter().position(|p| p.0 == key) {
            return k;
        }
        // a 16-bit float target holds values up to 65504: the shader keeps them finite
        let half = key.format != wgpu::TextureFormat::Rgba32Float;
        let variant = (key.mapping, key.per_vertex, key.shading, half);
        let (vs, fs) = self.reflect_shaders(gpu, variant);
        let primitive = wgpu::PrimitiveState {
            front_face: match key.cull {
                Cull::BackMirrored => wgpu::FrontFace::Cw,
                _ => wgpu::FrontFace::Ccw,
            },
            cull_mode: match key.cull {
                Cull::None => None,
                Cull::Back | Cull::BackMirrored => Some(wgpu::Face::Back),
            },
            ..wgpu::PrimitiveState::default()
        };
        let reflect = gpu
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("mirrorball reflect"),
                layout: Some(&layouts.reflect),
                vertex: wgpu::VertexState {
                    module: vs,
                    entry_point: Some("main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2],
                    })],
                },
                primitive,
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth24Plus,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: key.samples,
                    ..wgpu::MultisampleState::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: fs,
                    entry_point: Some("main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: key.format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        self.reflect.push((key, reflect));
        self.reflect.len() - 1
    }

    /// The reflect pipeline at `k` (from [`Self::reflect`]).
    pub(crate) fn reflect_at(&self, k: usize) -> &wgpu::RenderPipeline {
        &self.reflect[k].1
    }

    /// The vertex and fragment shaders of `variant` (compiled on first use).
    fn reflect_shaders(
        &mut self,
        gpu: &Gpu,
        variant: ShaderVariant,
    ) -> (&wgpu::ShaderModule, &wgpu::ShaderModule) {
        let (mapping, per_vertex, shading, half) = variant;
        if !self.reflect_modules.iter().any(|m| m.0 == variant) {
            use wgpu::naga::ShaderStage::{Fragment, Vertex as VertexStage};
            let mut defines = mapping.defines(per_vertex);
            defines.extend(shading.defines());
            if half {
                defines.push(("HALF_TARGET", "1"));
            }
            let vs = shader(
                gpu,
                include_str!("shaders/reflect.vert"),
                VertexStage,
                "reflect.vert",
                &defines,
            );
            let fs = shader(
                gpu,
                include_str!("shaders/reflect.frag"),
                Fragment,
                "reflect.frag",
                &defines,
            );
            self.reflect_modules.push((variant, vs, fs));
        }
        let (_, vs, fs) = self
            .reflect_modules
            .iter()
            .find(|m| m.0 == variant)
            .expect("compiled");
        (vs, fs)
    }

    /// The index of the skybox pipeline for a target (made on first use), for
    /// [`Self::sky_at`].
    pub(crate) fn sky(
        &mut self,
        gpu: &Gpu,
        layouts: &Layouts,
        format: wgpu::TextureFormat,
        samples: u32,
        latlong: bool,
    ) -> usize {
        if let Some(k) = self
            .sky
            .iter()
            .position(|p| p.0 == format && p.1 == samples && p.2 == latlong)
        {
            return k;
        }
        let module = if latlong {
            MODULE_SKY_LATLONG_FS
        } else {
            MODULE_SKY_FS
        };
        let p = self.fullscreen(gpu, layouts, module, format, samples, true);
        self.sky.push((format, samples, latlong, p));
        self.sky.len() - 1
    }

    /// The skybox pipeline at `k` (from [`Self::sky`]).
    pub(crate) fn sky_at(&self, k: usize) -> &wgpu::RenderPipeline {
        &self.sky[k].3
    }

    /// The pipeline that makes a sphere map of `format` from the cube map (made on first use,
    /// or again for another format).
    pub(crate) fn sphere(
        &mut self,
        gpu: &Gpu,
        layouts: &Layouts,
        format: wgpu::TextureFormat,
    ) -> &wgpu::RenderPipeline {
        if self.sphere.as_ref().map(|p| p.0) != Some(format) {
            let p = self.fullscreen(gpu, layouts, MODULE_SPHERE_FS, format, 1, false);
            self.sphere = Some((format, p));
        }
        &self.sphere.as_ref().expect("made").1
    }

    /// A pipeline drawing one triangle over the whole target with the fragment shader
    /// `modules[fragment]`, passing the depth test always (without writing depth) if `depth`.
    fn fullscreen(
        &self,
        gpu: &Gpu,
        layouts: &Layouts,
        fragment: usize,
        format: wgpu::TextureFormat,
        samples: u32,
        depth: bool,
    ) -> wgpu::RenderPipeline {
        gpu.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("mirrorball full frame"),
                layout: Some(&layouts.fullscreen),
                vertex: wgpu::VertexState {
                    module: &self.modules[MODULE_SKY_VS],
                    entry_point: Some("main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: depth.then_some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth24Plus,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Always),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..wgpu::MultisampleState::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &self.modules[fragment],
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
            })
    }
}
