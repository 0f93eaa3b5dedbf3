//! DDS files with the DX10 header (through the `ddsfile` crate): cube maps (the cube flag, six
//! array layers) or 2D textures, with every level, in the DXGI formats R16G16B16A16_FLOAT,
//! R32G32B32A32_FLOAT, R11G11B10_FLOAT, R9G9B9E5_SHAREDEXP and BC6H_UF16. Faces are +X, -X, +Y, -Y, +Z,
//! -Z (Direct3D's order), rows top first; the data hold each face with all its levels.

use crate::gpu_format::GpuFormat;
use crate::ktx2::Texture;
use ddsfile::{AlphaMode, D3D10ResourceDimension, Dds, DxgiFormat, NewDxgiParams};

/// The DXGI format of `f`.
pub fn dxgi_format(f: GpuFormat) -> DxgiFormat {
    match f {
        GpuFormat::Rgba16f => DxgiFormat::R16G16B16A16_Float,
        GpuFormat::Rgba32f => DxgiFormat::R32G32B32A32_Float,
        GpuFormat::B10g11r11 => DxgiFormat::R11G11B10_Float,
        GpuFormat::Rgb9e5 => DxgiFormat::R9G9B9E5_SharedExp,
        GpuFormat::Bc6h => DxgiFormat::BC6H_UF16,
    }
}

/// Encodes `tex` as a DDS file.
pub fn encode(tex: &Texture) -> Result<Vec<u8>, String> {
    let (w, h) = tex.size();
    let faces = tex.faces() as u32;
    let mut dds = Dds::new_dxgi(NewDxgiParams {
        height: h,
        width: w,
        depth: None,
        format: dxgi_format(tex.format),
        mipmap_levels: Some(tex.levels.len() as u32),
        array_layers: (faces == 6).then_some(6),
        caps2: None,
        is_cubemap: faces == 6,
        resource_dimension: D3D10ResourceDimension::Texture2D,
        alpha_mode: if tex.format.has_alpha() {
            AlphaMode::Straight
        } else {
            AlphaMode::Opaque
        },
    })
    .map_err(|e| e.to_string())?;
    for f in 0..faces {
        let mut data = Vec::new();
        for level in &tex.levels {
            tex.format.encode_image(&level[f as usize], &mut data);
        }
        let slot = dds.get_mut_data(f).map_err(|e| e.to_string())?;
        if slot.len() != data.len() {
            return Err(format!(
                "internal error: a face takes {} bytes, the DDS layout {}",
                data.len(),
                slot.len()
            ));
        }
        slot.copy_from_slice(&data);
    }
    let mut out = Vec::new();
    dds.write(&mut out).map_err(|e| e.to_string())?;
    Ok(out)
}
