//! The DFG table of the split sum: the directional albedo of GGX with the height-correlated
//! Smith visibility (the glTF specification's appendix B), split by the Fresnel term.
//!
//! Texel `(i, j)` of an `N` x `N` table holds `n . v = (i + 0.5) / N` (columns, left to right)
//! and perceptual roughness `(j + 0.5) / N` (rows, top row first; alpha is its square), at the
//! texel centres. With `Fc = (1 - v . h)^5`, `A = integral of (1 - Fc) f (n . l)` and
//! `B = integral of Fc f (n . l)` for the specular BRDF `f` without its Fresnel term.

use crate::Image;
use glam::Vec4;
use rayon::prelude::*;

/// What the two channels of the table hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LutKind {
    /// `(A, B)`: specular = `F0 A + B` (Karis 2013; glTF Sample Viewer, Bevy).
    #[default]
    SplitSum,
    /// `(B, A + B)`: specular = `mix(B, A + B, F0)`, and `A + B` gives the multiple-scattering
    /// compensation `1 + F0 (1 / (A + B) - 1)` (Filament).
    Multiscatter,
}

/// The Gauss-Legendre points per axis of each texel's integral over the half vectors.
const POINTS: usize = 32;

/// The height-correlated Smith visibility `G / (4 (n . l) (n . v))`.
pub fn visibility(nv: f64, nl: f64, a2: f64) -> f64 {
    let gv = nl * (nv * nv * (1.0 - a2) + a2).sqrt();
    let gl = nv * (nl * nl * (1.0 - a2) + a2).sqrt();
    0.5 / (gv + gl)
}

/// The nodes and weights of the `n`-point Gauss-Legendre rule on `[-1, 1]`.
pub(crate) fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-14 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// `(A, B)` for `n . v` and perceptual roughness: the integral over half vectors `h`, with the
/// polar angle through the GGX distribution's cumulative function (so that the peak of a
/// smooth surface is resolved) and a Gauss-Legendre rule on both axes.
pub fn dfg_texel(nv: f64, roughness: f64) -> (f64, f64) {
    static RULE: std::sync::OnceLock<(Vec<f64>, Vec<f64>)> = std::sync::OnceLock::new();
    let (x, w) = RULE.get_or_init(|| gauss_legendre(POINTS));
    let a2 = roughness.powi(4);
    let v = glam::DVec3::new((1.0 - nv * nv).max(0.0).sqrt(), 0.0, nv);
    let (mut a, mut b) = (0.0, 0.0);
    for (&xu, &wu) in x.iter().zip(w) {
        // u: the share of D (n . h) below the polar angle, as u = 1 - s^2 (du = 2 s ds):
        // near grazing half vectors cos theta goes as sqrt(1 - u), smooth in s
        let sq = 0.5 * (xu + 1.0);
        let u = 1.0 - sq * sq;
        let cos2 = (1.0 - u) / (1.0 + (a2 - 1.0) * u);
        let (ct, st) = (cos2.sqrt(), (1.0 - cos2).max(0.0).sqrt());
        // l = 2 (v . h) h - v is above the horizon for phi below phi_max
        let sv = (1.0 - nv * nv).max(0.0).sqrt();
        let c0 = if st * sv > 0.0 {
            nv * (1.0 - 2.0 * cos2) / (2.0 * ct * st * sv)
        } else if nv * (2.0 * cos2 - 1.0) > 0.0 {
            -1.0
        } else {
            1.0
        };
        if c0 >= 1.0 {
            continue;
        }
        let phi_max = c0.max(-1.0).acos();
        for (&xp, &wp) in x.iter().zip(w) {
            // phi over [0, phi_max]; the other side of the plane of n and v mirrors it
            let phi = 0.5 * phi_max * (xp + 1.0);
            let h = glam::DVec3::new(st * phi.cos(), st * phi.sin(), ct);
            let vh = v.dot(h);
            let nl = 2.0 * vh * ct - nv;
            if nl <= 0.0 || vh <= 0.0 {
                continue;
            }
            // f (n . l) over the density of l, D (n . h) / (4 v . h), times the rule's weight:
            // du = 2 s ds and dphi / (2 pi), twice for both sides
            let g = visibility(nv, nl, a2) * 4.0 * nl * vh / ct;
            let weight = 2.0 * sq * 0.5 * wu * (0.5 * phi_max * wp) / std::f64::consts::PI;
            let fc = (1.0 - vh).powi(5);
            a += (1.0 - fc) * g * weight;
            b += fc * g * weight;
        }
    }
    (a, b)
}

/// The `size` x `size` table of `kind` (red and green; blue 0, alpha 1).
pub fn dfg_lut(size: u32, kind: LutKind) -> Image {
    let n = size.max(1);
    let texels: Vec<Vec4> = (0..n * n)
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k % n, k / n);
            let nv = (i as f64 + 0.5) / n as f64;
            let r = (j as f64 + 0.5) / n as f64;
            let (a, b) = dfg_texel(nv, r);
            let (x, y) = match kind {
                LutKind::SplitSum => (a, b),
                LutKind::Multiscatter => (b, a + b),
            };
            Vec4::new(x as f32, y as f32, 0.0, 1.0)
        })
        .collect();
    Image::from_texels(n, n, texels).unwrap_or_else(|| unreachable!("n * n texels"))
}
