//! Rasterizing reflective objects with the lecture's GLSL shaders.
//!
//! [`SceneRenderer`] keeps a scene on the GPU (vertex and index buffers, materials, the
//! environment's cube map, pipelines) and draws frames into a [`RenderTarget`] or a window's
//! surface: the meshes (world space) with a depth buffer, optionally multisampled, the
//! environment behind them as a skybox. Sphere mapping reads a sphere map made for the camera
//! (uploaded, or remade on the GPU from the cube map for every view); cube mapping reads the
//! cube map, or per object a cube map drawn from the object's centre each frame. Maps are
//! uploaded with all their mip levels and read at level 0, as the CPU renderer's bilinear
//! lookups do; pixel centres are shaded, as the CPU ray caster samples them.
//!
//! [`render`], [`render_each`], [`dynamic_cubes`] and [`sphere_map_for`] are one-shot wrappers
//! that read the result back as an [`Image`].

use crate::{Gpu, GpuError, ReadBack};
use glam::{Mat3, Mat4, Vec3, Vec4};
use mirrorball_core::{EnvMap, Image, Projection};
use mirrorball_scene::{Aabb, Blend, Camera, Material, Mesh};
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
    /// The world-space reflection straight into a lat-long map (the ideal the others
    /// approximate, up to the lat-long map's own sampling).
    Direct,
    /// The eye-space normal into a matcap image: `uv = n.xy / 2 + 1/2`.
    Matcap,
}

impl GpuMapping {
    /// The shader variant's preprocessor defines.
    fn defines(self, per_vertex: bool) -> Vec<(&'static str, &'static str)> {
        let mut d = match self {
            GpuMapping::Sphere => vec![("SPHERE", "1")],
            GpuMapping::Cube => vec![],
            GpuMapping::CubeEyeSpace => vec![("CUBE_EYE", "1")],
            GpuMapping::Direct => vec![("DIRECT", "1")],
            GpuMapping::Matcap => vec![("MATCAP", "1")],
        };
        if per_vertex {
            d.push(("PER_VERTEX", "1"));
        }
        d
    }
}

/// How an object's colour is made, fixed per shader variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Shading {
    /// 0: its base colour alone (not a mirror); 1: env; 2: add; 3: mix; 4: multiply.
    blend: u8,
    fresnel: bool,
    /// A base colour texture is read.
    textured: bool,
}

impl Shading {
    fn of(m: &Material) -> Shading {
        Shading {
            blend: if !m.mirror {
                0
            } else {
                match m.blend {
                    Blend::Env => 1,
                    Blend::Add(_) => 2,
                    Blend::Mix(_) => 3,
                    Blend::Multiply => 4,
                }
            },
            fresnel: m.fresnel && m.mirror,
            textured: m.base_texture.is_some(),
        }
    }

    fn defines(self) -> Vec<(&'static str, &'static str)> {
        let mut d = vec![match self.blend {
            0 => ("MATTE", "1"),
            1 => ("BLEND_ENV", "1"),
            2 => ("BLEND_ADD", "1"),
            3 => ("BLEND_MIX", "1"),
            _ => ("BLEND_MULTIPLY", "1"),
        }];
        if self.fresnel {
            d.push(("FRESNEL", "1"));
        }
        if self.textured {
            d.push(("TEXTURED", "1"));
        }
        d
    }
}

/// Which faces a draw skips.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cull {
    /// None: open meshes, or the eye inside the object's bounds.
    None,
    /// Back faces of a closed mesh wound counter-clockwise seen from outside.
    Back,
    /// The same seen through a projection that mirrors x (the faces of dynamic cube maps).
    BackMirrored,
}

/// Whether the triangles close a volume with every edge shared by two triangles that run it
/// in opposite directions, wound counter-clockwise seen from outside (positive volume).
fn closed_outward(mesh: &Mesh) -> bool {
    use std::collections::HashMap;
    // vertices at the same position (to a millionth of the mesh's size) are one: the seams of
    // uv maps, poles
    let b = mesh.bounds();
    let scale = 1e6 / b.extent().max_element().max(f32::MIN_POSITIVE);
    let mut ids: HashMap<[i64; 3], u32> = HashMap::with_capacity(mesh.positions.len());
    let welded: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            let n = ids.len() as u32;
            let q = ((*p - b.min) * scale).round().as_i64vec3().to_array();
            *ids.entry(q).or_insert(n)
        })
        .collect();
    let mut edges: HashMap<(u32, u32), i32> = HashMap::with_capacity(mesh.indices.len() * 3);
    let mut volume = 0.0f64;
    for t in &mesh.indices {
        let w = t.map(|i| welded.get(i as usize).copied().unwrap_or(u32::MAX));
        if w.contains(&u32::MAX) {
            return false;
        }
        if w[0] == w[1] || w[1] == w[2] || w[2] == w[0] {
            // a degenerate triangle covers nothing
            continue;
        }
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
        }
        let p = |i: u32| mesh.positions[i as usize].as_dvec3();
        volume += p(t[0]).dot(p(t[1]).cross(p(t[2])));
    }
    // every undirected edge used once each way (a welded, consistently wound surface)
    edges.values().all(|&n| n == 0) && volume > 0.0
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
    /// Samples per pixel of the colour and depth targets: 1, or 4 for 4x MSAA (silhouettes
    /// antialiased, each pixel still shaded once; the picture is resolved in 16-bit float).
    pub msaa: u32,
}

