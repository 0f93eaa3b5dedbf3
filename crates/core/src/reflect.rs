//! Reflection vectors and the lookups of environment mapping.
//!
//! The reflection of the eye vector `e` (unit, from the eye to the surface point) about the unit
//! normal `n` is `r = e - 2 n (n . e)`, GLSL's `reflect(e, n)`. Sphere mapping computes it in eye
//! space and indexes the map with `m = 2 sqrt(rx^2 + ry^2 + (rz + 1)^2)`, `s = rx/m + 1/2`,
//! `t = ry/m + 1/2`; cube and lat-long mapping compute it in world space and index by direction.
//! In world space the camera position comes from the view matrix `V` (eye from world) as
//! `C = -transpose(mat3(V)) * V[3].xyz`.

use glam::{Mat3, Mat4, Vec2, Vec3};

/// `r = e - 2 n (n . e)`.
#[inline]
pub fn reflect(e: Vec3, n: Vec3) -> Vec3 {
    e - 2.0 * n * n.dot(e)
}

/// The sphere map's `(s, t)` of an eye-space reflection vector, exactly the seed's vertex
/// shader: `m = 2 sqrt(rx^2 + ry^2 + (rz+1)^2)`, `s = rx/m + 0.5`, `t = ry/m + 0.5` (`t`
/// upwards). At `r = -Z`, where `m = 0`, the result is the rim point `(1, 0.5)`.
#[inline]
pub fn sphere_map_st(r: Vec3) -> Vec2 {
    let m = 2.0 * (r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0)).sqrt();
    if m > 0.0 {
        Vec2::new(r.x / m + 0.5, r.y / m + 0.5)
    } else {
        Vec2::new(1.0, 0.5)
    }
}

/// The matcap lookup of an eye-space normal: `uv = n.xy / 2 + 1/2` (`v` upwards).
#[inline]
pub fn matcap_uv(n_eye: Vec3) -> Vec2 {
    Vec2::new(n_eye.x * 0.5 + 0.5, n_eye.y * 0.5 + 0.5)
}

/// The cube face (0..5 = +X, -X, +Y, -Y, +Z, -Z) and `(s, t)` of a world-space direction.
#[inline]
pub fn cube_face_st(r: Vec3) -> (u8, f32, f32) {
    let (f, s, t) = crate::cube::dir_to_face_st(r.as_dvec3());
    (f, s as f32, t as f32)
}

/// The camera's world position from a view matrix (eye from world):
/// `C = -transpose(mat3(V)) * V[3].xyz`.
#[inline]
pub fn camera_position(view: Mat4) -> Vec3 {
    -(Mat3::from_mat4(view).transpose() * view.w_axis.truncate())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect_matches_glsl() {
        let e = Vec3::new(1.0, -1.0, 0.0).normalize();
        let r = reflect(e, Vec3::Y);
        assert!((r - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
        assert!((r - e.reflect(Vec3::Y)).length() < 1e-6);
    }

    #[test]
    fn camera_position_from_look_at() {
        let eye = Vec3::new(1.0, 2.0, 5.0);
        let v = glam::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y);
        assert!((camera_position(v) - eye).length() < 1e-5);
    }

    #[test]
    fn sphere_map_centre_and_rim() {
        assert_eq!(sphere_map_st(Vec3::Z), Vec2::new(0.5, 0.5));
        let s = sphere_map_st(Vec3::X);
        assert!((s.x - 0.853_553_4).abs() < 1e-6 && (s.y - 0.5).abs() < 1e-6);
    }
}
