//! One frame of a [`SceneRenderer`]: the maps its mapping needs (made on first use or when the
//! view turns), the dynamic cube maps, then the picture. `render --gpu` and the viewer draw
//! through [`SceneRenderer::frame`] alone.

use crate::renderer::{Lookup, PassOptions, SceneRenderer};
use crate::upload::upload_map;
use crate::upload::view;
use crate::{FrameOptions, Gpu, GpuError, RenderTarget, SphereMap};
use glam::Mat3;
use mirrorball_scene::{Camera, Mapping};

impl SceneRenderer {
    /// One frame seen by `camera` drawn into a target of its size (one sample a pixel) and
    /// read back: the picture `render --gpu` writes.
    pub fn render_image(
        &mut self,
        gpu: &Gpu,
        camera: &Camera,
        opts: &FrameOptions,
    ) -> Result<mirrorball_core::Image, GpuError> {
        let target = RenderTarget::new(gpu, camera.width, camera.height, 1)?;
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("mirrorball frame"),
            });
        self.frame(gpu, &mut encoder, &target, camera, opts)?;
        gpu.queue.submit([encoder.finish()]);
        gpu.wait()?;
        target.read(gpu)
    }

    /// Records one frame seen by `camera` into `target`: with sphere mapping the sphere map
    /// `opts.sphere` asks for (drawn on the GPU from the environment's cube map when there is
    /// none yet, or when the view it is made for turned), with dynamic-cube mapping every
    /// mirror's cube map, with direct and matcap mapping their maps (made from the placed
    /// environment when first needed); then the objects in front of the sky or the
    /// background colour.
    pub fn frame(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        camera: &Camera,
        opts: &FrameOptions,
    ) -> Result<(), GpuError> {
        let lookup = Lookup::of(opts.mapping, opts.cube_eye_space)?;
        self.begin_frame();
        self.prepare_maps(gpu, lookup)?;
        if lookup == Lookup::Sphere {
            let now = Mat3::from_mat4(camera.world_from_eye());
            let make = match opts.sphere {
                SphereMap::PerView { size } => Some((now, size)),
                SphereMap::ForView {
                    world_from_eye,
                    size,
                } => Some((world_from_eye, size)),
                SphereMap::Frozen { size } if self.maps.sphere.is_none() => Some((now, size)),
                SphereMap::Frozen { .. } | SphereMap::Given => None,
            };
            if let Some((rotation, size)) = make {
                if self.maps.sphere_for != Some((rotation, size)) {
                    self.draw_sphere_map(gpu, encoder, rotation, size)?;
                }
            }
        }
        if opts.mapping == Mapping::DynamicCube {
            self.draw_dynamic_cubes(gpu, encoder, opts.dynamic_size, opts.per_vertex)?;
        } else {
            self.clear_dynamic_cubes();
        }
        let pass = PassOptions {
            mapping: lookup,
            per_vertex: opts.per_vertex,
            sky: opts.background.is_none(),
            background: opts.background,
        };
        self.draw(gpu, encoder, target, camera, &pass)
    }

    /// Makes the lat-long map of direct mapping and the matcap from the placed environment
    /// when `lookup` needs them and they are not there yet.
    fn prepare_maps(&mut self, gpu: &Gpu, lookup: Lookup) -> Result<(), GpuError> {
        let Some((env, cube_size)) = &self.maps.placed else {
            return Ok(());
        };
        match lookup {
            Lookup::Direct if self.maps.latlong.is_none() => {
                let latlong = env.latlong_map(*cube_size);
                let v = view(
                    &upload_map(gpu, &latlong, "mirrorball lat-long map")?,
                    false,
                );
                self.maps.latlong = Some(v);
            }
            Lookup::Matcap if self.maps.matcap.is_none() => {
                env.map().check_matcap()?;
                let v = view(&upload_map(gpu, env.map(), "mirrorball matcap")?, false);
                self.maps.matcap = Some(v);
            }
            _ => {}
        }
        Ok(())
    }
}
