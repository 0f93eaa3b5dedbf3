//! Copying one layer of a texture into a mappable buffer and reading its bytes back.

use crate::{Gpu, GpuError};

/// A copy of level 0, layer `layer` of a texture, recorded into an encoder; after the encoder
/// is submitted, [`ReadBack::bytes`] waits for it and returns the texels.
pub struct ReadBack {
    buffer: wgpu::Buffer,
    row_bytes: usize,
    padded: usize,
    height: usize,
}

impl ReadBack {
    /// Records the copy of `texture`'s layer `layer` (`texel_bytes` bytes a texel).
    pub fn record(
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        layer: u32,
        texel_bytes: u32,
    ) -> ReadBack {
        let (w, h) = (texture.width(), texture.height());
        let row_bytes = w * texel_bytes;
        // rows of a buffer copy start at multiples of 256 bytes
        let padded = row_bytes.div_ceil(256) * 256;
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mirrorball read back"),
            size: padded as u64 * h as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: 0,
                    y: 0,
                    z: layer,
                },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        ReadBack {
            buffer,
            row_bytes: row_bytes as usize,
            padded: padded as usize,
            height: h as usize,
        }
    }

    /// The texels, rows top first, without the rows' padding (waits for the GPU).
    pub fn bytes(&self, gpu: &Gpu) -> Result<Vec<u8>, GpuError> {
        let data = gpu.read_back(&self.buffer)?;
        let mut out = Vec::with_capacity(self.row_bytes * self.height);
        for j in 0..self.height {
            out.extend_from_slice(&data[j * self.padded..j * self.padded + self.row_bytes]);
        }
        Ok(out)
    }
}
