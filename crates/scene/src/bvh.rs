//! A bounding volume hierarchy over triangles, for casting rays.
//!
//! Build: top-down binned surface area heuristic over the triangles' boxes (16 bins per axis,
//! binary nodes of 32 bytes, leaves of at most [`MAX_LEAF`](crate::MAX_LEAF) triangles where
//! splitting is no cheaper, median splits below depth 30 to bound the depth), then collapsed
//! into a 4-wide tree. Single-threaded and deterministic: the same triangles in the same order
//! give the same tree, bit for bit.
//!
//! Layout: flat arrays. A node holds its four children's boxes as six `Vec4`s (min x, max x,
//! min y, max y, min z, max z, one child per lane; 112 bytes with the child references),
//! padded outwards by a relative 2^-20 so that rounding never loses a triangle, nor a ray that
//! lies in a box's face plane. The leaves' triangles are copied into one array in leaf order
//! as `v0, v1 - v0, v2 - v0`, ready for the Möller-Trumbore test of [`crate::ray`].
//!
//! Traversal: [`Bvh::intersect`] is an ordered closest-hit traversal. A ray tests the four
//! boxes of a node at once (the slab test in glam's SSE2 `Vec4`, with the near and far planes
//! chosen once per ray by the signs of its direction), visits the nearest box hit next and
//! pushes the others, farthest first, with their entry distances onto a fixed stack; popped
//! entries farther than the closest hit so far are skipped. [`Bvh::occluded`] stops at the
//! first hit. Ties between triangles at the same `t` go to the one met first, which depends
//! only on the tree, so results are deterministic.
//!
//! Its speed, against the `obvhs` crate and a binary BVH, is measured by `examples/bvh_speed.rs`
//! and `benches/bvh.rs`; the figures are in BENCHMARKS.md.

use crate::bvh_build::{self, WideNode};
use crate::ray::intersect_triangle;
use crate::{Aabb, Hit, Mesh, Ray};
use glam::{Vec3, Vec4};

/// A triangle to build a BVH over, with the ids a [`Hit`] reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// The three vertices (counter-clockwise front, though both sides are hit).
    pub vertices: [Vec3; 3],
    /// The object it belongs to ([`Hit::object`]).
    pub object: u32,
    /// Its index within the object ([`Hit::triangle`]).
    pub index: u32,
}

/// A child reference with this bit set is a leaf: bits 28 to 30 hold the triangle count,
/// bits 0 to 27 the first triangle. Otherwise it is the index of a node.
const LEAF: u32 = 1 << 31;
/// The reference of an unused child slot (its box is empty, so it is never followed).
const NONE: u32 = u32::MAX;
/// The most triangles a BVH can hold (leaf references have 28 bits for the first one).
pub const MAX_TRIANGLES: usize = 1 << 28;

/// A 4-wide node: `b` holds min x, max x, min y, max y, min z, max z of the four children, one
/// child per lane; `child` their references.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node {
    b: [Vec4; 6],
    child: [u32; 4],
}

/// A leaf triangle, ready for intersection.
#[derive(Clone, Copy, Debug)]
struct Tri {
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
}

/// A bounding volume hierarchy over triangles.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
    ids: Vec<(u32, u32)>,
    bounds: Aabb,
    depth: usize,
}

/// Traversal stack entries (a child reference and its entry distance) for the deepest trees.
const STACK: usize = 192;
/// The stack of trees of depth 21 or less (a million triangles give about 12).
const SMALL_STACK: usize = 64;

/// The ray's data for the slab test.
struct RayBoxes {
    origin: [Vec4; 3],
    inv_dir: [Vec4; 3],
    /// Per axis, the index in `Node::b` of the near plane (0 or 1); the far one is `1 - near`.
    near: [usize; 3],
}

impl RayBoxes {
    #[inline(always)]
    fn new(ray: &Ray) -> Self {
        // A zero component becomes a tiny one of the same sign: 1/d is then huge but finite,
        // and the slab test stays free of 0 * inf.
        let safe = |d: f32| {
            if d.abs() < 1e-30 {
                1.0 / 1e-30f32.copysign(d)
            } else {
                1.0 / d
            }
        };
        let inv = [safe(ray.dir.x), safe(ray.dir.y), safe(ray.dir.z)];
        RayBoxes {
            origin: [
                Vec4::splat(ray.origin.x),
                Vec4::splat(ray.origin.y),
                Vec4::splat(ray.origin.z),
            ],
            inv_dir: inv.map(Vec4::splat),
            near: inv.map(|i| (i < 0.0) as usize),
        }
    }

