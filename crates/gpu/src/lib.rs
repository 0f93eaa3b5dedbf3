//! mirrorball-gpu: environment mapping on the GPU through wgpu.
//!
//! [`Gpu`] opens a headless device (Vulkan, or OpenGL through EGL) without a window; with no
//! adapter at all it says so and suggests the CPU renderer or Mesa's lavapipe. [`CubeSampler`]
//! uploads a cube map exactly as mirrorball stores it (faces +X, -X, +Y, -Y, +Z, -Z as the six
//! layers of a cube texture, rows top first) and samples it in directions with the GPU's own
//! cube sampler: the check that mirrorball's face table is the one GPUs use.

#![deny(missing_docs)]

mod bindings;
mod cube_sampler;
mod device;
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
pub use oneshot::{dynamic_cubes, render, render_each, sphere_map_for};
pub use present::{Curve, Present};
pub use read_back::ReadBack;
pub use renderer::{FrameOptions, GpuMapping, GpuRenderOptions, SceneRenderer};
pub use target::RenderTarget;
/// The wgpu this crate draws with, for callers that record their own commands.
pub use wgpu;
