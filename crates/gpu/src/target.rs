//! What frames are drawn into and read back from: [`RenderTarget`] (colour, resolve and depth
//! textures), the attachments of one pass, and the read-back of a float texture as an
//! [`Image`].

use crate::upload::{pass_texture, view};
use crate::{Gpu, GpuError, ReadBack};
use glam::Vec4;
use mirrorball_core::Image;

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

    /// A pass drawing into the target: into the multisampled texture resolved into the
    /// picture with MSAA, else into the picture itself.
    pub(crate) fn attachments(&self) -> Attachments<'_> {
        let (color, resolve) = match &self.msaa {
            Some(m) => (m, Some(&self.resolved_view)),
            None => (&self.resolved_view, None),
        };
        Attachments {
            color,
            resolve,
            depth: &self.depth,
            format: self.format,
            samples: self.samples,
        }
    }
}

/// What one pass draws into.
pub(crate) struct Attachments<'a> {
    /// The colour attachment (multisampled with MSAA).
    pub(crate) color: &'a wgpu::TextureView,
    /// The single-sample texture the colour is resolved into, with MSAA.
    pub(crate) resolve: Option<&'a wgpu::TextureView>,
    /// The depth buffer (`Depth24Plus`, as many samples as the colour).
    pub(crate) depth: &'a wgpu::TextureView,
    /// The colour format.
    pub(crate) format: wgpu::TextureFormat,
    /// Samples per pixel.
    pub(crate) samples: u32,
}

/// Copies layer `layer` of `texture` (level 0, `w` x `h`, `Rgba32Float` or `Rgba16Float`) into
/// an image.
pub(crate) fn read_texture(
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