    /// Entry distances into the four boxes of `node` within `(t_min, t_max)`, and the mask of
    /// the boxes hit (bit `k` for lane `k`).
    #[inline(always)]
    fn enter(&self, node: &Node, t_min: f32, t_max: f32) -> (Vec4, u32) {
        let [nx, ny, nz] = self.near;
        let tx0 = (node.b[nx] - self.origin[0]) * self.inv_dir[0];
        let tx1 = (node.b[1 - nx] - self.origin[0]) * self.inv_dir[0];
        let ty0 = (node.b[2 + ny] - self.origin[1]) * self.inv_dir[1];
        let ty1 = (node.b[3 - ny] - self.origin[1]) * self.inv_dir[1];
        let tz0 = (node.b[4 + nz] - self.origin[2]) * self.inv_dir[2];
        let tz1 = (node.b[5 - nz] - self.origin[2]) * self.inv_dir[2];
        let near = tx0.max(ty0).max(tz0.max(Vec4::splat(t_min)));
        let far = tx1.min(ty1).min(tz1.min(Vec4::splat(t_max)));
        (near, near.cmple(far).bitmask())
    }
}

impl Bvh {
    /// Builds the BVH over `triangles` (deterministic; see the module docs).
    ///
    /// # Panics
    /// With more than [`MAX_TRIANGLES`] (2^28) triangles.
    pub fn build(triangles: &[Triangle]) -> Bvh {
        assert!(
            triangles.len() <= MAX_TRIANGLES,
            "a BVH holds at most 2^28 triangles, got {}",
            triangles.len()
        );
        let boxes: Vec<Aabb> = triangles
            .iter()
            .map(|t| Aabb::from_points(&t.vertices))
            .collect();
        let built = bvh_build::build(&boxes);
        let tris = built
            .order
            .iter()
            .map(|&i| {
                let [a, b, c] = triangles[i as usize].vertices;
                Tri {
                    v0: a,
                    e1: b - a,
                    e2: c - a,
                }
            })
            .collect();
        let ids = built
            .order
            .iter()
            .map(|&i| {
                let t = &triangles[i as usize];
                (t.object, t.index)
            })
            .collect();
        if triangles.is_empty() {
            return Bvh {
                nodes: Vec::new(),
                tris,
                ids,
                bounds: Aabb::EMPTY,
                depth: 0,
            };
        }
        let (wide, depth) = bvh_build::collapse(&built);
        assert!(3 * depth < STACK, "BVH too deep ({depth})");
        Bvh {
            nodes: wide.iter().map(flatten).collect(),
            tris,
            ids,
            bounds: built.nodes[0].bounds,
            depth,
        }
    }

    /// Builds the BVH over every triangle of `meshes` (already in world space); object `k`
    /// of a [`Hit`] is `meshes[k]`. Triangles with an index out of range are left out
    /// ([`Mesh::validate`] reports them).
    pub fn from_meshes(meshes: &[&Mesh]) -> Bvh {
        let mut tris = Vec::with_capacity(meshes.iter().map(|m| m.triangle_count()).sum());
        for (object, m) in meshes.iter().enumerate() {
            let n = m.positions.len();
            for (index, t) in m.indices.iter().enumerate() {
                if t.iter().any(|&i| i as usize >= n) {
                    continue;
                }
                tris.push(Triangle {
                    vertices: t.map(|i| m.positions[i as usize]),
                    object: object as u32,
                    index: index as u32,
                });
            }
        }
        Bvh::build(&tris)
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Number of (4-wide) nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The depth of the 4-wide tree (1 for a lone root, 0 for an empty tree).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The bounds of every triangle (empty when there are none).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Tests the triangles of leaf reference `code`, narrowing `t_max` and updating `best`.
    #[inline(always)]
    fn leaf(
        &self,
        code: u32,
        ray: &Ray,
        t_min: f32,
        t_max: &mut f32,
        best: &mut Option<(usize, f32, f32)>,
    ) {
        let first = (code & 0x0fff_ffff) as usize;
        let count = ((code >> 28) & 7) as usize;
        for (k, tri) in self.tris[first..first + count].iter().enumerate() {
            if let Some((t, u, v)) = intersect_triangle(ray, tri.v0, tri.e1, tri.e2, t_min, *t_max)
            {
                *t_max = t;
                *best = Some((first + k, u, v));
            }
        }
    }

    /// The closest hit of `ray` with `t_min < t < t_max`, if any.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        // A small stack (zeroed for every ray) serves every tree of depth up to 21.
        if 3 * self.depth < SMALL_STACK {
            self.intersect_with(ray, t_min, t_max, &mut [(0, 0.0); SMALL_STACK])
        } else {
            self.intersect_with(ray, t_min, t_max, &mut [(0, 0.0); STACK])
        }
    }

