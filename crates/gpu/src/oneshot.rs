//! One-shot wrappers around [`SceneRenderer`] that read the result back: [`render`] and
//! [`render_each`] (a picture as an [`Image`]), [`dynamic_cubes`] (the mirrors' cube maps) and
//! [`sphere_map_for`] (a sphere map for a view).

use crate::renderer::{Lookup, PassOptions};
use crate::upload::expect_projection;
use crate::{Gpu, GpuError, GpuRenderOptions, RenderTarget, SceneRenderer};
use glam::Mat3;
use mirrorball_core::{EnvMap, Image, Projection};
use mirrorball_scene::{Camera, Material, Mesh};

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
    let lookup = Lookup::of(opts.mapping, opts.cube_eye_space)?;
    let want = lookup.projection();
    if lookup == Lookup::Matcap {
        for e in envs {
            e.check_matcap()?;
        }
    } else if let Some(env) = envs.iter().find(|e| e.projection() != want) {
        return Err(GpuError::WrongProjection {
            what: lookup.name(),
            want,
            got: env.projection(),
        });
    }
    let target = RenderTarget::new(gpu, camera.width, camera.height, opts.msaa)?;
    let mut r = SceneRenderer::from_objects(gpu, objects)?;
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
        &PassOptions {
            mapping: lookup,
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
    let mut r = SceneRenderer::from_objects(gpu, objects)?;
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

/// The sphere map of `cube` (a world-space cube map) for the view turned by `world_from_eye`
/// (a rotation), `size` texels square, made on the GPU (see
/// [`SceneRenderer::draw_sphere_map`]).
pub fn sphere_map_for(
    gpu: &Gpu,
    cube: &EnvMap,
    world_from_eye: Mat3,
    size: u32,
) -> Result<EnvMap, GpuError> {
    expect_projection(cube, Projection::Cube, "a sphere map for a view")?;
    let mut r = SceneRenderer::from_objects(gpu, &[])?;
    r.set_environment(gpu, cube)?;
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("mirrorball sphere map"),
        });
    r.draw_sphere_map(gpu, &mut encoder, world_from_eye, size)?;
    gpu.queue.submit([encoder.finish()]);
    Ok(r.read_sphere_map(gpu)?.expect("made"))
}
