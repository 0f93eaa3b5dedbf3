//! Resampling accuracy: seam continuity, round trips, per-texel accuracy against the analytic
//! environment, area averaging when shrinking, rotation and determinism.

use glam::{DVec3, Vec4};
use mirrorball_core::{
    resample, EnvMap, Filter, Image, Orientation, Procedural, Projection, ResampleOptions, TexCoord,
};
use mirrorball_testkit::point_map;

fn opts() -> ResampleOptions {
    ResampleOptions::default()
}

/// A test function with a Lipschitz constant below 7 per radian.
fn wavy(d: DVec3) -> Vec4 {
    let v = (5.0 * d.x).sin() * (4.0 * d.y).cos() + d.z;
    Vec4::new(v as f32, (0.5 * v) as f32, 1.0, 1.0)
}

fn great_circle_normals() -> Vec<DVec3> {
    let mut n = vec![
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(0.0, 1.0, 1.0),
        DVec3::new(1.0, -1.0, 0.0),
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(1.0, -1.0, 1.0),
        DVec3::new(-1.0, 1.0, 1.0),
        DVec3::new(0.3, 0.2, 1.0),
    ];
    for x in n.iter_mut() {
        *x = x.normalize();
    }
    n
}

#[test]
fn bilinear_is_continuous_across_every_seam_and_pole() {
    // A jump at a seam would be of the order of the difference between texels far apart
    // on the sphere; a continuous sample moves by at most lipschitz * step.
    let step = 2e-4f64;
    let allowed = 3.0 * 7.0 * step;
    for p in [
        Projection::LatLong,
        Projection::Cube,
        Projection::Octahedral,
    ] {
        let map = point_map(p, 32, wavy);
        for n in great_circle_normals() {
            let a = n.any_orthonormal_vector();
            let b = n.cross(a);
            let mut prev: Option<Vec4> = None;
            let steps = (2.0 * std::f64::consts::PI / step) as usize;
            for k in 0..=steps {
                let t = k as f64 * step;
                let d = a * t.cos() + b * t.sin();
                let v = map.sample(d, Filter::Bilinear);
                if let Some(pv) = prev {
                    let jump = (v - pv).abs().max_element() as f64;
                    // where three cube faces meet there is no fourth texel to interpolate
                    // with: the sample may step there by a small fraction of what one texel
                    // spans (a wrong neighbour would jump by a large fraction of it)
                    let a = d.abs();
                    let near_corner = p == Projection::Cube
                        && a.min_element() / a.max_element() > 1.0 - 3.0 / 32.0;
                    let allowed = if near_corner {
                        allowed + 0.02 * 7.0 * (2.0 / 32.0)
                    } else {
                        allowed
                    };
                    assert!(
                        jump <= allowed,
                        "{p}: jump {jump} > {allowed} at {d} on the circle normal to {n}"
                    );
                }
                prev = Some(v);
            }
        }
    }
}

#[test]
fn latlong_cube_latlong_round_trip() {
    let f = |d: DVec3| Procedural::Smooth.eval(d);
    let src = point_map(Projection::LatLong, 1024, f).with_mips();
    let cube = resample(&src, Projection::Cube, 512, &opts(), &|_| {}).with_mips();
    let back = resample(&cube, Projection::LatLong, 1024, &opts(), &|_| {});
    let (mut rel_sum, mut max_abs, mut n) = (0.0f64, 0.0f32, 0usize);
    for (a, b) in src.base().texels().iter().zip(back.base().texels()) {
        for k in 0..3 {
            let e = (a[k] - b[k]).abs();
            max_abs = max_abs.max(e);
            rel_sum += (e / a[k].abs().max(1e-3)) as f64;
            n += 1;
        }
    }
    let mean_rel = rel_sum / n as f64;
    println!("round trip: mean relative error {mean_rel:e}, max absolute {max_abs:e}");
    assert!(mean_rel <= 1e-4, "mean relative error {mean_rel:e}");
    assert!(max_abs <= 0.01, "max absolute error {max_abs}");
}

/// Largest angle between the centre of texel (i, j) and its neighbours' centres.
fn texel_angle(p: Projection, face: u8, i: u32, j: u32, w: u32, h: u32) -> Option<f64> {
    let c = |i: f64, j: f64| {
        p.coord_to_dir(TexCoord {
            face,
            u: (i + 0.5) / w as f64,
            v: (j + 0.5) / h as f64,
        })
    };
    let d = c(i as f64, j as f64)?;
    let mut m: f64 = 0.0;
    for (di, dj) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
        m = m.max(d.angle_between(c(i as f64 + di, j as f64 + dj)?));
    }
    Some(m)
}

