//! Uploads of maps and textures: environment maps with all their levels (a cube map as six
//! layers), base colour textures (8-bit sRGB where that holds them exactly), the textures that
//! passes draw into, and their views.

use crate::{Gpu, GpuError};
use glam::Vec4;
use mirrorball_core::{EnvMap, Image, Projection};
use wgpu::util::DeviceExt;

/// The format maps are uploaded in: 32-bit float where the device filters it, else 16-bit.
pub(crate) fn map_format(gpu: &Gpu) -> wgpu::TextureFormat {
    if gpu.float32_filterable {
        wgpu::TextureFormat::Rgba32Float
    } else {
        wgpu::TextureFormat::Rgba16Float
    }
}

/// `texels` in the upload format ([`map_format`]).
pub(crate) fn texel_bytes(gpu: &Gpu, texels: &[Vec4]) -> Vec<u8> {
    if gpu.float32_filterable {
        bytemuck::cast_slice(texels).to_vec()
    } else {
        texels
            .iter()
            .flat_map(|t| t.to_array().map(|v| half::f16::from_f32(v).to_bits()))
            .flat_map(|h| h.to_le_bytes())
            .collect()
    }
}

/// Uploads every level of `map` (a 2D map, or a cube map as six layers).
pub(crate) fn upload_map(gpu: &Gpu, map: &EnvMap, label: &str) -> Result<wgpu::Texture, GpuError> {
    let cube = map.projection() == Projection::Cube;
    let (w, h) = map.face_size(0);
    let max = gpu.device.limits().max_texture_dimension_2d;
    if w > max || h > max {
        return Err(GpuError::TooLarge {
            what: format!("the {label} texture"),
            size: format!("{w}x{h} texels"),
            limit: max,
        });
    }
    let layers = if cube { 6 } else { 1 };
    // layer major: every level of layer 0, then of layer 1, ...
    let mut data = Vec::new();
    for layer in 0..layers {
        for level in 0..map.levels().len() {
            let img = map.levels()[level].texels();
            let (lw, lh) = map.face_size(level);
            let n = (lw * lh) as usize;
            let start = layer as usize * n;
            data.extend(texel_bytes(gpu, &img[start..start + n]));
        }
    }
    Ok(gpu.device.create_texture_with_data(
        &gpu.queue,
        &wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: layers,
            },
            mip_level_count: map.levels().len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: map_format(gpu),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &data,
    ))
}

/// `Ok` when `map` is of projection `want`, else an error saying what `what` needs.
pub(crate) fn expect_projection(
    map: &EnvMap,
    want: Projection,
    what: &'static str,
) -> Result<(), GpuError> {
    if map.projection() == want {
        Ok(())
    } else {
        Err(GpuError::WrongProjection {
            what,
            want,
            got: map.projection(),
        })
    }
}

/// A `w` x `h` texture of `layers` layers, one level, that passes draw into.
pub(crate) fn pass_texture(
    gpu: &Gpu,
    label: &str,
    (w, h, layers): (u32, u32, u32),
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// The 8-bit sRGB bytes of `img` when they hold it exactly (a texture read from an 8-bit PNG
/// or JPEG), else `None`.
fn srgb8_bytes(img: &Image) -> Option<Vec<u8>> {
    use mirrorball_core::srgb::{linear_to_srgb, srgb_to_linear};
    let mut out = Vec::with_capacity(img.texels().len() * 4);
    for t in img.texels() {
        let e = (linear_to_srgb(t.truncate()) * 255.0).round();
        if !e.is_finite() || e.min_element() < 0.0 || e.max_element() > 255.0 {
            return None;
        }
        let back = srgb_to_linear(e / 255.0);
        let a = (t.w * 255.0).round();
        if (back - t.truncate()).abs().max_element() > 1e-6 || (a / 255.0 - t.w).abs() > 1e-6 {
            return None;
        }
        out.extend([e.x as u8, e.y as u8, e.z as u8, a as u8]);
    }
    Some(out)
}

/// A base colour texture: 8-bit sRGB when that holds it exactly (the GPU decodes before it
/// filters, as the CPU filters linear values), else float.
pub(crate) fn upload_base_texture(gpu: &Gpu, img: &Image) -> Result<wgpu::Texture, GpuError> {
    let (w, h) = (img.width(), img.height());
    let max = gpu.device.limits().max_texture_dimension_2d;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(GpuError::TooLarge {
            what: "a base colour texture".into(),
            size: format!("{w}x{h} texels"),
            limit: max,
        });
    }
    let (format, data) = match srgb8_bytes(img) {
        Some(bytes) => (wgpu::TextureFormat::Rgba8UnormSrgb, bytes),
        None => (map_format(gpu), texel_bytes(gpu, img.texels())),
    };
    Ok(gpu.device.create_texture_with_data(
        &gpu.queue,
        &wgpu::TextureDescriptor {
            label: Some("mirrorball base colour"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &data,
    ))
}

/// The view of every level and layer of `tex`: a cube, or 2D.
pub(crate) fn view(tex: &wgpu::Texture, cube: bool) -> wgpu::TextureView {
    view_as(
        tex,
        if cube {
            wgpu::TextureViewDimension::Cube
        } else {
            wgpu::TextureViewDimension::D2
        },
    )
}

/// A view of `tex` of dimension `dim`.
pub(crate) fn view_as(tex: &wgpu::Texture, dim: wgpu::TextureViewDimension) -> wgpu::TextureView {
    tex.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(dim),
        ..wgpu::TextureViewDescriptor::default()
    })
}
