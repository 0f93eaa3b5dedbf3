//! Local probes with parallax correction against ray tracing: a mirror sphere moved about a
//! textured room whose walls are exactly the probe's proxy.

use glam::{Mat4, Vec3, Vec4};
use mirrorball_core::{EnvMap, Environment, Image, Orientation, Projection};
use mirrorball_cpu::{render, RenderOptions};
use mirrorball_scene::{
    primitives, Blend, Camera, LocalProbe, Mapping, Material, Proxy, RenderScene,
};
use mirrorball_testkit::scene_of;
use std::sync::Arc;

/// A smooth texture, so that what is measured is the lookup, not the texture's edges.
fn wall_texture() -> Arc<Image> {
    let n = 64;
    let mut img = Image::new(n, n, Vec4::ONE);
    for j in 0..n {
        for i in 0..n {
            let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            let tau = std::f32::consts::TAU;
            img.set(
                i,
                j,
                Vec4::new(
                    0.5 + 0.4 * (tau * u).sin(),
                    0.5 + 0.4 * (tau * v).cos(),
                    0.3 + 0.4 * u * v,
                    1.0,
                ),
            );
        }
    }
    Arc::new(img)
}

fn matte(texture: &Arc<Image>) -> Material {
    Material {
        base_texture: Some(texture.clone()),
        mirror: false,
        ..Material::default()
    }
}

/// A room (`room`'s walls), a mirror sphere of radius `r` at `at`, a camera looking at it
/// from `eye`, 96 x 96, and the room's probe at `probe_at`.
fn scene(room: Proxy, at: Vec3, r: f32, eye: Vec3, probe_at: Vec3) -> RenderScene {
    scene_with(room, (at, r, Material::default()), eye, probe_at)
}

/// [`scene`] with a sphere of another material.
fn scene_with(
    room: Proxy,
    (at, r, ball_material): (Vec3, f32, Material),
    eye: Vec3,
    probe_at: Vec3,
) -> RenderScene {
    let texture = wall_texture();
    let walls = match room {
        Proxy::Box { min, max } => primitives::cube().transformed(
            &(Mat4::from_translation((min + max) / 2.0) * Mat4::from_scale((max - min) / 2.0)),
        ),
        Proxy::Sphere { centre, radius } => primitives::sphere(96)
            .transformed(&(Mat4::from_translation(centre) * Mat4::from_scale(Vec3::splat(radius)))),
    };
    let ball = primitives::sphere(128)
        .transformed(&(Mat4::from_translation(at) * Mat4::from_scale(Vec3::splat(r))));
    let mut s = scene_of(vec![
        ("room".into(), walls, matte(&texture)),
        ("mirror".into(), ball, ball_material),
    ]);
    s.camera = Camera {
        eye,
        target: at,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        width: 96,
        height: 96,
    };
    let black = EnvMap::new(Projection::LatLong, Image::new(2, 1, Vec4::ZERO)).unwrap();
    s.environment = Environment::new(black, Orientation::default());
    s.probes = vec![LocalProbe {
        name: "room".into(),
        position: probe_at,
        proxy: room,
        influence: room.bounds(),
        blend_distance: 0.0,
        file: None,
    }];
    s
}

/// The pixels whose centre ray meets the sphere (`at`, `r`).
fn mirror_pixels(camera: &Camera, at: Vec3, r: f32) -> Vec<usize> {
    let rays = camera.primary_rays();
    let mut out = Vec::new();
    for j in 0..camera.height {
        for i in 0..camera.width {
            let ray = rays.ray(i as f32 + 0.5, j as f32 + 0.5);
            let oc = ray.origin - at;
            let b = oc.dot(ray.dir);
            // a margin inside the silhouette: the mesh is not the exact sphere there
            if b * b - (oc.length_squared() - (0.97 * r) * (0.97 * r)) > 0.0 {
                out.push((j * camera.width + i) as usize);
            }
        }
    }
    out
}

/// Mean absolute difference (RGB) on `pixels`.
fn mean_on(a: &Image, b: &Image, pixels: &[usize]) -> f64 {
    let (ta, tb) = (a.texels(), b.texels());
    let sum: f64 = pixels
        .iter()
        .map(|&k| ((ta[k] - tb[k]).truncate().abs().element_sum() / 3.0) as f64)
        .sum();
    sum / pixels.len() as f64
}

