//! BVH build and ray casting on the 100k-triangle sphere (`sphere:158`, 99,224 triangles).
//!
//! Throughput is per 256 x 256 block of primary rays (the camera 3.2 units away, the sphere
//! filling most of the frame) and per 65,536 incoherent rays (random origins 3 units out,
//! aimed at random points inside), on one thread.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::Vec3;
use mirrorball_scene::{builtin_mesh, Bvh, Camera, Ray};

fn bench(c: &mut Criterion) {
    let mesh = builtin_mesh("sphere:158").unwrap().unwrap();
    let bvh = Bvh::from_meshes(&[&mesh]);
    let cam = Camera {
        eye: Vec3::new(0.0, 0.0, 3.2),
        width: 256,
        height: 256,
        ..Camera::default()
    };
    let pr = cam.primary_rays();
    let primary: Vec<Ray> = (0..256 * 256)
        .map(|k| pr.ray((k % 256) as f32 + 0.5, (k / 256) as f32 + 0.5))
        .collect();
    let mut seed = 0x2545f4914f6cdd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    let random: Vec<Ray> = (0..256 * 256)
        .map(|_| {
            let o = Vec3::new(next(), next(), next()).normalize_or(Vec3::X) * 3.0;
            let aim = Vec3::new(next(), next(), next()) * 0.7;
            Ray::new(o, (aim - o).normalize())
        })
        .collect();

    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    g.bench_function("build sphere:158", |b| {
        b.iter(|| Bvh::from_meshes(&[&mesh]))
    });
    g.throughput(Throughput::Elements(primary.len() as u64));
    g.bench_function("primary rays 256x256", |b| {
        b.iter(|| {
            primary
                .iter()
                .filter(|r| bvh.intersect(r, 0.0, f32::INFINITY).is_some())
                .count()
        })
    });
    g.bench_function("incoherent rays 65536", |b| {
        b.iter(|| {
            random
                .iter()
                .filter(|r| bvh.intersect(r, 0.0, f32::INFINITY).is_some())
                .count()
        })
    });
    g.bench_function("occlusion, incoherent rays 65536", |b| {
        b.iter(|| {
            random
                .iter()
                .filter(|r| bvh.occluded(r, 0.0, f32::INFINITY))
                .count()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
