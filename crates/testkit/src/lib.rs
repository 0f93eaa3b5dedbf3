//! Test helpers shared by mirrorball's crates (never published).
//!
//! - [`Rng`]: a small deterministic generator (SplitMix64), never seeded from entropy, so a
//!   randomised test sees the same numbers on every run;
//! - [`point_map`] and [`analytic`]: environments known in closed form, sampled at the exact
//!   texel centres, for tests that compare a renderer or a resampler with the exact answer;
//! - [`scene_of`] and [`posed`]: a [`RenderScene`] of given objects, then the same objects
//!   seen by another camera in another environment.

use glam::{DVec3, Vec3, Vec4};
use mirrorball_core::{EnvMap, Environment, Image, Orientation, Projection, TexCoord};
use mirrorball_scene::{Camera, Material, Mesh, RenderScene};

/// SplitMix64: a 64-bit state advanced by the golden-ratio increment and mixed (Steele,
/// Lea and Flood, "Fast splittable pseudorandom number generators", 2014).
#[derive(Clone, Debug)]
pub struct Rng(pub u64);

impl Rng {
    /// A generator whose state starts at `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        // 0x9E37_79B9_7F4A_7C15 is 2^64 / the golden ratio; the two multipliers are the
        // mixing constants of the SplitMix64 finaliser
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// `n` random bytes (the top byte of each draw).
    pub fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| (self.next_u64() >> 56) as u8).collect()
    }

    /// Uniform in `[0, 1)`, 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[0, 1)` in single precision, 24 bits.
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Log-uniform over `[2^lo, 2^hi)`.
    pub fn log_uniform(&mut self, lo: f32, hi: f32) -> f32 {
        (lo + (hi - lo) * self.unit()).exp2()
    }

    /// A direction uniform on the unit sphere (`z` uniform in `[-1, 1]`, the azimuth uniform).
    pub fn dir(&mut self) -> DVec3 {
        let z = 2.0 * self.uniform() - 1.0;
        let phi = 2.0 * std::f64::consts::PI * self.uniform();
        let r = (1.0 - z * z).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// A map of projection `p` and `size` holding `f` at the exact centre of every texel (zero
/// outside a disc map's disc).
pub fn point_map(p: Projection, size: u32, f: impl Fn(DVec3) -> Vec4 + Sync) -> EnvMap {
    EnvMap::from_fn(p, size, &|_| {}, |face, i, j, w, h| {
        let c = TexCoord::centre(face, i, j, w, h);
        p.coord_to_dir(c).map(&f).unwrap_or(Vec4::ZERO)
    })
}

/// A smooth HDR environment with values up to about 4, in closed form: the radiance from
/// world direction `d`.
pub fn analytic(d: Vec3) -> Vec3 {
    let d = d.normalize();
    Vec3::new(
        2.0 + 1.5 * d.x + 0.5 * d.y * d.z,
        1.0 + 0.8 * d.y + 0.6 * d.x * d.x,
        1.5 - 1.0 * d.z + 0.3 * (2.0 * d.x).sin() * d.y,
    )
}

/// [`analytic`] sampled at the texel centres of a `2 height` x `height` lat-long map, placed
/// in the world unturned.
pub fn analytic_env(height: u32) -> Environment {
    let map = point_map(Projection::LatLong, height, |d| {
        analytic(d.as_vec3()).extend(1.0)
    });
    Environment::new(map, Orientation::default())
}

/// The mean absolute difference of the colours (R, G, B) of two images of one size.
pub fn rgb_mean_abs(a: &Image, b: &Image) -> f64 {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let sum: f64 = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(x, y)| ((*x - *y).truncate().abs().element_sum() / 3.0) as f64)
        .sum();
    sum / a.texels().len() as f64
}

/// `objects` (name, world-space mesh, material) in a scene of their own, with the default
/// camera and a black environment: set both with [`posed`].
pub fn scene_of(objects: Vec<(String, Mesh, Material)>) -> RenderScene {
    let black = EnvMap::new(Projection::LatLong, Image::new(2, 1, Vec4::ZERO)).expect("2x1");
    RenderScene::new(
        objects,
        Camera::default(),
        Environment::new(black, Orientation::default()),
    )
    .expect("valid meshes")
}

/// The objects of `scene` seen by `camera` in `environment`.
pub fn posed(scene: &RenderScene, camera: &Camera, environment: &Environment) -> RenderScene {
    let mut s = scene.clone();
    s.camera = *camera;
    s.environment = environment.clone();
    s
}

/// Per pixel of `camera` whose centre ray meets the exact unit sphere at the origin: the pixel's
/// index, the ray's direction and the unit normal where it meets the sphere first.
pub fn unit_sphere_pixels(camera: &Camera) -> Vec<(usize, DVec3, DVec3)> {
    let rays = camera.primary_rays();
    let mut out = Vec::new();
    for j in 0..camera.height {
        for i in 0..camera.width {
            let r = rays.ray(i as f32 + 0.5, j as f32 + 0.5);
            let (o, d) = (r.origin.as_dvec3(), r.dir.as_dvec3());
            let b = o.dot(d);
            let disc = b * b - (o.dot(o) - 1.0);
            if disc <= 0.0 {
                continue;
            }
            let p = o + d * (-b - disc.sqrt());
            out.push(((j * camera.width + i) as usize, d, p.normalize()));
        }
    }
    out
}
