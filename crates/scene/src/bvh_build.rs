//! Building the BVH: top-down binned surface area heuristic.
//!
//! Each node's triangles are split by the plane, among `BINS - 1` candidates per axis spaced
//! evenly across the bounds of their centroids, that minimises the surface area heuristic
//! `C_trav + (A_left N_left + A_right N_right) / A_node` (in units of one triangle test,
//! `C_trav` = [`TRAVERSAL_COST`]); a node becomes a leaf when that is no cheaper than testing
//! all its triangles and it has at most [`MAX_LEAF`] of them. Nodes whose centroids all
//! coincide are split in the middle of their (deterministic) order. Below depth
//! [`MEDIAN_DEPTH`] every split is at the median, which bounds the tree's depth (and so
//! the traversal stack) by `MEDIAN_DEPTH + 32`.
//!
//! (Wald, "On fast Construction of SAH-based Bounding Volume Hierarchies", 2007, for the
//! binning.) Subtrees over many triangles build their halves in parallel; the build is
//! deterministic: the same triangles in the same order give the same tree, bit for bit,
//! whatever the thread count.
//!
//! The binary tree is then collapsed into a 4-wide one for traversal ([`collapse`]): a ray
//! tests the four child boxes of a node at once in SIMD lanes, which halves the depth and the
//! number of steps of a traversal.

use crate::Aabb;
use glam::Vec3;

/// Number of bins per axis.
pub(crate) const BINS: usize = 16;
/// The most triangles in a leaf.
pub const MAX_LEAF: usize = 4;
/// Cost of visiting a node, relative to one triangle test.
pub(crate) const TRAVERSAL_COST: f32 = 1.0;
/// Depth from which splits are at the median.
pub(crate) const MEDIAN_DEPTH: usize = 30;

/// A node of the build: its bounds and either two children (`count == 0`, children at `first`
/// and `first + 1`) or `count` triangles from `first` in the builder's order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BuildNode {
    pub bounds: Aabb,
    pub first: u32,
    pub count: u32,
}

/// The result of a build: nodes (root first) and the order of the triangles in the leaves.
pub(crate) struct Built {
    pub nodes: Vec<BuildNode>,
    pub order: Vec<u32>,
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: u32,
}

const EMPTY_BIN: Bin = Bin {
    bounds: Aabb::EMPTY,
    count: 0,
};

/// Builds over triangles given by their bounding boxes.
pub(crate) fn build(boxes: &[Aabb]) -> Built {
    build_with(boxes, PARALLEL_BELOW)
}

/// Subtrees over at least this many triangles build their two halves on two threads.
const PARALLEL_BELOW: usize = 8192;

/// [`build`], splitting subtrees of at least `parallel` triangles across threads. The tree
/// is the same whatever `parallel` and the thread count: a node's two children sit side by
/// side, followed by all of the left child's descendants, then all of the right child's, as
/// the serial depth-first build lays them out.
fn build_with(boxes: &[Aabb], parallel: usize) -> Built {
    if boxes.is_empty() {
        let root = BuildNode {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        };
        return Built {
            nodes: vec![root],
            order: Vec::new(),
        };
    }
    // each triangle's box, centroid and index side by side, moved as the nodes partition them:
    // every pass over a node's triangles reads memory in order
    let mut items: Vec<Item> = boxes
        .iter()
        .enumerate()
        .map(|(k, b)| Item {
            bounds: *b,
            centroid: b.center(),
            index: k as u32,
        })
        .collect();
    let ctx = Ctx { parallel };
    let (root, below) = ctx.subtree(&mut items, 0, 1);
    let mut nodes = Vec::with_capacity(below.len() + 1);
    nodes.push(shifted(root, 1));
    nodes.extend(below.into_iter().map(|n| shifted(n, 1)));
    let order = items.iter().map(|it| it.index).collect();
    Built { nodes, order }
}

