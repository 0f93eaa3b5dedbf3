//! Indexed triangle meshes.
//!
//! A [`Mesh`] holds per-vertex positions, unit normals and (optionally) texture coordinates,
//! and triangles as triples of vertex indices. Triangles wind counter-clockwise seen from the
//! side their normals point to (the front face of OpenGL, glTF and wgpu's defaults).
//!
//! Texture coordinates follow glTF: `v = 0` is the top row of the image. Loaders of formats
//! with the opposite convention (OBJ) flip `v` on reading.

use crate::{Aabb, SceneError};
use glam::{Mat3, Mat4, Vec2, Vec3};

/// The largest magnitude accepted in a vertex coordinate. Products of two coordinates (and
/// sums of a few of them, as in cross products, bounds and camera framing) stay finite in
/// `f32` below it.
pub const MAX_COORDINATE: f32 = 1e18;

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<Vec3>,
    /// Texture coordinates, one per position, or empty when the mesh has none.
    pub uvs: Vec<Vec2>,
    /// Triangles, as indices into the vertex arrays, counter-clockwise seen from the front.
    pub indices: Vec<[u32; 3]>,
}

impl Mesh {
    /// A mesh of `positions` and `indices` with area-weighted smooth normals and no texture
    /// coordinates.
    pub fn from_triangles(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Self {
        let mut m = Mesh {
            positions,
            normals: Vec::new(),
            uvs: Vec::new(),
            indices,
        };
        m.compute_smooth_normals();
        m
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Checks that the mesh can be rendered: it has faces, every index is in range, every
    /// position, normal and texture coordinate is finite, no coordinate of a position is
    /// larger than [`MAX_COORDINATE`], and there is one normal (and one uv, when there are
    /// any) per position. `name` (a file or built-in name) starts every
    /// message: `teapot.obj: the mesh has no faces`.
    pub fn validate(&self, name: &str) -> Result<(), SceneError> {
        let n = self.positions.len();
        if self.indices.is_empty() {
            return Err(SceneError::NoFaces { name: name.into() });
        }
        if self.normals.len() != n {
            return Err(SceneError::AttributeLength {
                name: name.into(),
                attribute: "normal",
                got: self.normals.len(),
                expected: n,
            });
        }
        if !self.uvs.is_empty() && self.uvs.len() != n {
            return Err(SceneError::AttributeLength {
                name: name.into(),
                attribute: "uv",
                got: self.uvs.len(),
                expected: n,
            });
        }
        for (triangle, t) in self.indices.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= n) {
                return Err(SceneError::IndexOutOfRange {
                    name: name.into(),
                    triangle,
                    index,
                    vertices: n,
                });
            }
        }
        let non_finite =
            |vertex: usize, attribute: &'static str, value: String| SceneError::NonFinite {
                name: name.into(),
                vertex,
                attribute,
                value,
            };
        if let Some(v) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(non_finite(v, "position", format!("{}", self.positions[v])));
        }
        if let Some(v) = self
            .positions
            .iter()
            .position(|p| p.abs().max_element() > MAX_COORDINATE)
        {
            return Err(SceneError::FarPosition {
                name: name.into(),
                vertex: v,
                value: format!("{}", self.positions[v]),
            });
        }
        if let Some(v) = self.normals.iter().position(|p| !p.is_finite()) {
            return Err(non_finite(v, "normal", format!("{}", self.normals[v])));
        }
        if let Some(v) = self.uvs.iter().position(|p| !p.is_finite()) {
            return Err(non_finite(v, "uv", format!("{}", self.uvs[v])));
        }
        Ok(())
    }

    /// Whether the triangles close a volume: every edge shared by two triangles that run it in
    /// opposite directions, wound counter-clockwise seen from outside (positive volume).
    /// Vertices at the same position (to a millionth of the mesh's size) count as one, so uv
    /// seams and poles do not open the surface. A renderer may cull the back faces of such a
    /// mesh while the eye is outside it.
    pub fn is_closed_outward(&self) -> bool {
        use std::collections::HashMap;
        let b = self.bounds();
        let scale = 1e6 / b.extent().max_element().max(f32::MIN_POSITIVE);
        let mut ids: HashMap<[i64; 3], u32> = HashMap::with_capacity(self.positions.len());
        let welded: Vec<u32> = self
            .positions
            .iter()
            .map(|p| {
                let n = ids.len() as u32;
                let q = ((*p - b.min) * scale).round().as_i64vec3().to_array();
                *ids.entry(q).or_insert(n)
            })
            .collect();
        let mut edges: HashMap<(u32, u32), i32> = HashMap::with_capacity(self.indices.len() * 3);
        let mut volume = 0.0f64;
        for t in &self.indices {
            let w = t.map(|i| welded.get(i as usize).copied().unwrap_or(u32::MAX));
            if w.contains(&u32::MAX) {
                return false;
            }
            if w[0] == w[1] || w[1] == w[2] || w[2] == w[0] {
                // a degenerate triangle covers nothing
                continue;
            }
            for k in 0..3 {
                let (a, b) = (w[k], w[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
            let p = |i: u32| self.positions[i as usize].as_dvec3();
            volume += p(t[0]).dot(p(t[1]).cross(p(t[2])));
        }
        // every undirected edge used once each way (a welded, consistently wound surface)
        edges.values().all(|&n| n == 0) && volume > 0.0
    }

    /// Replaces the normals by smooth, area-weighted vertex normals: each vertex gets the
    /// normalised sum of the (unnormalised) cross products of the triangles around it, so a
    /// triangle counts in proportion to its area. A vertex that no triangle with area touches
    /// gets +Y. Indices out of range are skipped (and reported by [`Mesh::validate`]).
    pub fn compute_smooth_normals(&mut self) {
        let n = self.positions.len();
        let mut acc = vec![Vec3::ZERO; n];
        for t in &self.indices {
            let [a, b, c] = t.map(|i| i as usize);
            if a >= n || b >= n || c >= n {
                continue;
            }
            let (pa, pb, pc) = (self.positions[a], self.positions[b], self.positions[c]);
            let w = (pb - pa).cross(pc - pa);
            if !w.is_finite() {
                continue;
            }
            acc[a] += w;
            acc[b] += w;
            acc[c] += w;
        }
        self.normals = acc
            .into_iter()
            .map(|s| s.try_normalize().unwrap_or(Vec3::Y))
            .collect();
    }

    /// Removes the vertices no triangle uses (keeping the order of the others) when there are
    /// more than three per triangle, so that a mesh never holds more vertices than its
    /// triangles can reach. Indices out of range are left as they are (and reported by
    /// [`Mesh::validate`]).
    pub(crate) fn drop_unused_vertices(&mut self) {
        let n = self.positions.len();
        if n <= 3 * self.indices.len() {
            return;
        }
        let mut new_index = vec![u32::MAX; n];
        for t in &self.indices {
            for &i in t {
                if let Some(slot) = new_index.get_mut(i as usize) {
                    *slot = 0;
                }
            }
        }
        let mut next = 0u32;
        for slot in &mut new_index {
            if *slot == 0 {
                *slot = next;
                next += 1;
            }
        }
        retain_used(&mut self.positions, &new_index);
        retain_used(&mut self.normals, &new_index);
        retain_used(&mut self.uvs, &new_index);
        for t in &mut self.indices {
            for i in t.iter_mut() {
                if let Some(&k) = new_index.get(*i as usize) {
                    *i = k;
                }
            }
        }
    }

    /// The unit geometric normal of triangle `t` (counter-clockwise front), or zero for a
    /// degenerate triangle.
    pub fn face_normal(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.indices[t].map(|i| self.positions[i as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// The mesh moved by `world_from_object`: positions by the matrix, normals by its inverse
    /// transpose (renormalised). A transform that mirrors (negative determinant) also reverses
    /// each triangle's winding, so that triangles stay counter-clockwise seen from the side the
    /// normals point to.
    pub fn transformed(&self, world_from_object: &Mat4) -> Mesh {
        let normal_matrix = Mat3::from_mat4(*world_from_object).inverse().transpose();
        let mirrored = world_from_object.determinant() < 0.0;
        Mesh {
            positions: self
                .positions
                .iter()
                .map(|&p| world_from_object.transform_point3(p))
                .collect(),
            normals: self
                .normals
                .iter()
                .map(|&n| (normal_matrix * n).try_normalize().unwrap_or(n))
                .collect(),
            uvs: self.uvs.clone(),
            indices: if mirrored {
                self.indices.iter().map(|&[a, b, c]| [a, c, b]).collect()
            } else {
                self.indices.clone()
            },
        }
    }

    /// The bounding box of the vertices (empty for a mesh without vertices).
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(&self.positions)
    }

    /// Appends `other`'s vertices and triangles. When only one of the two has texture
    /// coordinates, the other's vertices get `(0, 0)`.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.positions.len() as u32;
        let with_uvs = !self.uvs.is_empty() || !other.uvs.is_empty();
        if with_uvs && self.uvs.is_empty() {
            self.uvs = vec![Vec2::ZERO; self.positions.len()];
        }
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        if with_uvs {
            if other.uvs.is_empty() {
                self.uvs.resize(self.positions.len(), Vec2::ZERO);
            } else {
                self.uvs.extend_from_slice(&other.uvs);
            }
        }
        self.indices
            .extend(other.indices.iter().map(|t| t.map(|i| i + base)));
    }
}

/// Keeps the values whose vertex has a new index (all of them unless there is one per vertex).
fn retain_used<T>(values: &mut Vec<T>, new_index: &[u32]) {
    if values.len() == new_index.len() {
        let mut v = 0;
        values.retain(|_| {
            v += 1;
            new_index[v - 1] != u32::MAX
        });
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn closed_meshes_are_told_from_open_ones() {
        use crate::primitives;
        assert!(primitives::sphere(16).is_closed_outward());
        assert!(primitives::cube().is_closed_outward());
        assert!(!primitives::plane().is_closed_outward());
        // turned inside out: the volume is negative
        let mut inside_out = primitives::sphere(16);
        for t in &mut inside_out.indices {
            t.swap(1, 2);
        }
        assert!(!inside_out.is_closed_outward());
        // a hole
        let mut holed = primitives::sphere(16);
        holed.indices.remove(100);
        assert!(!holed.is_closed_outward());
    }

    use super::*;

    fn quad() -> Mesh {
        Mesh::from_triangles(
            vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    #[test]
    fn smooth_normals_of_a_flat_quad_face_plus_z() {
        let m = quad();
        for n in &m.normals {
            assert!((*n - Vec3::Z).length() < 1e-6, "{n}");
        }
        m.validate("quad").unwrap();
    }

    #[test]
    fn smooth_normals_are_area_weighted() {
        // Two triangles sharing vertex 0: a big one facing +Z and a small one facing +X.
        let mut m = Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::new(10.0, 0.0, 0.0),
                Vec3::new(0.0, 10.0, 0.0),
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            indices: vec![[0, 1, 2], [0, 3, 4]],
            ..Default::default()
        };
        m.compute_smooth_normals();
        let n0 = m.normals[0];
        // Weights: 100 for +Z, 1 for +X.
        let expect = Vec3::new(1.0, 0.0, 100.0).normalize();
        assert!((n0 - expect).length() < 1e-5, "{n0} vs {expect}");
    }

    #[test]
    fn validate_reports_each_problem() {
        let empty = Mesh::default();
        assert_eq!(
            empty.validate("teapot.obj").unwrap_err().to_string(),
            "teapot.obj: the mesh has no faces"
        );

        let mut m = quad();
        m.indices[1] = [0, 2, 7];
        let e = m.validate("q.obj").unwrap_err().to_string();
        assert_eq!(
            e,
            "q.obj: triangle 1 refers to vertex 7, but the mesh has 4 vertices"
        );

        let mut m = quad();
        m.positions[2].y = f32::NAN;
        let e = m.validate("q.obj").unwrap_err().to_string();
        assert!(
            e.starts_with("q.obj: vertex 2 has a non-finite position"),
            "{e}"
        );

        let mut m = quad();
        m.positions[3].x = f32::INFINITY;
        assert!(m.validate("q").is_err());

        let mut m = quad();
        m.normals.pop();
        assert_eq!(
            m.validate("q.obj").unwrap_err().to_string(),
            "q.obj: the mesh has 3 normals for 4 vertices"
        );

        let mut m = quad();
        m.uvs = vec![Vec2::ZERO; 2];
        assert_eq!(
            m.validate("q.obj").unwrap_err().to_string(),
            "q.obj: the mesh has 2 uvs for 4 vertices"
        );
    }

    #[test]
    fn far_positions_are_refused_with_the_vertex() {
        let mut m = quad();
        m.positions[1].z = -3e18;
        assert_eq!(
            m.validate("big.obj: object 0").unwrap_err().to_string(),
            "big.obj: object 0: vertex 1 has position [1, 0, -3000000000000000000], beyond the \
             limit of 1000000000000000000 in a coordinate"
        );
        m.positions[1].z = -1e18;
        m.validate("ok").unwrap();
    }

    #[test]
    fn unused_vertices_are_dropped_when_they_outnumber_the_triangles() {
        let mut m = quad();
        m.uvs = (0..4).map(|k| Vec2::splat(k as f32)).collect();
        m.indices = vec![[3, 1, 2], [2, 1, 3]];
        m.drop_unused_vertices();
        m.validate("q").unwrap();
        assert_eq!(
            m.positions.len(),
            4,
            "three vertices per triangle are kept as they are"
        );
        for k in 0..20 {
            m.positions.push(Vec3::splat(k as f32));
            m.normals.push(Vec3::Y);
            m.uvs.push(Vec2::ZERO);
        }
        m.drop_unused_vertices();
        m.validate("q").unwrap();
        assert_eq!(m.indices, vec![[2, 0, 1], [1, 0, 2]]);
        assert_eq!(m.positions[2], Vec3::new(0.0, 1.0, 0.0));
        assert_eq!(
            m.uvs,
            vec![Vec2::splat(1.0), Vec2::splat(2.0), Vec2::splat(3.0)]
        );
    }

    #[test]
    fn transform_moves_points_and_normals() {
        let m = quad();
        let t = Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0))
            * Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0))
            * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        let w = m.transformed(&t);
        // The quad's +Z normal turns to +Y.
        for n in &w.normals {
            assert!((*n - Vec3::Y).length() < 1e-5, "{n}");
        }
        assert!((w.positions[2] - Vec3::new(2.0, 0.0, 4.0)).length() < 1e-5);
        assert_eq!(w.indices, m.indices);

        // A non-uniform scale: normals by the inverse transpose stay perpendicular.
        let s = Mat4::from_scale(Vec3::new(3.0, 1.0, 1.0)) * Mat4::from_rotation_y(0.7);
        let tilted = quad().transformed(&s);
        let e1 = tilted.positions[1] - tilted.positions[0];
        assert!(tilted.normals[0].dot(e1).abs() < 1e-5);

        // A mirror flips the winding, so the face normal still agrees with the vertex normal.
        let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        let mm = quad().transformed(&mirror);
        assert!(mm.face_normal(0).dot(mm.normals[0]) > 0.99);
    }

    #[test]
    fn append_offsets_indices_and_fills_uvs() {
        let mut a = quad();
        let mut b = quad();
        b.uvs = vec![Vec2::ONE; 4];
        a.append(&b);
        assert_eq!(a.vertex_count(), 8);
        assert_eq!(a.indices[3], [4, 6, 7]);
        assert_eq!(a.uvs.len(), 8);
        assert_eq!(a.uvs[0], Vec2::ZERO);
        assert_eq!(a.uvs[7], Vec2::ONE);
        a.validate("a").unwrap();
        assert_eq!(a.bounds().max, Vec3::new(1.0, 1.0, 0.0));
    }
}
