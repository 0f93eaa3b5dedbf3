//! The GPU renderer (the lecture's GLSL shaders through wgpu, on Mesa's lavapipe in CI) against
//! the CPU renderer: the same scene, camera and maps give the same picture within 1/255 on the
//! display-encoded output (silhouettes differ between rasterizing and ray casting).

use glam::Mat3;
use glam::{Vec3, Vec4};
use mirrorball_core::compare::diff_stats;
use mirrorball_core::srgb::linear_to_srgb;
use mirrorball_core::{Environment, Image, Orientation, Procedural, Projection};
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_gpu::GpuRenderOptions;
use mirrorball_scene::{primitives, Blend, Camera, Mapping, Material, RenderScene};
use mirrorball_testkit::{posed, scene_of};

mod common;
use common::gpu;

/// The camera most tests look through: a 160x120 view of the origin from above and in front.
fn view_camera() -> Camera {
    Camera {
        eye: Vec3::new(0.3, 0.8, 3.6),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        width: 160,
        height: 120,
    }
}

/// A scene of one object.
fn one_object(mesh: &mirrorball_scene::Mesh, material: &Material) -> RenderScene {
    scene_of(vec![("object".into(), mesh.clone(), material.clone())])
}

/// The world-from-eye rotation of `camera`.
fn rotation(camera: &Camera) -> Mat3 {
    Mat3::from_mat4(camera.world_from_eye())
}

fn srgb(img: &Image) -> Image {
    Image::from_fn(img.width(), img.height(), |i, j| {
        let c = linear_to_srgb(img.get(i, j).truncate());
        // 8-bit, as a PNG would hold it
        (c * 255.0).round().extend(255.0) / 255.0
    })
}

#[test]
fn gpu_matches_cpu_for_each_mapping_and_blend() {
    let Some(gpu) = gpu() else { return };
    let map = Procedural::Sky.render(Projection::LatLong, 512, 1, &Orientation::default());
    let env = Environment::new(map, Orientation::default());
    let camera = view_camera();
    let cube = env.cube_map(256);
    let sphere = env.sphere_map(rotation(&camera), 256);
    let mesh = primitives::sphere(64);
    let blends = [
        Blend::Env,
        Blend::Add(0.4),
        Blend::Mix(0.8),
        Blend::Multiply,
    ];
    for (mapping, eye_space, per_vertex) in [
        (Mapping::Cube, false, false),
        (Mapping::Cube, false, true),
        (Mapping::Cube, true, false),
        (Mapping::Cube, true, true),
        (Mapping::Sphere, false, true),
        (Mapping::Sphere, false, false),
        (Mapping::Direct, false, false),
        (Mapping::Direct, false, true),
    ] {
        for (blend, fresnel) in blends
            .iter()
            .map(|&b| (b, false))
            .chain([(Blend::Mix(0.2), true)])
        {
            let material = Material {
                base_color: Vec4::new(0.8, 0.3, 0.1, 1.0),
                blend,
                fresnel,
                ..Material::default()
            };
            let geo = one_object(&mesh, &material);
            // the CPU computes the reflection in world space: the eye-space variant on the
            // GPU must agree with it
            let opts = RenderOptions {
                mapping,
                per_vertex,
                background: Background::Color(Vec3::ZERO),
                cube_size: 256,
                sphere_size: 256,
                ..RenderOptions::default()
            };
            let cpu = mirrorball_cpu::render(&posed(&geo, &camera, &env), &opts, &|_| {})
                .unwrap()
                .image;
            let map = match mapping {
                Mapping::Sphere => &sphere,
                Mapping::Direct => env.map(),
                _ => &cube,
            };
            let gpu_img = mirrorball_gpu::render(
                &gpu,
                &[(&mesh, &material)],
                &camera,
                map,
                None,
                &GpuRenderOptions {
                    mapping,
                    cube_eye_space: eye_space,
                    per_vertex,
                    background: Some(Vec3::ZERO),
                    msaa: 1,
                },
            )
            .unwrap();
            let s = diff_stats(&srgb(&cpu), &srgb(&gpu_img), 0.1, None).unwrap();
            println!(
                "{mapping:?} eye space {eye_space} per vertex {per_vertex} {blend} fresnel {fresnel}: mean {:.2e} ({:.4}/255), max {:.3}, over 0.1 {:.4}%",
                s.mean_abs,
                s.mean_abs * 255.0,
                s.max,
                s.over_threshold * 100.0
            );
            assert!(
                s.mean_abs <= 1.0 / 255.0,
                "{mapping:?} {per_vertex} {blend}: mean {}",
                s.mean_abs
            );
            // silhouette pixels only: a rasterizer and a ray caster disagree on coverage there
            assert!(
                s.over_threshold < 0.02,
                "{mapping:?} {per_vertex} {blend}: {s:?}"
            );
        }
    }
}

