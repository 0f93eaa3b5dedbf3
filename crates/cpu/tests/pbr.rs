//! The material model (`Blend::Pbr`) on every path: the split sum from the baked chain
//! (`cube`), the same split sum from the source (`direct`) and Monte Carlo (`raytrace`),
//! against each other, against the white furnace, and the tracer's convergence.

use glam::{DVec3, Vec3, Vec4};
use mirrorball_core::ibl::dfg_texel;
use mirrorball_core::{EnvMap, Environment, Image, Orientation, Projection};
use mirrorball_cpu::{Background, RenderOptions};
use mirrorball_scene::{primitives::sphere, Blend, Camera, Mapping, Material, RenderScene};
use mirrorball_testkit::{analytic, point_map, posed, scene_of, unit_sphere_pixels};

fn camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 0.6, 3.4),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 38.0,
        width: 64,
        height: 64,
    }
}

fn material(metallic: f32, roughness: f32) -> Material {
    Material {
        blend: Blend::Pbr,
        metallic,
        roughness,
        ..Material::default()
    }
}

fn ball(m: Material, env: &Environment) -> RenderScene {
    let s = scene_of(vec![("ball".into(), sphere(96), m)]);
    posed(&s, &camera(), env)
}

fn uniform(v: f32) -> Environment {
    let map = EnvMap::new(Projection::LatLong, Image::new(64, 32, Vec4::splat(v))).unwrap();
    Environment::new(map, Orientation::default())
}

/// The smooth closed-form environment at 512 x 256.
fn smooth() -> Environment {
    let map = point_map(Projection::LatLong, 256, |d| {
        analytic(d.as_vec3()).extend(1.0)
    });
    Environment::new(map, Orientation::default())
}

/// The smooth one with a sun of 10^4 times its radiance, 1.5 degrees in radius (about four
/// texels across), up and to the left of the camera's view.
fn sunny() -> Environment {
    let sun = DVec3::new(-0.5, 0.7, 0.5).normalize();
    let map = point_map(Projection::LatLong, 256, |d| {
        let base = analytic(d.as_vec3());
        let inside = d.dot(sun) > 1.5f64.to_radians().cos();
        (if inside { base * 1e4 } else { base }).extend(1.0)
    });
    Environment::new(map, Orientation::default())
}

fn opts(mapping: Mapping, spp: u32) -> RenderOptions {
    RenderOptions {
        mapping,
        spp,
        background: Background::Color(Vec3::ZERO),
        max_depth: 4,
        ..RenderOptions::default()
    }
}

fn render(scene: &RenderScene, o: &RenderOptions) -> Image {
    mirrorball_cpu::render(scene, o, &|_| {}).unwrap().image
}

/// Pixels whose centre ray meets the unit sphere with `n . v` at least `margin`, and that
/// `n . v`.
fn ball_pixels(margin: f64) -> Vec<(usize, f64)> {
    unit_sphere_pixels(&camera())
        .into_iter()
        .map(|(k, d, n)| (k, -d.dot(n)))
        .filter(|&(_, nv)| nv >= margin)
        .collect()
}

/// Mean absolute difference over `pixels` (all channels) over the mean of `reference`.
fn relative_mean(a: &Image, reference: &Image, pixels: &[(usize, f64)]) -> f64 {
    let (mut diff, mut sum) = (0.0f64, 0.0f64);
    for (k, _) in pixels {
        let (x, y) = (a.texels()[*k].truncate(), reference.texels()[*k].truncate());
        diff += (x - y).abs().element_sum() as f64;
        sum += y.element_sum() as f64;
    }
    diff / sum
}

/// The root mean square difference over `pixels`, relative to the mean of `b`.
fn relative_rms(a: &Image, b: &Image, pixels: &[(usize, f64)]) -> f64 {
    let (mut sq, mut sum) = (0.0f64, 0.0f64);
    for (k, _) in pixels {
        let (x, y) = (a.texels()[*k].truncate(), b.texels()[*k].truncate());
        sq += (x - y).length_squared() as f64 / 3.0;
        sum += y.element_sum() as f64 / 3.0;
    }
    let n = pixels.len() as f64;
    (sq / n).sqrt() / (sum / n)
}

/// A one-pixel camera with a field of view of 0.01 degrees aimed at the point `n` of the unit
/// sphere from 3 units along `v`: every path of the pixel starts from that point.
fn point_camera(n: Vec3, v: Vec3) -> Camera {
    let side = n.cross(v).try_normalize().unwrap_or(Vec3::X);
    Camera {
        eye: n + v * 3.0,
        target: n,
        up: side,
        fov_y_deg: 0.01,
        width: 1,
        height: 1,
    }
}

