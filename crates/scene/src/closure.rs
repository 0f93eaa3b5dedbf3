//! Whether a mesh encloses a volume, and which way its triangles face: what lets a renderer
//! skip the triangles that face away from an eye outside it, as a GPU culls back faces.
//!
//! A mesh is closed when, with vertices at the same position (to a millionth of its size)
//! taken as one, every edge of a
//! triangle with three distinct vertices is met exactly once in each direction: each edge
//! borders two triangles that wind it opposite ways, so the surface has no border and one
//! orientation. Its signed volume then says whether the counter-clockwise fronts face out
//! (positive) or in. From an eye outside a closed mesh, the first surface every ray meets is
//! a front; the faces turned away from the eye are behind others.

use crate::Mesh;
use rayon::prelude::*;

/// The grid vertices are welded on, as a share of the mesh's largest extent: a crack
/// narrower than this is taken as closed (a ray through it is within a renderer's margin
/// of the edges either side).
const WELD: f32 = 1.0 / (1 << 20) as f32;

/// What a mesh encloses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Closure {
    /// Not closed (a border, an edge used twice the same way, or no volume).
    Open,
    /// Closed, its counter-clockwise fronts facing out.
    Outward,
    /// Closed, its fronts facing in.
    Inward,
}

impl Closure {
    /// +1 for [`Closure::Outward`], -1 for [`Closure::Inward`], `None` when open.
    pub fn sign(self) -> Option<f32> {
        match self {
            Closure::Open => None,
            Closure::Outward => Some(1.0),
            Closure::Inward => Some(-1.0),
        }
    }
}

impl Mesh {
    /// Whether the mesh is closed and which way it faces (see the module notes). Triangles
    /// with an index out of range make it open.
    pub fn closure(&self) -> Closure {
        // one id per position, on a grid of a millionth of the mesh's size: the seam of a
        // sphere (u = 0 and u = 1) is the same points give or take rounding
        let size = crate::Aabb::from_points(&self.positions)
            .extent()
            .max_element();
        let cell = if size > 0.0 && size.is_finite() {
            size * WELD
        } else {
            1.0
        };
        let mut keyed: Vec<([i64; 3], u32)> = self
            .positions
            .iter()
            .enumerate()
            .map(|(k, p)| ((*p / cell).round().to_array().map(|x| x as i64), k as u32))
            .collect();
        keyed.par_sort_unstable();
        let mut weld = vec![0u32; self.positions.len()];
        let mut id = 0u32;
        for (k, &(key, vertex)) in keyed.iter().enumerate() {
            if k > 0 && keyed[k - 1].0 != key {
                id += 1;
            }
            weld[vertex as usize] = id;
        }
        let mut edges: Vec<u64> = Vec::with_capacity(3 * self.indices.len());
        let mut volume = 0.0f64;
        for t in &self.indices {
            if t.iter().any(|&i| i as usize >= weld.len()) {
                return Closure::Open;
            }
            let [a, b, c] = t.map(|i| weld[i as usize]);
            if a == b || b == c || c == a {
                continue; // no area: it borders nothing
            }
            let edge = |x: u32, y: u32| ((x as u64) << 32) | y as u64;
            edges.extend([edge(a, b), edge(b, c), edge(c, a)]);
            let [p, q, r] = t.map(|i| self.positions[i as usize].as_dvec3());
            volume += p.dot(q.cross(r));
        }
        if edges.is_empty() {
            return Closure::Open;
        }
        // every directed edge once, and the reversed edges the same set
        let mut reversed: Vec<u64> = edges.iter().map(|e| e.rotate_left(32)).collect();
        rayon::join(
            || edges.par_sort_unstable(),
            || reversed.par_sort_unstable(),
        );
        if edges.windows(2).any(|w| w[0] == w[1]) {
            return Closure::Open;
        }
        let paired = edges == reversed;
        match (paired, volume.partial_cmp(&0.0)) {
            (true, Some(std::cmp::Ordering::Greater)) => Closure::Outward,
            (true, Some(std::cmp::Ordering::Less)) => Closure::Inward,
            _ => Closure::Open,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives;

    #[test]
    fn solids_are_closed_and_sheets_are_open() {
        assert_eq!(primitives::sphere(8).closure(), Closure::Outward);
        assert_eq!(primitives::sphere(158).closure(), Closure::Outward);
        assert_eq!(primitives::cube().closure(), Closure::Outward);
        assert_eq!(primitives::torus(24).closure(), Closure::Outward);
        assert_eq!(primitives::plane().closure(), Closure::Open);
        // turned inside out
        let mut inside = primitives::cube();
        for t in &mut inside.indices {
            t.swap(1, 2);
        }
        assert_eq!(inside.closure(), Closure::Inward);
        // a face missing
        let mut holed = primitives::cube();
        holed.indices.pop();
        assert_eq!(holed.closure(), Closure::Open);
        // a face turned the wrong way
        let mut flipped = primitives::cube();
        flipped.indices[0].swap(1, 2);
        assert_eq!(flipped.closure(), Closure::Open);
    }
}
