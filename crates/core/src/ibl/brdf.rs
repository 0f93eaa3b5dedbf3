//! The glTF metallic-roughness BRDF, as every renderer of mirrorball evaluates it.
//!
//! - Specular: GGX with the height-correlated Smith visibility of the glTF specification's
//!   appendix B, `f_s = F(v . h) D(h) V(l, v)`, Schlick's Fresnel with
//!   `F0 = mix(0.04, base, metallic)`, `alpha = roughness^2`.
//! - Diffuse: Lambert, `base (1 - metallic) / pi`, weighted by `1 - E_d(n . v)` where `E_d` is
//!   the directional albedo of the dielectric's specular layer (albedo scaling): what the
//!   specular layer reflects is not also scattered diffusely, so a white dielectric in a
//!   uniform environment of radiance 1 reflects exactly 1 (the glTF appendix's
//!   `mix(diffuse, specular, F(v . h))` reflects up to 1.7 at grazing angles).
//! - Multiple scattering (optional): the specular layer scaled by
//!   `1 + F0 (1 / E(n . v) - 1)` with `E = A + B` the single-scattering albedo at `F0 = 1`
//!   (Turquin 2019; the same energy Fdez-Aguera 2019 adds), so a white metal reflects 1.
//!
//! The split sum (`split_sum`) and the Monte Carlo tracer (`sample_specular`,
//! `sample_diffuse`) read the same albedo table ([`Dfg`]), so they differ only by the split-sum
//! approximation itself.

use super::lut::dfg_texel;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// The reflectance at normal incidence of a dielectric (index of refraction 1.5).
pub const DIELECTRIC_F0: f32 = 0.04;

/// Below this alpha the specular lobe is taken as a perfect mirror (GGX of alpha 1e-3 is
/// narrower than a texel of any map mirrorball reads).
pub const MIRROR_ALPHA: f32 = 1e-3;

/// Nodes a side of the table every renderer reads.
pub const DFG_SIZE: u32 = 128;

/// A surface point's material, textures applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pbr {
    /// Linear base colour.
    pub base: Vec3,
    /// Metalness, 0 to 1.
    pub metallic: f32,
    /// Perceptual roughness, 0 to 1 (`alpha = roughness^2`).
    pub roughness: f32,
    /// Whether the surface has a specular layer (false: Lambert alone, a matte surface).
    pub specular: bool,
}

impl Pbr {
    /// The GGX alpha.
    pub fn alpha(&self) -> f32 {
        self.roughness * self.roughness
    }

    /// Reflectance at normal incidence.
    pub fn f0(&self) -> Vec3 {
        if !self.specular {
            return Vec3::ZERO;
        }
        Vec3::splat(DIELECTRIC_F0).lerp(self.base, self.metallic)
    }

    /// The Lambertian colour (before the albedo scaling).
    pub fn diffuse(&self) -> Vec3 {
        if !self.specular {
            return self.base;
        }
        self.base * (1.0 - self.metallic)
    }

    /// The layers' albedos at `nv`, from one read of the table.
    pub fn albedos(&self, nv: f32, multiscatter: bool) -> Albedos {
        if !self.specular {
            return Albedos {
                specular: Vec3::ZERO,
                compensation: Vec3::ONE,
                diffuse_weight: 1.0,
            };
        }
        let (a, b) = Dfg::get().ab(nv, self.roughness);
        let f0 = self.f0();
        let comp = compensation(f0, a + b, multiscatter);
        let f0_d = Vec3::splat(DIELECTRIC_F0);
        let e_d = (DIELECTRIC_F0 * a + b) * compensation(f0_d, a + b, multiscatter).x;
        Albedos {
            specular: (f0 * a + Vec3::splat(b)) * comp,
            compensation: comp,
            diffuse_weight: (1.0 - e_d).max(0.0),
        }
    }

    /// The split sum: `prefiltered` is the GGX-filtered radiance about the reflection vector
    /// at this roughness, `irradiance` the cosine-weighted radiance over pi about the normal.
    pub fn split_sum(
        &self,
        nv: f32,
        prefiltered: Vec3,
        irradiance: Vec3,
        multiscatter: bool,
    ) -> Vec3 {
        let al = self.albedos(nv, multiscatter);
        prefiltered * al.specular + irradiance * self.diffuse() * al.diffuse_weight
    }
}