    /// [`Bvh::intersect`] with the traversal stack given (at least `3 * depth` entries).
    #[inline(always)]
    fn intersect_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        stack: &mut [(u32, f32)],
    ) -> Option<Hit> {
        let rb = RayBoxes::new(ray);
        let mut t_max = t_max;
        let mut best: Option<(usize, f32, f32)> = None;
        let mut sp = 0;
        let mut code = 0u32;
        loop {
            if code & LEAF != 0 {
                self.leaf(code, ray, t_min, &mut t_max, &mut best);
            } else {
                let node = &self.nodes[code as usize];
                let (near, mask) = rb.enter(node, t_min, t_max);
                if mask != 0 {
                    let d = near.to_array();
                    let mut kids = [(0u32, 0f32); 4];
                    let mut k = 0;
                    for (lane, (&child, &dist)) in node.child.iter().zip(&d).enumerate() {
                        if mask & (1 << lane) != 0 {
                            kids[k] = (child, dist);
                            k += 1;
                        }
                    }
                    // Nearest first (insertion sort, stable), then push all but the nearest,
                    // farthest first.
                    for i in 1..k {
                        let x = kids[i];
                        let mut j = i;
                        while j > 0 && kids[j - 1].1 > x.1 {
                            kids[j] = kids[j - 1];
                            j -= 1;
                        }
                        kids[j] = x;
                    }
                    for &kid in kids[1..k].iter().rev() {
                        stack[sp] = kid;
                        sp += 1;
                    }
                    code = kids[0].0;
                    continue;
                }
            }
            // Pop the nearest pending child that is still in front of the closest hit.
            loop {
                if sp == 0 {
                    return best.map(|(i, u, v)| {
                        let (object, triangle) = self.ids[i];
                        Hit {
                            t: t_max,
                            object,
                            triangle,
                            u,
                            v,
                        }
                    });
                }
                sp -= 1;
                let (c, d) = stack[sp];
                if d < t_max {
                    code = c;
                    break;
                }
            }
        }
    }

    /// True when `ray` hits any triangle with `t_min < t < t_max` (a shadow or visibility
    /// test; stops at the first hit found).
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        if 3 * self.depth < SMALL_STACK {
            self.occluded_with(ray, t_min, t_max, &mut [0; SMALL_STACK])
        } else {
            self.occluded_with(ray, t_min, t_max, &mut [0; STACK])
        }
    }

    /// [`Bvh::occluded`] with the traversal stack given (at least `3 * depth + 1` entries).
    #[inline(always)]
    fn occluded_with(&self, ray: &Ray, t_min: f32, t_max: f32, stack: &mut [u32]) -> bool {
        let rb = RayBoxes::new(ray);
        let mut sp = 0;
        let mut code = 0u32;
        loop {
            if code & LEAF != 0 {
                let first = (code & 0x0fff_ffff) as usize;
                let count = ((code >> 28) & 7) as usize;
                for tri in &self.tris[first..first + count] {
                    if intersect_triangle(ray, tri.v0, tri.e1, tri.e2, t_min, t_max).is_some() {
                        return true;
                    }
                }
            } else {
                let node = &self.nodes[code as usize];
                let (_, mask) = rb.enter(node, t_min, t_max);
                for lane in 0..4 {
                    if mask & (1 << lane) != 0 {
                        stack[sp] = node.child[lane];
                        sp += 1;
                    }
                }
            }
            if sp == 0 {
                return false;
            }
            sp -= 1;
            code = stack[sp];
        }
    }

    /// The surface area heuristic cost of the 4-wide tree, in units of one triangle test per
    /// ray that hits the root box: the sum over nodes of their area relative to the root's,
    /// plus that of the leaves times their triangle counts (for comparing builds).
    pub fn sah_cost(&self) -> f32 {
        let root = self.bounds.area().max(f32::MIN_POSITIVE);
        let mut cost = 1.0;
        for n in &self.nodes {
            for lane in 0..4 {
                let c = n.child[lane];
                if c == NONE {
                    continue;
                }
                let e = Vec3::new(
                    n.b[1][lane] - n.b[0][lane],
                    n.b[3][lane] - n.b[2][lane],
                    n.b[5][lane] - n.b[4][lane],
                );
                let a = 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x) / root;
                cost += if c & LEAF != 0 {
                    a * ((c >> 28) & 7) as f32
                } else {
                    a
                };
            }
        }
        cost
    }

    /// The largest number of triangles in a leaf ([`MAX_LEAF`](crate::MAX_LEAF) at most).
    pub fn max_leaf(&self) -> usize {
        self.leaves().map(|(_, count)| count).max().unwrap_or(0)
    }

    /// Every leaf, as (first triangle, count).
    fn leaves(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.nodes.iter().flat_map(|n| {
            n.child
                .iter()
                .filter(|&&c| c != NONE && c & LEAF != 0)
                .map(|&c| ((c & 0x0fff_ffff) as usize, ((c >> 28) & 7) as usize))
        })
    }
}

