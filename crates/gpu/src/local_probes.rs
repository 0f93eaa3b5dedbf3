//! A scene's local probes on the GPU (mirrorball_scene::local_probe): their cube maps as one
//! cube array (layer `k` the probe `k`), their positions, proxies and influence boxes in a
//! uniform block (binding 13 and 14 of the object group), read by reflect.frag's
//! `LOCAL_PROBES` variant exactly as the CPU renderer's `Frame::local_colour` reads them.
//!
//! With the probes' baked lighting (`RenderScene::probe_lighting`), `pbr` objects read it as
//! the CPU's `Frame::local_lighting` does: the chains as one cube array (binding 15; layer
//! `k * levels + l` holds level `l` of probe `k` at that level's mip, as crate::lighting
//! stores the environment's chain), the irradiance cubes as another (binding 16, layer `k`)
//! and each probe's SH9 in the uniform block.

use crate::lighting::{cube_view, texture, write_faces};
use crate::{Gpu, GpuError, SceneRenderer};
use mirrorball_core::ibl::{Lighting, SH_CONSTANTS};
use mirrorball_core::{EnvMap, Projection};
use mirrorball_scene::{LocalProbe, Proxy};
use std::sync::Arc;
use wgpu::util::DeviceExt;

/// The most probes a scene may have on the GPU (the uniform block's arrays).
pub const MAX_PROBES: usize = 8;

/// What the shader reads of the probes.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ProbeUniforms {
    /// x: how many probes, y: 1 for parallax correction, z: levels of each chain, w: mips of
    /// the chains' array.
    info: [f32; 4],
    /// Each probe's position.
    position: [[f32; 4]; MAX_PROBES],
    /// A box's min corner, or a sphere's centre and radius (w).
    shape_min: [[f32; 4]; MAX_PROBES],
    /// A box's max corner; w: 1 for a sphere.
    shape_max: [[f32; 4]; MAX_PROBES],
    /// The influence box's min corner.
    influence_min: [[f32; 4]; MAX_PROBES],
    /// Its max corner; w: the blend distance.
    influence_max: [[f32; 4]; MAX_PROBES],
    /// Each probe's SH9 in the irradiance form (coefficient `i` of probe `k` at `9 k + i`).
    sh: [[f32; 4]; 9 * MAX_PROBES],
}

/// The probes as uploaded.
pub(crate) struct LocalMaps {
    /// The cube maps, a cube array.
    pub(crate) cubes: wgpu::TextureView,
    /// The [`ProbeUniforms`].
    pub(crate) uniforms: wgpu::Buffer,
    /// The probes' chains and irradiance cubes (two cube arrays), when their lighting is set.
    pub(crate) lighting: Option<(wgpu::TextureView, wgpu::TextureView)>,
}

fn uniforms(probes: &[LocalProbe], parallax: bool) -> ProbeUniforms {
    let mut u: ProbeUniforms = bytemuck::Zeroable::zeroed();
    u.info = [probes.len() as f32, parallax as u32 as f32, 1.0, 1.0];
    for (k, p) in probes.iter().enumerate() {
        u.position[k] = p.position.extend(1.0).to_array();
        (u.shape_min[k], u.shape_max[k]) = match p.proxy {
            Proxy::Box { min, max } => (min.extend(0.0).to_array(), max.extend(0.0).to_array()),
            Proxy::Sphere { centre, radius } => {
                (centre.extend(radius).to_array(), [0.0, 0.0, 0.0, 1.0])
            }
        };
        u.influence_min[k] = p.influence.0.extend(0.0).to_array();
        u.influence_max[k] = p.influence.1.extend(p.blend_distance).to_array();
    }
    u
}

/// The uniforms of no probes, bound where none are set.
pub(crate) fn no_probes(gpu: &Gpu) -> wgpu::Buffer {
    gpu.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mirrorball no local probes"),
            contents: bytemuck::bytes_of(&uniforms(&[], false)),
            usage: wgpu::BufferUsages::UNIFORM,
        })
}