impl Default for GpuRenderOptions {
    fn default() -> Self {
        GpuRenderOptions {
            mapping: GpuMapping::Cube,
            per_vertex: false,
            background: None,
            msaa: 1,
        }
    }
}

/// What one frame of a [`SceneRenderer`] draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOptions {
    /// The lookup.
    pub mapping: GpuMapping,
    /// Reflections per vertex instead of per pixel.
    pub per_vertex: bool,
    /// Draw the environment's cube map behind the objects (needs
    /// [`SceneRenderer::set_environment`]); otherwise the target is cleared to `background`.
    pub sky: bool,
    /// The clear colour (linear); `None` clears to transparent black.
    pub background: Option<Vec3>,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniforms {
    model_view: [[f32; 4]; 4],
    pvm: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    view_inverse: [[f32; 4]; 4],
    world_from_clip: [[f32; 4]; 4],
    eye: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MaterialUniforms {
    base_color: [f32; 4],
    weight: [f32; 4],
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
        return Err(GpuError::TooLarge {
            what: format!("the {label} texture"),
            size: format!("{w}x{h} texels"),
            limit: max,
        });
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

/// `Ok` when `map` is of projection `want`, else an error saying what `what` needs.
fn expect_projection(map: &EnvMap, want: Projection, what: &'static str) -> Result<(), GpuError> {
    if map.projection() == want {
        Ok(())
    } else {
        Err(GpuError::WrongProjection {
            what,
            want,
            got: map.projection(),
        })
    }
}

/// A `w` x `h` texture of `layers` layers, one level, that passes draw into.
fn pass_texture(
    gpu: &Gpu,
    label: &str,
    (w, h, layers): (u32, u32, u32),
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// The 8-bit sRGB bytes of `img` when they hold it exactly (a texture read from an 8-bit PNG
/// or JPEG), else `None`.
fn srgb8_bytes(img: &Image) -> Option<Vec<u8>> {
    use mirrorball_core::compare::{linear_to_srgb, srgb_to_linear};
    let mut out = Vec::with_capacity(img.texels().len() * 4);
    for t in img.texels() {
        let e = (linear_to_srgb(t.truncate()) * 255.0).round();
        if !e.is_finite() || e.min_element() < 0.0 || e.max_element() > 255.0 {
            return None;
        }
        let back = srgb_to_linear(e / 255.0);
        let a = (t.w * 255.0).round();
        if (back - t.truncate()).abs().max_element() > 1e-6 || (a / 255.0 - t.w).abs() > 1e-6 {
            return None;
        }
        out.extend([e.x as u8, e.y as u8, e.z as u8, a as u8]);
    }
    Some(out)
}

/// A base colour texture: 8-bit sRGB when that holds it exactly (the GPU decodes before it
/// filters, as the CPU filters linear values), else float.
fn upload_base_texture(gpu: &Gpu, img: &Image) -> Result<wgpu::Texture, GpuError> {
    let (w, h) = (img.width(), img.height());
    let max = gpu.device.limits().max_texture_dimension_2d;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(GpuError::TooLarge {
            what: "a base colour texture".into(),
            size: format!("{w}x{h} texels"),
            limit: max,
        });
    }
    let (format, data) = match srgb8_bytes(img) {
        Some(bytes) => (wgpu::TextureFormat::Rgba8UnormSrgb, bytes),
        None => (map_format(gpu), texel_bytes(gpu, img.texels())),
    };
    Ok(gpu.device.create_texture_with_data(
        &gpu.queue,
        &wgpu::TextureDescriptor {
            label: Some("mirrorball base colour"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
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

/// The blend itself and Fresnel are shader variants ([`Shading`]); the uniforms hold the base
/// colour and the reflection's weight.
fn material_uniforms(m: &Material) -> MaterialUniforms {
    let k = match m.blend {
        Blend::Add(k) | Blend::Mix(k) => k,
        Blend::Env | Blend::Multiply => 1.0,
    };
    MaterialUniforms {
        base_color: m.base_color.to_array(),
        weight: [k, 0.0, 0.0, 0.0],
    }
}

/// Colour (and, for MSAA, resolve) and depth textures to draw a frame into.
pub struct RenderTarget {
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    samples: u32,
    msaa: Option<wgpu::TextureView>,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    depth: wgpu::TextureView,
}

impl RenderTarget {
    /// A `width` x `height` target: `Rgba32Float` with one sample, `Rgba16Float` with MSAA
    /// (`samples` 4), the single-sample result readable as a texture and by [`Self::read`].
    pub fn new(gpu: &Gpu, width: u32, height: u32, samples: u32) -> Result<RenderTarget, GpuError> {
        let format = if samples > 1 {
            wgpu::TextureFormat::Rgba16Float
        } else {
            wgpu::TextureFormat::Rgba32Float
        };
        Self::with_format(gpu, width, height, format, samples)
    }

    /// A target of any renderable colour format.
    pub fn with_format(
        gpu: &Gpu,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        samples: u32,
    ) -> Result<RenderTarget, GpuError> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(GpuError::TooLarge {
                what: "an image".into(),
                size: format!("{width}x{height} pixels"),
                limit: max,
            });
        }
        if samples != 1 && samples != 4 {
            return Err(GpuError::BadSamples(samples));
        }
        let tex = |label, format, samples, usage| {
            pass_texture(gpu, label, (width, height, 1), format, samples, usage)
        };
        let resolved = tex(
            "mirrorball frame colour",
            format,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let msaa = (samples > 1).then(|| {
            view(
                &tex(
                    "mirrorball frame colour (multisampled)",
                    format,
                    samples,
                    wgpu::TextureUsages::RENDER_ATTACHMENT,
                ),
                false,
            )
        });
        let depth = view(
            &tex(
                "mirrorball frame depth",
                wgpu::TextureFormat::Depth24Plus,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            ),
            false,
        );
        let resolved_view = view(&resolved, false);
        Ok(RenderTarget {
            width,
            height,
            format,
            samples,
            msaa,
            resolved,
            resolved_view,
            depth,
        })
    }

    /// Width and height in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The single-sample picture, for sampling in a later pass.
    pub fn view(&self) -> &wgpu::TextureView {
        &self.resolved_view
    }

    /// Reads the picture back (waits for the GPU).
    pub fn read(&self, gpu: &Gpu) -> Result<Image, GpuError> {
        read_texture(gpu, &self.resolved, 0, self.width, self.height, self.format)
    }
}

/// Copies layer `layer` of `texture` (level 0, `w` x `h`, `Rgba32Float` or `Rgba16Float`) into
/// an image.
fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    layer: u32,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
) -> Result<Image, GpuError> {
    let texel = match format {
        wgpu::TextureFormat::Rgba32Float => 16,
        wgpu::TextureFormat::Rgba16Float => 8,
        f => return Err(GpuError::Unreadable(f)),
    };
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("mirrorball read back"),
        });
    let copy = ReadBack::record(gpu, &mut encoder, texture, layer, texel);
    gpu.queue.submit([encoder.finish()]);
    let data = copy.bytes(gpu)?;
    let texels = if texel == 16 {
        bytemuck::pod_collect_to_vec::<u8, Vec4>(&data)
    } else {
        data.chunks_exact(8)
            .map(|t| {
                let c = |k: usize| half::f16::from_le_bytes([t[2 * k], t[2 * k + 1]]).to_f32();
                Vec4::new(c(0), c(1), c(2), c(3))
            })
            .collect()
    };
    Ok(Image::from_texels(w, h, texels).expect("size matches"))
}

struct Object {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
    material: wgpu::Buffer,
    mirror: bool,
    shading: Shading,
    bounds: Aabb,
    closed: bool,
    base: wgpu::TextureView,
    /// A map of its own (uploaded, or its dynamic cube map) instead of the shared one.
    own: Option<wgpu::TextureView>,
    /// Its dynamic cube map: the texture, one view per face, and its size.
    dynamic: Option<(wgpu::Texture, Vec<wgpu::TextureView>, u32)>,
}

/// A compiled pair of reflect shaders: mapping, per vertex, shading, 16-bit target.
type ShaderVariant = (GpuMapping, bool, Shading, bool);

/// What a reflect pipeline is made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct PipelineKey {
    format: wgpu::TextureFormat,
    samples: u32,
    mapping: GpuMapping,
    per_vertex: bool,
    shading: Shading,
    cull: Cull,
}

/// A scene kept on the GPU, drawn frame after frame (see the module's documentation).
pub struct SceneRenderer {
    objects: Vec<Object>,
    bounds: Aabb,
    camera_layout: wgpu::BindGroupLayout,
    object_layout: wgpu::BindGroupLayout,
    sky_layout: wgpu::BindGroupLayout,
    reflect_layout: wgpu::PipelineLayout,
    fullscreen_layout: wgpu::PipelineLayout,
    modules: [wgpu::ShaderModule; 3],
    reflect_modules: Vec<(ShaderVariant, wgpu::ShaderModule, wgpu::ShaderModule)>,
    camera_buffer: wgpu::Buffer,
    slot_stride: u64,
    slots: u32,
    next_slot: u32,
    pipelines: Vec<(PipelineKey, wgpu::RenderPipeline)>,
    sky_pipelines: Vec<(wgpu::TextureFormat, u32, wgpu::RenderPipeline)>,
    sphere_pipeline: Option<(wgpu::TextureFormat, wgpu::RenderPipeline)>,
    sampler: wgpu::Sampler,
    repeat: wgpu::Sampler,
    white: wgpu::TextureView,
    white_cube: wgpu::TextureView,
    env: Option<wgpu::TextureView>,
    sky_bind: Option<wgpu::BindGroup>,
    sphere: Option<wgpu::TextureView>,
    latlong: Option<wgpu::TextureView>,
    matcap: Option<wgpu::TextureView>,
    wrap_u: wgpu::Sampler,
    generated_sphere: Option<(wgpu::Texture, wgpu::TextureView, u32)>,
    dynamic_depth: Option<(wgpu::TextureView, u32)>,
}

const MODULE_SKY_VS: usize = 0;
const MODULE_SKY_FS: usize = 1;
const MODULE_SPHERE_FS: usize = 2;

impl SceneRenderer {
    /// Uploads `objects` (world-space meshes and their materials; meshes without faces are
    /// skipped) and compiles the shaders.
    pub fn new(gpu: &Gpu, objects: &[(&Mesh, &Material)]) -> Result<SceneRenderer, GpuError> {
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
        let camera_layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
        let object_layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mirrorball object"),
            entries: &[
                uniform(0, wgpu::ShaderStages::FRAGMENT),
                tex_entry(1, wgpu::TextureViewDimension::D2),
                tex_entry(2, wgpu::TextureViewDimension::Cube),
                tex_entry(3, wgpu::TextureViewDimension::D2),
                sampler_entry(4),
                sampler_entry(5),
                sampler_entry(6),
            ],
        });
        let sky_layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mirrorball sky"),
            entries: &[
                tex_entry(0, wgpu::TextureViewDimension::Cube),
                sampler_entry(1),
            ],
        });
        let reflect_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mirrorball reflect"),
            bind_group_layouts: &[Some(&camera_layout), Some(&object_layout)],
            immediate_size: 0,
        });
        let fullscreen_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mirrorball sky"),
            bind_group_layouts: &[Some(&camera_layout), Some(&sky_layout)],
            immediate_size: 0,
        });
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
        ];
        let align = dev.limits().min_uniform_buffer_offset_alignment.max(256) as u64;
        let slot_stride = (std::mem::size_of::<CameraUniforms>() as u64).div_ceil(align) * align;
        // a frame: the sphere map, six faces per mirror, the picture
        let slots = 4 + 6 * objects.len() as u32;
        let camera_buffer = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mirrorball cameras"),
            size: slot_stride * slots as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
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
        let wrap_u = dev.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("mirrorball lat-long"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..wgpu::SamplerDescriptor::default()
        });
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
        let mut uploaded = Vec::new();
        let mut bounds = Aabb::EMPTY;
        for (mesh, material) in objects {
            let idx: Vec<u32> = mesh.indices.iter().flatten().copied().collect();
            if idx.is_empty() {
                continue;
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
            let b = mesh.bounds();
            bounds = bounds.union(&b);
            uploaded.push(Object {
                vertices,
                indices,
                count: idx.len() as u32,
                material: material_buffer,
                mirror: material.mirror,
                shading: Shading::of(material),
                bounds: b,
                closed: closed_outward(mesh),
                base,
                own: None,
                dynamic: None,
            });
        }
        Ok(SceneRenderer {
            objects: uploaded,
            bounds,
            camera_layout,
            object_layout,
            sky_layout,
            reflect_layout,
            fullscreen_layout,
            modules,
            reflect_modules: Vec::new(),
            camera_buffer,
            slot_stride,
            slots,
            next_slot: 0,
            pipelines: Vec::new(),
            sky_pipelines: Vec::new(),
            sphere_pipeline: None,
            sampler,
            repeat,
            white,
            white_cube,
            env: None,
            sky_bind: None,
            sphere: None,
            latlong: None,
            matcap: None,
            wrap_u,
            generated_sphere: None,
            dynamic_depth: None,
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

    /// Changes object `k`'s blend, factor, colour or Fresnel (its base texture stays).
    pub fn set_material(&mut self, gpu: &Gpu, k: usize, material: &Material) {
        if let Some(o) = self.objects.get_mut(k) {
            o.mirror = material.mirror;
            o.shading = Shading::of(material);
            gpu.queue.write_buffer(
                &o.material,
                0,
                bytemuck::bytes_of(&material_uniforms(material)),
            );
        }
    }

    /// The environment as a world-space cube map: the skybox, the map cube mapping reads, the
    /// source of sphere maps made per view and of dynamic cube maps.
    pub fn set_environment(&mut self, gpu: &Gpu, cube: &EnvMap) -> Result<(), GpuError> {
        expect_projection(cube, Projection::Cube, "the environment")?;
        let v = view(&upload_map(gpu, cube, "mirrorball environment")?, true);
        self.sky_bind = Some(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball sky"),
            layout: &self.sky_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&v),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        }));
        self.env = Some(v);
        Ok(())
    }

    /// A sphere map for sphere mapping, made elsewhere (it is used as it is whatever the view).
    pub fn set_sphere_map(&mut self, gpu: &Gpu, sphere: &EnvMap) -> Result<(), GpuError> {
        expect_projection(sphere, Projection::Sphere, "sphere mapping")?;
        self.sphere = Some(view(
            &upload_map(gpu, sphere, "mirrorball sphere map")?,
            false,
        ));
        Ok(())
    }

    /// The lat-long map that direct mapping reads.
    pub fn set_latlong(&mut self, gpu: &Gpu, latlong: &EnvMap) -> Result<(), GpuError> {
        expect_projection(latlong, Projection::LatLong, "direct mapping")?;
        self.latlong = Some(view(
            &upload_map(gpu, latlong, "mirrorball lat-long map")?,
            false,
        ));
        Ok(())
    }

    /// The image that matcap mapping reads (any square 2D map, top row first).
    pub fn set_matcap(&mut self, gpu: &Gpu, matcap: &EnvMap) -> Result<(), GpuError> {
        let (w, h) = matcap.face_size(0);
        if matcap.projection() == Projection::Cube || w != h {
            return Err(GpuError::NotSquare {
                what: "a matcap",
                width: w,
                height: h,
                projection: matcap.projection(),
            });
        }
        self.matcap = Some(view(&upload_map(gpu, matcap, "mirrorball matcap")?, false));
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

    /// Whether sphere mapping has a sphere map (given, or made for a view).
    pub fn has_sphere_map(&self) -> bool {
        self.sphere.is_some()
    }

    /// Starts a frame: the per-pass camera slots are reused from the first.
    pub fn begin_frame(&mut self) {
        self.next_slot = 0;
    }

    fn camera_slot(
        &mut self,
        gpu: &Gpu,
        camera: &Camera,
        bounds: &Aabb,
        flip_x: bool,
    ) -> Result<u32, GpuError> {
        if self.next_slot >= self.slots {
            return Err(GpuError::TooManyPasses);
        }
        let (near, far) = camera.near_far(bounds);
        let view_m = camera.view_matrix();
        let mut proj = camera.proj_matrix(near, far);
        if flip_x {
            proj = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * proj;
        }
        let pvm = proj * view_m;
        let u = CameraUniforms {
            model_view: view_m.to_cols_array_2d(),
            pvm: pvm.to_cols_array_2d(),
            normal: Mat4::from_mat3(Mat3::from_mat4(view_m).inverse().transpose())
                .to_cols_array_2d(),
            view: view_m.to_cols_array_2d(),
            view_inverse: view_m.inverse().to_cols_array_2d(),
            world_from_clip: pvm.inverse().to_cols_array_2d(),
            eye: camera.eye.extend(1.0).to_array(),
        };
        let offset = self.next_slot as u64 * self.slot_stride;
        gpu.queue
            .write_buffer(&self.camera_buffer, offset, bytemuck::bytes_of(&u));
        self.next_slot += 1;
        Ok(offset as u32)
    }

    fn camera_bind(&self, gpu: &Gpu) -> wgpu::BindGroup {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball camera"),
            layout: &self.camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &self.camera_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniforms>() as u64),
                }),
            }],
        })
    }

    /// The reflect pipeline for `key` (compiled on first use).
    fn pipeline(&mut self, gpu: &Gpu, key: PipelineKey) -> usize {
        if let Some(k) = self.pipelines.iter().position(|p| p.0 == key) {
            return k;
        }
        // a 16-bit float target holds values up to 65504: the shader keeps them finite
        let half = key.format != wgpu::TextureFormat::Rgba32Float;
        let variant = (key.mapping, key.per_vertex, key.shading, half);
        if !self.reflect_modules.iter().any(|m| m.0 == variant) {
            use wgpu::naga::ShaderStage::{Fragment, Vertex as VertexStage};
            let mut defines = key.mapping.defines(key.per_vertex);
            defines.extend(key.shading.defines());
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
                layout: Some(&self.reflect_layout),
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
        self.pipelines.push((key, reflect));
        self.pipelines.len() - 1
    }

    /// The skybox pipeline for a target.
    fn sky_pipeline(&mut self, gpu: &Gpu, format: wgpu::TextureFormat, samples: u32) -> usize {
        if let Some(k) = self
            .sky_pipelines
            .iter()
            .position(|p| p.0 == format && p.1 == samples)
        {
            return k;
        }
        let p = self.fullscreen_pipeline(gpu, MODULE_SKY_FS, format, samples, true);
        self.sky_pipelines.push((format, samples, p));
        self.sky_pipelines.len() - 1
    }

    fn fullscreen_pipeline(
        &self,
        gpu: &Gpu,
        fragment: usize,
        format: wgpu::TextureFormat,
        samples: u32,
        depth: bool,
    ) -> wgpu::RenderPipeline {
        gpu.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("mirrorball full frame"),
                layout: Some(&self.fullscreen_layout),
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

    /// The bind group of object `k`: its material, the map it reads.
    fn object_bind(
        &self,
        gpu: &Gpu,
        k: usize,
        opts: &FrameOptions,
        own: bool,
    ) -> Result<wgpu::BindGroup, GpuError> {
        let o = &self.objects[k];
        let own = if own { o.own.as_ref() } else { None };
        let (sphere, cube) = match opts.mapping {
            GpuMapping::Sphere => {
                let s = own.or(self.sphere.as_ref()).ok_or(GpuError::MissingMap {
                    user: "sphere mapping",
                    map: "a sphere map",
                })?;
                (s, &self.white_cube)
            }
            GpuMapping::Cube | GpuMapping::CubeEyeSpace => {
                let c = own.or(self.env.as_ref()).ok_or(GpuError::MissingMap {
                    user: "cube mapping",
                    map: "a cube map",
                })?;
                (&self.white, c)
            }
            GpuMapping::Direct => {
                let s = own.or(self.latlong.as_ref()).ok_or(GpuError::MissingMap {
                    user: "direct mapping",
                    map: "a lat-long map",
                })?;
                (s, &self.white_cube)
            }
            GpuMapping::Matcap => {
                let s = own.or(self.matcap.as_ref()).ok_or(GpuError::MissingMap {
                    user: "matcap mapping",
                    map: "a matcap image",
                })?;
                (s, &self.white_cube)
            }
        };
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
                resource: wgpu::BindingResource::Sampler(&self.sampler),
            },
            wgpu::BindGroupEntry {
                binding: 5,
                resource: wgpu::BindingResource::Sampler(&self.repeat),
            },
            wgpu::BindGroupEntry {
                binding: 6,
                resource: wgpu::BindingResource::Sampler(&self.wrap_u),
            },
        ];
        Ok(gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mirrorball object"),
            layout: &self.object_layout,
            entries: &entries,
        }))
    }

    /// One pass: clear, the sky, every object but `skip`.
    #[allow(clippy::too_many_arguments)]
    fn pass(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        resolve: Option<&wgpu::TextureView>,
        depth: &wgpu::TextureView,
        (format, samples): (wgpu::TextureFormat, u32),
        camera: &Camera,
        opts: &FrameOptions,
        skip: Option<usize>,
        flip_x: bool,
    ) -> Result<(), GpuError> {
        let bounds = match skip {
            None => self.bounds,
            Some(s) => self
                .objects
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != s)
                .fold(Aabb::EMPTY, |b, (_, o)| b.union(&o.bounds)),
        };
        let offset = self.camera_slot(gpu, camera, &bounds, flip_x)?;
        let sky_pipeline = opts.sky.then(|| self.sky_pipeline(gpu, format, samples));
        let camera_bind = self.camera_bind(gpu);
        let own = skip.is_none();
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
            let key = PipelineKey {
                format,
                samples,
                mapping: opts.mapping,
                per_vertex: opts.per_vertex,
                shading: o.shading,
                cull,
            };
            let p = self.pipeline(gpu, key);
            draws.push((k, p, self.object_bind(gpu, k, opts, own)?));
        }
        let clear = opts.background.map_or(Vec4::ZERO, |c| c.extend(1.0));
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("mirrorball frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: clear.x as f64,
                        g: clear.y as f64,
                        b: clear.z as f64,
                        a: clear.w as f64,
                    }),
                    store: if resolve.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &camera_bind, &[offset]);
        if let Some(sp) = sky_pipeline {
            let sky = self.sky_bind.as_ref().ok_or(GpuError::MissingMap {
                user: "the skybox",
                map: "the environment's cube map",
            })?;
            pass.set_pipeline(&self.sky_pipelines[sp].2);
            pass.set_bind_group(1, sky, &[]);
            pass.draw(0..3, 0..1);
        }
        for (k, p, bind) in &draws {
            let o = &self.objects[*k];
            pass.set_pipeline(&self.pipelines[*p].1);
            pass.set_bind_group(1, bind, &[]);
            pass.set_vertex_buffer(0, o.vertices.slice(..));
            pass.set_index_buffer(o.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..o.count, 0, 0..1);
        }
        Ok(())
    }

    /// Records a frame seen by `camera` into `target`.
    pub fn draw(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        camera: &Camera,
        opts: &FrameOptions,
    ) -> Result<(), GpuError> {
        let (color, resolve) = match &target.msaa {
            Some(m) => (m, Some(&target.resolved_view)),
            None => (&target.resolved_view, None),
        };
        self.pass(
            gpu,
            encoder,
            color,
            resolve,
            &target.depth,
            (target.format, target.samples),
            camera,
            opts,
            None,
            false,
        )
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
        use mirrorball_core::cube::face_ab_to_dir;
        let max = gpu.device.limits().max_texture_dimension_2d;
        if size == 0 || size > max {
            return Err(GpuError::TooLarge {
                what: "a dynamic cube map".into(),
                size: format!("{size} texels a face"),
                limit: max,
            });
        }
        let format = map_format(gpu);
        if self.dynamic_depth.as_ref().map(|d| d.1) != Some(size) {
            let depth = pass_texture(
                gpu,
                "mirrorball dynamic cube depth",
                (size, size, 1),
                wgpu::TextureFormat::Depth24Plus,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            );
            self.dynamic_depth = Some((view(&depth, false), size));
        }
        let opts = FrameOptions {
            mapping: GpuMapping::Cube,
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
                self.objects[k].dynamic = Some((tex, faces, size));
            }
            let centre = self.objects[k].bounds.center();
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
                // a right-handed camera sees the face mirrored left to right (the cube is seen
                // from inside): the projection flips x back to the face table's layout
                let face = self.objects[k].dynamic.as_ref().expect("made").1[f as usize].clone();
                let depth = self.dynamic_depth.as_ref().expect("made").0.clone();
                self.pass(
                    gpu,
                    encoder,
                    &face,
                    None,
                    &depth,
                    (format, 1),
                    &camera,
                    &opts,
                    Some(k),
                    true,
                )?;
            }
            let cube = view(&self.objects[k].dynamic.as_ref().expect("made").0, true);
            self.objects[k].own = Some(cube);
        }
        Ok(())
    }

    /// Every object back on the shared maps.
    pub fn clear_dynamic_cubes(&mut self) {
        for o in &mut self.objects {
            o.own = None;
        }
    }

    /// Records the sphere map of the environment's cube map for `camera`'s orientation,
    /// `size` texels square, by a pass applying the inverse of the sphere-map formula to every
    /// texel; sphere mapping then reads it (sphere mapping stays right when the camera turns).
    pub fn draw_sphere_map(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        camera: &Camera,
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
        let sky = self.sky_bind.clone().ok_or(GpuError::MissingMap {
            user: "a sphere map for the view",
            map: "the environment's cube map",
        })?;
        let format = map_format(gpu);
        if self.sphere_pipeline.as_ref().map(|p| p.0) != Some(format) {
            let p = self.fullscreen_pipeline(gpu, MODULE_SPHERE_FS, format, 1, false);
            self.sphere_pipeline = Some((format, p));
        }
        if self.generated_sphere.as_ref().map(|s| s.2) != Some(size) {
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
            self.generated_sphere = Some((tex, v, size));
        }
        if self.next_slot >= self.slots {
            return Err(GpuError::TooManyPasses);
        }
        // the shader reads the world-from-eye rotation in place of the world-from-clip matrix
        let u = CameraUniforms {
            model_view: Mat4::IDENTITY.to_cols_array_2d(),
            pvm: Mat4::IDENTITY.to_cols_array_2d(),
            normal: Mat4::IDENTITY.to_cols_array_2d(),
            view: Mat4::IDENTITY.to_cols_array_2d(),
            view_inverse: Mat4::IDENTITY.to_cols_array_2d(),
            world_from_clip: camera.world_from_eye().to_cols_array_2d(),
            eye: [0.0; 4],
        };
        let offset = self.next_slot as u64 * self.slot_stride;
        gpu.queue
            .write_buffer(&self.camera_buffer, offset, bytemuck::bytes_of(&u));
        self.next_slot += 1;
        let camera_bind = self.camera_bind(gpu);
        let target = self.generated_sphere.as_ref().expect("made").1.clone();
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
            pass.set_pipeline(&self.sphere_pipeline.as_ref().expect("made").1);
            pass.set_bind_group(0, &camera_bind, &[offset as u32]);
            pass.set_bind_group(1, &sky, &[]);
            pass.draw(0..3, 0..1);
        }
        self.sphere = Some(target);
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
        let Some((tex, _, size)) = &self.generated_sphere else {
            return Ok(None);
        };
        let img = read_texture(gpu, tex, 0, *size, *size, map_format(gpu))?;
        Ok(Some(EnvMap::new(Projection::Sphere, img).expect("square")))
    }
}

