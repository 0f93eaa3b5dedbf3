//! How an environment map is laid out in one image (or six).
//!
//! A [`Layout`] is a projection plus, for cube maps, the arrangement of the six faces. With
//! face size `N` (faces +X -X +Y -Y +Z -Z, each stored unrotated after the OpenGL / Vulkan /
//! D3D / KTX face table):
//!
//! - `cube` ([`Layout::Faces`]): six files named by a `{face}` pattern
//!   (posx negx posy negy posz negz), or one `N` x `6N` image with the faces stacked top to
//!   bottom, which is how [`EnvMap`] stores a cube map in memory;
//! - `hcross`, `4N` x `3N`: row 0 `. +Y . .`; row 1 `-X +Z +X -Z`; row 2 `. -Y . .`;
//! - `vcross`, `3N` x `4N`: row 0 `. +Y .`; row 1 `-X +Z +X`; row 2 `. -Y .`; row 3 `. -Z .`,
//!   with -Z turned by 180 degrees so that it touches -Y along its edge as on the sphere;
//! - `hstrip`, `6N` x `N`, and `vstrip`, `N` x `6N`: the faces in face order.
//!
//! Empty cells of a cross are black with alpha 0. Texels that touch in a cross touch on the
//! sphere, so no seam inside a cross is a jump.

use crate::error::{LayoutError, UnknownName};
use glam::Vec4;
use mirrorball_core::{EnvMap, Image, Projection};
use std::fmt;
use std::str::FromStr;

/// How an environment map is stored in an image file (or six files).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layout {
    /// Equirectangular, 2:1.
    LatLong,
    /// Six cube faces: six files through a `{face}` pattern, or one `N` x `6N` stack.
    Faces,
    /// Horizontal cross, `4N` x `3N`.
    HCross,
    /// Vertical cross, `3N` x `4N`, -Z turned by 180 degrees.
    VCross,
    /// Horizontal strip, `6N` x `N`, faces in face order.
    HStrip,
    /// Vertical strip, `N` x `6N`, faces in face order.
    VStrip,
    /// GL_SPHERE_MAP mirror ball, square.
    Sphere,
    /// Debevec angular light probe, square.
    Angular,
    /// Octahedral equal-area, square.
    Octahedral,
}

/// Column and row (in faces) of each face, in face order, in each cross.
const HCROSS_CELLS: [(u32, u32); 6] = [(2, 1), (0, 1), (1, 0), (1, 2), (1, 1), (3, 1)];
const VCROSS_CELLS: [(u32, u32); 6] = [(2, 1), (0, 1), (1, 0), (1, 2), (1, 1), (1, 3)];
/// The vertical cross stores -Z (face 5) turned by 180 degrees.
const VCROSS_TURNED: usize = 5;

impl Layout {
    /// Every layout, in a fixed order.
    pub const ALL: [Layout; 9] = [
        Layout::LatLong,
        Layout::Faces,
        Layout::HCross,
        Layout::VCross,
        Layout::HStrip,
        Layout::VStrip,
        Layout::Sphere,
        Layout::Angular,
        Layout::Octahedral,
    ];

    const NAMES: [&'static str; 9] = [
        "latlong",
        "cube",
        "hcross",
        "vcross",
        "hstrip",
        "vstrip",
        "sphere",
        "angular",
        "octahedral",
    ];

    /// The projection stored in this layout.
    pub fn projection(self) -> Projection {
        match self {
            Layout::LatLong => Projection::LatLong,
            Layout::Faces | Layout::HCross | Layout::VCross | Layout::HStrip | Layout::VStrip => {
                Projection::Cube
            }
            Layout::Sphere => Projection::Sphere,
            Layout::Angular => Projection::Angular,
            Layout::Octahedral => Projection::Octahedral,
        }
    }

    /// The name as the command line spells it (`latlong`, `cube`, `hcross`, ...).
    pub fn name(self) -> &'static str {
        let k = Layout::ALL.iter().position(|&l| l == self).unwrap_or(0);
        Layout::NAMES[k]
    }

    /// True for the cube layouts (faces, crosses, strips).
    pub fn is_cube(self) -> bool {
        self.projection() == Projection::Cube
    }

    /// The image size, in face sizes, of a cube layout (`(4, 3)` for the horizontal cross);
    /// `None` for the other layouts.
    fn cube_cells(self) -> Option<(u32, u32)> {
        match self {
            Layout::Faces | Layout::VStrip => Some((1, 6)),
            Layout::HStrip => Some((6, 1)),
            Layout::HCross => Some((4, 3)),
            Layout::VCross => Some((3, 4)),
            _ => None,
        }
    }

    /// Where face `k` of a cube layout sits, in face sizes from the top left.
    fn cell(self, k: usize) -> (u32, u32) {
        match self {
            Layout::HCross => HCROSS_CELLS[k],
            Layout::VCross => VCROSS_CELLS[k],
            Layout::HStrip => (k as u32, 0),
            _ => (0, k as u32),
        }
    }
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Layout {
    type Err = UnknownName;

    /// Parses a layout name: `latlong`, `cube`, `hcross`, `vcross`, `hstrip`, `vstrip`,
    /// `sphere`, `angular` or `octahedral` (ASCII case ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase();
        Layout::NAMES
            .iter()
            .position(|&n| n == lower)
            .map(|k| Layout::ALL[k])
            .ok_or_else(|| UnknownName {
                what: "layout",
                name: s.to_string(),
                expected: &Layout::NAMES,
            })
    }
}

