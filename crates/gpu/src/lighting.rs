//! The lighting of `pbr` objects on the GPU: the scene's baked [`Lighting`] uploaded as the
//! shaders read it, the same maps the CPU renderer's split sum reads.
//!
//! - The prefiltered chain as one cube array: layer `k` (faces `6k` to `6k + 5`) holds level
//!   `k` at the mip level whose size is that level's (a baked chain's faces halve down to
//!   [`MIN_FACE`](mirrorball_core::ibl::MIN_FACE) and stay there, so levels past that share its mip; a chain read from a file
//!   halves to 1 x 1); a lookup reads two layers at their mips and blends them, as
//!   `Lighting::specular` does.
//! - The level made for an object's own roughness, when the lighting has one, as a cube of its
//!   own (read instead of the chain, as on the CPU).
//! - The irradiance cube, the SH9 in the irradiance form (each coefficient times its basis
//!   constant) and the DFG table of `brdf::Dfg` (registered on its corners).

use crate::upload::{map_format, texel_bytes, view_as};
use crate::{Gpu, GpuError, SceneRenderer};
use mirrorball_core::ibl::brdf::{Dfg, DFG_SIZE};
use mirrorball_core::ibl::{Diffuse, Lighting, SH_CONSTANTS};
use mirrorball_core::{EnvMap, Image};
use wgpu::util::DeviceExt;

/// What the shaders read of the lighting (binding 11 of the object group).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct LightingUniforms {
    /// The irradiance form of the SH9, each coefficient times its basis constant.
    sh: [[f32; 4]; 9],
    /// Levels of the chain, mips of the cube array, 1 for multiple scattering.
    chain: [f32; 4],
    /// The DFG table's nodes a side.
    dfg: [f32; 4],
}

/// The lighting as uploaded.
pub(crate) struct PbrMaps {
    /// The chain, a cube array.
    pub(crate) chain: wgpu::TextureView,
    /// The irradiance cube.
    pub(crate) irradiance: wgpu::TextureView,
    /// The DFG table.
    pub(crate) dfg: wgpu::TextureView,
    /// The [`LightingUniforms`], and what they hold.
    pub(crate) uniforms: wgpu::Buffer,
    values: LightingUniforms,
    /// Where diffuse light is read (a shader define of each object's variant).
    diffuse: Diffuse,
    /// The levels made for one roughness each.
    pub(crate) exact: Vec<(f32, wgpu::TextureView)>,
}

/// A texture of `layers` square layers of face `n`, `mips` levels, in the map format.
pub(crate) fn texture(gpu: &Gpu, label: &str, n: u32, layers: u32, mips: u32) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: n,
            height: n,
            depth_or_array_layers: layers,
        },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: map_format(gpu),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

/// Writes the six faces of `image` (a cube map level, faces stacked) to layers `layer..+6` at
/// `mip`.
pub(crate) fn write_faces(gpu: &Gpu, tex: &wgpu::Texture, image: &Image, layer: u32, mip: u32) {
    let n = image.width();
    let bytes = texel_bytes(gpu, image.texels());
    let texel = if gpu.float32_filterable { 16 } else { 8 };
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: tex,
            mip_level: mip,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
        &bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(n * texel),
            rows_per_image: Some(n),
        },
        wgpu::Extent3d {
            width: n,
            height: n,
            depth_or_array_layers: 6,
        },
    );
}

pub(crate) fn cube_view(tex: &wgpu::Texture, array: bool) -> wgpu::TextureView {
    if array {
        view_as(tex, wgpu::TextureViewDimension::CubeArray)
    } else {
        view_as(tex, wgpu::TextureViewDimension::Cube)
    }
}

/// The mips of a chain's cube array: its faces halve from level to level down to the
/// smallest and stay there ([`MIN_FACE`](mirrorball_core::ibl::MIN_FACE) for a baked chain, 1 x 1 for a full mip chain read
/// from a file), so level `k` lies at mip `min(k, mips - 1)`.
pub(crate) fn chain_mips(levels: &[EnvMap]) -> u32 {
    let n = levels[0].face_size(0).0;
    let smallest = levels.iter().map(|l| l.face_size(0).0).min().unwrap_or(n);
    (n / smallest.clamp(1, n)).ilog2() + 1
}

/// Uploads one cube map level (a single-level cube texture).
fn upload_cube(gpu: &Gpu, map: &EnvMap, label: &str) -> wgpu::TextureView {
    let n = map.face_size(0).0;
    let tex = texture(gpu, label, n, 6, 1);
    write_faces(gpu, &tex, map.base(), 0, 0);
    cube_view(&tex, false)
}

