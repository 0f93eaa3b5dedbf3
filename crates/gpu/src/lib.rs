//! mirrorball-gpu: environment mapping on the GPU through wgpu.
//!
//! [`Gpu`] opens a headless device (Vulkan, or OpenGL through EGL) without a window; with no
//! adapter at all it says so and suggests the CPU renderer or Mesa's lavapipe. [`CubeSampler`]
//! uploads a cube map exactly as mirrorball stores it (faces +X, -X, +Y, -Y, +Z, -Z as the six
//! layers of a cube texture, rows top first) and samples it in directions with the GPU's own
//! cube sampler: the check that mirrorball's face table is the one GPUs use.
//!
//! [`SceneRenderer`] keeps a [`mirrorball_scene::RenderScene`] on the GPU and draws it with
//! the lecture's GLSL shaders, one [`SceneRenderer::frame`] at a time, into a
//! [`RenderTarget`] or a window's surface:
//!
//! ```
//! use mirrorball_gpu::{FrameOptions, Gpu, RenderTarget, SceneRenderer, SphereMap};
//! use mirrorball_scene::{Mapping, Overrides, Scene};
//! let scene = Scene::open("teapot")?.resolve(&Overrides::default())?;
//! let Ok(gpu) = Gpu::new() else { return Ok(()) }; // no GPU adapter here: nothing to show
//! let target = RenderTarget::new(&gpu, scene.camera.width, scene.camera.height, 4)?;
//! let mut renderer = SceneRenderer::for_scene(&gpu, &scene, 512, 1 << 28)?;
//! let opts = FrameOptions {
//!     mapping: Mapping::Sphere,
//!     cube_eye_space: false,
//!     per_vertex: true,
//!     sphere: SphereMap::PerView { size: 512 },
//!     dynamic_size: 256,
//!     background: None,
//! };
//! let mut encoder = gpu.device.create_command_encoder(&Default::default());
//! renderer.frame(&gpu, &mut encoder, &target, &scene.camera, &opts)?;
//! gpu.queue.submit([encoder.finish()]);
//! let picture = target.read(&gpu)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

mod bindings;
mod cube_sampler;
mod device;
mod frame;
mod lighting;
mod local_probes;
mod oneshot;
mod passes;
mod pipelines;
mod present;
mod read_back;
mod renderer;
mod target;
mod upload;

pub use cube_sampler::CubeSampler;
pub use device::{Gpu, GpuError};
pub use local_probes::MAX_PROBES;
pub use oneshot::{dynamic_cubes, render, render_each, sphere_map_for};
pub use present::{Curve, Present};
pub use read_back::ReadBack;
pub use renderer::{FrameOptions, GpuRenderOptions, SceneRenderer, SphereMap};
pub use target::RenderTarget;
/// The wgpu this crate draws with, for callers that record their own commands.
pub use wgpu;
