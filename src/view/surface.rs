//! The window's wgpu surface and its configuration: the format picked for the window, resizes,
//! and the next frame's texture, with an outdated surface configured again and a lost one made
//! again.

use anyhow::Result;
use mirrorball_gpu::{wgpu, Gpu, GpuError};
use std::sync::Arc;
use winit::window::Window;

/// The surface of the viewer's window, configured for the GPU that draws into it.
pub(super) struct WindowSurface {
    instance: wgpu::Instance,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The window the surface presents to (a lost surface is made again for it).
    window: Arc<Window>,
}

/// What asking the surface for the next frame gave.
pub(super) enum Acquired {
    /// The texture to draw the frame into.
    Frame(wgpu::SurfaceTexture),
    /// No frame this time: the surface timed out or is occluded, or it was outdated and has
    /// been configured again.
    Skip,
    /// No frame this time: the surface was lost and has been made again.
    Remade,
}

/// Makes the surface of `window` (a GPU is then picked that can present to it).
pub(super) fn create(
    instance: &wgpu::Instance,
    window: &Arc<Window>,
) -> Result<wgpu::Surface<'static>> {
    let surface = instance.create_surface(window.clone()).map_err(|e| {
        GpuError::Surface(format!(
            "cannot draw into the window ({e}): no Vulkan or OpenGL driver that presents to \
             this display? Install one (Debian: mesa-vulkan-drivers), or draw without a \
             window with `mirrorball render --gpu`"
        ))
    })?;
    Ok(surface)
}

impl WindowSurface {
    /// Configures `surface` for `gpu` at the window's size: a format that is not sRGB where
    /// the adapter offers one, presented in order (FIFO), and readable (for grabs) where the
    /// surface allows it.
    pub(super) fn new(
        instance: wgpu::Instance,
        window: Arc<Window>,
        surface: wgpu::Surface<'static>,
        gpu: &Gpu,
    ) -> Result<WindowSurface> {
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or_else(|| {
                GpuError::Surface(format!(
                    "the adapter {} cannot present to this window",
                    gpu.info.name
                ))
            })?;
        let size = window.inner_size();
        // read back too, for grabs, where the surface allows it
        let usage =
            wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&gpu.device, &config);
        Ok(WindowSurface {
            instance,
            surface,
            config,
            window,
        })
    }

    /// The size the surface is configured for (0 in either direction while the window is
    /// minimised).
    pub(super) fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    pub(super) fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    /// Whether the surface's textures can be copied out (for grabs of the window).
    pub(super) fn can_read_back(&self) -> bool {
        self.config.usage.contains(wgpu::TextureUsages::COPY_SRC)
    }

    /// Takes the window's new size, and configures the surface for it unless it is empty.
    pub(super) fn resize(&mut self, device: &wgpu::Device, width: u32, height: u32) {
        self.config.width = width;
        self.config.height = height;
        if width > 0 && height > 0 {
            self.surface.configure(device, &self.config);
        }
    }

    /// The texture to draw the next frame into, or why there is none this time; an error where
    /// the surface gives none for another reason, or a lost one cannot be made again.
    pub(super) fn acquire(&mut self, device: &wgpu::Device) -> Result<Acquired> {
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Ok(Acquired::Frame(t)),
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                Ok(Acquired::Skip)
            }
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(device, &self.config);
                Ok(Acquired::Skip)
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                // a lost surface is made again for the same window
                self.surface = self
                    .instance
                    .create_surface(self.window.clone())
                    .map_err(|e| GpuError::Surface(format!("lost, then {e}")))?;
                self.surface.configure(device, &self.config);
                Ok(Acquired::Remade)
            }
            other => Err(GpuError::Surface(format!("cannot get the next frame: {other:?}")).into()),
        }
    }
}
