//! Times resampling a lat-long into a 512-texel cube for several source sizes (one thread and
//! all threads): `cargo run --release -p mirrorball-core --example resample_speed`.

use mirrorball_core::{resample, Orientation, Procedural, Projection, ResampleOptions};
use std::time::Instant;

fn main() {
    for h in [128u32, 512, 1024] {
        let src = Procedural::Smooth.render(Projection::LatLong, h, 1, &Orientation::default());
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut best = f64::INFINITY;
            for _ in 0..5 {
                let t = Instant::now();
                let out = pool.install(|| {
                    resample(
                        &src,
                        Projection::Cube,
                        512,
                        &ResampleOptions::default(),
                        &|_| {},
                    )
                });
                std::hint::black_box(out);
                best = best.min(t.elapsed().as_secs_f64());
            }
            println!(
                "latlong {}x{h} -> cube 512, {threads} thread(s): {:.1} ms ({:.0} ns per texel per thread)",
                2 * h,
                best * 1e3,
                best * 1e9 * threads as f64 / (6.0 * 512.0 * 512.0)
            );
        }
    }
}
