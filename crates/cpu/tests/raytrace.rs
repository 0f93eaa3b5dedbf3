//! Ray tracing and probes: where environment mapping goes wrong, and probes that fix part of it.

use glam::{DVec3, Mat4, Vec3, Vec4};
use mirrorball_core::{
    reflect::reflect, resample, EnvMap, Environment, Image, Orientation, Procedural, Projection,
    ResampleOptions, TexCoord,
};
use mirrorball_cpu::{Background, ProbeSpec, RenderOptions};
use mirrorball_scene::{primitives, Camera, Mapping, Material, RenderScene};
use mirrorball_testkit::{posed, scene_of};

/// The probe of `scene`'s objects in `env`.
fn probe(
    scene: &RenderScene,
    env: &Environment,
    spec: &ProbeSpec,
    progress: &(dyn Fn(u64) + Sync),
) -> EnvMap {
    mirrorball_cpu::probe(&posed(scene, &scene.camera, env), spec, progress).unwrap()
}

fn spec(at: Vec3, projection: Projection, size: u32, spp: u32) -> ProbeSpec {
    ProbeSpec {
        at,
        projection,
        size,
        spp,
        max_depth: 8,
        max_texels: mirrorball_core::DEFAULT_MAX_TEXELS,
    }
}

fn env() -> Environment {
    let map = Procedural::Smooth.render(Projection::LatLong, 512, 1, &Orientation::default());
    Environment::new(map, Orientation::default())
}

// A small mirror and a large matte sphere six units away, so that what the mirror sees of B
// from its centre is close to what it sees from its surface (little parallax).
const A: Vec3 = Vec3::new(-3.0, 0.0, 0.0);
const RA: f32 = 0.5;
const B: Vec3 = Vec3::new(3.0, 0.0, 0.0);
const RB: f32 = 2.0;

/// A mirror sphere at A and a matte red sphere at B.
fn two_spheres() -> RenderScene {
    let at = |c: Vec3, r: f32| {
        primitives::sphere(128)
            .transformed(&(Mat4::from_translation(c) * Mat4::from_scale(Vec3::splat(r))))
    };
    let red = Material {
        base_color: Vec4::new(1.0, 0.0, 0.0, 1.0),
        mirror: false,
        ..Material::default()
    };
    scene_of(vec![
        ("sphere 0".into(), at(A, RA), Material::default()),
        ("sphere 1".into(), at(B, RB), red),
    ])
}

fn camera() -> Camera {
    Camera {
        eye: Vec3::new(-1.8, 0.3, 2.0),
        target: A,
        up: Vec3::Y,
        fov_y_deg: 25.0,
        width: 200,
        height: 150,
    }
}

fn ray_sphere(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.dot(oc) - r * r);
    if disc <= 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 1e-9).then_some(t)
}

/// For each pixel whose centre ray hits sphere A well inside its silhouette (and not sphere B
/// first): whether its reflected ray hits sphere B, and how close it comes to B's silhouette
/// (|distance of the ray from B's centre - B's radius|).
fn analytic_mask(cam: &Camera) -> Vec<(usize, bool, f64)> {
    let rays = cam.primary_rays();
    let (a, b) = (A.as_dvec3(), B.as_dvec3());
    let mut out = Vec::new();
    for j in 0..cam.height {
        for i in 0..cam.width {
            let r = rays.ray(i as f32 + 0.5, j as f32 + 0.5);
            let (o, d) = (r.origin.as_dvec3(), r.dir.as_dvec3());
            let Some(t) = ray_sphere(o, d, a, RA as f64) else {
                continue;
            };
            if ray_sphere(o, d, b, RB as f64).is_some_and(|tb| tb < t) {
                continue;
            }
            let p = o + d * t;
            let n = (p - a).normalize();
            if -d.dot(n) < 0.25 {
                continue; // near A's silhouette the tessellation decides
            }
            let refl = reflect(d.as_vec3(), n.as_vec3()).as_dvec3();
            let oc = p - b;
            let closest = (oc - refl * oc.dot(refl)).length();
            let ahead = oc.dot(refl) < 0.0;
            let rb = RB as f64;
            out.push((
                (j * cam.width + i) as usize,
                ahead && closest < rb,
                (closest - rb).abs(),
            ));
        }
    }
    out
}

fn render_with(geo: &RenderScene, e: &Environment, mapping: Mapping, probes: bool) -> Image {
    let opts = RenderOptions {
        mapping,
        probe_at_centre: probes,
        background: Background::Color(Vec3::ZERO),
        cube_size: 128,
        ..RenderOptions::default()
    };
    mirrorball_cpu::render(&posed(geo, &camera(), e), &opts, &|_| {})
        .unwrap()
        .image
}

fn err(a: &Image, b: &Image, k: usize) -> f32 {
    (a.texels()[k] - b.texels()[k])
        .truncate()
        .abs()
        .max_element()
}

#[test]
fn raytrace_differs_from_cube_exactly_where_the_spheres_see_each_other() {
    let (geo, e) = (two_spheres(), env());
    let traced = render_with(&geo, &e, Mapping::Raytrace, false);
    let cube = render_with(&geo, &e, Mapping::Cube, false);
    let mask = analytic_mask(&camera());
    let (mut inside, mut outside, mut wrong_in, mut wrong_out) = (0, 0, 0, 0);
    for &(k, sees_b, edge) in &mask {
        if edge < 0.02 {
            continue; // within a tessellation's width of B's silhouette
        }
        let differs = err(&traced, &cube, k) > 0.05;
        if sees_b {
            inside += 1;
            wrong_in += (!differs) as u32;
        } else {
            outside += 1;
            wrong_out += differs as u32;
        }
    }
    println!(
        "mask: {inside} pixels see B, {outside} do not; mismatches {wrong_in} and {wrong_out}"
    );
    assert!(inside > 300, "the view should show B in A: {inside}");
    assert_eq!(wrong_in, 0, "pixels that see B but render alike");
    assert_eq!(wrong_out, 0, "pixels that do not see B but differ");
}