/// The unit vector at `n . v = nv` from `n`, turned about `axis`.
fn view_at(n: Vec3, nv: f32, axis: Vec3) -> Vec3 {
    let t = axis.cross(n).normalize();
    (n * nv + t * (1.0 - nv * nv).max(0.0).sqrt()).normalize()
}

#[test]
fn white_furnace_reflects_the_directional_albedo_on_every_path() {
    let env = uniform(1.0);
    let pixels = ball_pixels(0.1);
    for roughness in [0.1f32, 0.5, 1.0] {
        let metal = ball(material(1.0, roughness), &env);
        let plastic = ball(material(0.0, roughness), &env);
        for multiscatter in [false, true] {
            let want = |nv: f64| {
                let (a, b) = dfg_texel(nv, roughness as f64);
                if multiscatter {
                    1.0
                } else {
                    a + b
                }
            };
            // the split sums at every pixel of the ball (each sampled at its centre)
            for mapping in [Mapping::Cube, Mapping::Direct] {
                let o = RenderOptions {
                    multiscatter,
                    ..opts(mapping, 1)
                };
                let img = render(&metal, &o);
                let worst = pixels
                    .iter()
                    .map(|&(k, nv)| (img.texels()[k].x as f64 - want(nv)).abs())
                    .fold(0.0, f64::max);
                assert!(
                    worst <= 0.01,
                    "{mapping} roughness {roughness}: off by {worst}"
                );
                let img = render(&plastic, &o);
                let most = pixels
                    .iter()
                    .map(|&(k, _)| img.texels()[k].truncate().max_element())
                    .fold(0.0f32, f32::max);
                // the irradiance cube holds the cosine integral within 0.1 %
                assert!(most <= 1.001, "{mapping} roughness {roughness}: {most}");
            }
            // Monte Carlo at points of n . v from 0.1 to 1, 2^18 paths each (a weight's spread
            // is up to 1.2 times the albedo at roughness 1: 0.23 % for the mean), seeded apart
            let n = Vec3::new(0.2, 0.4, 0.9).normalize();
            for (seed, nv) in [0.1f32, 0.5, 1.0].into_iter().enumerate() {
                let o = RenderOptions {
                    multiscatter,
                    seed: seed as u64,
                    ..opts(Mapping::Raytrace, 1 << 18)
                };
                let cam = point_camera(n, view_at(n, nv, Vec3::Y));
                let got = render(&posed(&metal, &cam, &env), &o).texels()[0].x as f64;
                let e = (got - want(nv as f64)).abs();
                eprintln!(
                    "raytrace roughness {roughness} ms {multiscatter} n.v {nv}: {got} want {}",
                    want(nv as f64)
                );
                assert!(
                    e <= 0.01,
                    "raytrace roughness {roughness} n.v {nv}: off by {e}"
                );
                let got = render(&posed(&plastic, &cam, &env), &o).texels()[0];
                assert!(
                    got.max_element() <= 1.01,
                    "raytrace dielectric {roughness}: {got}"
                );
            }
        }
    }
}

#[test]
fn split_sum_from_the_baked_chain_matches_it_from_the_source() {
    let pixels = ball_pixels(0.0);
    for (name, env) in [("smooth", smooth()), ("sun", sunny())] {
        for roughness in [0.1f32, 0.3, 0.6, 1.0] {
            // one scene, so one baked lighting, for both materials
            let mut scene = ball(material(1.0, roughness), &env);
            for metallic in [1.0, 0.0] {
                scene.set_material(0, material(metallic, roughness));
                let cube = render(&scene, &opts(Mapping::Cube, 1));
                let direct = render(&scene, &opts(Mapping::Direct, 1));
                let e = relative_mean(&cube, &direct, &pixels);
                eprintln!("{name} roughness {roughness} metallic {metallic}: baking error {e:.5}");
                assert!(e <= 0.005, "{name} roughness {roughness}: {e}");
            }
        }
    }
}

#[test]
fn monte_carlo_converges_as_one_over_root_spp() {
    let scene = ball(material(1.0, 0.5), &sunny());
    let pixels = ball_pixels(0.2);
    let run = |spp, seed| {
        let o = RenderOptions {
            seed,
            ..opts(Mapping::Raytrace, spp)
        };
        render(&scene, &o)
    };
    // the spread of two independent runs measures the error of one
    let error = |spp| relative_rms(&run(spp, 1), &run(spp, 2), &pixels);
    let (e16, e64) = (error(16), error(64));
    let ratio = e16 / e64;
    assert!(
        (1.6..=2.4).contains(&ratio),
        "16 spp {e16}, 64 spp {e64}: ratio {ratio}"
    );
}

