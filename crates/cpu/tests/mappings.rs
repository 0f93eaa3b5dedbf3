//! The renderer against analytic answers and the mappings against each other.

use glam::{Vec3, Vec4};
use mirrorball_core::{reflect::reflect, Environment, Image};
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_scene::{primitives::sphere, Camera, Mapping, Material, RenderScene};
use mirrorball_testkit::{analytic, analytic_env, posed, scene_of, unit_sphere_pixels};

/// The analytic environment point-sampled at the texel centres of a 2048 x 1024 lat-long.
fn env() -> Environment {
    analytic_env(1024)
}

fn camera(eye: Vec3) -> Camera {
    Camera {
        eye,
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 35.0,
        width: 160,
        height: 160,
    }
}

fn mirror_sphere(rings: u32) -> RenderScene {
    scene_of(vec![("sphere".into(), sphere(rings), Material::default())])
}

fn opts(mapping: Mapping) -> RenderOptions {
    RenderOptions {
        mapping,
        background: Background::Color(Vec3::ZERO),
        ..RenderOptions::default()
    }
}

/// Pixels whose centre ray hits the exact unit sphere at least `margin` (in cos of the
/// angle between the ray and the normal) inside the silhouette, with the analytic answer.
fn analytic_pixels(cam: &Camera, margin: f32) -> Vec<(usize, Vec3)> {
    unit_sphere_pixels(cam)
        .into_iter()
        .filter(|(_, d, n)| -d.dot(*n) >= margin as f64)
        .map(|(k, d, n)| (k, analytic(reflect(d.as_vec3(), n.as_vec3()))))
        .collect()
}

fn mean_abs(img: &Image, pixels: &[(usize, Vec3)]) -> f64 {
    let mut s = 0.0;
    for (k, want) in pixels {
        let got = img.texels()[*k].truncate();
        s += ((got - *want).abs().element_sum() / 3.0) as f64;
    }
    s / pixels.len() as f64
}

fn mean_abs_between(a: &Image, b: &Image, pixels: &[(usize, Vec3)]) -> f64 {
    let mut s = 0.0;
    for (k, _) in pixels {
        let d = a.texels()[*k] - b.texels()[*k];
        s += (d.truncate().abs().element_sum() / 3.0) as f64;
    }
    s / pixels.len() as f64
}

#[test]
fn direct_mirror_sphere_matches_the_analytic_answer() {
    let cam = camera(Vec3::new(0.0, 0.8, 4.0));
    let img = mirrorball_cpu::render(
        &posed(&mirror_sphere(256), &cam, &env()),
        &opts(Mapping::Direct),
        &|_| {},
    )
    .unwrap()
    .image;
    let pixels = analytic_pixels(&cam, 0.1);
    assert!(pixels.len() > 5000, "{} pixels on the sphere", pixels.len());
    let e = mean_abs(&img, &pixels);
    println!(
        "direct vs analytic: mean absolute error {e:e} over {} pixels",
        pixels.len()
    );
    assert!(e <= 1e-3, "mean absolute error {e}");
}

#[test]
fn raytrace_of_one_convex_mirror_equals_direct() {
    let cam = camera(Vec3::new(0.0, 0.8, 4.0));
    let (g, e) = (mirror_sphere(64), env());
    let a = mirrorball_cpu::render(&posed(&g, &cam, &e), &opts(Mapping::Direct), &|_| {})
        .unwrap()
        .image;
    let b = mirrorball_cpu::render(&posed(&g, &cam, &e), &opts(Mapping::Raytrace), &|_| {})
        .unwrap()
        .image;
    let pixels: Vec<_> = (0..a.len()).map(|k| (k, Vec3::ZERO)).collect();
    let d = mean_abs_between(&a, &b, &pixels);
    assert!(d <= 1e-4, "raytrace differs from direct by {d}");
}

#[test]
fn sphere_mapping_is_right_for_its_view_and_wrong_for_another() {
    let cam = camera(Vec3::new(0.0, 0.8, 4.0));
    let (g, e) = (mirror_sphere(256), env());
    let pixels = analytic_pixels(&cam, 0.3);
    let direct = mirrorball_cpu::render(&posed(&g, &cam, &e), &opts(Mapping::Direct), &|_| {})
        .unwrap()
        .image;
    let sphere = mirrorball_cpu::render(&posed(&g, &cam, &e), &opts(Mapping::Sphere), &|_| {})
        .unwrap()
        .image;
    let same = mean_abs_between(&direct, &sphere, &pixels);
    println!("sphere mapping, own view: {same:e}");
    assert!(
        same < 5e-3,
        "sphere mapping from its own view differs by {same}"
    );
    let mut stale = opts(Mapping::Sphere);
    stale.sphere_from_view = Some(camera(Vec3::new(4.0, 0.0, 0.5)));
    let moved = mirrorball_cpu::render(&posed(&g, &cam, &e), &stale, &|_| {})
        .unwrap()
        .image;
    let wrong = mean_abs_between(&direct, &moved, &pixels);
    println!("sphere mapping, map made for another view: {wrong:e}");
    assert!(
        wrong > 20.0 * same && wrong > 0.1,
        "a stale sphere map should be visibly wrong: {wrong}"
    );
}

