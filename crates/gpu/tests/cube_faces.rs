//! The face table of CONVENTIONS.md holds on real GPU sampling: a cube map as mirrorball
//! stores it, bound as a cube texture and sampled with nearest filtering in a dense set of
//! directions, returns for every direction the texel mirrorball's own lookup picks.
//!
//! Runs on any wgpu adapter (Mesa's lavapipe in CI). Without one it fails under CI and is
//! skipped with a note elsewhere.

use glam::{DVec3, Vec3, Vec4};
use mirrorball_core::{EnvMap, Image, Projection, TexCoord};
use mirrorball_gpu::{CubeSampler, Gpu};
use mirrorball_testkit::Rng;

fn gpu() -> Option<Gpu> {
    match Gpu::new() {
        Ok(g) => {
            eprintln!("GPU: {} ({:?})", g.info.name, g.info.backend);
            Some(g)
        }
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping the GPU test: {e}");
            None
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    }
}

/// A cube map whose texel (i, j) of face f holds (f, i, j, 1).
fn labelled(n: u32) -> EnvMap {
    let faces: [Image; 6] = std::array::from_fn(|f| {
        Image::from_fn(n, n, |i, j| Vec4::new(f as f32, i as f32, j as f32, 1.0))
    });
    EnvMap::from_faces(&faces).unwrap()
}

#[test]
fn gpu_cube_sampling_follows_the_face_table() {
    let Some(gpu) = gpu() else { return };
    let n = 16u32;
    let map = labelled(n);
    let sampler = CubeSampler::new(&gpu, &map).unwrap();
    // every texel centre of every face, and random directions away from texel edges
    let mut dirs: Vec<DVec3> = Vec::new();
    for face in 0..6u8 {
        for j in 0..n {
            for i in 0..n {
                let c = TexCoord {
                    face,
                    u: (i as f64 + 0.5) / n as f64,
                    v: (j as f64 + 0.5) / n as f64,
                };
                dirs.push(Projection::Cube.coord_to_dir(c).unwrap());
            }
        }
    }
    let mut rng = Rng(42);
    while dirs.len() < 40_000 {
        let d = rng.dir();
        let c = Projection::Cube.dir_to_coord(d).unwrap();
        let (x, y) = (c.u * n as f64, c.v * n as f64);
        let edge = |t: f64| (t - t.round()).abs() < 0.02;
        // leave out directions where two axes nearly tie for the largest (a face's edge)
        let mut a = d.abs().to_array();
        a.sort_by(f64::total_cmp);
        let tie = a[2] - a[1] < 1e-3 * a[2];
        if !edge(x) && !edge(y) && !tie {
            dirs.push(d);
        }
    }
    let got = sampler
        .sample(
            &gpu,
            &dirs.iter().map(|d| d.as_vec3()).collect::<Vec<Vec3>>(),
        )
        .unwrap();
    assert_eq!(got.len(), dirs.len());
    let mut wrong = Vec::new();
    for (d, g) in dirs.iter().zip(&got) {
        let c = Projection::Cube.dir_to_coord(*d).unwrap();
        let want = map.sample_nearest(c, 0);
        if *g != want {
            wrong.push((*d, want, *g));
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} directions read another texel on the GPU, e.g. {:?} (want, got)",
        wrong.len(),
        dirs.len(),
        &wrong[..wrong.len().min(5)]
    );
}

#[test]
fn a_cube_map_that_is_not_one_is_refused() {
    let Some(gpu) = gpu() else { return };
    let ll = EnvMap::new(Projection::LatLong, Image::new(8, 4, Vec4::ONE)).unwrap();
    let Err(e) = CubeSampler::new(&gpu, &ll) else {
        panic!("a lat-long is no cube map")
    };
    assert!(e.to_string().contains("needs a cube map"), "{e}");
}
