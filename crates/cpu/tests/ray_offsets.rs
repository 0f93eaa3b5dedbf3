//! Rays leaving a surface start off it by the hit point's own rounding error, not by a share
//! of the scene's size: an object no ray reaches changes no pixel, and a scene scaled by 10^6
//! renders the same picture.

use glam::{Mat4, Vec3, Vec4};
use mirrorball_core::{Environment, Image, Orientation, Procedural, Projection};
use mirrorball_cpu::{render, RenderOptions};
use mirrorball_scene::{primitives, Camera, Mapping, Material, RenderScene};
use mirrorball_testkit::scene_of;
use std::sync::Arc;

/// A checker texture, so that a ray landing elsewhere on the floor changes colour.
fn checker() -> Arc<Image> {
    let n = 64;
    let mut img = Image::new(n, n, Vec4::ONE);
    for j in 0..n {
        for i in 0..n {
            let on = ((i / 8) + (j / 8)) % 2 == 0;
            let v = if on { 0.9 } else { 0.15 };
            img.set(i, j, Vec4::new(v, v * 0.8, v * 0.6, 1.0));
        }
    }
    Arc::new(img)
}

/// Two mirror spheres of radius `s` over a textured floor of half-size `3 s`, the camera
/// scaled with them, 160 x 120; with `far`, a sphere of radius 0.01 s, 100 s under the floor.
fn scene(s: f32, far: bool) -> RenderScene {
    let place = |m: mirrorball_scene::Mesh, at: Vec3, scale: Vec3| {
        m.transformed(
            &(Mat4::from_scale(Vec3::splat(s))
                * Mat4::from_translation(at)
                * Mat4::from_scale(scale)),
        )
    };
    let floor = Material {
        base_texture: Some(checker()),
        mirror: false,
        ..Material::default()
    };
    let mut objects = vec![
        (
            "floor".to_string(),
            place(primitives::plane(), Vec3::ZERO, Vec3::new(3.0, 1.0, 3.0)),
            floor,
        ),
        (
            "left".to_string(),
            place(
                primitives::sphere(96),
                Vec3::new(-0.9, 0.8, 0.0),
                Vec3::splat(0.8),
            ),
            Material::default(),
        ),
        (
            "right".to_string(),
            place(
                primitives::sphere(96),
                Vec3::new(0.9, 0.7, -0.3),
                Vec3::splat(0.7),
            ),
            Material::default(),
        ),
    ];
    if far {
        let unseen = place(
            primitives::sphere(16),
            Vec3::new(0.0, -100.0, 0.0),
            Vec3::splat(0.01),
        );
        objects.push(("unseen".to_string(), unseen, Material::default()));
    }
    let mut sc = scene_of(objects);
    sc.camera = Camera {
        eye: Vec3::new(0.0, 1.6, 4.0) * s,
        target: Vec3::new(0.0, 0.5, 0.0) * s,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        width: 160,
        height: 120,
    };
    let map = Procedural::Smooth.render(Projection::LatLong, 128, 1, &Orientation::default());
    sc.environment = Environment::new(map, Orientation::default());
    sc
}

fn traced(s: &RenderScene) -> Image {
    let opts = RenderOptions {
        mapping: Mapping::Raytrace,
        ..RenderOptions::default()
    };
    render(s, &opts, &|_| {}).unwrap().image
}

#[test]
fn an_object_no_ray_reaches_changes_no_pixel() {
    let (without, with) = (traced(&scene(1.0, false)), traced(&scene(1.0, true)));
    let differ = without
        .texels()
        .iter()
        .zip(with.texels())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} pixels changed");
}

#[test]
fn a_scene_scaled_a_millionfold_renders_the_same_picture() {
    let (small, large) = (traced(&scene(1e-3, false)), traced(&scene(1e3, false)));
    let reference = traced(&scene(1.0, false));
    let mut worst = (0.0f32, 0.0f32);
    for img in [&small, &large] {
        let d: Vec<f32> = img
            .texels()
            .iter()
            .zip(reference.texels())
            .map(|(a, b)| (*a - *b).truncate().abs().max_element())
            .collect();
        let mean = d.iter().sum::<f32>() / d.len() as f32;
        let max = d.iter().cloned().fold(0.0, f32::max);
        eprintln!("against scale 1: mean {mean:.2e}, max {max:.2e}");
        worst = (worst.0.max(mean), worst.1.max(max));
    }
    assert!(worst.0 <= 1e-5, "mean {}", worst.0);
}