/// What a surface reflects of uniform light at one `n . v` ([`Pbr::albedos`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Albedos {
    /// The directional albedo of the specular layer, per channel.
    pub specular: Vec3,
    /// The multiple-scattering factor of the specular layer (1 without).
    pub compensation: Vec3,
    /// The diffuse layer's weight: `1 - E_d`, the dielectric's specular albedo taken away (1
    /// without a specular layer).
    pub diffuse_weight: f32,
}

/// `1 + F0 (1 / E - 1)`, or 1.
fn compensation(f0: Vec3, e: f32, multiscatter: bool) -> Vec3 {
    if multiscatter && e > 0.0 {
        Vec3::ONE + f0 * (1.0 / e - 1.0)
    } else {
        Vec3::ONE
    }
}

/// Schlick's Fresnel term.
#[inline]
pub fn schlick(f0: Vec3, cos: f32) -> Vec3 {
    let m = (1.0 - cos.clamp(0.0, 1.0)).powi(5);
    f0 + (Vec3::ONE - f0) * m
}

/// The GGX normal distribution `D(h)` for `n . h` and `alpha^2`.
#[inline]
pub fn ggx_d(nh: f32, a2: f32) -> f32 {
    let t = nh * nh * (a2 - 1.0) + 1.0;
    a2 / (PI * t * t)
}

/// Smith's masking of one direction, `G1 = 2 (n . w) / ((n . w) + sqrt(a2 + (1 - a2)(n . w)^2))`.
#[inline]
pub fn smith_g1(nw: f32, a2: f32) -> f32 {
    2.0 * nw / (nw + (a2 + (1.0 - a2) * nw * nw).sqrt())
}

/// The height-correlated Smith masking-shadowing `G2(l, v)`.
#[inline]
pub fn smith_g2(nl: f32, nv: f32, a2: f32) -> f32 {
    // 4 (n . l)(n . v) times the visibility of super::lut::visibility
    let gv = nl * (nv * nv * (1.0 - a2) + a2).sqrt();
    let gl = nv * (nl * nl * (1.0 - a2) + a2).sqrt();
    2.0 * nl * nv / (gv + gl)
}

/// An orthonormal frame `(t, b)` about the unit vector `n` (Duff et al. 2017).
#[inline]
pub fn frame(n: Vec3) -> (Vec3, Vec3) {
    let s = 1.0f32.copysign(n.z);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
        Vec3::new(b, s + n.y * n.y * a, -n.y),
    )
}

/// A half vector of the GGX distribution of the normals visible from `v` (local frame, `z`
/// the normal; Heitz 2018), from two uniform numbers.
pub fn sample_vndf(v: Vec3, alpha: f32, u: Vec2) -> Vec3 {
    // the view direction in the frame where the distribution is the hemisphere
    let vh = Vec3::new(alpha * v.x, alpha * v.y, v.z).normalize();
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 {
        Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
    } else {
        Vec3::X
    };
    let t2 = vh.cross(t1);
    // a point of the projected disc, squeezed where the hemisphere hides it
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    Vec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize()
}

/// A cosine-distributed direction about `z` from two uniform numbers.
pub fn sample_cosine(u: Vec2) -> Vec3 {
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u.x).max(0.0).sqrt())
}

/// The split sum's `(A, B)` at [`DFG_SIZE`] x [`DFG_SIZE`] nodes, `n . v` and perceptual
/// roughness each from 0 to 1 inclusive (the table a renderer reads, registered on its
/// corners so that roughness 1 and `n . v = 1` are in it; [`super::dfg_lut`] writes the file
/// engines read, registered on texel centres), read bilinearly.
#[derive(Clone, Debug)]
pub struct Dfg {
    size: u32,
    ab: Vec<Vec2>,
}