/// Angle between a texel's centre direction and its solid-angle centroid.
fn centroid_offset(p: Projection, c: TexCoord, w: u32, h: u32) -> f64 {
    let mut sum = DVec3::ZERO;
    for b in 0..8 {
        for a in 0..8 {
            let s = TexCoord {
                face: c.face,
                u: c.u + ((a as f64 + 0.5) / 8.0 - 0.5) / w as f64,
                v: c.v + ((b as f64 + 0.5) / 8.0 - 0.5) / h as f64,
            };
            if let Some(d) = p.coord_to_dir(s) {
                sum += d * p.density(s);
            }
        }
    }
    sum.angle_between(p.coord_to_dir(c).unwrap())
}

#[test]
fn every_texel_is_within_bilinear_error_of_its_centre_value() {
    // Bilinear interpolation of a function whose second derivative along great circles is
    // bounded by M2 errs by at most M2 h^2 / 8 for texel spacing h. Each output texel may
    // carry the source's interpolation error and its own averaging error; a texel integrated
    // over its solid angle also moves by the offset of its solid-angle centroid from its
    // centre (large only next to the lat-long poles), times the gradient bound G.
    let m2 = 1.5;
    let g = 1.0;
    let f = |d: DVec3| Procedural::Smooth.eval(d);
    let src = point_map(Projection::LatLong, 1024, f).with_mips();
    let h_src = std::f64::consts::PI / 1024.0;
    for (to, size) in [
        (Projection::Cube, 64),
        (Projection::Cube, 700),
        (Projection::LatLong, 128),
        (Projection::Sphere, 256),
        (Projection::Angular, 256),
        (Projection::Octahedral, 256),
    ] {
        let out = resample(&src, to, size, &opts(), &|_| {});
        let (fw, fh) = out.face_size(0);
        let faces = if to == Projection::Cube { 6 } else { 1 };
        let (mut worst_ratio, mut mean_err, mut count) = (0.0f64, 0.0f64, 0usize);
        let mut worst_at = (0u8, 0u32, 0u32, 0.0f64, 0.0f64);
        for face in 0..faces {
            for j in 0..fh {
                for i in 0..fw {
                    // texels the disc's rim cuts are partly undefined; skip them
                    let Some(h_out) = texel_angle(to, face, i, j, fw, fh) else {
                        continue;
                    };
                    let c = TexCoord {
                        face,
                        u: (i as f64 + 0.5) / fw as f64,
                        v: (j as f64 + 0.5) / fh as f64,
                    };
                    let want = f(to.coord_to_dir(c).unwrap());
                    let got = out.texel(0, face, i, j);
                    let err = (got - want).truncate().abs().max_element() as f64;
                    let shift = centroid_offset(to, c, fw, fh);
                    let tol = m2 * (h_src * h_src + h_out * h_out) / 8.0 + g * shift + 1e-6;
                    if err / tol > worst_ratio {
                        worst_ratio = err / tol;
                        worst_at = (face, i, j, err, tol);
                    }
                    mean_err += err;
                    count += 1;
                }
            }
        }
        mean_err /= count as f64;
        println!("{to} {size}: worst error / bound {worst_ratio:.3} at (face, i, j, err, bound) {worst_at:?}, mean error {mean_err:e}");
        assert!(
            worst_ratio <= 1.0,
            "{to} {size}: a texel is {worst_ratio:.2} times the bilinear error bound off"
        );
    }
}