/// The layout an image of this size must have, where its shape says so: 2:1 lat-long,
/// 4:3 horizontal cross, 3:4 vertical cross, 6:1 horizontal strip, 1:6 vertical strip (each
/// with a whole face size). `None` for square images (a sphere, angular or octahedral map:
/// ambiguous) and for every other shape.
pub fn detect_layout(width: u32, height: u32) -> Option<Layout> {
    if width == 0 || height == 0 {
        return None;
    }
    let (w, h) = (width as u64, height as u64);
    let fits = |cw: u64, ch: u64| w % cw == 0 && h % ch == 0 && w / cw == h / ch;
    if w == 2 * h {
        Some(Layout::LatLong)
    } else if fits(4, 3) {
        Some(Layout::HCross)
    } else if fits(3, 4) {
        Some(Layout::VCross)
    } else if fits(6, 1) {
        Some(Layout::HStrip)
    } else if fits(1, 6) {
        Some(Layout::VStrip)
    } else {
        None
    }
}

/// Reads an image stored in `layout` as an environment map. Cube layouts become the `N` x `6N`
/// face stack. Fails when the image's size does not fit the layout exactly (aspect and a whole
/// face size).
pub fn image_to_env(img: Image, layout: Layout) -> Result<EnvMap, LayoutError> {
    let (w, h) = (img.width(), img.height());
    let shape_error = LayoutError::Shape {
        layout,
        width: w,
        height: h,
    };
    let Some((cw, ch)) = layout.cube_cells() else {
        return EnvMap::new(layout.projection(), img).map_err(|_| shape_error);
    };
    if w == 0 || h == 0 || w % cw != 0 || h % ch != 0 || w / cw != h / ch {
        return Err(shape_error);
    }
    if matches!(layout, Layout::Faces | Layout::VStrip) {
        return EnvMap::new(Projection::Cube, img).map_err(|_| shape_error);
    }
    let n = w / cw;
    let faces: [Image; 6] = std::array::from_fn(|k| {
        let (ci, cj) = layout.cell(k);
        let face = img.crop(ci * n, cj * n, n, n);
        if layout == Layout::VCross && k == VCROSS_TURNED {
            face.rotated_180()
        } else {
            face
        }
    });
    EnvMap::from_faces(&faces).map_err(|_| shape_error)
}

/// Level 0 of `map` as one image in `layout`: cube maps assembled into the cross or strip
/// ([`Layout::Faces`] gives the `N` x `6N` stack), empty cross cells black with alpha 0; any
/// other map's image as it is.
///
/// # Panics
///
/// When `layout` is a cube layout and `map` is not a cube map (resample it first; `write_env`
/// checks this and returns an error instead).
pub fn env_to_image(map: &EnvMap, layout: Layout) -> Image {
    let Some((cw, ch)) = layout.cube_cells() else {
        return map.base().clone();
    };
    assert!(
        map.projection() == Projection::Cube,
        "env_to_image: a {} map cannot be stored as {}",
        map.projection(),
        layout.name()
    );
    if matches!(layout, Layout::Faces | Layout::VStrip) {
        return map.base().clone();
    }
    let n = map.base().width();
    let mut out = Image::new(cw * n, ch * n, Vec4::ZERO);
    for k in 0..6 {
        let face = map.face(0, k as u8);
        let face = if layout == Layout::VCross && k == VCROSS_TURNED {
            face.rotated_180()
        } else {
            face
        };
        let (ci, cj) = layout.cell(k);
        out.paste(&face, ci * n, cj * n);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for l in Layout::ALL {
            assert_eq!(l.name().parse::<Layout>().unwrap(), l);
        }
        assert_eq!("CUBE".parse::<Layout>().unwrap(), Layout::Faces);
        let e = "cross".parse::<Layout>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown layout \"cross\" (expected one of: latlong, cube, hcross, vcross, hstrip, \
             vstrip, sphere, angular, octahedral)"
        );
    }

    #[test]
    fn projections_and_cubeness() {
        let cubes: Vec<_> = Layout::ALL.iter().filter(|l| l.is_cube()).collect();
        assert_eq!(cubes.len(), 5);
        assert_eq!(Layout::Octahedral.projection(), Projection::Octahedral);
        assert_eq!(Layout::HStrip.projection(), Projection::Cube);
    }

    #[test]
    fn cells_are_distinct_and_inside() {
        for l in Layout::ALL.into_iter().filter(|l| l.is_cube()) {
            let (cw, ch) = l.cube_cells().unwrap();
            let cells: Vec<_> = (0..6).map(|k| l.cell(k)).collect();
            for (k, &(i, j)) in cells.iter().enumerate() {
                assert!(i < cw && j < ch, "{l} face {k} at {i},{j}");
                assert!(!cells[..k].contains(&(i, j)), "{l} face {k} reuses a cell");
            }
        }
    }
}