/// A triangle as the build sees it.
#[derive(Clone, Copy)]
struct Item {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

/// `node` with the index of its children moved by `by` (leaves are kept).
fn shifted(node: BuildNode, by: usize) -> BuildNode {
    if node.count == 0 {
        BuildNode {
            first: node.first + by as u32,
            ..node
        }
    } else {
        node
    }
}

/// What a node becomes: a leaf, or an inner node whose triangles are partitioned at `mid`.
enum Decision {
    Leaf(Aabb),
    Split(Aabb, usize),
}

/// The bounds of the triangles of `range` and the bounds of their centroids.
fn bounds_of(range: &[Item]) -> (Aabb, Aabb) {
    let mut b = Aabb::EMPTY;
    let mut c = Aabb::EMPTY;
    for it in range {
        b = b.union(&it.bounds);
        c.grow(it.centroid);
    }
    (b, c)
}

/// Decides the node over `range` (at `depth`), partitioning `range` when it splits.
fn decide(range: &mut [Item], depth: usize) -> Decision {
    let (bounds, cbounds) = bounds_of(range);
    let n = range.len();
    if n == 1 {
        return Decision::Leaf(bounds);
    }
    let mid = if depth >= MEDIAN_DEPTH {
        None
    } else {
        match best_split(range, &cbounds) {
            Some((axis, bin, cost)) => {
                let leaf_cost = n as f32;
                let split_cost = TRAVERSAL_COST + cost / bounds.area().max(f32::MIN_POSITIVE);
                if n <= MAX_LEAF && leaf_cost <= split_cost {
                    return Decision::Leaf(bounds);
                }
                let m = partition(range, &cbounds, axis, bin);
                (m > 0 && m < n).then_some(m)
            }
            None => None,
        }
    };
    match mid {
        Some(m) => Decision::Split(bounds, m),
        None if n <= MAX_LEAF => Decision::Leaf(bounds),
        None => {
            median_split(range, &cbounds);
            Decision::Split(bounds, n / 2)
        }
    }
}

/// The build's one setting: subtrees over at least `parallel` triangles split across threads.
struct Ctx {
    parallel: usize,
}

impl Ctx {
    /// The node over `range` (whose first triangle is at `at` in the whole order) and its
    /// descendants, laid out depth first; the indices of children count from the start of
    /// the returned descendants.
    fn subtree(&self, range: &mut [Item], at: usize, depth: usize) -> (BuildNode, Vec<BuildNode>) {
        if range.len() < self.parallel {
            return self.serial(range, at, depth);
        }
        let n = range.len();
        let (bounds, mid) = match decide(range, depth) {
            Decision::Leaf(bounds) => {
                let leaf = BuildNode {
                    bounds,
                    first: at as u32,
                    count: n as u32,
                };
                return (leaf, Vec::new());
            }
            Decision::Split(bounds, mid) => (bounds, mid),
        };
        let (lo, hi) = range.split_at_mut(mid);
        let ((l, lb), (r, rb)) = rayon::join(
            || self.subtree(lo, at, depth + 1),
            || self.subtree(hi, at + mid, depth + 1),
        );
        let (l_at, r_at) = (2, 2 + lb.len());
        let mut below = Vec::with_capacity(2 + lb.len() + rb.len());
        below.push(shifted(l, l_at));
        below.push(shifted(r, r_at));
        below.extend(lb.into_iter().map(|x| shifted(x, l_at)));
        below.extend(rb.into_iter().map(|x| shifted(x, r_at)));
        let node = BuildNode {
            bounds,
            first: 0,
            count: 0,
        };
        (node, below)
    }