#[test]
fn cube_mapping_matches_direct_within_bilinear_error() {
    let cam = camera(Vec3::new(0.3, 0.8, 4.0));
    let (g, e) = (mirror_sphere(256), env());
    let pixels = analytic_pixels(&cam, 0.1);
    let direct = mirrorball_cpu::render(&posed(&g, &cam, &e), &opts(Mapping::Direct), &|_| {})
        .unwrap()
        .image;
    let mut o = opts(Mapping::Cube);
    o.cube_size = 256;
    let cube = mirrorball_cpu::render(&posed(&g, &cam, &e), &o, &|_| {})
        .unwrap()
        .image;
    let d = mean_abs_between(&direct, &cube, &pixels);
    println!("cube vs direct: {d:e}");
    assert!(d < 1e-3, "cube mapping differs from direct by {d}");
    // the reflection computed in eye space and turned back (the lecture's first cube shader)
    // is the same vector up to rounding, per pixel and per vertex
    for per_vertex in [false, true] {
        let world = RenderOptions {
            per_vertex,
            ..o.clone()
        };
        let eye = RenderOptions {
            cube_eye_space: true,
            ..world.clone()
        };
        let a = mirrorball_cpu::render(&posed(&g, &cam, &e), &world, &|_| {}).unwrap();
        let b = mirrorball_cpu::render(&posed(&g, &cam, &e), &eye, &|_| {}).unwrap();
        let d = mean_abs_between(&a.image, &b.image, &pixels);
        println!("cube, eye space vs world space, per vertex {per_vertex}: {d:e}");
        assert!(d < 1e-5, "eye-space cube reflection differs by {d}");
    }
    o.trilinear = true;
    let tri = mirrorball_cpu::render(&posed(&g, &cam, &e), &o, &|_| {})
        .unwrap()
        .image;
    let d = mean_abs_between(&direct, &tri, &pixels);
    assert!(
        d < 5e-3,
        "trilinear cube mapping differs from direct by {d}"
    );
}

#[test]
fn per_vertex_converges_to_per_pixel() {
    let cam = camera(Vec3::new(0.0, 0.8, 4.0));
    let e = env();
    let pixels = analytic_pixels(&cam, 0.3);
    let mut last = f64::INFINITY;
    for (k, rings) in [8u32, 16, 32, 64].into_iter().enumerate() {
        let g = mirror_sphere(rings);
        for mapping in [Mapping::Sphere, Mapping::Cube] {
            let pp = mirrorball_cpu::render(&posed(&g, &cam, &e), &opts(mapping), &|_| {})
                .unwrap()
                .image;
            let mut pv_opts = opts(mapping);
            pv_opts.per_vertex = true;
            let pv = mirrorball_cpu::render(&posed(&g, &cam, &e), &pv_opts, &|_| {})
                .unwrap()
                .image;
            let d = mean_abs_between(&pp, &pv, &pixels);
            println!("{mapping} {rings} rings: per vertex vs per pixel {d:e}");
            if mapping == Mapping::Cube {
                if k == 0 {
                    assert!(
                        d > 0.02,
                        "a coarse sphere should show per-vertex error: {d}"
                    );
                }
                assert!(
                    d < last,
                    "error should shrink with tessellation: {d} after {last}"
                );
                last = d;
            }
        }
    }
    assert!(last < 0.01, "64 rings still differ by {last}");
}

#[test]
fn output_does_not_depend_on_thread_count() {
    let cam = camera(Vec3::new(0.0, 0.8, 4.0));
    let (g, e) = (mirror_sphere(32), env());
    let mut o = opts(Mapping::Cube);
    o.spp = 4;
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| {
                mirrorball_cpu::render(&posed(&g, &cam, &e), &o, &|_| {})
                    .unwrap()
                    .image
            })
    };
    let (a, b) = (run(1), run(3));
    let bits = |img: &Image| -> Vec<u32> {
        img.texels()
            .iter()
            .flat_map(|t: &Vec4| t.to_array().map(f32::to_bits))
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
}
