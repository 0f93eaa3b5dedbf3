//! A hierarchy of the source map's texels for integrating zonal kernels over the sphere.
//!
//! Every face of the source map gets a pyramid: level 0 holds its texels, each level above
//! merges 2 x 2 nodes of the one below. A node keeps, for two weights (solid angle, and
//! radiance times solid angle as luminance), their sum, their mean direction and the covariance
//! of the direction about it (the radiance sums per channel ride on the luminance moments).
//!
//! An integral `sum over texels t of L_t K(r . d_t) omega_t` for a kernel `K` of the cosine of
//! the angle to `r` is taken over whole nodes where the kernel is smooth across them, and down
//! to texels where it is not. A node's share is its weight times the second-order expansion of
//! `K` about the node's mean, `E[K(x)] = K(mean x) + K''(mean x) var(x) / 2` with `x = r . d`
//! (linear in `d`, so the mean and variance of `x` follow exactly from the moments of `d`).
//! The error of a node is then of fourth order in its size over the kernel's local scale, and a
//! bright texel (a sun) inside a large node is still placed where it is.

use crate::{EnvMap, Projection};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// The moments of one node.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Node {
    /// The unit direction of the node's solid-angle mean.
    pub g: Vec3,
    /// The largest angle from `g` to a texel centre of the node plus that texel's radius.
    pub rho: f32,
    /// `sin(min(rho, pi))`.
    pub sin_rho: f32,
    /// Solid angle.
    pub omega: f32,
    /// Solid-angle-weighted mean direction (not of unit length).
    pub om_mu: Vec3,
    /// Solid-angle-weighted covariance of the direction: xx, yy, zz, xy, xz, yz.
    pub om_cov: [f32; 6],
    /// Radiance times solid angle, per channel.
    pub e: Vec3,
    /// Luminance-weighted mean direction.
    pub e_mu: Vec3,
    /// Radiance-weighted mean direction of each channel (red, green, blue).
    pub c_mu: [Vec3; 3],
    /// Luminance-weighted covariance of the direction.
    pub e_cov: [f32; 6],
}

/// Moments accumulated in double precision while the tree is built.
#[derive(Clone, Copy, Default)]
struct Acc {
    w: f64,
    mu: DVec3,
    // second moment about the origin: xx, yy, zz, xy, xz, yz
    m2: [f64; 6],
}

impl Acc {
    fn point(w: f64, d: DVec3) -> Acc {
        Acc {
            w,
            mu: d * w,
            m2: [
                w * d.x * d.x,
                w * d.y * d.y,
                w * d.z * d.z,
                w * d.x * d.y,
                w * d.x * d.z,
                w * d.y * d.z,
            ],
        }
    }

    fn add(&mut self, o: &Acc) {
        self.w += o.w;
        self.mu += o.mu;
        for k in 0..6 {
            self.m2[k] += o.m2[k];
        }
    }

    /// (mean, covariance) per unit weight; `fallback` when the weight is zero.
    fn central(&self, fallback: (Vec3, [f32; 6])) -> (Vec3, [f32; 6]) {
        if self.w <= 0.0 {
            return fallback;
        }
        let m = self.mu / self.w;
        let e = |k: usize| self.m2[k] / self.w;
        let cov = [
            (e(0) - m.x * m.x).max(0.0),
            (e(1) - m.y * m.y).max(0.0),
            (e(2) - m.z * m.z).max(0.0),
            e(3) - m.x * m.y,
            e(4) - m.x * m.z,
            e(5) - m.y * m.z,
        ];
        (m.as_vec3(), cov.map(|c| c as f32))
    }
}

/// The full moments of a node while building.
#[derive(Clone, Copy, Default)]
struct Build {
    om: Acc,
    lum: Acc,
    e: DVec3,
    // radiance-weighted direction sums per channel
    c_mu: [DVec3; 3],
    rho: f64,
}

/// One face's pyramid level: `w` x `h` nodes, row by row.
struct Grid {
    w: usize,
    h: usize,
    nodes: Vec<Node>,
}

/// What the traversal reads of every node it visits (32 bytes): where the node is, how large,
/// and where its children are.
#[derive(Clone, Copy, Debug, Default)]
struct Hot {
    g: Vec3,
    rho: f32,
    sin_rho: f32,
    omega: f32,
    /// Index of the first child (children are stored together); 0 children for a finest node.
    first: u32,
    children: u32,
}

/// The pyramids of every face of a source map, flattened: each node's children stored side
/// by side, the moments apart from what the traversal reads.
pub(crate) struct Tree {
    hot: Vec<Hot>,
    cold: Vec<Node>,
    /// The nodes a traversal starts from: the largest no wider than [`MAX_NODE_RADIUS`].
    start: Vec<u32>,
    /// Texels with a negative channel, counted and set to 0.
    pub negative: u64,
}

