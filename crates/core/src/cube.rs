//! Cube map projection, with the OpenGL / Vulkan / Direct3D / KTX face table and no flips.
//!
//! Faces are numbered +X, -X, +Y, -Y, +Z, -Z (0..5). A direction `r` selects the face of its
//! largest absolute component (ties: X before Y before Z); then, with `ma` that component,
//!
//! | face | sc  | tc  |
//! |------|-----|-----|
//! | +X   | -rz | -ry |
//! | -X   | +rz | -ry |
//! | +Y   | +rx | +rz |
//! | -Y   | +rx | -rz |
//! | +Z   | +rx | -ry |
//! | -Z   | -rx | -ry |
//!
//! and `s = (sc/|ma| + 1)/2`, `t = (tc/|ma| + 1)/2`, with `t` growing down the stored face
//! (row 0 has `t` near 0). This is exactly what a GPU's cube sampler does, so a face written here
//! and bound as a cube texture reproduces the environment.
//!
//! In memory a cube map of face size `N` is one `N` x `6N` image: the faces stacked top to
//! bottom in face order.

use glam::DVec3;

/// File-name tokens of the faces, in face order.
pub const FACE_TOKENS: [&str; 6] = ["posx", "negx", "posy", "negy", "posz", "negz"];

/// Short names of the faces, in face order.
pub const FACE_NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

/// The face a direction falls on (ties: X before Y before Z).
#[inline]
pub fn face_of(r: DVec3) -> u8 {
    let a = r.abs();
    if a.x >= a.y && a.x >= a.z {
        if r.x >= 0.0 {
            0
        } else {
            1
        }
    } else if a.y >= a.z {
        if r.y >= 0.0 {
            2
        } else {
            3
        }
    } else if r.z >= 0.0 {
        4
    } else {
        5
    }
}

/// `(sc, tc, |ma|)` of a direction on a given face (the table above).
#[inline]
pub fn face_sc_tc_ma(face: u8, r: DVec3) -> (f64, f64, f64) {
    match face {
        0 => (-r.z, -r.y, r.x.abs()),
        1 => (r.z, -r.y, r.x.abs()),
        2 => (r.x, r.z, r.y.abs()),
        3 => (r.x, -r.z, r.y.abs()),
        4 => (r.x, -r.y, r.z.abs()),
        _ => (-r.x, -r.y, r.z.abs()),
    }
}

/// Face and `(s, t)` of a direction. `s` and `t` lie in `[0, 1]`.
#[inline]
pub fn dir_to_face_st(r: DVec3) -> (u8, f64, f64) {
    let face = face_of(r);
    let (sc, tc, ma) = face_sc_tc_ma(face, r);
    (face, (sc / ma + 1.0) * 0.5, (tc / ma + 1.0) * 0.5)
}

/// The (not normalised) direction through point `(a, b) = (2s - 1, 2t - 1)` of a face's plane.
/// `a` and `b` may lie outside `[-1, 1]`: the point is then on the face's plane extended.
#[inline]
pub fn face_ab_to_dir(face: u8, a: f64, b: f64) -> DVec3 {
    match face {
        0 => DVec3::new(1.0, -b, -a),
        1 => DVec3::new(-1.0, -b, a),
        2 => DVec3::new(a, 1.0, b),
        3 => DVec3::new(a, -1.0, -b),
        4 => DVec3::new(a, -b, 1.0),
        _ => DVec3::new(-a, -b, -1.0),
    }
}

/// [`face_ab_to_dir`] in single precision.
#[inline(always)]
pub fn face_ab_to_dir_f32(face: u8, a: f32, b: f32) -> [f32; 3] {
    match face {
        0 => [1.0, -b, -a],
        1 => [-1.0, -b, a],
        2 => [a, 1.0, b],
        3 => [a, -1.0, -b],
        4 => [a, -b, 1.0],
        _ => [-a, -b, -1.0],
    }
}

/// The unit direction at `(s, t)` of a face.
#[inline]
pub fn face_st_to_dir(face: u8, s: f64, t: f64) -> DVec3 {
    face_ab_to_dir(face, 2.0 * s - 1.0, 2.0 * t - 1.0).normalize()
}

/// Solid angle per unit area of `(s, t)`: `4 / (1 + a^2 + b^2)^(3/2)`.
#[inline]
pub fn density(s: f64, t: f64) -> f64 {
    let a = 2.0 * s - 1.0;
    let b = 2.0 * t - 1.0;
    let q = 1.0 + a * a + b * b;
    4.0 / (q * q.sqrt())
}

fn area_corner(a: f64, b: f64) -> f64 {
    (a * b).atan2((a * a + b * b + 1.0).sqrt())
}

/// Exact solid angle of texel `(i, j)` of an `n`-texel face.
pub fn texel_solid_angle(i: u32, j: u32, n: u32) -> f64 {
    let step = 2.0 / n as f64;
    let a0 = -1.0 + i as f64 * step;
    let b0 = -1.0 + j as f64 * step;
    let (a1, b1) = (a0 + step, b0 + step);
    area_corner(a1, b1) - area_corner(a0, b1) - area_corner(a1, b0) + area_corner(a0, b0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_example_selects_pos_x() {
        let (f, s, t) = dir_to_face_st(DVec3::new(5.0, -1.0, 2.0));
        assert_eq!(f, 0);
        assert!(
            (s - 0.3).abs() < 1e-12 && (t - 0.6).abs() < 1e-12,
            "{s} {t}"
        );
    }

    #[test]
    fn texel_solid_angles_sum_to_sphere() {
        let n = 16;
        let mut total = 0.0;
        for j in 0..n {
            for i in 0..n {
                total += texel_solid_angle(i, j, n);
            }
        }
        let err = (total * 6.0 - 4.0 * std::f64::consts::PI).abs();
        assert!(err < 1e-12, "sum {total} off by {err}");
    }
}