/// (corrected, uncorrected) errors against ray tracing on the mirror's pixels.
fn errors(s: &RenderScene, at: Vec3, r: f32) -> (f64, f64) {
    let cube = |parallax| RenderOptions {
        mapping: Mapping::Cube,
        probe_size: 256,
        parallax,
        ..RenderOptions::default()
    };
    let traced = RenderOptions {
        mapping: Mapping::Raytrace,
        ..RenderOptions::default()
    };
    let truth = render(s, &traced, &|_| {}).unwrap().image;
    let fixed = render(s, &cube(true), &|_| {}).unwrap().image;
    let infinite = render(s, &cube(false), &|_| {}).unwrap().image;
    let pixels = mirror_pixels(&s.camera, at, r);
    assert!(pixels.len() > 2000, "{} mirror pixels", pixels.len());
    (
        mean_on(&fixed, &truth, &pixels),
        mean_on(&infinite, &truth, &pixels),
    )
}

fn check(room: Proxy, centre: Vec3, towards: Vec3, reach: f32) {
    let r = 0.45;
    let mut rows = Vec::new();
    for k in 0..8 {
        let at = centre + towards.normalize() * reach * k as f32 / 7.0;
        // the camera 1.6 in front of the sphere, towards the room's centre and a little above
        let back = (centre - at).normalize_or(Vec3::Z);
        let eye = at + (back + Vec3::Z).normalize() * 1.6 + Vec3::new(0.0, 0.25, 0.0);
        let s = scene(room, at, r, eye, centre);
        let (fixed, infinite) = errors(&s, at, r);
        eprintln!(
            "{room:?}: sphere {:.2} from the probe: corrected {fixed:.2e}, uncorrected {infinite:.2e}",
            (at - centre).length()
        );
        rows.push(((at - centre).length(), fixed, infinite));
    }
    for &(d, fixed, infinite) in &rows {
        assert!(fixed <= 2e-3, "corrected {fixed} at {d}");
        if d > 0.5 {
            assert!(
                infinite > 10.0 * fixed,
                "at {d}: {infinite} against {fixed}"
            );
        }
    }
    // the uncorrected error grows with the distance from the probe; the corrected does not
    let (near, far) = (rows[1], rows[7]);
    assert!(
        far.2 > 3.0 * near.2,
        "uncorrected {} near, {} far",
        near.2,
        far.2
    );
    let worst = rows.iter().map(|r| r.1).fold(0.0, f64::max);
    let best = rows.iter().map(|r| r.1).fold(1.0, f64::min);
    assert!(
        worst < 3.0 * best.max(2e-4),
        "corrected from {best} to {worst}"
    );
}

#[test]
fn a_box_probe_sees_what_rays_see_in_a_box_room() {
    let room = Proxy::Box {
        min: Vec3::new(-3.0, -1.0, -4.0),
        max: Vec3::new(3.0, 3.0, 4.0),
    };
    check(
        room,
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.5, 0.2, -0.8),
        2.6,
    );
}

#[test]
fn a_sphere_probe_sees_what_rays_see_in_a_round_room() {
    let room = Proxy::Sphere {
        centre: Vec3::new(0.0, 1.0, 0.0),
        radius: 4.0,
    };
    check(
        room,
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(-0.6, 0.3, -0.7),
        1.9,
    );
}

/// The colour of the centre pixel of a mirror sphere moved along x through a long room lit
/// by two probes whose influence boxes overlap over [-1, 1], read without parallax
/// correction (so the two disagree), the camera moving with the sphere.
fn sweep(blend_distance: f32) -> Vec<Vec3> {
    let room = Proxy::Box {
        min: Vec3::new(-6.0, -1.0, -3.0),
        max: Vec3::new(6.0, 3.0, 3.0),
    };
    let (min, max) = room.bounds();
    (0..=120)
        .map(|k| {
            let at = Vec3::new(-3.0 + 6.0 * k as f32 / 120.0, 1.0, 0.0);
            let eye = at + Vec3::new(0.0, 0.0, 2.0);
            let mut s = scene(room, at, 0.45, eye, Vec3::new(-3.0, 1.0, 0.0));
            s.camera.width = 9;
            s.camera.height = 9;
            let a = LocalProbe {
                name: "west".into(),
                position: Vec3::new(-3.0, 1.0, 0.0),
                proxy: room,
                influence: (min, Vec3::new(1.0, max.y, max.z)),
                blend_distance,
                file: None,
            };
            let b = LocalProbe {
                name: "east".into(),
                position: Vec3::new(3.0, 1.0, 0.0),
                influence: (Vec3::new(-1.0, min.y, min.z), max),
                ..a.clone()
            };
            s.probes = vec![a, b];
            let opts = RenderOptions {
                mapping: Mapping::Cube,
                probe_size: 32,
                // the global environment's cube (unused inside the room): small, to be quick
                cube_size: 8,
                parallax: false,
                ..RenderOptions::default()
            };
            render(&s, &opts, &|_| {})
                .unwrap()
                .image
                .get(4, 4)
                .truncate()
        })
        .collect()
}