/// Nodes wider than this (radians) are always split: the kernel's expansion would not hold.
const MAX_NODE_RADIUS: f32 = 0.5;

/// The pyramids flattened breadth first, so that every node's children lie side by side.
fn flatten(faces: Vec<Vec<Grid>>) -> (Vec<Hot>, Vec<Node>, Vec<u32>) {
    let mut order: Vec<(usize, usize, usize, usize)> = Vec::new();
    for (f, grids) in faces.iter().enumerate() {
        let top = grids.len() - 1;
        for j in 0..grids[top].h {
            for i in 0..grids[top].w {
                order.push((f, top, i, j));
            }
        }
    }
    let roots = order.len();
    let mut hot = Vec::new();
    let mut cold = Vec::new();
    let mut at = 0;
    while at < order.len() {
        let (f, k, i, j) = order[at];
        let grid = &faces[f][k];
        let n = grid.nodes[j * grid.w + i];
        let first = order.len();
        if k > 0 {
            let below = &faces[f][k - 1];
            for cj in 2 * j..(2 * j + 2).min(below.h) {
                for ci in 2 * i..(2 * i + 2).min(below.w) {
                    if below.nodes[cj * below.w + ci].omega > 0.0 {
                        order.push((f, k - 1, ci, cj));
                    }
                }
            }
        }
        hot.push(Hot {
            g: n.g,
            rho: n.rho,
            sin_rho: n.sin_rho,
            omega: n.omega,
            first: first as u32,
            children: (order.len() - first) as u32,
        });
        cold.push(n);
        at += 1;
    }
    // the start: roots split while wider than the expansion holds
    let mut start: Vec<u32> = (0..roots as u32).collect();
    loop {
        let mut next = Vec::with_capacity(start.len() * 4);
        let mut split = false;
        for &n in &start {
            let h = hot[n as usize];
            if h.rho > MAX_NODE_RADIUS && h.children > 0 {
                next.extend(h.first..h.first + h.children);
                split = true;
            } else if h.omega > 0.0 {
                next.push(n);
            }
        }
        start = next;
        if !split {
            break;
        }
    }
    (hot, cold, start)
}

/// The bytes a tree of at most `nodes` finest nodes takes while it is built.
pub(crate) fn tree_bytes(nodes: u64) -> u64 {
    let each = std::mem::size_of::<Node>() + std::mem::size_of::<Build>();
    nodes.saturating_mul(each as u64 * 4 / 3 + 1)
}

/// Rec. 709 luminance.
fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

fn finish(b: &Build) -> Node {
    let g = if b.om.w > 0.0 {
        (b.om.mu / b.om.w).normalize_or_zero()
    } else {
        DVec3::Z
    };
    let om = b.om.central((g.as_vec3(), [0.0; 6]));
    let lum = b.lum.central(om);
    let c_mu = std::array::from_fn(|c| {
        if b.e[c] > 0.0 {
            (b.c_mu[c] / b.e[c]).as_vec3()
        } else {
            lum.0
        }
    });
    Node {
        c_mu,
        g: g.as_vec3(),
        rho: b.rho as f32,
        sin_rho: b.rho.min(std::f64::consts::PI).sin() as f32,
        omega: b.om.w as f32,
        om_mu: om.0,
        om_cov: om.1,
        e: b.e.as_vec3(),
        e_mu: lum.0,
        e_cov: lum.1,
    }
}

impl Tree {
    /// The tree of `map`'s base level, its finest nodes blocks of `2^k` x `2^k` texels for the
    /// smallest `k` that keeps them within `max_nodes` (their moments still those of every
    /// texel). Texels outside a disc map's disc (no solid angle) take no part; negative
    /// channels are set to 0 and counted.
    pub(crate) fn new(map: &EnvMap, max_nodes: u64) -> Tree {
        let p = map.projection();
        let nfaces = if p == Projection::Cube { 6 } else { 1 };
        let (w, h) = map.face_size(0);
        let mut block = 1usize;
        while (w as u64).div_ceil(block as u64) * (h as u64).div_ceil(block as u64) * nfaces
            > max_nodes.max(1)
            && block < w.max(h) as usize
        {
            block *= 2;
        }
        let negative = std::sync::atomic::AtomicU64::new(0);
        let texels = Texels::new(p, w, h);
        let faces = (0..nfaces as u8)
            .map(|face| {
                let (mut lw, mut lh) = ((w as usize).div_ceil(block), (h as usize).div_ceil(block));
                let mut level: Vec<Build> = (0..lw * lh)
                    .into_par_iter()
                    .map(|k| {
                        let (bi, bj) = (k % lw * block, k / lw * block);
                        if block == 1 {
                            return leaf(map, &texels, face, bi as u32, bj as u32, &negative);
                        }
                        let mut b = Build::default();
                        let mut kids = Vec::with_capacity(block * block);
                        for j in bj..(bj + block).min(h as usize) {
                            for i in bi..(bi + block).min(w as usize) {
                                let t = leaf(map, &texels, face, i as u32, j as u32, &negative);
                                b.add(&t);
                                kids.push(t);
                            }
                        }
                        b.bound(&kids);
                        b
                    })
                    .collect();
                let mut grids = vec![Grid {
                    w: lw,
                    h: lh,
                    nodes: level.par_iter().map(finish).collect(),
                }];
                while lw > 1 || lh > 1 {
                    let (nw, nh) = (lw.div_ceil(2), lh.div_ceil(2));
                    let up: Vec<Build> = (0..nw * nh)
                        .into_par_iter()
                        .map(|k| merge(&level, lw, lh, k % nw, k / nw))
                        .collect();
                    grids.push(Grid {
                        w: nw,
                        h: nh,
                        nodes: up.par_iter().map(finish).collect(),
                    });
                    level = up;
                    (lw, lh) = (nw, nh);
                }
                grids
            })
            .collect();
        let (hot, cold, start) = flatten(faces);
        Tree {
            hot,
            cold,
            start,
            negative: negative.into_inner(),
        }
    }