#[test]
fn gpu_picture_is_not_empty() {
    let Some(gpu) = gpu() else { return };
    let map = Procedural::Sky.render(Projection::LatLong, 256, 1, &Orientation::default());
    let env = Environment::new(map, Orientation::default());
    let camera = Camera {
        eye: Vec3::new(0.0, 0.5, 3.6),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        width: 96,
        height: 64,
    };
    let mesh = primitives::sphere(32);
    let img = mirrorball_gpu::render(
        &gpu,
        &[(&mesh, &Material::default())],
        &camera,
        &env.cube_map(64),
        None,
        &GpuRenderOptions {
            mapping: Mapping::Cube,
            cube_eye_space: false,
            per_vertex: false,
            background: Some(Vec3::new(1.0, 0.0, 1.0)),
            msaa: 1,
        },
    )
    .unwrap();
    if let Ok(dir) = std::env::var("MIRRORBALL_GPU_PICTURE") {
        mirrorball_io::write_image(&img, std::path::Path::new(&dir), &Default::default()).unwrap();
    }
    // the corner shows the clear colour, the centre the sphere's reflection of the sky
    assert_eq!(img.get(0, 0), Vec4::new(1.0, 0.0, 1.0, 1.0));
    let c = img.get(48, 32);
    assert!(c.z > 0.2 && c.x < 0.9, "centre {c}");
}

#[test]
fn sizes_over_the_gpu_limits_are_clear_errors() {
    let Some(gpu) = gpu() else { return };
    let max = gpu.device.limits().max_texture_dimension_2d;
    let map = Procedural::Smooth.render(Projection::Cube, 4, 1, &Orientation::default());
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        width: max + 1,
        height: 8,
    };
    let mesh = primitives::sphere(8);
    let opts = GpuRenderOptions {
        mapping: Mapping::Cube,
        cube_eye_space: false,
        per_vertex: false,
        background: None,
        msaa: 1,
    };
    let e = mirrorball_gpu::render(
        &gpu,
        &[(&mesh, &Material::default())],
        &camera,
        &map,
        None,
        &opts,
    )
    .expect_err("an image wider than the GPU allows");
    assert!(e.to_string().contains("this GPU's limit"), "{e}");
    // a sphere map where a cube map is needed
    let sphere = Procedural::Smooth.render(Projection::Sphere, 8, 1, &Orientation::default());
    let camera = Camera { width: 8, ..camera };
    let e = mirrorball_gpu::render(
        &gpu,
        &[(&mesh, &Material::default())],
        &camera,
        &sphere,
        None,
        &opts,
    )
    .expect_err("cube mapping with a sphere map");
    assert!(e.to_string().contains("needs a cube map"), "{e}");
}

#[test]
fn dynamic_cube_of_a_lone_object_is_the_sky() {
    let Some(gpu) = gpu() else { return };
    let map = Procedural::Sky.render(Projection::LatLong, 256, 1, &Orientation::default());
    let env = Environment::new(map, Orientation::default());
    let sky = env.cube_map(32);
    let mesh = primitives::sphere(16);
    let material = Material::default();
    let cubes =
        mirrorball_gpu::dynamic_cubes(&gpu, &[(&mesh, &material)], &sky, 32, false).unwrap();
    // every texel of the dynamic cube is the sky's texel in the same direction
    let mut worst = 0.0f32;
    for (a, b) in cubes[0].base().texels().iter().zip(sky.base().texels()) {
        worst = worst.max((*a - *b).truncate().abs().max_element());
    }
    assert!(worst < 1e-3, "dynamic cube differs from the sky by {worst}");
}

