//! Times the BVH: build and closest-hit rays per second, one thread and all threads.
//!
//! `cargo run --release -p mirrorball-scene --example bvh_speed [MESH] [SIZE]`
//! (default `sphere:158`, about 100k triangles, at 1024 x 1024). Prints the build time and the
//! rays per second of primary rays (the camera at distance 3.2, the sphere filling most of the
//! frame) and of incoherent rays (random origins 3 units out aimed at random points inside).

use glam::Vec3;
use mirrorball_scene::{builtin_mesh, Bvh, Camera, Ray};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("sphere:158");
    let size: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1024);
    let mesh = builtin_mesh(name)
        .expect("a built-in mesh name")
        .expect("a valid built-in mesh");
    let t = Instant::now();
    let bvh = Bvh::from_meshes(&[&mesh]);
    let build = t.elapsed();
    println!(
        "{name}: {} triangles, build {:.1} ms, {} nodes, depth {}, SAH cost {:.1}",
        bvh.triangle_count(),
        build.as_secs_f64() * 1e3,
        bvh.node_count(),
        bvh.depth(),
        bvh.sah_cost()
    );
    let cam = Camera {
        eye: Vec3::new(0.0, 0.0, 3.2),
        width: size,
        height: size,
        ..Camera::default()
    };
    let rays = cam.primary_rays();
    let primary: Vec<Ray> = (0..size * size)
        .map(|k| rays.ray((k % size) as f32 + 0.5, (k / size) as f32 + 0.5))
        .collect();
    let mut seed = 0x2545f4914f6cdd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    let random: Vec<Ray> = (0..size * size)
        .map(|_| {
            let o = Vec3::new(next(), next(), next()).normalize_or(Vec3::X) * 3.0;
            let aim = Vec3::new(next(), next(), next()) * 0.7;
            Ray::new(o, (aim - o).normalize())
        })
        .collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    for (label, set) in [("primary", &primary), ("incoherent", &random)] {
        for n in [1, threads] {
            let best = (0..5)
                .map(|_| {
                    let t = Instant::now();
                    let hits = trace(&bvh, set, n);
                    (t.elapsed().as_secs_f64(), hits)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap();
            println!(
                "  {label:>10} rays, {n} thread(s): {:.1} Mrays/s ({} of {} hit)",
                set.len() as f64 / best.0 / 1e6,
                best.1,
                set.len()
            );
        }
    }
}

/// Casts every ray on `threads` threads; returns the number of hits.
fn trace(bvh: &Bvh, rays: &[Ray], threads: usize) -> usize {
    let chunk = rays.len().div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> = rays
            .chunks(chunk)
            .map(|part| {
                s.spawn(move || {
                    part.iter()
                        .filter(|r| bvh.intersect(r, 0.0, f32::INFINITY).is_some())
                        .count()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).sum()
    })
}
