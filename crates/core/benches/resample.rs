//! Resampling throughput: the conversions users run most.

use criterion::{criterion_group, criterion_main, Criterion};
use mirrorball_core::{resample, Orientation, Procedural, Projection, ResampleOptions};

fn bench(c: &mut Criterion) {
    let latlong = Procedural::Sky
        .render(Projection::LatLong, 1024, 1, &Orientation::default())
        .with_mips();
    let cube = Procedural::Sky
        .render(Projection::Cube, 512, 1, &Orientation::default())
        .with_mips();
    let opts = ResampleOptions::default();
    let mut g = c.benchmark_group("resample");
    g.sample_size(10);
    g.bench_function("latlong 2048x1024 -> cube 512", |b| {
        b.iter(|| resample(&latlong, Projection::Cube, 512, &opts, &|_| {}))
    });
    g.bench_function("cube 512 -> latlong 2048x1024", |b| {
        b.iter(|| resample(&cube, Projection::LatLong, 1024, &opts, &|_| {}))
    });
    g.bench_function("latlong 2048x1024 -> sphere 512", |b| {
        b.iter(|| resample(&latlong, Projection::Sphere, 512, &opts, &|_| {}))
    });
    g.bench_function("latlong 2048x1024 -> cube 32 (area average)", |b| {
        b.iter(|| resample(&latlong, Projection::Cube, 32, &opts, &|_| {}))
    });
    g.bench_function("mips of latlong 2048x1024", |b| {
        b.iter(|| latlong.clone().with_mips())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