#[test]
fn shrinking_gives_the_area_average() {
    // A 4096 x 2048 lat-long of a smooth function plus a checker of 8-texel period, shrunk
    // to a 32-texel cube (each texel covers about 50 x 50 source texels). Point sampling
    // would alias the checker to 0 or 0.5; the area average is the smooth part plus 0.25.
    let (w, h) = (4096u32, 2048u32);
    let img = Image::from_fn(w, h, |i, j| {
        let d = Projection::LatLong
            .coord_to_dir(TexCoord::new(
                (i as f64 + 0.5) / w as f64,
                (j as f64 + 0.5) / h as f64,
            ))
            .unwrap();
        let check = if ((i / 4) + (j / 4)) % 2 == 0 {
            0.5
        } else {
            0.0
        };
        Procedural::Smooth.eval(d) + Vec4::new(check, check, check, 0.0)
    });
    let src = EnvMap::new(Projection::LatLong, img).unwrap();
    // brute force: bin every source texel into the cube texel under its centre
    let n = 32u32;
    let mut sum = vec![0f64; 6 * (n * n) as usize];
    let mut wsum = vec![0f64; 6 * (n * n) as usize];
    for j in 0..h {
        let sa = mirrorball_core::latlong::texel_solid_angle(j, w, h);
        for i in 0..w {
            let d = Projection::LatLong
                .coord_to_dir(TexCoord::new(
                    (i as f64 + 0.5) / w as f64,
                    (j as f64 + 0.5) / h as f64,
                ))
                .unwrap();
            let c = Projection::Cube.dir_to_coord(d).unwrap();
            let ci = ((c.u * n as f64) as u32).min(n - 1);
            let cj = ((c.v * n as f64) as u32).min(n - 1);
            let k = ((c.face as u32 * n + cj) * n + ci) as usize;
            sum[k] += src.base().get(i, j).x as f64 * sa;
            wsum[k] += sa;
        }
    }
    let src = src.with_mips();
    let out = resample(&src, Projection::Cube, n, &opts(), &|_| {});
    let mut worst = 0.0f64;
    for (k, t) in out.base().texels().iter().enumerate() {
        let want = sum[k] / wsum[k];
        worst = worst.max((t.x as f64 - want).abs());
    }
    println!("area average: worst difference {worst}");
    assert!(
        worst < 0.02,
        "worst difference from the area average {worst}"
    );
}

#[test]
fn rotation_moves_the_environment() {
    let f = |d: DVec3| Procedural::Smooth.eval(d);
    let src = point_map(Projection::LatLong, 256, f).with_mips();
    let o = Orientation::from_yaw_pitch_roll(30.0, -20.0, 10.0).with_mirror_x(true);
    let out = resample(
        &src,
        Projection::Cube,
        64,
        &ResampleOptions {
            filter: Filter::Bilinear,
            orientation: o,
        },
        &|_| {},
    );
    let mut worst = 0.0f32;
    for face in 0..6u8 {
        for j in 0..64 {
            for i in 0..64 {
                let c = TexCoord {
                    face,
                    u: (i as f64 + 0.5) / 64.0,
                    v: (j as f64 + 0.5) / 64.0,
                };
                let d = Projection::Cube.coord_to_dir(c).unwrap();
                let want = f(o.source_dir(d));
                worst = worst.max((out.texel(0, face, i, j) - want).abs().max_element());
            }
        }
    }
    assert!(worst < 2e-3, "rotated map off by {worst}");
}

#[test]
fn output_does_not_depend_on_thread_count() {
    let src = Procedural::Sky
        .render(Projection::LatLong, 256, 2, &Orientation::default())
        .with_mips();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            Projection::ALL
                .map(|to| resample(&src, to, 48, &opts(), &|_| {}).into_base())
                .to_vec()
        })
    };
    let one = run(1);
    let four = run(4);
    for (a, b) in one.iter().zip(&four) {
        let same = a
            .texels()
            .iter()
            .zip(b.texels())
            .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits));
        assert!(same, "output differs between 1 and 4 threads");
    }
}

#[test]
fn the_mip_levels_resampling_reads_give_the_full_chains_texels() {
    // shrinking by factors from under 2 to over 100, into every kind of output: the levels
    // `mip_levels_needed` names give the same texels, bit for bit, as the whole chain
    let src = point_map(Projection::LatLong, 512, |d| {
        let v = (9.0 * d.x).sin() * (7.0 * d.y).cos() + d.z;
        Vec4::new(v as f32, (0.5 * v) as f32, 1.0, 1.0)
    });
    let full = src.clone().with_mips();
    for (to, size) in [
        (Projection::Cube, 256),
        (Projection::Cube, 64),
        (Projection::Cube, 4),
        (Projection::LatLong, 128),
        (Projection::Sphere, 96),
        (Projection::Octahedral, 48),
        (Projection::Angular, 32),
    ] {
        let needed = mirrorball_core::mip_levels_needed(&src, to, size, Filter::Bilinear);
        let mut some = src.clone();
        some.build_mips_to(needed);
        assert_eq!(some.levels().len(), needed.min(full.levels().len()));
        let a = resample(&full, to, size, &opts(), &|_| {});
        let b = resample(&some, to, size, &opts(), &|_| {});
        println!("{to} {size}: {needed} of {} levels", full.levels().len());
        assert!(
            a.base().texels() == b.base().texels(),
            "{to} {size}: {needed} levels give other texels than the full chain"
        );
    }
}