/// The mapping's name in messages.
fn mapping_name(mapping: GpuMapping) -> &'static str {
    match mapping {
        GpuMapping::Sphere => "sphere mapping",
        GpuMapping::Cube => "cube mapping",
        GpuMapping::CubeEyeSpace => "eye-space cube mapping",
        GpuMapping::Direct => "direct mapping",
        GpuMapping::Matcap => "matcap mapping",
    }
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
    let want = match opts.mapping {
        GpuMapping::Sphere => Projection::Sphere,
        GpuMapping::Cube | GpuMapping::CubeEyeSpace => Projection::Cube,
        GpuMapping::Direct => Projection::LatLong,
        GpuMapping::Matcap => Projection::Sphere,
    };
    let fits = |e: &EnvMap| match opts.mapping {
        GpuMapping::Matcap => e.projection() != Projection::Cube,
        _ => e.projection() == want,
    };
    if let Some(env) = envs.iter().find(|e| !fits(e)) {
        return Err(GpuError::WrongProjection {
            what: mapping_name(opts.mapping),
            want,
            got: env.projection(),
        });
    }
    let target = RenderTarget::new(gpu, camera.width, camera.height, opts.msaa)?;
    let mut r = SceneRenderer::new(gpu, objects)?;
    if let Some(s) = sky {
        r.set_environment(gpu, s)?;
    }
    // the objects with faces, in order
    let kept: Vec<&EnvMap> = objects
        .iter()
        .zip(envs)
        .filter(|((m, _), _)| !m.indices.is_empty())
        .map(|(_, e)| *e)
        .collect();
    r.set_object_maps(gpu, &kept)?;
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("mirrorball render"),
        });
    r.draw(
        gpu,
        &mut encoder,
        &target,
        camera,
        &FrameOptions {
            mapping: opts.mapping,
            per_vertex: opts.per_vertex,
            sky: sky.is_some(),
            background: opts.background,
        },
    )?;
    gpu.queue.submit([encoder.finish()]);
    target.read(gpu)
}

