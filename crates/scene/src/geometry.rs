//! A scene's triangles in world space with their BVH, and what a ray hit looks like there:
//! position, normals and texture coordinates interpolated at the hit.
//!
//! At a hit with barycentric weights `(w0, w1, w2)` (see [`Hit::weights`]), the shading normal
//! is `normalize(w0 n0 + w1 n1 + w2 n2)` (the geometric normal where that sum vanishes), the
//! texture coordinates `w0 uv0 + w1 uv1 + w2 uv2`, and the geometric normal
//! `normalize((p1 - p0) x (p2 - p0))`, the side the triangle winds counter-clockwise around.

use crate::{Aabb, Bvh, Closure, Hit, Mesh, Ray};
use glam::{Vec2, Vec3};

/// The surface at a hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// The hit point, in the mesh's space.
    pub position: Vec3,
    /// The unit shading normal (interpolated vertex normals), as the mesh has it.
    pub normal: Vec3,
    /// The unit geometric normal of the triangle (counter-clockwise front).
    pub geometric_normal: Vec3,
    /// The interpolated texture coordinates (zero when the mesh has none).
    pub uv: Vec2,
    /// True when the ray arrived at the front of the triangle (against its geometric normal).
    pub front_face: bool,
    /// The hit point as the barycentric combination of the triangle's vertices, where rays
    /// leaving the surface start ([`crate::ray::offset_origin`]).
    pub point: Vec3,
    /// The bound of `point`'s absolute rounding error, per axis.
    pub error: Vec3,
}

impl Surface {
    /// The shading normal turned to face the ray's origin (flipped on a back-face hit), as
    /// reflection wants it.
    pub fn facing_normal(&self) -> Vec3 {
        if self.front_face {
            self.normal
        } else {
            -self.normal
        }
    }
}

impl Mesh {
    /// The surface of triangle `hit.triangle` at `hit`'s barycentric coordinates, seen along
    /// `ray` (see the module docs). Panics when the triangle or its indices are out of range.
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> Surface {
        let [a, b, c] = self.indices[hit.triangle as usize].map(|i| i as usize);
        let w = hit.weights();
        let p = &self.positions;
        let geometric_normal = (p[b] - p[a]).cross(p[c] - p[a]).normalize_or_zero();
        let n = &self.normals;
        let normal = (n[a] * w[0] + n[b] * w[1] + n[c] * w[2])
            .try_normalize()
            .unwrap_or(geometric_normal);
        let uv = if self.uvs.is_empty() {
            Vec2::ZERO
        } else {
            self.uvs[a] * w[0] + self.uvs[b] * w[1] + self.uvs[c] * w[2]
        };
        // the point from its weights (summing to 1 within rounding, so it lies on the
        // triangle's plane up to the rounding of the sum) and that rounding's bound
        let (pa, pb, pc) = (p[a] * w[0], p[b] * w[1], p[c] * w[2]);
        let point = pa + pb + pc;
        let error = (pa.abs() + pb.abs() + pc.abs()) * crate::ray::gamma(7);
        Surface {
            position: ray.at(hit.t),
            normal,
            geometric_normal,
            uv,
            front_face: geometric_normal.dot(ray.dir) <= 0.0,
            point,
            error,
        }
    }
}

/// World-space meshes and a BVH over all their triangles.
#[derive(Clone, Debug)]
pub struct SceneGeometry {
    /// The meshes in world space; object `k` of a [`Hit`] is `meshes[k]`.
    pub meshes: Vec<Mesh>,
    /// The BVH over all their triangles.
    pub bvh: Bvh,
    /// Whether each mesh is closed, and which way it faces ([`Mesh::closure`]).
    pub closures: Vec<Closure>,
}

impl SceneGeometry {
    /// Builds the BVH over `meshes` (already in world space), and finds which are closed.
    pub fn new(meshes: Vec<Mesh>) -> Self {
        let refs: Vec<&Mesh> = meshes.iter().collect();
        let (bvh, closures) = rayon::join(
            || Bvh::from_meshes(&refs),
            || meshes.iter().map(Mesh::closure).collect(),
        );
        SceneGeometry {
            meshes,
            bvh,
            closures,
        }
    }

    /// The bounds of every triangle.
    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    /// The closest hit along `ray` with `t_min < t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.bvh.intersect(ray, t_min, t_max)
    }

    /// True when something lies along `ray` with `t_min < t < t_max`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.bvh.occluded(ray, t_min, t_max)
    }

    /// The world-space surface at `hit`.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> Surface {
        self.meshes[hit.object as usize].surface(ray, hit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives;

    #[test]
    fn sphere_hits_interpolate_normals_and_uvs() {
        let g = SceneGeometry::new(vec![primitives::sphere(64)]);
        let ray = Ray::new(glam::Vec3::new(0.3, 0.2, 5.0), Vec3::NEG_Z);
        let hit = g.intersect(&ray, 0.0, f32::INFINITY).unwrap();
        let s = g.surface(&ray, &hit);
        assert!(s.front_face);
        // On a sphere the normal is the position.
        assert!(
            (s.normal - s.position.normalize()).length() < 1e-3,
            "{} vs {}",
            s.normal,
            s.position
        );
        assert!(s.geometric_normal.dot(s.normal) > 0.99);
        // uv follows the lat-long convention: u = 0.5 + atan2(x, -z) / 2 pi, v = acos(y) / pi.
        let p = s.position.normalize();
        let u = 0.5 + p.x.atan2(-p.z) / std::f32::consts::TAU;
        let v = p.y.acos() / std::f32::consts::PI;
        assert!(
            (s.uv - Vec2::new(u, v)).length() < 2e-3,
            "{} vs {u}, {v}",
            s.uv
        );
        // From inside, the back face is hit and the facing normal turns inwards.
        let inside = Ray::new(Vec3::ZERO, Vec3::X);
        let h = g.intersect(&inside, 0.0, f32::INFINITY).unwrap();
        let s = g.surface(&inside, &h);
        assert!(!s.front_face);
        assert!(s.facing_normal().dot(Vec3::X) < -0.99);
    }

    #[test]
    fn teapot_seen_from_outside_shows_outward_normals() {
        let g = SceneGeometry::new(vec![primitives::builtin_mesh("teapot").unwrap().unwrap()]);
        let cam = crate::Camera::framing(&g.bounds(), 40.0, 64, 64);
        let rays = cam.primary_rays();
        let (mut front, mut hits) = (0, 0);
        for j in 0..64 {
            for i in 0..64 {
                let ray = rays.ray(i as f32 + 0.5, j as f32 + 0.5);
                if let Some(h) = g.intersect(&ray, 0.0, f32::INFINITY) {
                    hits += 1;
                    let s = g.surface(&ray, &h);
                    if s.front_face && s.normal.dot(ray.dir) < 0.0 {
                        front += 1;
                    }
                }
            }
        }
        assert!(hits > 500, "{hits}");
        // Seen from outside, nearly every visible point faces the camera (the inside of the
        // spout's mouth and of the rim are the exceptions).
        assert!(front as f64 > 0.95 * hits as f64, "{front} of {hits}");
    }
}