    /// The integral of `kernel` about the unit direction `r` over the map, with the same
    /// kernel's integral of solid angle: `(sum L K omega, sum K omega)`.
    pub(crate) fn integrate(&self, r: Vec3, kernel: &impl Zonal) -> (DVec3, f64) {
        let mut sum = DVec3::ZERO;
        let mut weight = 0.0f64;
        let mut stack: Vec<u32> = Vec::with_capacity(self.start.len() + 256);
        let scale = kernel.scale();
        let horizon = kernel.horizon_radius();
        stack.extend(self.start.iter().rev());
        while let Some(k) = stack.pop() {
            let h = &self.hot[k as usize];
            let xg = r.dot(h.g);
            let (sin_rho, rho) = (h.sin_rho, h.rho);
            // wholly behind the horizon, where every kernel is zero
            if xg < -sin_rho && rho < std::f32::consts::FRAC_PI_2 {
                continue;
            }
            if h.children > 0 {
                let chord = (2.0 * (1.0 - xg)).max(0.0).sqrt();
                let near = (chord - rho).max(0.0);
                let straddles = xg.abs() < sin_rho;
                let smooth = if near < scale {
                    rho <= NEAR_RATIO * scale
                } else {
                    rho <= FAR_RATIO * near
                };
                if !smooth || (straddles && rho > horizon) || rho > MAX_NODE_RADIUS {
                    stack.extend(h.first..h.first + h.children);
                    continue;
                }
            }
            let n = &self.cold[k as usize];
            weight += n.omega as f64 * expect(kernel, r, n.om_mu, &n.om_cov);
            if n.e != Vec3::ZERO {
                sum += shares(kernel, r, n);
            }
        }
        (sum, weight)
    }
}

/// The variance of `x = r . d` over a node whose directions have covariance `cov`.
#[inline]
fn variance(r: Vec3, cov: &[f32; 6]) -> f32 {
    let v = r.x * r.x * cov[0]
        + r.y * r.y * cov[1]
        + r.z * r.z * cov[2]
        + 2.0 * (r.x * r.y * cov[3] + r.x * r.z * cov[4] + r.y * r.z * cov[5]);
    v.max(0.0)
}

/// The expected kernel value over a node with mean direction `mu` and covariance `cov`.
#[inline]
fn expect(kernel: &impl Zonal, r: Vec3, mu: Vec3, cov: &[f32; 6]) -> f64 {
    let (f, _, f2) = kernel.eval(r.dot(mu) as f64);
    (f + 0.5 * f2 * variance(r, cov) as f64).max(0.0)
}

/// The radiance a node adds: each channel's sum times the kernel expanded about the
/// luminance mean, moved to first order to the channel's own mean.
#[inline]
fn shares(kernel: &impl Zonal, r: Vec3, n: &Node) -> DVec3 {
    let x = r.dot(n.e_mu) as f64;
    let (f, f1, f2) = kernel.eval(x);
    let base = f + 0.5 * f2 * variance(r, &n.e_cov) as f64;
    DVec3::from_array(std::array::from_fn(|c| {
        let dx = r.dot(n.c_mu[c]) as f64 - x;
        n.e[c] as f64 * (base + f1 * dx).max(0.0)
    }))
}

/// The largest node radius, as a share of the kernel's scale, taken whole near the peak.
const NEAR_RATIO: f32 = 0.4;
/// The largest node radius, as a share of its distance, taken whole away from the peak.
const FAR_RATIO: f32 = 0.4;

