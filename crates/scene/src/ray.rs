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

/// `n u / (1 - n u)` for the unit roundoff `u = 2^-24` of `f32`: the bound of the relative
/// error of `n` rounded operations.
#[inline]
pub fn gamma(n: u32) -> f32 {
    let nu = n as f32 * (f32::EPSILON * 0.5);
    nu / (1.0 - nu)
}

/// The next `f32` above `x` (`x` itself for infinities and NaN).
#[inline]
fn next_up(x: f32) -> f32 {
    if !x.is_finite() {
        return x;
    }
    let b = x.to_bits();
    if x == 0.0 {
        f32::from_bits(1)
    } else if x > 0.0 {
        f32::from_bits(b + 1)
    } else {
        f32::from_bits(b - 1)
    }
}

/// The next `f32` below `x`.
#[inline]
fn next_down(x: f32) -> f32 {
    -next_up(-x)
}

/// The origin of a ray leaving the surface point `p` in direction `dir`, where `p` is within
/// `error` (per axis, absolute) of the surface and `n` is the surface's geometric normal:
/// `p` moved along `n`, to the side `dir` goes, by the error bound's extent along `n`, then
/// one float further on each moved axis, so that the origin lies on that side of the surface
/// whatever the rounding (the error-bound method of Pharr, Jakob and Humphreys, "Physically
/// Based Rendering", 3rd ed., 3.9). It depends only on the point and its triangle, not on the
/// size of the rest of the scene.
#[inline]
pub fn offset_origin(p: Vec3, error: Vec3, n: Vec3, dir: Vec3) -> Vec3 {
    let d = n.abs().dot(error);
    let mut offset = n * d;
    if dir.dot(n) < 0.0 {
        offset = -offset;
    }
    let o = p + offset;
    let away = |x: f32, by: f32| {
        if by > 0.0 {
            next_up(x)
        } else if by < 0.0 {
            next_down(x)
        } else {
            x
        }
    };
    Vec3::new(
        away(o.x, offset.x),
        away(o.y, offset.y),
        away(o.z, offset.z),
    )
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

    /// Rays reflected off a shallow convex fold of two triangles, far from the origin, near
    /// their shared edge: spawned at the offset origin none meets the other triangle, though
    /// from the interpolated point itself some do.
    #[test]
    fn offset_origins_clear_the_neighbouring_triangle() {
        let at = Vec3::new(1000.0, -700.0, 300.0);
        // the edge along z; face A in the plane y = 0 (x < 0), face B tilted 2 degrees down
        let (a0, a1, a2) = (at, at + Vec3::Z, at + Vec3::new(-1.0, 0.0, 0.5));
        let tilt = 2f32.to_radians();
        let b2 = at + Vec3::new(tilt.cos(), -tilt.sin(), 0.5);
        let (mut clear, mut control) = (0, 0);
        for k in 0..2000 {
            // hits on A within a hair of the edge, seen from above at a grazing angle
            let s = (k as f32 + 0.5) / 2000.0;
            let target = a0 + (a1 - a0) * (0.2 + 0.6 * s) + Vec3::new(-1e-4 * s, 0.0, 0.0);
            let dir = Vec3::new(0.9, -0.15, 0.1 * (s - 0.5)).normalize();
            let ray = Ray::new(target - dir * 3.0, dir);
            let Some((t, u, v)) = intersect_triangle(&ray, a0, a1 - a0, a2 - a0, 0.0, 9.0) else {
                continue;
            };
            let w = [1.0 - u - v, u, v];
            let (pa, pb, pc) = (a0 * w[0], a1 * w[1], a2 * w[2]);
            let point = pa + pb + pc;
            let error = (pa.abs() + pb.abs() + pc.abs()) * gamma(7);
            let n = Vec3::Y;
            let r = ray.dir - 2.0 * ray.dir.dot(n) * n;
            let spawned = Ray::new(offset_origin(point, error, n, r), r);
            let hits_b = |o: &Ray| intersect_triangle(o, a0, a1 - a0, b2 - a0, 0.0, 9.0).is_some();
            assert!(t > 0.0);
            clear += hits_b(&spawned) as u32;
            control += hits_b(&Ray::new(point, r)) as u32;
        }
        assert_eq!(clear, 0, "{clear} spawned rays met the neighbour");
        assert!(control > 0, "the control never meets the neighbour");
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