/// Lays out a 4-wide node: boxes padded (see the module docs), unused slots empty.
fn flatten(node: &WideNode) -> Node {
    let mut out = Node {
        b: [
            Vec4::INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::INFINITY,
            Vec4::NEG_INFINITY,
        ],
        child: [NONE; 4],
    };
    for (lane, slot) in node.iter().enumerate() {
        let Some(c) = slot else { continue };
        let pad = c.bounds.min.abs().max(c.bounds.max.abs()) * (1.0 / 1048576.0) + 1e-20;
        let (lo, hi) = (c.bounds.min - pad, c.bounds.max + pad);
        for axis in 0..3 {
            out.b[2 * axis][lane] = lo[axis];
            out.b[2 * axis + 1][lane] = hi[axis];
        }
        out.child[lane] = if c.count != 0 {
            LEAF | (c.count << 28) | c.first
        } else {
            c.first
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives;
    use crate::MAX_LEAF;

    /// Closest hit by testing every triangle.
    fn brute(mesh: &Mesh, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, u32)> {
        let mut best: Option<(f32, u32)> = None;
        let mut t_max = t_max;
        for (k, t) in mesh.indices.iter().enumerate() {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            if let Some((t, _, _)) = intersect_triangle(ray, a, b - a, c - a, t_min, t_max) {
                t_max = t;
                best = Some((t, k as u32));
            }
        }
        best
    }

    #[test]
    fn bvh_hits_equal_brute_force_on_the_teapot() {
        let mesh = primitives::builtin_mesh("teapot:6").unwrap().unwrap();
        let bvh = Bvh::from_meshes(&[&mesh]);
        assert_eq!(bvh.triangle_count(), mesh.triangle_count());
        let mut rng = mirrorball_testkit::Rng::new(0x9e3779b97f4a7c15);
        let mut dir = || rng.dir().as_vec3();
        let (mut hits, mut occluded) = (0, 0);
        for k in 0..1000 {
            // Half the rays start outside and aim at the teapot, half start inside it.
            let ray = if k % 2 == 0 {
                let o = dir() * 2.5;
                let aim = (dir() * 0.5 - o).normalize();
                Ray::new(o, aim)
            } else {
                Ray::new(dir() * 0.1, dir())
            };
            let expect = brute(&mesh, &ray, 1e-4, f32::INFINITY);
            let got = bvh.intersect(&ray, 1e-4, f32::INFINITY);
            match (expect, got) {
                (None, None) => {}
                (Some((t, tri)), Some(h)) => {
                    hits += 1;
                    assert_eq!(h.object, 0);
                    // The same t; the same triangle unless two share that t (an edge).
                    assert!(
                        (h.t - t).abs() <= 1e-6 * t.max(1.0),
                        "ray {k}: {} vs {t}",
                        h.t
                    );
                    if h.triangle != tri {
                        let [a, b, c] =
                            mesh.indices[h.triangle as usize].map(|i| mesh.positions[i as usize]);
                        assert!(intersect_triangle(&ray, a, b - a, c - a, 1e-4, 1e9).is_some());
                    }
                    let p = ray.at(h.t);
                    let [a, b, c] =
                        mesh.indices[h.triangle as usize].map(|i| mesh.positions[i as usize]);
                    let q = a * (1.0 - h.u - h.v) + b * h.u + c * h.v;
                    assert!((p - q).length() < 1e-4, "ray {k}: {p} vs {q}");
                }
                (e, g) => panic!("ray {k}: brute force {e:?}, bvh {g:?}"),
            }
            let o = bvh.occluded(&ray, 1e-4, f32::INFINITY);
            assert_eq!(o, expect.is_some(), "ray {k}");
            occluded += o as usize;
            // A t_max just before the hit hides it.
            if let Some((t, _)) = expect {
                assert!(
                    !bvh.occluded(&ray, 1e-4, t * 0.999)
                        || brute(&mesh, &ray, 1e-4, t * 0.999).is_some()
                );
            }
        }
        assert!(hits > 400, "only {hits} hits");
        assert_eq!(hits, occluded);
    }

    #[test]
    fn build_is_deterministic_and_bounded() {
        let mesh = primitives::sphere(40);
        let a = Bvh::from_meshes(&[&mesh]);
        let b = Bvh::from_meshes(&[&mesh]);
        assert_eq!(a.node_count(), b.node_count());
        for (x, y) in a.nodes.iter().zip(&b.nodes) {
            for (p, q) in x.b.iter().zip(&y.b) {
                assert_eq!(
                    p.to_array().map(f32::to_bits),
                    q.to_array().map(f32::to_bits)
                );
            }
            assert_eq!(x.child, y.child);
        }
        assert_eq!(a.ids, b.ids);
        assert!(a.max_leaf() <= MAX_LEAF);
        assert!(a.depth() < STACK);
        // Every triangle is in exactly one leaf.
        let mut seen = vec![0u8; a.triangle_count()];
        for (first, count) in a.leaves() {
            for s in &mut seen[first..first + count] {
                *s += 1;
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
        let bounds = a.bounds();
        assert!((bounds.max - Vec3::ONE).abs().max_element() < 1e-5);
    }

    #[test]
    fn objects_are_reported_and_degenerate_input_is_fine() {
        let a = primitives::sphere(8);
        let b = primitives::cube().transformed(&glam::Mat4::from_translation(Vec3::X * 5.0));
        let bvh = Bvh::from_meshes(&[&a, &b]);
        let h = bvh
            .intersect(
                &Ray::new(Vec3::new(5.0, 0.0, 10.0), Vec3::NEG_Z),
                0.0,
                f32::INFINITY,
            )
            .unwrap();
        assert_eq!(h.object, 1);
        assert!((h.t - 9.0).abs() < 1e-5);
        let h = bvh
            .intersect(
                &Ray::new(Vec3::new(0.0, 0.0, 10.0), Vec3::NEG_Z),
                0.0,
                f32::INFINITY,
            )
            .unwrap();
        assert_eq!(h.object, 0);
        // Axis-aligned rays with zero direction components through a box face work.
        let h = bvh.intersect(
            &Ray::new(Vec3::new(5.0, 1.0, 10.0), Vec3::NEG_Z),
            0.0,
            100.0,
        );
        assert!(h.is_some());

        // Many identical triangles (all centroids equal) still build, in small leaves.
        let t = Triangle {
            vertices: [Vec3::ZERO, Vec3::X, Vec3::Y],
            object: 0,
            index: 0,
        };
        let same = Bvh::build(&vec![t; 1000]);
        assert!(same.max_leaf() <= MAX_LEAF);
        assert!(same.depth() < STACK);
        assert!(same.occluded(&Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::NEG_Z), 0.0, 2.0));
        let empty = Bvh::build(&[]);
        assert!(empty
            .intersect(&Ray::new(Vec3::ZERO, Vec3::X), 0.0, 1.0)
            .is_none());
        assert!(!empty.occluded(&Ray::new(Vec3::ZERO, Vec3::X), 0.0, 1.0));
        assert!(empty.bounds().is_empty());
    }
}