#[test]
fn gpu_sphere_map_per_view_matches_the_cpu_one() {
    let Some(gpu) = gpu() else { return };
    let map = Procedural::Smooth.render(Projection::Cube, 256, 1, &Orientation::default());
    let env = Environment::new(map.clone(), Orientation::default());
    let camera = Camera {
        eye: Vec3::new(3.0, 1.0, 2.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        width: 64,
        height: 64,
    };
    let cpu = env.sphere_map(rotation(&camera), 512);
    let gpu_map = mirrorball_gpu::sphere_map_for(&gpu, &map, rotation(&camera), 512).unwrap();
    let (mut sum, mut n, mut worst) = (0.0f64, 0usize, 0.0f32);
    for (a, b) in cpu.base().texels().iter().zip(gpu_map.base().texels()) {
        if a.w == 0.0 || b.w == 0.0 {
            assert_eq!(a.w, b.w, "the disc's edge differs");
            continue;
        }
        let e = (*a - *b).truncate().abs().max_element();
        worst = worst.max(e);
        sum += e as f64;
        n += 1;
    }
    println!(
        "GPU sphere map vs CPU: mean {:.2e}, worst {worst:.2e} over {n} texels",
        sum / n as f64
    );
    // the largest differences sit on the rim, where the map squeezes the back hemisphere
    assert!(
        sum / (n as f64) < 1e-4 && worst < 0.05,
        "mean {} worst {worst}",
        sum / n as f64
    );
}

#[test]
fn msaa_brings_silhouettes_towards_the_supersampled_cpu_render() {
    let Some(gpu) = gpu() else { return };
    let map = Procedural::Sky.render(Projection::LatLong, 512, 1, &Orientation::default());
    let env = Environment::new(map, Orientation::default());
    let camera = view_camera();
    let cube = env.cube_map(256);
    let mesh = primitives::sphere(64);
    let material = Material::default();
    let geo = one_object(&mesh, &material);
    // a white background: the silhouette is the sphere's largest contrast
    let opts = RenderOptions {
        mapping: Mapping::Cube,
        background: Background::Color(Vec3::ONE),
        cube_size: 256,
        spp: 64,
        ..RenderOptions::default()
    };
    let reference = srgb(
        &mirrorball_cpu::render(&posed(&geo, &camera, &env), &opts, &|_| {})
            .unwrap()
            .image,
    );
    let error = |msaa| {
        let img = mirrorball_gpu::render(
            &gpu,
            &[(&mesh, &material)],
            &camera,
            &cube,
            None,
            &GpuRenderOptions {
                mapping: Mapping::Cube,
                cube_eye_space: false,
                per_vertex: false,
                background: Some(Vec3::ONE),
                msaa,
            },
        )
        .unwrap();
        diff_stats(&reference, &srgb(&img), 0.1, None).unwrap()
    };
    let (one, four) = (error(1), error(4));
    println!(
        "against 64 spp on the CPU: 1 sample RMSE {:.4}, {:.3}% over 0.1; 4x MSAA RMSE {:.4}, \
         {:.3}% over 0.1",
        one.rmse,
        one.over_threshold * 100.0,
        four.rmse,
        four.over_threshold * 100.0
    );
    // the interior is shaded once per pixel either way: the silhouette's pixels, the largest
    // errors, are what MSAA changes
    assert!(
        four.rmse < 0.75 * one.rmse,
        "MSAA {four:?} vs one sample {one:?}"
    );
    assert!(
        four.over_threshold < 0.6 * one.over_threshold,
        "MSAA {four:?} vs one sample {one:?}"
    );
}

#[test]
fn gpu_matcap_matches_the_cpu_one() {
    let Some(gpu) = gpu() else { return };
    // a mirror-ball picture used as a matcap
    let matcap = Procedural::Sky.render(Projection::Sphere, 256, 1, &Orientation::default());
    let env = Environment::new(matcap.clone(), Orientation::default());
    let camera = view_camera();
    let mesh = primitives::torus(48);
    let material = Material::default();
    let geo = one_object(&mesh, &material);
    for per_vertex in [false, true] {
        let opts = RenderOptions {
            mapping: Mapping::Matcap,
            per_vertex,
            background: Background::Color(Vec3::ZERO),
            ..RenderOptions::default()
        };
        let cpu = mirrorball_cpu::render(&posed(&geo, &camera, &env), &opts, &|_| {})
            .unwrap()
            .image;
        let img = mirrorball_gpu::render(
            &gpu,
            &[(&mesh, &material)],
            &camera,
            &matcap,
            None,
            &GpuRenderOptions {
                mapping: Mapping::Matcap,
                cube_eye_space: false,
                per_vertex,
                background: Some(Vec3::ZERO),
                msaa: 1,
            },
        )
        .unwrap();
        let s = diff_stats(&srgb(&cpu), &srgb(&img), 0.1, None).unwrap();
        println!(
            "matcap per vertex {per_vertex}: mean {:.2e}, max {:.3}, over 0.1 {:.4}%",
            s.mean_abs,
            s.max,
            s.over_threshold * 100.0
        );
        assert!(s.mean_abs <= 1.0 / 255.0, "{s:?}");
    }
}

#[test]
fn textured_objects_match_the_cpu_whatever_the_texture_shape() {
    use mirrorball_core::srgb::srgb_to_linear;
    let Some(gpu) = gpu() else { return };
    let map = Procedural::Sky.render(Projection::LatLong, 256, 1, &Orientation::default());
    let env = Environment::new(map, Orientation::default());
    let cube = env.cube_map(128);
    let camera = view_camera();
    let mesh = primitives::sphere(48);
    // 8-bit sRGB texels (uploaded as 8-bit sRGB) and HDR ones (uploaded as float), neither
    // square
    let ldr = Image::from_fn(64, 24, |i, j| {
        let v = ((i * 37 + j * 91) % 256) as f32 / 255.0;
        srgb_to_linear(Vec3::new(v, 1.0 - v, ((i / 8 + j / 8) % 2) as f32)).extend(1.0)
    });
    let hdr = Image::from_fn(24, 40, |i, j| {
        Vec4::new(0.1 + i as f32 * 0.07, 2.5, 0.3 + j as f32 * 0.01, 1.0)
    });
    for (name, texture) in [("8-bit", ldr), ("float", hdr)] {
        let material = Material {
            base_color: Vec4::new(0.9, 0.8, 0.7, 1.0),
            base_texture: Some(std::sync::Arc::new(texture)),
            blend: Blend::Mix(0.5),
            ..Material::default()
        };
        let geo = one_object(&mesh, &material);
        let opts = RenderOptions {
            mapping: Mapping::Cube,
            background: Background::Color(Vec3::ZERO),
            cube_size: 128,
            ..RenderOptions::default()
        };
        let cpu = mirrorball_cpu::render(&posed(&geo, &camera, &env), &opts, &|_| {})
            .unwrap()
            .image;
        let img = mirrorball_gpu::render(
            &gpu,
            &[(&mesh, &material)],
            &camera,
            &cube,
            None,
            &GpuRenderOptions {
                mapping: Mapping::Cube,
                cube_eye_space: false,
                per_vertex: false,
                background: Some(Vec3::ZERO),
                msaa: 1,
            },
        )
        .unwrap();
        let s = diff_stats(&srgb(&cpu), &srgb(&img), 0.1, None).unwrap();
        println!(
            "{name} texture: mean {:.2e}, max {:.3}, over 0.1 {:.4}%",
            s.mean_abs,
            s.max,
            s.over_threshold * 100.0
        );
        assert!(s.mean_abs <= 1.0 / 255.0, "{name}: {s:?}");
    }
}