    /// [`Ctx::subtree`] on one thread, with a stack of nodes to fill in.
    fn serial(&self, range: &mut [Item], at: usize, depth: usize) -> (BuildNode, Vec<BuildNode>) {
        let empty = BuildNode {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        };
        let mut nodes = Vec::with_capacity((2 * range.len() / MAX_LEAF).max(1) + 1);
        nodes.push(empty);
        // (node, start, end, depth): nodes to fill in
        let mut work = vec![(0usize, 0usize, range.len(), depth)];
        while let Some((node, start, end, depth)) = work.pop() {
            let mid = match decide(&mut range[start..end], depth) {
                Decision::Leaf(bounds) => {
                    nodes[node] = BuildNode {
                        bounds,
                        first: (at + start) as u32,
                        count: (end - start) as u32,
                    };
                    continue;
                }
                Decision::Split(bounds, mid) => {
                    // children counted from the start of the descendants, one place after
                    // the node at 0
                    nodes[node] = BuildNode {
                        bounds,
                        first: (nodes.len() - 1) as u32,
                        count: 0,
                    };
                    start + mid
                }
            };
            let left = nodes.len();
            nodes.push(empty);
            nodes.push(empty);
            // right first, so the left subtree is filled in (and laid out) first
            work.push((left + 1, mid, end, depth + 1));
            work.push((left, start, mid, depth + 1));
        }
        let below = nodes.split_off(1);
        let root = nodes[0];
        (root, below)
    }
}

/// The bin of a centroid along `axis`.
#[inline]
fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// The cheapest binned split: `(axis, first bin of the right side, SAH numerator)`, or `None`
/// when the centroids all coincide. The bins of the three axes fill in one pass.
fn best_split(range: &[Item], cbounds: &Aabb) -> Option<(usize, usize, f32)> {
    let extent = cbounds.extent();
    // (Also skips a NaN extent.)
    let live = [0, 1, 2].map(|a| extent[a].partial_cmp(&0.0) == Some(std::cmp::Ordering::Greater));
    let lo = cbounds.min;
    let scale = [0, 1, 2].map(|a| {
        if live[a] {
            BINS as f32 / extent[a]
        } else {
            0.0
        }
    });
    let mut bins = [[EMPTY_BIN; BINS]; 3];
    for it in range {
        for axis in 0..3 {
            if live[axis] {
                let b = &mut bins[axis][bin_of(it.centroid[axis], lo[axis], scale[axis])];
                b.bounds = b.bounds.union(&it.bounds);
                b.count += 1;
            }
        }
    }
    let mut best: Option<(usize, usize, f32)> = None;
    for axis in 0..3 {
        if !live[axis] {
            continue;
        }
        let bins = &bins[axis];
        // right_cost[k]: area * count of bins k..BINS.
        let mut right_cost = [0.0f32; BINS];
        let mut acc = EMPTY_BIN;
        for k in (1..BINS).rev() {
            acc.bounds = acc.bounds.union(&bins[k].bounds);
            acc.count += bins[k].count;
            right_cost[k] = acc.bounds.area() * acc.count as f32;
        }
        let mut left = EMPTY_BIN;
        for k in 1..BINS {
            left.bounds = left.bounds.union(&bins[k - 1].bounds);
            left.count += bins[k - 1].count;
            if left.count == 0 || left.count as usize == range.len() {
                continue;
            }
            let cost = left.bounds.area() * left.count as f32 + right_cost[k];
            if best.is_none_or(|(_, _, c)| cost < c) {
                best = Some((axis, k, cost));
            }
        }
    }
    best
}

/// Moves the triangles whose centroid falls in a bin below `bin` along `axis` to the front;
/// returns how many there are.
fn partition(range: &mut [Item], cbounds: &Aabb, axis: usize, bin: usize) -> usize {
    let lo = cbounds.min[axis];
    let scale = BINS as f32 / cbounds.extent()[axis];
    let (mut i, mut j) = (0, range.len());
    while i < j {
        if bin_of(range[i].centroid[axis], lo, scale) < bin {
            i += 1;
        } else {
            j -= 1;
            range.swap(i, j);
        }
    }
    i
}

/// Orders the first half of `range` before the second along the longest centroid axis (ties
/// by index, so the result is deterministic).
fn median_split(range: &mut [Item], cbounds: &Aabb) {
    let e = cbounds.extent();
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = range.len() / 2;
    range.select_nth_unstable_by(mid, |a, b| {
        a.centroid[axis]
            .total_cmp(&b.centroid[axis])
            .then(a.index.cmp(&b.index))
    });
}

/// A child slot of a 4-wide node: its bounds and either an inner node (`count == 0`, the
/// 4-wide node's index in `first`) or a leaf (`count` triangles from `first`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct WideChild {
    pub bounds: Aabb,
    pub first: u32,
    pub count: u32,
}

