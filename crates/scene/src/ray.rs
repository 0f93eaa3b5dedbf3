//! Rays, ray-triangle intersection and hits.
//!
//! A ray is `origin + t dir`; hits are searched for `t` in an open interval `(t_min, t_max)`.
//! `dir` need not be unit length (then `t` is in units of `dir`), but camera rays have unit
//! directions, so their `t` is a distance.
//!
//! The triangle test is Möller and Trumbore's ("Fast, Minimum Storage Ray/Triangle
//! Intersection", 1997) in `f32`, on the triangle's first vertex `v0` and edges
//! `e1 = v1 - v0`, `e2 = v2 - v0`; both sides of a triangle are hit. The barycentric
//! coordinates `(u, v)` weigh `v1` and `v2`: the hit point is `(1 - u - v) v0 + u v1 + v v2`.
//! The test accepts barycentrics down to `-BARY_EPS` (and `u + v` up to `1 + BARY_EPS`), so a
//! ray through an edge shared by two triangles hits at least one of them despite rounding
//! (Möller-Trumbore is not watertight by itself); interpolation clamps them back into the
//! triangle.

use glam::Vec3;

/// How far outside a triangle, in barycentric units, a hit is still accepted.
pub const BARY_EPS: f32 = 1e-6;

/// A ray: the points `origin + t dir`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Its direction (unit length for camera rays; any non-zero length works).
    pub dir: Vec3,
}

impl Ray {
    /// The ray from `origin` along `dir`.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray { origin, dir }
    }

    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// The closest intersection of a ray with a scene's triangles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The ray parameter of the hit point.
    pub t: f32,
    /// The object (mesh) the triangle belongs to, as numbered when the BVH was built.
    pub object: u32,
    /// The triangle's index within its mesh.
    pub triangle: u32,
    /// Barycentric weight of the triangle's second vertex.
    pub u: f32,
    /// Barycentric weight of the triangle's third vertex.
    pub v: f32,
}

impl Hit {
    /// The barycentric weights `(w0, w1, w2)` of the three vertices, clamped into the triangle
    /// (non-negative, summing to 1).
    pub fn weights(&self) -> [f32; 3] {
        let u = self.u.max(0.0);
        let v = self.v.max(0.0);
        let s = u + v;
        let (u, v) = if s > 1.0 { (u / s, v / s) } else { (u, v) };
        [1.0 - u - v, u, v]
    }
}

/// Intersects `ray` with the triangle `v0 + u e1 + v e2`; returns `(t, u, v)` when the ray
/// hits it with `t_min < t < t_max`. Degenerate (zero-area) triangles are never hit.
#[inline(always)]
pub fn intersect_triangle(
    ray: &Ray,
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - v0;
    let u = s.dot(p) * inv;
    if !(-BARY_EPS..=1.0 + BARY_EPS).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.dir.dot(q) * inv;
    if v < -BARY_EPS || u + v > 1.0 + BARY_EPS {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_and_misses_outside() {
        let (v0, v1, v2) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let r = Ray::new(Vec3::new(0.25, 0.5, 2.0), Vec3::NEG_Z);
        let (t, u, v) = intersect_triangle(&r, v0, v1 - v0, v2 - v0, 0.0, 10.0).unwrap();
        assert!((t - 2.0).abs() < 1e-6 && (u - 0.25).abs() < 1e-6 && (v - 0.5).abs() < 1e-6);
        let p = r.at(t);
        assert!((p - (v0 * (1.0 - u - v) + v1 * u + v2 * v)).length() < 1e-6);
        // Behind the ray start, beyond t_max, outside the triangle:
        assert!(intersect_triangle(&r, v0, v1, v2, 0.0, 1.5).is_none());
        assert!(intersect_triangle(&r, v0, v1, v2, 2.5, 10.0).is_none());
        let off = Ray::new(Vec3::new(0.75, 0.5, 2.0), Vec3::NEG_Z);
        assert!(intersect_triangle(&off, v0, v1, v2, 0.0, 10.0).is_none());
        // The back side is hit too.
        let back = Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::Z);
        assert!(intersect_triangle(&back, v0, v1, v2, 0.0, 10.0).is_some());
        // A degenerate triangle is not.
        assert!(intersect_triangle(&r, v0, Vec3::X, Vec3::X * 2.0, 0.0, 10.0).is_none());
    }

    #[test]
    fn shared_edge_is_not_a_crack() {
        // Two triangles sharing the diagonal of the unit square; rays along the diagonal.
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y);
        for k in 1..1000 {
            let s = k as f32 / 1000.0;
            let r = Ray::new(Vec3::new(s, s, 1.0), Vec3::new(0.0, 0.0, -1.0));
            let h1 = intersect_triangle(&r, a, b - a, c - a, 0.0, 9.0);
            let h2 = intersect_triangle(&r, a, c - a, d - a, 0.0, 9.0);
            assert!(h1.is_some() || h2.is_some(), "crack at {s}");
        }
    }

    #[test]
    fn weights_are_clamped() {
        let h = Hit {
            t: 1.0,
            object: 0,
            triangle: 0,
            u: -1e-7,
            v: 0.6,
        };
        let w = h.weights();
        assert!(w.iter().all(|&x| x >= 0.0));
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }
}
