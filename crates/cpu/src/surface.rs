//! What the CPU renderer reads at a hit of a [`RenderScene`]: the surface with its normals
//! turned towards the incoming ray, the rays leaving it, and ray differentials on a
//! triangle's plane.

use glam::{Vec2, Vec3};
use mirrorball_scene::{Hit, Ray, RenderScene};

/// The surface at a hit point, normals turned towards the incoming ray.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    /// World position.
    pub position: Vec3,
    /// Unit shading normal, facing the incoming ray.
    pub normal: Vec3,
    /// Unit geometric normal, facing the incoming ray.
    pub geometric: Vec3,
    /// Texture coordinates (zero when the mesh has none).
    pub uv: Vec2,
    /// Barycentric weights of the triangle's vertices.
    pub weights: [f32; 3],
    /// True when the normals were flipped (the ray hit the back of the triangle).
    pub flipped: bool,
    /// The point as its triangle's barycentric combination, and its error bound: where rays
    /// leaving the surface start ([`SurfacePoint::spawn`]).
    point: Vec3,
    error: Vec3,
}

impl SurfacePoint {
    /// The ray leaving the surface in direction `dir`: its origin just off the surface on
    /// the side the surface was seen from, by the hit point's own rounding error
    /// (mirrorball_scene::ray::offset_origin), whatever the size of the rest of the scene.
    /// A reflection about a shading normal can point under the facet (`dir` against
    /// `geometric`): that ray then meets the facet itself, as it would from the exact point.
    #[inline]
    pub(crate) fn spawn(&self, dir: Vec3) -> Ray {
        let n = self.geometric;
        let origin = mirrorball_scene::ray::offset_origin(self.point, self.error, n, n);
        Ray::new(origin, dir)
    }
}

/// The surface at `hit`, normals turned to face the incoming ray.
#[inline]
pub(crate) fn surface(scene: &RenderScene, ray: &Ray, hit: &Hit) -> SurfacePoint {
    let s = scene.geometry().surface(ray, hit);
    let sign = if s.front_face { 1.0 } else { -1.0 };
    SurfacePoint {
        position: s.position,
        normal: s.normal * sign,
        geometric: s.geometric_normal * sign,
        uv: s.uv,
        weights: hit.weights(),
        flipped: !s.front_face,
        point: s.point,
        error: s.error,
    }
}

/// Barycentric weights (unclamped, possibly outside the triangle) of where `ray` meets the
/// plane of triangle `t` of `object`; `None` when the ray runs parallel to it.
pub(crate) fn plane_weights(
    scene: &RenderScene,
    object: u32,
    t: u32,
    ray: &Ray,
) -> Option<[f32; 3]> {
    let mesh = scene.mesh(object);
    let [a, b, c] = mesh.indices[t as usize].map(|i| mesh.positions[i as usize]);
    let (e1, e2) = (b - a, c - a);
    let n = e1.cross(e2);
    let denom = n.dot(ray.dir);
    if denom.abs() < 1e-12 {
        return None;
    }
    let q = ray.origin + ray.dir * (n.dot(a - ray.origin) / denom) - a;
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (q1, q2) = (q.dot(e1), q.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det.abs() < 1e-20 {
        return None;
    }
    let u = (d22 * q1 - d12 * q2) / det;
    let v = (d11 * q2 - d12 * q1) / det;
    Some([1.0 - u - v, u, v])
}