#[test]
fn a_probe_from_the_centre_brings_back_the_other_sphere() {
    let (geo, e) = (two_spheres(), env());
    let traced = render_with(&geo, &e, Mapping::Raytrace, false);
    let cube = render_with(&geo, &e, Mapping::Cube, false);
    let probed = render_with(&geo, &e, Mapping::Cube, true);
    let mask = analytic_mask(&camera());
    let mean = |img: &Image| {
        mask.iter()
            .map(|&(k, _, _)| err(&traced, img, k) as f64)
            .sum::<f64>()
            / mask.len() as f64
    };
    let (e_cube, e_probe) = (mean(&cube), mean(&probed));
    println!("mean error on sphere A against ray tracing: cube {e_cube:.5}, probe {e_probe:.5}");
    assert!(
        e_probe < 0.5 * e_cube,
        "the probe should at least halve the error: {e_cube} -> {e_probe}"
    );
}

#[test]
fn probe_of_an_empty_scene_is_the_converted_environment() {
    let e = env();
    let geo = scene_of(Vec::new());
    for (to, size) in [
        (Projection::Cube, 128),
        (Projection::Sphere, 512),
        (Projection::LatLong, 512),
    ] {
        let p = probe(&geo, &e, &spec(Vec3::ZERO, to, size, 1), &|_| {});
        let c = resample(e.map(), to, size, &ResampleOptions::default(), &|_| {});
        let worst = p
            .base()
            .texels()
            .iter()
            .zip(c.base().texels())
            .map(|(a, b)| (*a - *b).truncate().abs().max_element())
            .fold(0.0f32, f32::max);
        println!("{to} {size}: probe vs conversion, worst {worst:e}");
        assert!(worst < 1e-4, "{to}: probe and conversion differ by {worst}");
    }
}

#[test]
fn probe_inside_a_box_sees_the_walls() {
    // six matte walls of a box [-5, 5]^3, each its own colour
    let colours = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
    ];
    // the plane primitive is [-1, 1]^2 in XZ at y = 0; place one on each side (+X -X +Y -Y +Z -Z)
    let s = Mat4::from_scale(Vec3::splat(5.0));
    let place = [
        Mat4::from_translation(Vec3::X * 5.0)
            * Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2)
            * s,
        Mat4::from_translation(Vec3::NEG_X * 5.0)
            * Mat4::from_rotation_z(-std::f32::consts::FRAC_PI_2)
            * s,
        Mat4::from_translation(Vec3::Y * 5.0) * s,
        Mat4::from_translation(Vec3::NEG_Y * 5.0) * s,
        Mat4::from_translation(Vec3::Z * 5.0)
            * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2)
            * s,
        Mat4::from_translation(Vec3::NEG_Z * 5.0)
            * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2)
            * s,
    ];
    let objects = place
        .iter()
        .zip(colours)
        .enumerate()
        .map(|(k, (m, c))| {
            let material = Material {
                base_color: c.extend(1.0),
                mirror: false,
                ..Material::default()
            };
            (
                format!("wall {k}"),
                primitives::plane().transformed(m),
                material,
            )
        })
        .collect();
    let geo = scene_of(objects);
    let at = Vec3::new(1.0, 2.0, -0.5);
    let n = 32;
    let p = probe(&geo, &env(), &spec(at, Projection::Cube, n, 1), &|_| {});
    let mut wrong = 0;
    for face in 0..6u8 {
        for j in 0..n {
            for i in 0..n {
                let d = Projection::Cube
                    .coord_to_dir(TexCoord {
                        face,
                        u: (i as f64 + 0.5) / n as f64,
                        v: (j as f64 + 0.5) / n as f64,
                    })
                    .unwrap();
                // the wall hit first: the smallest positive t over the six planes
                let o = at.as_dvec3();
                let mut best = (f64::INFINITY, 0usize);
                for (k, (axis, side)) in [
                    (0, 1.0),
                    (0, -1.0),
                    (1, 1.0),
                    (1, -1.0),
                    (2, 1.0),
                    (2, -1.0),
                ]
                .into_iter()
                .enumerate()
                {
                    if d[axis] * side > 0.0 {
                        let t = (5.0 * side - o[axis]) / d[axis];
                        if t < best.0 {
                            best = (t, k);
                        }
                    }
                }
                let got = p.texel(0, face, i, j).truncate();
                if (got - colours[best.1]).abs().max_element() > 1e-4 {
                    wrong += 1;
                }
            }
        }
    }
    assert_eq!(wrong, 0, "{wrong} probe texels show the wrong wall");
}

#[test]
fn disc_probes_leave_the_outside_empty() {
    let geo = scene_of(Vec::new());
    let p = probe(
        &geo,
        &env(),
        &spec(Vec3::ZERO, Projection::Angular, 16, 4),
        &|_| {},
    );
    assert_eq!(p.base().get(0, 0), Vec4::ZERO);
    assert_eq!(p.base().get(8, 8).w, 1.0);
    let _ = EnvMap::new(Projection::Angular, Image::new(2, 2, Vec4::ZERO)).unwrap();
}