/// Per object, the cube map it sees from the centre of its bounds, drawn on the GPU (see
/// [`SceneRenderer::draw_dynamic_cubes`]), read back with mip levels; objects that are not
/// mirrors get `env`.
pub fn dynamic_cubes(
    gpu: &Gpu,
    objects: &[(&Mesh, &Material)],
    env: &EnvMap,
    size: u32,
    per_vertex: bool,
) -> Result<Vec<EnvMap>, GpuError> {
    let mut r = SceneRenderer::new(gpu, objects)?;
    r.set_environment(gpu, env)?;
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("mirrorball dynamic cubes"),
        });
    r.draw_dynamic_cubes(gpu, &mut encoder, size, per_vertex)?;
    gpu.queue.submit([encoder.finish()]);
    let mut out = Vec::with_capacity(objects.len());
    let mut k = 0;
    for (mesh, _) in objects {
        if mesh.indices.is_empty() {
            out.push(env.clone());
            continue;
        }
        out.push(match r.read_dynamic_cube(gpu, k)? {
            Some(m) => m.with_mips(),
            None => env.clone(),
        });
        k += 1;
    }
    Ok(out)
}

/// The sphere map of `cube` (a world-space cube map) for `camera`'s orientation, `size` texels
/// square, made on the GPU (see [`SceneRenderer::draw_sphere_map`]).
pub fn sphere_map_for(
    gpu: &Gpu,
    cube: &EnvMap,
    camera: &Camera,
    size: u32,
) -> Result<EnvMap, GpuError> {
    expect_projection(cube, Projection::Cube, "a sphere map for a view")?;
    let mut r = SceneRenderer::new(gpu, &[])?;
    r.set_environment(gpu, cube)?;
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("mirrorball sphere map"),
        });
    r.draw_sphere_map(gpu, &mut encoder, camera, size)?;
    gpu.queue.submit([encoder.finish()]);
    Ok(r.read_sphere_map(gpu)?.expect("made"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mirrorball_scene::primitives;

    #[test]
    fn closed_meshes_are_told_from_open_ones() {
        assert!(closed_outward(&primitives::sphere(16)));
        assert!(closed_outward(&primitives::cube()));
        assert!(!closed_outward(&primitives::plane()));
        // turned inside out: the volume is negative
        let mut inside_out = primitives::sphere(16);
        for t in &mut inside_out.indices {
            t.swap(1, 2);
        }
        assert!(!closed_outward(&inside_out));
        // a hole
        let mut holed = primitives::sphere(16);
        holed.indices.remove(100);
        assert!(!closed_outward(&holed));
    }
}