/// A 4-wide node: up to four children (unused slots are `None`).
pub(crate) type WideNode = [Option<WideChild>; 4];

/// Collapses the binary tree into a 4-wide one (the root first): each 4-wide node takes a
/// binary node's two children and keeps opening the inner child with the largest surface
/// area (the first such on ties) until it has four children or only leaves. Returns the nodes
/// and the depth of the 4-wide tree.
pub(crate) fn collapse(built: &Built) -> (Vec<WideNode>, usize) {
    let n2 = &built.nodes;
    let mut wide: Vec<WideNode> = vec![[None; 4]];
    let mut depth = 0;
    // (binary node, wide node, depth)
    let mut work = vec![(0usize, 0usize, 1usize)];
    while let Some((k2, kw, d)) = work.pop() {
        depth = depth.max(d);
        let mut kids: Vec<usize> = if n2[k2].count != 0 {
            vec![k2]
        } else {
            vec![n2[k2].first as usize, n2[k2].first as usize + 1]
        };
        while kids.len() < 4 {
            let mut open: Option<(usize, f32)> = None;
            for (at, &c) in kids.iter().enumerate() {
                let a = n2[c].bounds.area();
                if n2[c].count == 0 && open.is_none_or(|(_, best)| a > best) {
                    open = Some((at, a));
                }
            }
            let Some((at, _)) = open else { break };
            let c = kids[at];
            kids.splice(at..at + 1, [n2[c].first as usize, n2[c].first as usize + 1]);
        }
        let mut node: WideNode = [None; 4];
        for (slot, &c) in node.iter_mut().zip(&kids) {
            let b = n2[c];
            *slot = Some(if b.count != 0 {
                WideChild {
                    bounds: b.bounds,
                    first: b.first,
                    count: b.count,
                }
            } else {
                wide.push([None; 4]);
                let index = wide.len() - 1;
                work.push((c, index, d + 1));
                WideChild {
                    bounds: b.bounds,
                    first: index as u32,
                    count: 0,
                }
            });
        }
        wide[kw] = node;
    }
    (wide, depth)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Boxes of small triangles scattered deterministically, some coinciding.
    fn boxes(n: usize) -> Vec<Aabb> {
        let mut x = 12345u32;
        let mut next = move || {
            x = x.wrapping_mul(1664525).wrapping_add(1013904223);
            (x >> 8) as f32 / (1u32 << 24) as f32
        };
        (0..n)
            .map(|k| {
                let c = if k % 97 == 0 {
                    Vec3::splat(0.5)
                } else {
                    Vec3::new(next(), next() * 0.2, next() * 3.0)
                };
                let mut b = Aabb::EMPTY;
                b.grow(c);
                b.grow(c + Vec3::new(next(), next(), next()) * 0.01);
                b
            })
            .collect()
    }

    #[test]
    fn the_parallel_build_lays_out_the_serial_tree() {
        let boxes = boxes(20_000);
        let serial = build_with(&boxes, usize::MAX);
        assert!(serial.nodes.len() > 5000);
        for parallel in [2, 64, 5000] {
            let split = build_with(&boxes, parallel);
            assert_eq!(
                split.order, serial.order,
                "order, parallel below {parallel}"
            );
            assert_eq!(
                format!("{:?}", split.nodes),
                format!("{:?}", serial.nodes),
                "nodes, parallel below {parallel}"
            );
        }
    }
}
