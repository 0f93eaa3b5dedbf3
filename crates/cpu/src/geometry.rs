//! The objects of a render in world space, and the BVH over them.

use crate::RenderError;
use glam::{Vec2, Vec3};
use mirrorball_scene::{Aabb, Bvh, Hit, Material, Mesh, Ray};

/// One object: a mesh already in world space and its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// The triangles, in world space, with vertex normals.
    pub mesh: Mesh,
    /// How the surface is shaded.
    pub material: Material,
}

/// The surface at a hit point.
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
}

/// World-space objects and a BVH over all their triangles.
#[derive(Debug)]
pub struct Geometry {
    objects: Vec<Object>,
    bvh: Bvh,
    bounds: Aabb,
}

impl Geometry {
    /// Validates every mesh (`name` is how errors call object `k`) and builds the BVH.
    pub fn new(objects: Vec<Object>, name: impl Fn(usize) -> String) -> Result<Self, RenderError> {
        for (k, o) in objects.iter().enumerate() {
            o.mesh.validate(&name(k))?;
        }
        let meshes: Vec<&Mesh> = objects.iter().map(|o| &o.mesh).collect();
        let bvh = Bvh::from_meshes(&meshes);
        let bounds = bvh.bounds();
        Ok(Geometry {
            objects,
            bvh,
            bounds,
        })
    }

    /// The objects, in the order given.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The BVH.
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Bounds of every triangle.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// A distance to move ray origins off surfaces: 1e-4 of the scene's size.
    pub fn epsilon(&self) -> f32 {
        if self.bounds.is_empty() {
            1e-4
        } else {
            (self.bounds.radius() * 1e-4).max(1e-6)
        }
    }

    /// The closest hit along `ray` beyond `t_min`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32) -> Option<Hit> {
        self.bvh.intersect(ray, t_min, f32::INFINITY)
    }

    /// The surface at `hit`, normals turned to face `dir` (the incoming ray).
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let mesh = &self.objects[hit.object as usize].mesh;
        let [a, b, c] = mesh.indices[hit.triangle as usize].map(|i| i as usize);
        let w = hit.weights();
        let n = (mesh.normals[a] * w[0] + mesh.normals[b] * w[1] + mesh.normals[c] * w[2])
            .normalize_or_zero();
        let p = &mesh.positions;
        let mut ng = (p[b] - p[a]).cross(p[c] - p[a]).normalize_or_zero();
        let mut n = if n == Vec3::ZERO { ng } else { n };
        let flipped = ng.dot(ray.dir) > 0.0;
        if flipped {
            ng = -ng;
            n = -n;
        }
        let uv = if mesh.uvs.is_empty() {
            Vec2::ZERO
        } else {
            mesh.uvs[a] * w[0] + mesh.uvs[b] * w[1] + mesh.uvs[c] * w[2]
        };
        SurfacePoint {
            position: ray.at(hit.t),
            normal: n,
            geometric: ng,
            uv,
            weights: w,
            flipped,
        }
    }

    /// Barycentric weights (unclamped, possibly outside the triangle) of where `ray` meets the
    /// plane of triangle `t` of `object`; `None` when the ray runs parallel to it.
    pub fn plane_weights(&self, object: u32, t: u32, ray: &Ray) -> Option<[f32; 3]> {
        let mesh = &self.objects[object as usize].mesh;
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
}
