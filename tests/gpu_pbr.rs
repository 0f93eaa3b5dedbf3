//! The material model (`--blend pbr`) on the GPU against the CPU: the same scene, camera and
//! baked lighting give the same picture within 1/255 on the display-encoded output, at every
//! roughness, metal and dielectric, with the irradiance cube and SH9, with and without the
//! multiple-scattering compensation, and with a roughness of its own level or between two of
//! the chain's.

use glam::Vec3;
use mirrorball_core::compare::diff_stats;
use mirrorball_core::ibl::{Diffuse, LightingOptions};
use mirrorball_core::srgb::linear_to_srgb;
use mirrorball_core::Image;
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_gpu::{FrameOptions, Gpu, SceneRenderer, SphereMap};
use mirrorball_scene::{Blend, Mapping, Overrides, RenderScene, Scene};

mod common;
use common::gpu;

fn srgb(img: &Image) -> Image {
    Image::from_fn(img.width(), img.height(), |i, j| {
        let c = linear_to_srgb(img.get(i, j).truncate());
        (c * 255.0).round().extend(255.0) / 255.0
    })
}

fn scene(metallic: f32, roughness: f32) -> RenderScene {
    let o = Overrides {
        blend: Some(Blend::Pbr),
        metallic: Some(metallic),
        roughness: Some(roughness),
        color: Some(Vec3::new(0.9, 0.6, 0.3)),
        size: Some((160, 120)),
        env: Some("builtin:sky".into()),
        lighting: LightingOptions {
            size: 128,
            ..LightingOptions::default()
        },
        ..Overrides::default()
    };
    Scene::open("sphere:64").unwrap().resolve(&o).unwrap()
}

fn gpu_render(gpu: &Gpu, scene: &RenderScene, diffuse: Diffuse, multiscatter: bool) -> Image {
    let mut r = SceneRenderer::for_scene(gpu, scene, 256, u64::MAX).unwrap();
    r.set_lighting_options(gpu, diffuse, multiscatter);
    let frame = FrameOptions {
        mapping: Mapping::Cube,
        cube_eye_space: false,
        per_vertex: false,
        sphere: SphereMap::PerView { size: 256 },
        dynamic_size: 64,
        background: Some(Vec3::ZERO),
    };
    r.render_image(gpu, &scene.camera, &frame).unwrap()
}

#[test]
fn gpu_material_model_matches_the_cpu_at_every_roughness() {
    let Some(gpu) = gpu() else { return };
    // 0, 3/7 and 1 are levels of the 128 chain's eight, 0.1 and 0.6 get levels of their own;
    // a roughness from a texture (0.55, negative here) reads the chain's two levels about it
    for (metallic, roughness) in [
        (1.0f32, 0.0f32),
        (1.0, 0.1),
        (1.0, 3.0 / 7.0),
        (0.0, 0.6),
        (0.5, 1.0),
        (1.0, -0.55),
    ] {
        let mut scene = scene(metallic, roughness.max(0.0));
        if roughness < 0.0 {
            let mut m = scene.material(0).clone();
            m.roughness = 1.0;
            let texel = glam::Vec4::new(1.0, -roughness, 1.0, 1.0);
            m.metallic_roughness_texture = Some(std::sync::Arc::new(Image::new(4, 4, texel)));
            scene.set_material(0, m);
        }
        for (diffuse, multiscatter) in [(Diffuse::Cube, false), (Diffuse::Sh, true)] {
            let opts = RenderOptions {
                mapping: Mapping::Cube,
                background: Background::Color(Vec3::ZERO),
                diffuse,
                multiscatter,
                ..RenderOptions::default()
            };
            let cpu = mirrorball_cpu::render(&scene, &opts, &|_| {})
                .unwrap()
                .image;
            let gpu_img = gpu_render(&gpu, &scene, diffuse, multiscatter);
            let s = diff_stats(&srgb(&cpu), &srgb(&gpu_img), 0.1, None).unwrap();
            println!(
                "metallic {metallic} roughness {roughness} {} multiscatter {multiscatter}: \
                 mean {:.4}/255, max {:.3}, over 0.1 {:.3}%",
                diffuse.name(),
                s.mean_abs * 255.0,
                s.max,
                s.over_threshold * 100.0
            );
            assert!(s.mean_abs <= 1.0 / 255.0, "roughness {roughness}: {s:?}");
            assert!(s.over_threshold < 0.02, "roughness {roughness}: {s:?}");
        }
    }
}

#[test]
fn textured_materials_of_different_sizes_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let wopts = mirrorball_io::WriteOptions::default();
    // an 8 x 4 base colour and a 2 x 2 metallic-roughness texture (stored values: green
    // roughness, blue metalness; the PNG holds them through the sRGB curve)
    let base = Image::from_fn(8, 4, |i, j| {
        glam::Vec4::new(0.2 + 0.1 * i as f32, 0.3, 0.1 + 0.2 * j as f32, 1.0)
    });
    let stored = |v: f32| mirrorball_core::srgb::decode(v as f64) as f32;
    let mr = Image::from_fn(2, 2, |i, j| {
        glam::Vec4::new(0.0, stored(0.2 + 0.6 * i as f32), stored(j as f32), 1.0)
    });
    mirrorball_io::write_image(&base, &d.join("base.png"), &wopts).unwrap();
    mirrorball_io::write_image(&mr, &d.join("mr.png"), &wopts).unwrap();
    let toml = |mr: &str| {
        format!(
            "[camera]\neye = [0, 0.5, 3.4]\nwidth = 160\nheight = 120\n[[object]]\n\
             mesh = \"sphere:48\"\n[object.material]\ntexture = \"base.png\"\nblend = \"pbr\"\n{mr}"
        )
    };
    std::fs::write(d.join("mr.toml"), toml("metallic_roughness = \"mr.png\"\n")).unwrap();
    std::fs::write(d.join("plain.toml"), toml("")).unwrap();
    let o = Overrides {
        lighting: LightingOptions {
            size: 64,
            ..LightingOptions::default()
        },
        ..Overrides::default()
    };
    let load = |name: &str| Scene::load(&d.join(name)).unwrap().resolve(&o).unwrap();
    let (textured, plain) = (load("mr.toml"), load("plain.toml"));
    let m = textured.material(0);
    let p = m.pbr_at(glam::Vec2::new(0.75, 0.75));
    assert!(
        (p.roughness - 0.8).abs() < 0.01 && (p.metallic - 1.0).abs() < 0.01,
        "{p:?}"
    );
    let opts = RenderOptions {
        mapping: Mapping::Cube,
        background: Background::Color(Vec3::ZERO),
        ..RenderOptions::default()
    };
    let cpu = mirrorball_cpu::render(&textured, &opts, &|_| {})
        .unwrap()
        .image;
    let gpu_img = gpu_render(&gpu, &textured, Diffuse::Cube, false);
    let s = diff_stats(&srgb(&cpu), &srgb(&gpu_img), 0.1, None).unwrap();
    assert!(s.mean_abs <= 1.0 / 255.0, "{s:?}");
    let untextured = mirrorball_cpu::render(&plain, &opts, &|_| {})
        .unwrap()
        .image;
    let apart = diff_stats(&srgb(&cpu), &srgb(&untextured), 0.1, None).unwrap();
    assert!(
        apart.mean_abs > 0.01,
        "the texture should change the picture: {apart:?}"
    );
}
