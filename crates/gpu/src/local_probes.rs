//! A scene's local probes on the GPU (mirrorball_scene::local_probe): their cube maps as one
//! cube array (layer `k` the probe `k`), their positions, proxies and influence boxes in a
//! uniform block (binding 13 and 14 of the object group), read by reflect.frag's
//! `LOCAL_PROBES` variant exactly as the CPU renderer's `Frame::local_colour` reads them.

use crate::lighting::{cube_view, texture, write_faces};
use crate::{Gpu, GpuError, SceneRenderer};
use mirrorball_core::{EnvMap, Projection};
use mirrorball_scene::{LocalProbe, Proxy};
use wgpu::util::DeviceExt;

/// The most probes a scene may have on the GPU (the uniform block's arrays).
pub const MAX_PROBES: usize = 8;

/// What the shader reads of the probes.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ProbeUniforms {
    /// x: how many probes, y: 1 for parallax correction.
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
}

/// The probes as uploaded.
pub(crate) struct LocalMaps {
    /// The cube maps, a cube array.
    pub(crate) cubes: wgpu::TextureView,
    /// The [`ProbeUniforms`].
    pub(crate) uniforms: wgpu::Buffer,
}

fn uniforms(probes: &[LocalProbe], parallax: bool) -> ProbeUniforms {
    let mut u: ProbeUniforms = bytemuck::Zeroable::zeroed();
    u.info = [probes.len() as f32, parallax as u32 as f32, 0.0, 0.0];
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

impl SceneRenderer {
    /// The scene's local probes and their cube maps (level 0 of each, all of one size, as
    /// `mirrorball_cpu::local_probe_maps` makes them), read with parallax correction when
    /// `parallax`, by every mirror of the blends when the mapping is cube mapping. No probes
    /// (an empty slice) turns them off.
    pub fn set_local_probes(
        &mut self,
        gpu: &Gpu,
        probes: &[LocalProbe],
        maps: &[EnvMap],
        parallax: bool,
    ) -> Result<(), GpuError> {
        if probes.is_empty() {
            self.maps.local = None;
            return Ok(());
        }
        let n = maps.first().map_or(0, |m| m.face_size(0).0);
        let fits = probes.len() <= MAX_PROBES
            && maps.len() == probes.len()
            && maps
                .iter()
                .all(|m| m.projection() == Projection::Cube && m.face_size(0).0 == n);
        if !fits {
            return Err(GpuError::TooLarge {
                what: "the local probes".into(),
                size: format!("{} probes, {} cube maps", probes.len(), maps.len()),
                limit: MAX_PROBES as u32,
            });
        }
        let tex = texture(gpu, "mirrorball local probes", n, 6 * maps.len() as u32, 1);
        for (k, m) in maps.iter().enumerate() {
            write_faces(gpu, &tex, m.base(), 6 * k as u32, 0);
        }
        let uniforms = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mirrorball local probes"),
                contents: bytemuck::bytes_of(&uniforms(probes, parallax)),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        self.maps.local = Some(LocalMaps {
            cubes: cube_view(&tex, true),
            uniforms,
        });
        Ok(())
    }
}
