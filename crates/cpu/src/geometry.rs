//! The objects of a render in world space: the scene crate's meshes and BVH, with each
//! object's material.

use crate::RenderError;
use glam::{Vec2, Vec3};
use mirrorball_scene::{Aabb, Bvh, Hit, Material, Mesh, Ray, SceneGeometry};

/// One object: a mesh already in world space and its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// The triangles, in world space, with vertex normals.
    pub mesh: Mesh,
    /// How the surface is shaded.
    pub material: Material,
}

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
}

/// World-space objects and a BVH over all their triangles.
#[derive(Debug)]
pub struct Geometry {
    scene: SceneGeometry,
    materials: Vec<Material>,
}

impl Geometry {
    /// Validates every mesh (`name` is how errors call object `k`) and builds the BVH.
    pub fn new(objects: Vec<Object>, name: impl Fn(usize) -> String) -> Result<Self, RenderError> {
        for (k, o) in objects.iter().enumerate() {
            o.mesh.validate(&name(k))?;
        }
        let (meshes, materials) = objects.into_iter().map(|o| (o.mesh, o.material)).unzip();
        Ok(Geometry {
            scene: SceneGeometry::new(meshes),
            materials,
        })
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True when there are no objects.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// Object `k`'s mesh, in world space.
    #[inline]
    pub fn mesh(&self, k: u32) -> &Mesh {
        &self.scene.meshes[k as usize]
    }

    /// Object `k`'s material.
    #[inline]
    pub fn material(&self, k: u32) -> &Material {
        &self.materials[k as usize]
    }

    /// Every object but `k`, as a scene of its own.
    pub fn without(&self, k: u32) -> Geometry {
        let (meshes, materials) = (0..self.len() as u32)
            .filter(|&i| i != k)
            .map(|i| (self.mesh(i).clone(), self.material(i).clone()))
            .unzip();
        Geometry {
            scene: SceneGeometry::new(meshes),
            materials,
        }
    }

    /// The BVH.
    pub fn bvh(&self) -> &Bvh {
        &self.scene.bvh
    }

    /// Bounds of every triangle.
    pub fn bounds(&self) -> Aabb {
        self.scene.bounds()
    }

    /// A distance to move ray origins off surfaces: 1e-4 of the scene's size.
    pub fn epsilon(&self) -> f32 {
        let b = self.bounds();
        if b.is_empty() {
            1e-4
        } else {
            (b.radius() * 1e-4).max(1e-6)
        }
    }

    /// The closest hit along `ray` beyond `t_min`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32) -> Option<Hit> {
        self.scene.intersect(ray, t_min, f32::INFINITY)
    }

    /// The surface at `hit`, normals turned to face the incoming ray.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let s = self.scene.surface(ray, hit);
        let sign = if s.front_face { 1.0 } else { -1.0 };
        SurfacePoint {
            position: s.position,
            normal: s.normal * sign,
            geometric: s.geometric_normal * sign,
            uv: s.uv,
            weights: hit.weights(),
            flipped: !s.front_face,
        }
    }

    /// Barycentric weights (unclamped, possibly outside the triangle) of where `ray` meets the
    /// plane of triangle `t` of `object`; `None` when the ray runs parallel to it.
    pub fn plane_weights(&self, object: u32, t: u32, ray: &Ray) -> Option<[f32; 3]> {
        let mesh = self.mesh(object);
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