/// Uploads the probes' `lighting` (one per probe, all of one size): the chains' and the
/// irradiance cubes' arrays, and sets the chains' shape and the SH9 in `u`.
fn upload_lighting(
    gpu: &Gpu,
    lighting: &[Arc<Lighting>],
    u: &mut ProbeUniforms,
) -> Result<(wgpu::TextureView, wgpu::TextureView), GpuError> {
    let first = &lighting[0];
    let levels = first.specular_levels().len();
    let n = first.specular_levels()[0].face_size(0).0;
    let m = first.irradiance_map().face_size(0).0;
    let faces = |l: &Lighting| -> Vec<u32> {
        l.specular_levels()
            .iter()
            .map(|m| m.face_size(0).0)
            .collect()
    };
    let same = lighting
        .iter()
        .all(|l| faces(l) == faces(first) && l.irradiance_map().face_size(0).0 == m);
    if !same {
        return Err(GpuError::TooLarge {
            what: "the local probes' lighting".into(),
            size: "chains of different sizes".into(),
            limit: MAX_PROBES as u32,
        });
    }
    let mips = crate::lighting::chain_mips(first.specular_levels());
    let layers = 6 * (levels * lighting.len()) as u32;
    let chains = texture(gpu, "mirrorball local probe chains", n, layers, mips);
    let irr = texture(
        gpu,
        "mirrorball local probe irradiance",
        m,
        6 * lighting.len() as u32,
        1,
    );
    for (k, l) in lighting.iter().enumerate() {
        for (i, level) in l.specular_levels().iter().enumerate() {
            let layer = 6 * (k * levels + i) as u32;
            write_faces(gpu, &chains, level.base(), layer, (i as u32).min(mips - 1));
        }
        write_faces(gpu, &irr, l.irradiance_map().base(), 6 * k as u32, 0);
        let e = l.sh().irradiance();
        for i in 0..9 {
            let c = e[i] * SH_CONSTANTS[i];
            u.sh[9 * k + i] = [c.x as f32, c.y as f32, c.z as f32, 0.0];
        }
    }
    u.info[2] = levels as f32;
    u.info[3] = mips as f32;
    Ok((cube_view(&chains, true), cube_view(&irr, true)))
}

impl SceneRenderer {
    /// The scene's local probes and their cube maps (level 0 of each, all of one size, as
    /// `mirrorball_cpu::local_probe_maps` makes them), read with parallax correction when
    /// `parallax`, by every mirror of the blends when the mapping is cube mapping; and, when
    /// `lighting` holds one per probe (`RenderScene::probe_lighting`), by the `pbr` objects.
    /// No probes (an empty slice) turns them off.
    pub fn set_local_probes(
        &mut self,
        gpu: &Gpu,
        probes: &[LocalProbe],
        maps: &[EnvMap],
        lighting: &[Arc<Lighting>],
        parallax: bool,
    ) -> Result<(), GpuError> {
        if probes.is_empty() {
            self.maps.local = None;
            return Ok(());
        }
        let n = maps.first().map_or(0, |m| m.face_size(0).0);
        let fits = probes.len() <= MAX_PROBES
            && maps.len() == probes.len()
            && (lighting.is_empty() || lighting.len() == probes.len())
            && maps
                .iter()
                .all(|m| m.projection() == Projection::Cube && m.face_size(0).0 == n);
        if !fits {
            return Err(GpuError::TooLarge {
                what: "the local probes".into(),
                size: format!(
                    "{} probes, {} cube maps, {} lightings",
                    probes.len(),
                    maps.len(),
                    lighting.len()
                ),
                limit: MAX_PROBES as u32,
            });
        }
        let tex = texture(gpu, "mirrorball local probes", n, 6 * maps.len() as u32, 1);
        for (k, m) in maps.iter().enumerate() {
            write_faces(gpu, &tex, m.base(), 6 * k as u32, 0);
        }
        let mut u = uniforms(probes, parallax);
        let lit = if lighting.is_empty() {
            None
        } else {
            Some(upload_lighting(gpu, lighting, &mut u)?)
        };
        let uniforms = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mirrorball local probes"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        self.maps.local = Some(LocalMaps {
            cubes: cube_view(&tex, true),
            uniforms,
            lighting: lit,
        });
        Ok(())
    }
}