impl Dfg {
    /// The table, made on first use (about 17 million quadrature points; the same numbers
    /// whatever the thread count).
    pub fn get() -> &'static Dfg {
        static TABLE: std::sync::OnceLock<Dfg> = std::sync::OnceLock::new();
        TABLE.get_or_init(|| Dfg::new(DFG_SIZE))
    }

    /// A table of `size` texels a side.
    pub fn new(size: u32) -> Dfg {
        use rayon::prelude::*;
        let n = size.max(2);
        let ab = (0..n * n)
            .into_par_iter()
            .map(|k| {
                let (i, j) = (k % n, k / n);
                let at = |i: u32| i as f64 / (n - 1) as f64;
                let (a, b) = dfg_texel(at(i).max(1e-4), at(j));
                Vec2::new(a as f32, b as f32)
            })
            .collect();
        Dfg { size: n, ab }
    }

    /// `(A, B)` at `n . v` and perceptual roughness (each clamped to 0..1).
    pub fn ab(&self, nv: f32, roughness: f32) -> (f32, f32) {
        let top = (self.size - 1) as f32;
        let x = nv.clamp(0.0, 1.0) * top;
        let y = roughness.clamp(0.0, 1.0) * top;
        let (i, j) = (x.floor() as u32, y.floor() as u32);
        let (i1, j1) = ((i + 1).min(self.size - 1), (j + 1).min(self.size - 1));
        let (fx, fy) = (x - i as f32, y - j as f32);
        let at = |i: u32, j: u32| self.ab[(j * self.size + i) as usize];
        let top = at(i, j).lerp(at(i1, j), fx);
        let bottom = at(i, j1).lerp(at(i1, j1), fx);
        let v = top.lerp(bottom, fy);
        (v.x, v.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_reads_the_quadrature_within_its_interpolation() {
        let t = Dfg::get();
        let mut worst = 0.0f64;
        for k in 0..441 {
            // the corners and edges of the table too
            let nv = 0.02 + 0.98 * (k % 21) as f64 / 20.0;
            let r = (k / 21) as f64 / 20.0;
            let (a, b) = dfg_texel(nv, r);
            let (ta, tb) = t.ab(nv as f32, r as f32);
            worst = worst.max((a - ta as f64).abs()).max((b - tb as f64).abs());
        }
        eprintln!("largest difference {worst}");
        assert!(worst < 2.5e-3, "largest difference {worst}");
    }

    #[test]
    fn vndf_samples_weigh_to_the_albedo() {
        // E(nv) = mean of G2 / G1 over visible normals, the table's A + B
        for (nv, r) in [(0.9f32, 0.5f32), (0.3, 0.8), (0.6, 0.2)] {
            let alpha = r * r;
            let a2 = alpha * alpha;
            let v = Vec3::new((1.0 - nv * nv).sqrt(), 0.0, nv);
            let n = 256;
            let mut sum = 0.0f64;
            for a in 0..n {
                for b in 0..n {
                    let u = Vec2::new((a as f32 + 0.5) / n as f32, (b as f32 + 0.5) / n as f32);
                    let h = sample_vndf(v, alpha, u);
                    let l = 2.0 * v.dot(h) * h - v;
                    if l.z > 0.0 {
                        sum += (smith_g2(l.z, nv, a2) / smith_g1(nv, a2)) as f64;
                    }
                }
            }
            let e = sum / (n * n) as f64;
            let (ta, tb) = dfg_texel(nv as f64, r as f64);
            assert!(
                (e - (ta + tb)).abs() < 2e-3,
                "nv {nv} r {r}: {e} vs {}",
                ta + tb
            );
        }
    }

    #[test]
    fn a_white_dielectric_and_a_compensated_metal_reflect_one() {
        for nv in [0.05f32, 0.3, 0.7, 1.0] {
            for r in [0.0f32, 0.3, 0.7, 1.0] {
                let white = |metallic| Pbr {
                    base: Vec3::ONE,
                    metallic,
                    roughness: r,
                    specular: true,
                };
                let d = white(0.0).split_sum(nv, Vec3::ONE, Vec3::ONE, false);
                assert!((d - Vec3::ONE).abs().max_element() < 1e-5, "{d}");
                let m = white(1.0).split_sum(nv, Vec3::ONE, Vec3::ONE, true);
                assert!((m - Vec3::ONE).abs().max_element() < 1e-5, "{m}");
                let single = white(1.0).split_sum(nv, Vec3::ONE, Vec3::ONE, false).x;
                let (a, b) = Dfg::get().ab(nv, r);
                assert!((single - (a + b)).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn frames_are_orthonormal() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
            Vec3::X,
        ] {
            let (t, b) = frame(n);
            assert!(t.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6 && t.dot(b).abs() < 1e-6);
            assert!((t.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
        }
    }
}
