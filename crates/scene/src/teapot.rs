//! The Utah teapot, tessellated from Martin Newell's 32 bicubic Bezier patches.
//!
//! Each patch `P(u, v) = sum_r sum_c B_r(v) B_c(u) P[r][c]` (Bernstein polynomials
//! `B_0..B_3` of degree 3, `r` the control point row, `c` its column) is sampled on an
//! `(N + 1) x (N + 1)` grid of `(u, v) = (j / N, i / N)` and split into `N x N` quads of two
//! triangles, so the mesh has `32 * 2 * N^2` triangles. Neighbouring patches share their edge
//! control points, so their edge vertices coincide; they are not welded (each patch keeps
//! its own vertices and its own `(u, v)` as texture coordinates).
//!
//! Normals are analytic: `n = dP/du x dP/dv`, normalised. The lid's knob and the bottom close
//! in poles, where a whole row of control points is one point and `dP/du` vanishes; there
//! the limit of the normal is used instead: near a pole at `v = 0`, `dP/du ~ v d2P/dudv`,
//! so `d2P/dudv` (negated at `v = 1`, and likewise for a column pole in `u`) takes the place
//! of the vanishing derivative. The quads that touch a pole have one zero-area triangle each;
//! they are kept so that every patch has the same count (they never hit a ray and do not
//! rasterise).
//!
//! The data is Z-up with the spout towards +X; it is turned to +Y up by
//! `(x, y, z) -> (x, z, -y)` (a rotation about X: the spout stays at +X, the handle at -X),
//! then centred on the middle of its control points' bounding box and scaled by the inverse
//! of that box's half-diagonal, so the teapot fits in the unit sphere about the origin.

use crate::teapot_data::{PATCHES, POINTS};
use crate::Mesh;
use glam::{DVec3, Vec2};

/// The default number of quads along each side of a patch.
pub const DEFAULT_DIVISIONS: u32 = 12;
/// The largest accepted number of quads along a side (4 million triangles).
pub const MAX_DIVISIONS: u32 = 256;
/// Number of Bezier patches.
pub const PATCH_COUNT: usize = 32;

/// The Bernstein polynomials of degree 3 at `t`.
fn bernstein(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t]
}

/// Their derivatives at `t`.
fn bernstein_derivative(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [
        -3.0 * s * s,
        3.0 * s * s - 6.0 * t * s,
        6.0 * t * s - 3.0 * t * t,
        3.0 * t * t,
    ]
}