#[test]
fn blended_probes_hand_over_without_a_jump() {
    let steps = |c: &[Vec3]| -> Vec<f32> {
        c.windows(2)
            .map(|w| (w[1] - w[0]).abs().max_element())
            .collect()
    };
    let smooth = steps(&sweep(1.0));
    let hard = steps(&sweep(0.0));
    let sorted = |v: &[f32]| {
        let mut v = v.to_vec();
        v.sort_by(f32::total_cmp);
        v
    };
    let (s, h) = (sorted(&smooth), sorted(&hard));
    let p90 = |v: &[f32]| v[v.len() * 9 / 10];
    eprintln!(
        "largest step of 120: blended {:.3e} (90th percentile {:.3e}); a hard border {:.3e}",
        s[s.len() - 1],
        p90(&s),
        h[h.len() - 1]
    );
    // the hard border jumps where one probe ends; the blend spreads it over 2 units
    assert!(
        h[h.len() - 1] > 10.0 * p90(&h),
        "the control shows no jump: {h:?}"
    );
    assert!(
        s[s.len() - 1] < 3.0 * p90(&s).max(1e-4),
        "blended steps: {s:?}"
    );
    assert!(s[s.len() - 1] < h[h.len() - 1] / 4.0);
}

/// A rough metal sphere (GGX, perceptual roughness 0.3) at three places off the centre of the
/// box room: the split sum from the probe's own baked lighting, its chain read in the
/// parallax-corrected direction, against a Monte Carlo path traced through the room; and the
/// same lighting read in the reflection's own direction.
#[test]
fn a_rough_sphere_is_lit_by_the_probe_where_the_walls_are() {
    let room = Proxy::Box {
        min: Vec3::new(-3.0, -1.0, -4.0),
        max: Vec3::new(3.0, 3.0, 4.0),
    };
    let centre = Vec3::new(0.0, 1.0, 0.0);
    let rough = Material {
        blend: Blend::Pbr,
        metallic: 1.0,
        roughness: 0.3,
        ..Material::default()
    };
    let r = 0.45;
    for towards in [
        Vec3::new(0.5, 0.2, -0.8),
        Vec3::new(-0.9, -0.3, 0.3),
        Vec3::new(0.2, 0.6, 0.9),
    ] {
        let at = centre + towards.normalize() * 2.2;
        let back = (centre - at).normalize();
        let eye = at + (back + Vec3::Z).normalize() * 1.6 + Vec3::new(0.0, 0.25, 0.0);
        let mut s = scene_with(room, (at, r, rough.clone()), eye, centre);
        (s.camera.width, s.camera.height) = (48, 48);
        let truth = RenderOptions {
            mapping: Mapping::Raytrace,
            spp: 400,
            ..RenderOptions::default()
        };
        let cube = |parallax| RenderOptions {
            mapping: Mapping::Cube,
            probe_size: 128,
            parallax,
            ..RenderOptions::default()
        };
        let truth = render(&s, &truth, &|_| {}).unwrap().image;
        let fixed = render(&s, &cube(true), &|_| {}).unwrap().image;
        let infinite = render(&s, &cube(false), &|_| {}).unwrap().image;
        let pixels = mirror_pixels(&s.camera, at, r);
        assert!(pixels.len() > 500, "{} sphere pixels", pixels.len());
        let (e_fixed, e_infinite) = (
            mean_on(&fixed, &truth, &pixels),
            mean_on(&infinite, &truth, &pixels),
        );
        eprintln!(
            "rough sphere {:.2} from the probe: corrected {e_fixed:.2e}, uncorrected {e_infinite:.2e}",
            (at - centre).length()
        );
        assert!(e_infinite > 3.0 * e_fixed, "{e_infinite} against {e_fixed}");
    }
}