#[test]
fn monte_carlo_at_roughness_zero_is_the_mirror_tracer() {
    let env = smooth();
    let mirror = ball(Material::default(), &env);
    let metal = ball(material(1.0, 0.0), &env);
    let o = opts(Mapping::Raytrace, 4);
    let (a, b) = (render(&metal, &o), render(&mirror, &o));
    // F0 = mix(0.04, 1, 1) is 1 to a rounding
    let worst = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(x, y)| ((*x - *y).abs() / y.max(Vec4::splat(1e-3))).max_element())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn monte_carlo_and_split_sum_differ_by_the_split_sum_alone() {
    // a convex object: the two differ only by the split-sum approximation; printed per
    // roughness, and at roughness 0 nothing but the sampling of the pixel is left
    let env = smooth();
    let pixels = ball_pixels(0.3);
    let mut errors = Vec::new();
    for roughness in [0.0f32, 0.1, 0.3, 0.6, 1.0] {
        let scene = ball(material(1.0, roughness), &env);
        // the same pixel samples on both paths at roughness 0, where the split sum is exact
        let spp = if roughness == 0.0 { 256 } else { 1 };
        let direct = render(&scene, &opts(Mapping::Direct, spp));
        let traced = render(&scene, &opts(Mapping::Raytrace, 256));
        let e = relative_mean(&traced, &direct, &pixels);
        eprintln!("roughness {roughness}: split sum against Monte Carlo {e:.5}");
        errors.push(e);
    }
    assert!(errors[0] < 1e-5, "{errors:?}");
}

/// The exact integral of the material model over every texel of `env` (a lat-long map) for
/// normal `n` and view direction `v`: `sum of L f (n . l) omega`.
fn brute_force(env: &Environment, p: &mirrorball_core::ibl::brdf::Pbr, n: Vec3, v: Vec3) -> Vec3 {
    use mirrorball_core::ibl::brdf::{ggx_d, schlick, smith_g2};
    let map = env.map();
    let (w, h) = map.face_size(0);
    let a2 = p.alpha() * p.alpha();
    let nv = n.dot(v);
    let diffuse = p.diffuse() * p.albedos(nv, false).diffuse_weight / std::f32::consts::PI;
    let mut sum = DVec3::ZERO;
    for j in 0..h {
        for i in 0..w {
            let c = mirrorball_core::TexCoord::centre(0, i, j, w, h);
            let l = Projection::LatLong.coord_to_dir(c).unwrap().as_vec3();
            let nl = n.dot(l);
            if nl <= 0.0 {
                continue;
            }
            let omega = Projection::LatLong.texel_solid_angle(0, i, j, w, h);
            let hv = (v + l).normalize();
            let spec = schlick(p.f0(), v.dot(hv)) * ggx_d(n.dot(hv), a2) * smith_g2(nl, nv, a2)
                / (4.0 * nl * nv);
            let radiance = map.texel(0, 0, i, j).truncate();
            sum += ((spec + diffuse) * radiance * nl).as_dvec3() * omega;
        }
    }
    sum.as_vec3()
}

#[test]
fn monte_carlo_equals_the_brute_force_integral_of_the_brdf() {
    // one pixel, a tiny field of view, aimed at a point where n . v = 0.5: every path starts
    // from the same point, so the pixel is the BRDF's integral against the environment
    let env = smooth();
    let n = Vec3::new(0.3, 0.5, 0.8).normalize();
    let v = view_at(n, 0.5, Vec3::X);
    let cam = point_camera(n, v);
    for (metallic, roughness, base) in [
        (1.0, 0.5, Vec3::new(0.9, 0.6, 0.3)),
        (0.0, 0.3, Vec3::new(0.2, 0.5, 0.8)),
        (0.5, 0.8, Vec3::ONE),
    ] {
        let m = Material {
            base_color: base.extend(1.0),
            ..material(metallic, roughness)
        };
        let scene = posed(
            &scene_of(vec![("ball".into(), sphere(256), m.clone())]),
            &cam,
            &env,
        );
        let got = render(&scene, &opts(Mapping::Raytrace, 1 << 16)).texels()[0].truncate();
        let want = brute_force(&env, &m.pbr_at(glam::Vec2::ZERO), n, v);
        let e = ((got - want).abs() / want).max_element();
        assert!(
            e < 0.01,
            "metallic {metallic} roughness {roughness}: {got} against {want}"
        );
    }
}

#[test]
fn a_scene_given_another_environment_bakes_its_own_lighting() {
    let a = ball(material(1.0, 0.5), &uniform(1.0));
    let o = opts(Mapping::Cube, 1);
    let first = render(&a, &o);
    let b = posed(&a, &camera(), &uniform(2.0));
    let second = render(&b, &o);
    let k = ball_pixels(0.5)[0].0;
    let ratio = second.texels()[k].x / first.texels()[k].x;
    assert!((ratio - 2.0).abs() < 1e-3, "{ratio}");
}