/// A kernel of the cosine `x` of the angle between the lookup direction and a direction,
/// zero behind the horizon (`x <= 0`).
pub(crate) trait Zonal: Sync {
    /// The kernel and its first and second derivatives at `x`.
    fn eval(&self, x: f64) -> (f64, f64, f64);
    /// The angle (radians) over which the kernel changes near its peak.
    fn scale(&self) -> f32;
    /// The largest node radius taken whole where it straddles the horizon.
    fn horizon_radius(&self) -> f32 {
        0.02
    }
}

/// Where the texels of a map lie: each one's direction, solid angle and radius (half its
/// diagonal, as an angle), from per-row and per-column tables for a lat-long map.
struct Texels {
    p: Projection,
    w: u32,
    h: u32,
    // lat-long: (sin theta, cos theta, solid angle, radius) per row, (sin phi, cos phi) per column
    rows: Vec<(f64, f64, f64, f64)>,
    cols: Vec<(f64, f64)>,
}

impl Texels {
    fn new(p: Projection, w: u32, h: u32) -> Texels {
        use std::f64::consts::PI;
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        if p == Projection::LatLong {
            let dphi = 2.0 * PI / w as f64;
            rows = (0..h)
                .map(|j| {
                    let (st, ct) = (PI * (j as f64 + 0.5) / h as f64).sin_cos();
                    let omega = crate::latlong::texel_solid_angle(j, w, h);
                    let tall = PI / h as f64;
                    (
                        st,
                        ct,
                        omega,
                        0.5 * (tall * tall + (st * dphi).powi(2)).sqrt(),
                    )
                })
                .collect();
            cols = (0..w)
                .map(|i| (2.0 * PI * ((i as f64 + 0.5) / w as f64 - 0.5)).sin_cos())
                .collect();
        }
        Texels {
            p,
            w,
            h,
            rows,
            cols,
        }
    }

    /// `(direction, solid angle, radius)` of texel `(i, j)` of `face`; `None` where the map
    /// has no texel (outside a disc).
    #[inline]
    fn at(&self, face: u8, i: u32, j: u32) -> Option<(DVec3, f64, f64)> {
        if self.p == Projection::LatLong {
            let (st, ct, omega, rho) = self.rows[j as usize];
            let (sp, cp) = self.cols[i as usize];
            return Some((DVec3::new(st * sp, ct, -st * cp), omega, rho));
        }
        let omega = self.p.texel_solid_angle(face, i, j, self.w, self.h);
        let c = crate::TexCoord::centre(face, i, j, self.w, self.h);
        let d = self.p.coord_to_dir(c).filter(|_| omega > 0.0)?;
        Some((d, omega, (omega * 0.5).sqrt()))
    }
}

/// The moments of texel `(i, j)` of `face`.
fn leaf(
    map: &EnvMap,
    at: &Texels,
    face: u8,
    i: u32,
    j: u32,
    negative: &std::sync::atomic::AtomicU64,
) -> Build {
    let Some((d, omega, rho)) = at.at(face, i, j) else {
        return Build::default();
    };
    let t = map.texel(0, face, i, j);
    let mut l = DVec3::new(t.x as f64, t.y as f64, t.z as f64);
    if l.min_element() < 0.0 {
        negative.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        l = l.max(DVec3::ZERO);
    }
    Build {
        om: Acc::point(omega, d),
        lum: Acc::point(luminance(l) * omega, d),
        e: l * omega,
        c_mu: [d * (l.x * omega), d * (l.y * omega), d * (l.z * omega)],
        rho,
    }
}

impl Build {
    fn add(&mut self, c: &Build) {
        self.om.add(&c.om);
        self.lum.add(&c.lum);
        self.e += c.e;
        for k in 0..3 {
            self.c_mu[k] += c.c_mu[k];
        }
    }

    /// Sets the radius to cover every one of `kids` (already added).
    fn bound(&mut self, kids: &[Build]) {
        let g = if self.om.w > 0.0 {
            (self.om.mu / self.om.w).normalize_or_zero()
        } else {
            DVec3::Z
        };
        for c in kids {
            if c.om.w > 0.0 {
                let cg = (c.om.mu / c.om.w).normalize_or_zero();
                let angle = g.dot(cg).clamp(-1.0, 1.0).acos();
                self.rho = self.rho.max(angle + c.rho);
            }
        }
    }
}

/// The merge of the up-to-four nodes under node `(i, j)` of the level above a `w` x `h` one.
fn merge(level: &[Build], w: usize, h: usize, i: usize, j: usize) -> Build {
    let mut b = Build::default();
    let mut kids = [Build::default(); 4];
    let mut n = 0;
    for cj in 2 * j..(2 * j + 2).min(h) {
        for ci in 2 * i..(2 * i + 2).min(w) {
            kids[n] = level[cj * w + ci];
            b.add(&kids[n]);
            n += 1;
        }
    }
    b.bound(&kids[..n]);
    b
}