impl PbrMaps {
    /// Uploads `lighting` with its options.
    pub(crate) fn upload(
        gpu: &Gpu,
        lighting: &Lighting,
        diffuse: Diffuse,
        multiscatter: bool,
    ) -> Result<PbrMaps, GpuError> {
        let levels = lighting.specular_levels();
        let n = levels[0].face_size(0).0;
        let max = gpu.device.limits().max_texture_dimension_2d;
        if n > max {
            return Err(GpuError::TooLarge {
                what: "the prefiltered lighting".into(),
                size: format!("{n} texels a face"),
                limit: max,
            });
        }
        let mips = chain_mips(levels);
        let tex = texture(
            gpu,
            "mirrorball prefiltered chain",
            n,
            6 * levels.len() as u32,
            mips,
        );
        for (k, level) in levels.iter().enumerate() {
            let mip = (k as u32).min(mips - 1);
            write_faces(gpu, &tex, level.base(), 6 * k as u32, mip);
        }
        let chain = cube_view(&tex, true);
        let irradiance = upload_cube(gpu, lighting.irradiance_map(), "mirrorball irradiance");
        let exact = lighting
            .exact_levels()
            .iter()
            .map(|(r, m)| (*r, upload_cube(gpu, m, "mirrorball exact level")))
            .collect();
        let table = Dfg::get();
        let dfg_texels: Vec<glam::Vec4> = (0..DFG_SIZE * DFG_SIZE)
            .map(|k| {
                let top = (DFG_SIZE - 1) as f32;
                let (i, j) = (k % DFG_SIZE, k / DFG_SIZE);
                let (a, b) = table.ab(i as f32 / top, j as f32 / top);
                glam::Vec4::new(a, b, 0.0, 1.0)
            })
            .collect();
        let dfg_tex = gpu.device.create_texture_with_data(
            &gpu.queue,
            &wgpu::TextureDescriptor {
                label: Some("mirrorball dfg"),
                size: wgpu::Extent3d {
                    width: DFG_SIZE,
                    height: DFG_SIZE,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: map_format(gpu),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &texel_bytes(gpu, &dfg_texels),
        );
        let dfg = dfg_tex.create_view(&wgpu::TextureViewDescriptor::default());
        let e = lighting.sh().irradiance();
        let sh = std::array::from_fn(|k| {
            let c = e[k] * SH_CONSTANTS[k];
            [c.x as f32, c.y as f32, c.z as f32, 0.0]
        });
        let u = LightingUniforms {
            sh,
            chain: [
                levels.len() as f32,
                mips as f32,
                multiscatter as u32 as f32,
                0.0,
            ],
            dfg: [DFG_SIZE as f32, 0.0, 0.0, 0.0],
        };
        let uniforms = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mirrorball lighting"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
        Ok(PbrMaps {
            chain,
            irradiance,
            dfg,
            uniforms,
            values: u,
            diffuse,
            exact,
        })
    }

    /// The level made for `roughness`, if there is one.
    pub(crate) fn exact_for(&self, roughness: f32) -> Option<&wgpu::TextureView> {
        self.exact
            .iter()
            .find(|(r, _)| *r == roughness)
            .map(|(_, v)| v)
    }
}

/// The uniforms bound where no lighting is uploaded.
pub(crate) fn empty_uniforms(gpu: &Gpu) -> wgpu::Buffer {
    let u = LightingUniforms {
        sh: [[0.0; 4]; 9],
        chain: [1.0, 1.0, 0.0, 0.0],
        dfg: [DFG_SIZE as f32, 0.0, 0.0, 0.0],
    };
    gpu.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mirrorball no lighting"),
            contents: bytemuck::bytes_of(&u),
            usage: wgpu::BufferUsages::UNIFORM,
        })
}

/// A white cube array of one cube, bound where no lighting is uploaded.
pub(crate) fn white_cube_array(gpu: &Gpu) -> wgpu::TextureView {
    let tex = texture(gpu, "mirrorball white cube array", 1, 6, 1);
    let white = Image::new(1, 6, glam::Vec4::ONE);
    write_faces(gpu, &tex, &white, 0, 0);
    cube_view(&tex, true)
}

impl SceneRenderer {
    /// The lighting `pbr` objects read: the scene's baked [`Lighting`]
    /// (`RenderScene::lighting`), diffuse light from the irradiance cube or SH9, with or
    /// without the multiple-scattering compensation.
    pub fn set_lighting(
        &mut self,
        gpu: &Gpu,
        lighting: &Lighting,
        diffuse: Diffuse,
        multiscatter: bool,
    ) -> Result<(), GpuError> {
        let maps = PbrMaps::upload(gpu, lighting, diffuse, multiscatter)?;
        self.maps.pbr = Some(maps);
        for k in 0..self.objects.len() {
            self.refresh_lighting(k);
        }
        Ok(())
    }

    /// How the lighting already set is read: diffuse light from the irradiance cube or SH9,
    /// with or without the multiple-scattering compensation.
    pub fn set_lighting_options(&mut self, gpu: &Gpu, diffuse: Diffuse, multiscatter: bool) {
        if let Some(p) = &mut self.maps.pbr {
            p.diffuse = diffuse;
            p.values.chain[2] = multiscatter as u32 as f32;
            gpu.queue
                .write_buffer(&p.uniforms, 0, bytemuck::bytes_of(&p.values));
        }
        for k in 0..self.objects.len() {
            self.refresh_lighting(k);
        }
    }

    /// Points object `k` at the level made for its roughness, if the lighting has one, and
    /// sets its variant's lighting defines (that level or the chain, SH9 or the cube).
    pub(crate) fn refresh_lighting(&mut self, k: usize) {
        let o = &mut self.objects[k];
        let exact = match (&self.maps.pbr, &o.pbr) {
            (Some(maps), Some(m)) if m.metallic_roughness_texture.is_none() && m.mirror => {
                maps.exact_for(m.roughness).cloned()
            }
            _ => None,
        };
        o.exact = exact;
        o.shading.exact = o.exact.is_some();
        o.shading.sh = self
            .maps
            .pbr
            .as_ref()
            .is_some_and(|p| p.diffuse == Diffuse::Sh);
    }
}
