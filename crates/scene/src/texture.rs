//! Textures: loading image files as linear light, decoding images embedded in models, and
//! the bilinear sampler of base colour textures.
//!
//! Texture coordinates follow glTF: `u = 0` is the left edge and `v = 0` the top edge of the
//! image (the first stored row), `u = 1` and `v = 1` the right and bottom edges. Texel `(i, j)`
//! is centred at `((i + 0.5) / W, (j + 0.5) / H)`. Sampling is bilinear between the four
//! nearest texel centres and wraps (repeats) in both directions, so `u` and `u + 1` sample the
//! same colour; this is glTF's default sampler (`REPEAT`, linear), which mirrorball applies
//! to every texture (a model's own sampler settings are not read).
//!
//! Files are read by [`mirrorball_io::read_image`] (PNG and JPEG decoded with the exact sRGB
//! curve, HDR and EXR linear). Images inside a glTF file (a buffer view or a `data:` URI) are
//! PNG or JPEG; they are decoded here with the `image` crate, colour channels through the
//! sRGB curve (glTF's base colour textures are sRGB-encoded), alpha linear.

use crate::files::Refusal;
use crate::SceneError;
use glam::{Vec2, Vec4};
use mirrorball_core::Image;
use std::path::Path;

/// The largest texture accepted, in texels (8192 x 8192).
pub const MAX_TEXTURE_TEXELS: u64 = 1 << 26;

/// The largest texture file read, in bytes (2 GiB: more than any image format mirrorball
/// reads needs for [`MAX_TEXTURE_TEXELS`] texels).
pub const MAX_TEXTURE_BYTES: u64 = 2 << 30;

/// Reads the texture file `path` as a linear-light image. Only a regular file (symbolic
/// links followed) of at most [`MAX_TEXTURE_BYTES`] is read.
pub fn load_texture(path: &Path) -> Result<Image, SceneError> {
    load_texture_within(path, MAX_TEXTURE_TEXELS)
}

/// [`load_texture`] with at most `max_texels` texels.
pub(crate) fn load_texture_within(path: &Path, max_texels: u64) -> Result<Image, SceneError> {
    let refuse = |message: String| SceneError::Texture {
        path: path.to_path_buf(),
        message,
    };
    match crate::files::regular_len(path) {
        Ok(len) if len > MAX_TEXTURE_BYTES => {
            return Err(refuse(format!(
                "the file holds {len} bytes, more than the {MAX_TEXTURE_BYTES} bytes a texture \
                 may hold"
            )))
        }
        Ok(_) => {}
        Err(Refusal::Io(e)) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(refuse("the file does not exist".into()))
        }
        Err(Refusal::Io(e)) => return Err(refuse(e.to_string())),
        Err(Refusal::NotRegular(kind)) => {
            return Err(refuse(format!("not a regular file ({kind})")))
        }
    }
    mirrorball_io::read_image(path, max_texels).map_err(SceneError::Image)
}

/// Decodes a PNG or JPEG held in memory (`name` says where it came from, for errors) to a
/// linear-light image, as `mirrorball_io` decodes files: 8- and 16-bit colour through the
/// sRGB curve, alpha linear.
pub fn decode_texture(bytes: &[u8], name: &Path) -> Result<Image, SceneError> {
    decode_texture_within(bytes, name, MAX_TEXTURE_TEXELS)
}

/// [`decode_texture`] with at most `max_texels` texels.
pub(crate) fn decode_texture_within(
    bytes: &[u8],
    name: &Path,
    max_texels: u64,
) -> Result<Image, SceneError> {
    mirrorball_io::decode_image(bytes, name, max_texels).map_err(SceneError::Image)
}

/// A texture that holds data, not colour (glTF's metallic-roughness): the stored values of an
/// 8- or 16-bit image, which loading turned to linear light through the sRGB curve, put
/// back; a floating-point image (`float`: HDR or EXR) as it is.
pub fn as_data(image: &Image, float: bool) -> Image {
    if float {
        return image.clone();
    }
    let texels = image
        .texels()
        .iter()
        .map(|t| mirrorball_core::srgb::linear_to_srgb(t.truncate()).extend(t.w))
        .collect();
    Image::from_texels(image.width(), image.height(), texels)
        .unwrap_or_else(|| unreachable!("the same size"))
}

/// Whether a texture file holds floating-point values (HDR, EXR), by its extension.
pub fn is_float_file(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    ["hdr", "exr", "pic"]
        .iter()
        .any(|x| ext.eq_ignore_ascii_case(x))
}

