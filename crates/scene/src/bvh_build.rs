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
//! binning.) The build is single-threaded and deterministic: the same triangles in the same
//! order give the same tree, bit for bit.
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
    let centroids: Vec<Vec3> = boxes.iter().map(|b| b.center()).collect();
    let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
    let mut nodes = Vec::with_capacity((2 * boxes.len() / MAX_LEAF).max(1) + 1);
    let bounds_of = |range: &[u32]| {
        let mut b = Aabb::EMPTY;
        let mut c = Aabb::EMPTY;
        for &i in range {
            b = b.union(&boxes[i as usize]);
            c.grow(centroids[i as usize]);
        }
        (b, c)
    };
    nodes.push(BuildNode {
        bounds: Aabb::EMPTY,
        first: 0,
        count: 0,
    });
    let mut max_depth = 0;
    if boxes.is_empty() {
        return Built { nodes, order };
    }
    // (node, start, end, depth): nodes to fill in.
    let mut work = vec![(0usize, 0usize, boxes.len(), 1usize)];
    while let Some((node, start, end, depth)) = work.pop() {
        max_depth = max_depth.max(depth);
        let (bounds, cbounds) = bounds_of(&order[start..end]);
        nodes[node].bounds = bounds;
        let n = end - start;
        let leaf = BuildNode {
            bounds,
            first: start as u32,
            count: n as u32,
        };
        if n == 1 {
            nodes[node] = leaf;
            continue;
        }
        let mid = if depth >= MEDIAN_DEPTH {
            None
        } else {
            match best_split(boxes, &centroids, &order[start..end], &cbounds) {
                Some((axis, bin, cost)) => {
                    let leaf_cost = n as f32;
                    let split_cost = TRAVERSAL_COST + cost / bounds.area().max(f32::MIN_POSITIVE);
                    if n <= MAX_LEAF && leaf_cost <= split_cost {
                        nodes[node] = leaf;
                        continue;
                    }
                    let m = partition(&centroids, &mut order[start..end], &cbounds, axis, bin);
                    (m > 0 && m < n).then_some(start + m)
                }
                None => None,
            }
        };
        let mid = match mid {
            Some(m) => m,
            None if n <= MAX_LEAF => {
                nodes[node] = leaf;
                continue;
            }
            None => {
                median_split(&centroids, &mut order[start..end], &cbounds);
                start + n / 2
            }
        };
        let left = nodes.len();
        nodes.push(BuildNode {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        });
        nodes.push(nodes[left]);
        nodes[node] = BuildNode {
            bounds,
            first: left as u32,
            count: 0,
        };
        // Right first, so the left subtree is filled in (and laid out) first.
        work.push((left + 1, mid, end, depth + 1));
        work.push((left, start, mid, depth + 1));
    }
    debug_assert!(max_depth <= MEDIAN_DEPTH + 33);
    Built { nodes, order }
}

/// The bin of a centroid along `axis`.
#[inline]
fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// The cheapest binned split: `(axis, first bin of the right side, SAH numerator)`, or `None`
/// when the centroids all coincide.
fn best_split(
    boxes: &[Aabb],
    centroids: &[Vec3],
    range: &[u32],
    cbounds: &Aabb,
) -> Option<(usize, usize, f32)> {
    let extent = cbounds.extent();
    let mut best: Option<(usize, usize, f32)> = None;
    for axis in 0..3 {
        // (Also skips a NaN extent.)
        if extent[axis].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        let lo = cbounds.min[axis];
        let scale = BINS as f32 / extent[axis];
        let mut bins = [EMPTY_BIN; BINS];
        for &i in range {
            let b = &mut bins[bin_of(centroids[i as usize][axis], lo, scale)];
            b.bounds = b.bounds.union(&boxes[i as usize]);
            b.count += 1;
        }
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
fn partition(
    centroids: &[Vec3],
    range: &mut [u32],
    cbounds: &Aabb,
    axis: usize,
    bin: usize,
) -> usize {
    let lo = cbounds.min[axis];
    let scale = BINS as f32 / cbounds.extent()[axis];
    let (mut i, mut j) = (0, range.len());
    while i < j {
        if bin_of(centroids[range[i] as usize][axis], lo, scale) < bin {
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
fn median_split(centroids: &[Vec3], range: &mut [u32], cbounds: &Aabb) {
    let e = cbounds.extent();
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = range.len() / 2;
    range.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis]
            .total_cmp(&centroids[b as usize][axis])
            .then(a.cmp(&b))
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