/// The control points of the teapot, turned to +Y up, centred and scaled (see the module
/// docs), in the order of [`POINTS`].
fn control_points() -> Vec<DVec3> {
    let up: Vec<DVec3> = POINTS
        .iter()
        .map(|&[x, y, z]| DVec3::new(x as f64, z as f64, -(y as f64)))
        .collect();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &p in &up {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let centre = (lo + hi) * 0.5;
    let scale = 2.0 / (hi - lo).length();
    up.into_iter().map(|p| (p - centre) * scale).collect()
}

/// One bicubic patch: 16 control points, row `r`, column `c` at `4 r + c`.
struct Patch([DVec3; 16]);

impl Patch {
    /// `P`, `dP/du`, `dP/dv` and `d2P/dudv` at `(u, v)`.
    fn eval(&self, u: f64, v: f64) -> [DVec3; 4] {
        let (bu, bv) = (bernstein(u), bernstein(v));
        let (du, dv) = (bernstein_derivative(u), bernstein_derivative(v));
        let mut out = [DVec3::ZERO; 4];
        for r in 0..4 {
            for c in 0..4 {
                let p = self.0[4 * r + c];
                out[0] += p * (bv[r] * bu[c]);
                out[1] += p * (bv[r] * du[c]);
                out[2] += p * (dv[r] * bu[c]);
                out[3] += p * (dv[r] * du[c]);
            }
        }
        out
    }

    /// The unit normal at `(u, v)`, with the pole limits of the module docs.
    fn normal(&self, u: f64, v: f64) -> DVec3 {
        const TINY: f64 = 1e-9;
        let [_, mut pu, mut pv, puv] = self.eval(u, v);
        if pu.length() < TINY {
            pu = if v < 0.5 { puv } else { -puv };
        }
        if pv.length() < TINY {
            pv = if u < 0.5 { puv } else { -puv };
        }
        let n = pu.cross(pv);
        if n.length() > TINY {
            return n.normalize();
        }
        // Not expected on the teapot: step a little into the patch.
        let (u2, v2) = (u + (0.5 - u) * 1e-3, v + (0.5 - v) * 1e-3);
        let [_, pu, pv, _] = self.eval(u2, v2);
        pu.cross(pv).normalize_or(DVec3::Y)
    }
}

/// The teapot with `divisions x divisions` quads per patch (at least 1).
pub fn teapot(divisions: u32) -> Mesh {
    let n = divisions.max(1);
    let points = control_points();
    let per_side = n + 1;
    let per_patch = (per_side * per_side) as usize;
    let mut mesh = Mesh {
        positions: Vec::with_capacity(PATCH_COUNT * per_patch),
        normals: Vec::with_capacity(PATCH_COUNT * per_patch),
        uvs: Vec::with_capacity(PATCH_COUNT * per_patch),
        indices: Vec::with_capacity(PATCH_COUNT * 2 * (n * n) as usize),
    };
    for indices in PATCHES.iter() {
        let patch = Patch(indices.map(|i| points[i as usize]));
        let base = mesh.positions.len() as u32;
        for i in 0..=n {
            let v = i as f64 / n as f64;
            for j in 0..=n {
                let u = j as f64 / n as f64;
                let [p, ..] = patch.eval(u, v);
                mesh.positions.push(p.as_vec3());
                mesh.normals.push(patch.normal(u, v).as_vec3());
                mesh.uvs.push(Vec2::new(u as f32, v as f32));
            }
        }
        for i in 0..n {
            for j in 0..n {
                let a = base + i * per_side + j; // (u, v)
                let b = a + 1; // u + du
                let d = a + per_side; // v + dv
                let c = d + 1;
                // dP/du x dP/dv is the outward normal: (a, b, d) winds around it.
                mesh.indices.push([a, b, d]);
                mesh.indices.push([b, c, d]);
            }
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn teapot_has_32_patches_of_triangles() {
        for n in [1, 4, 12] {
            let m = teapot(n);
            m.validate("teapot").unwrap();
            assert_eq!(m.triangle_count(), PATCH_COUNT * 2 * (n * n) as usize);
            assert_eq!(m.vertex_count(), PATCH_COUNT * ((n + 1) * (n + 1)) as usize);
        }
    }

    #[test]
    fn teapot_fits_the_unit_sphere_and_stands_up() {
        let m = teapot(12);
        let b = m.bounds();
        let r = m.positions.iter().map(|p| p.length()).fold(0.0, f32::max);
        assert!(r <= 1.0 && r > 0.6, "radius {r}");
        let e = b.extent();
        // Wider (spout to handle, X) than tall (Y), taller than 0.4 of the width.
        assert!(e.x > e.y && e.y > 0.4 * e.x, "extent {e}");
        // Symmetric front to back (Z): the data is mirror symmetric in its y.
        assert!((b.min.z + b.max.z).abs() < 1e-4, "{b:?}");
        // The spout (patches 16 to 19) is at +X, the handle (12 to 15) at -X.
        let per = 13 * 13;
        let mean_x = |patches: std::ops::Range<usize>| {
            let r = patches.start * per..patches.end * per;
            m.positions[r.clone()].iter().map(|p| p.x).sum::<f32>() / r.len() as f32
        };
        assert!(mean_x(16..20) > 0.4 && mean_x(12..16) < -0.4);
    }

    #[test]
    fn teapot_normals_point_outward() {
        let m = teapot(12);
        let c = m.positions.iter().copied().sum::<Vec3>() / m.vertex_count() as f32;
        // Area-weighted share of the surface whose normals point away from the centroid
        // (the inside of the rim, of the handle and the underside of the spout face it).
        let (mut out, mut all) = (0.0, 0.0);
        for t in &m.indices {
            let [a, b, d] = t.map(|i| m.positions[i as usize]);
            let area = (b - a).cross(d - a).length();
            let n: Vec3 = t.iter().map(|&i| m.normals[i as usize]).sum();
            let p = (a + b + d) / 3.0;
            all += area;
            if (p - c).dot(n) > 0.0 {
                out += area;
            }
        }
        let frac = out / all;
        assert!(
            frac > 0.85,
            "only {frac} of the surface faces away from the centroid"
        );
        for n in &m.normals {
            assert!((n.length() - 1.0).abs() < 1e-5);
        }
        // Triangles with area wind around their vertex normals.
        let mut bad = 0;
        let mut total = 0;
        for t in 0..m.triangle_count() {
            let f = m.face_normal(t);
            if f == Vec3::ZERO {
                continue;
            }
            total += 1;
            let n: Vec3 = m.indices[t].iter().map(|&i| m.normals[i as usize]).sum();
            if f.dot(n) <= 0.0 {
                bad += 1;
            }
        }
        assert!(
            bad == 0,
            "{bad} of {total} triangles wind against their normals"
        );
    }

    #[test]
    fn poles_have_vertical_normals() {
        let m = teapot(8);
        let points = control_points();
        // 203: the knob's top, 269: the bottom's centre (0-based indices into POINTS).
        for (pole, up) in [(203, true), (269, false)] {
            let at = points[pole].as_vec3();
            let mut found = 0;
            for (p, n) in m.positions.iter().zip(&m.normals) {
                if (*p - at).length() < 1e-6 {
                    found += 1;
                    let y = if up { n.y } else { -n.y };
                    assert!(y > 0.9999, "pole {pole}: normal {n}");
                }
            }
            assert_eq!(found, 4 * 9, "pole {pole}: 4 patches x 9 vertices");
        }
    }
}