/// The bilinear, repeating sample of `image` at `uv` (`v = 0` the top row; see the module
/// docs). An empty image samples as white; a non-finite `uv` as the first texel.
#[inline]
pub fn sample_bilinear_repeat(image: &Image, uv: Vec2) -> Vec4 {
    let (w, h) = (image.width() as i64, image.height() as i64);
    if w == 0 || h == 0 {
        return Vec4::ONE;
    }
    if !uv.is_finite() {
        return image.get(0, 0);
    }
    let x = uv.x * w as f32 - 0.5;
    let y = uv.y * h as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    // Far-out coordinates lose their fraction in f32 but stay in range after wrapping.
    let i0 = (x0 as i64).rem_euclid(w);
    let j0 = (y0 as i64).rem_euclid(h);
    let i1 = (i0 + 1) % w;
    let j1 = (j0 + 1) % h;
    let t = |i: i64, j: i64| image.get(i as u32, j as u32);
    let top = t(i0, j0).lerp(t(i1, j0), fx);
    let bottom = t(i0, j1).lerp(t(i1, j1), fx);
    top.lerp(bottom, fy)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Image {
        // 2 x 2: top row red, green; bottom row blue, white.
        Image::from_texels(
            2,
            2,
            vec![
                Vec4::new(1.0, 0.0, 0.0, 1.0),
                Vec4::new(0.0, 1.0, 0.0, 1.0),
                Vec4::new(0.0, 0.0, 1.0, 1.0),
                Vec4::ONE,
            ],
        )
        .unwrap()
    }

    #[test]
    fn texel_centres_sample_exactly_and_v_zero_is_the_top() {
        let img = checker();
        assert_eq!(
            sample_bilinear_repeat(&img, Vec2::new(0.25, 0.25)),
            img.get(0, 0)
        );
        assert_eq!(
            sample_bilinear_repeat(&img, Vec2::new(0.75, 0.25)),
            img.get(1, 0)
        );
        assert_eq!(
            sample_bilinear_repeat(&img, Vec2::new(0.25, 0.75)),
            img.get(0, 1)
        );
        // Half way between the two top texels.
        let mid = sample_bilinear_repeat(&img, Vec2::new(0.5, 0.25));
        assert!(
            (mid - Vec4::new(0.5, 0.5, 0.0, 1.0)).length() < 1e-6,
            "{mid}"
        );
    }

    #[test]
    fn sampling_repeats() {
        let img = checker();
        for uv in [
            Vec2::new(0.1, 0.3),
            Vec2::new(0.9, 0.95),
            Vec2::new(0.0, 0.0),
        ] {
            let a = sample_bilinear_repeat(&img, uv);
            for shift in [Vec2::new(1.0, 0.0), Vec2::new(-2.0, 3.0)] {
                let b = sample_bilinear_repeat(&img, uv + shift);
                assert!((a - b).length() < 1e-5, "{uv}: {a} vs {b}");
            }
        }
        // The left edge blends the first and last columns.
        let edge = sample_bilinear_repeat(&img, Vec2::new(0.0, 0.25));
        assert!(
            (edge - Vec4::new(0.5, 0.5, 0.0, 1.0)).length() < 1e-6,
            "{edge}"
        );
        assert!(sample_bilinear_repeat(&img, Vec2::NAN).is_finite());
    }

    #[test]
    fn missing_texture_names_the_file() {
        let e = load_texture(Path::new("no/such/wood.png"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "texture no/such/wood.png: the file does not exist");
        let e = load_texture(Path::new("/dev/zero"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "texture /dev/zero: not a regular file (a character device)"
        );
    }

    #[test]
    fn embedded_png_decodes_with_the_srgb_curve() {
        let mut png = Vec::new();
        let img =
            image::RgbaImage::from_raw(2, 1, vec![255, 128, 0, 255, 10, 20, 30, 128]).unwrap();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let d = decode_texture(&png, Path::new("model.glb#image0")).unwrap();
        assert_eq!((d.width(), d.height()), (2, 1));
        let t = d.get(0, 0);
        assert_eq!(t.x, 1.0);
        assert!((t.y - 0.2158605).abs() < 1e-5, "{t}"); // sRGB 128 -> 0.2158605
        assert!((d.get(1, 0).w - 128.0 / 255.0).abs() < 1e-6);
        let e = decode_texture(b"not an image", Path::new("m.glb#image1")).unwrap_err();
        let e = e.to_string();
        assert!(
            e.starts_with("m.glb#image1: not an HDR, EXR, PNG or JPEG"),
            "{e}"
        );
    }
}
