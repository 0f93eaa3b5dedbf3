use super::*;
use crate::Procedural;
use glam::DVec3;
use mirrorball_testkit::Rng;

/// A map holding `f` at the centre of every texel.
fn point_map(p: Projection, size: u32, f: impl Fn(DVec3) -> Vec4 + Sync) -> EnvMap {
    EnvMap::from_fn(p, size, &|_| {}, |face, i, j, w, h| {
        let c = TexCoord::centre(face, i, j, w, h);
        p.coord_to_dir(c).map(&f).unwrap_or(Vec4::ZERO)
    })
}

/// Every texel of `map` as (direction, solid angle, radiance).
fn texels(map: &EnvMap) -> Vec<(DVec3, f64, DVec3)> {
    let p = map.projection();
    let faces = if p == Projection::Cube { 6 } else { 1 };
    let (w, h) = map.face_size(0);
    let mut v = Vec::new();
    for face in 0..faces as u8 {
        for j in 0..h {
            for i in 0..w {
                let omega = p.texel_solid_angle(face, i, j, w, h);
                if let Some(d) = p.coord_to_dir(TexCoord::centre(face, i, j, w, h)) {
                    let t = map.texel(0, face, i, j);
                    let l = DVec3::new(t.x as f64, t.y as f64, t.z as f64);
                    v.push((d, omega, l));
                }
            }
        }
    }
    v
}

/// The brute-force reference: `sum L K omega / sum K omega` over every source texel.
fn reference(src: &[(DVec3, f64, DVec3)], r: DVec3, k: &impl Zonal, normalise: bool) -> DVec3 {
    let (mut s, mut w) = (DVec3::ZERO, 0.0);
    for &(d, omega, l) in src {
        let f = k.eval(r.dot(d)).0 * omega;
        s += l * f;
        w += f;
    }
    if normalise {
        s / w
    } else {
        s
    }
}

fn lum(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Directions to check: random ones, every cube edge and corner, and the `bright` brightest
/// source texels' directions (with small offsets).
fn probe_dirs(src: &[(DVec3, f64, DVec3)], random: usize, bright: usize) -> Vec<DVec3> {
    let mut rng = Rng::new(7);
    let mut dirs: Vec<DVec3> = (0..random).map(|_| rng.dir()).collect();
    for a in [-1.0, 1.0] {
        for b in [-1.0, 1.0] {
            dirs.push(DVec3::new(a, b, 0.0).normalize());
            dirs.push(DVec3::new(a, 0.0, b).normalize());
            dirs.push(DVec3::new(0.0, a, b).normalize());
            for c in [-1.0, 1.0] {
                dirs.push(DVec3::new(a, b, c).normalize());
            }
        }
    }
    let mut order: Vec<usize> = (0..src.len()).collect();
    order.sort_by(|&a, &b| lum(src[b].2).total_cmp(&lum(src[a].2)));
    for &k in order.iter().take(bright) {
        let o = DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()) - 0.5;
        dirs.push((src[k].0 + 0.02 * o).normalize());
    }
    dirs
}

/// Relative luminance errors and the worst channel error of the tree against the reference.
struct Errors {
    mean: f64,
    p99: f64,
    max: f64,
    channel: f64,
    bias: f64,
}

fn errors(tree: &Tree, src: &[(DVec3, f64, DVec3)], dirs: &[DVec3], k: &impl Zonal) -> Errors {
    let mut rel: Vec<f64> = Vec::new();
    let (mut channel, mut bias) = (0.0f64, 0.0);
    for &r in dirs {
        let want = reference(src, r, k, true);
        let (s, w) = tree.integrate(r.as_vec3(), k);
        let got = s / w;
        let e = (lum(got) - lum(want)) / lum(want);
        bias += e;
        rel.push(e.abs());
        for c in 0..3 {
            // a channel's error relative to the luminance (a channel near 0 has no scale)
            channel = channel.max((got[c] - want[c]).abs() / want[c].max(lum(want)));
        }
    }
    rel.sort_by(f64::total_cmp);
    let n = rel.len();
    Errors {
        mean: rel.iter().sum::<f64>() / n as f64,
        p99: rel[(n * 99 / 100).min(n - 1)],
        max: rel[n - 1],
        channel,
        bias: bias / n as f64,
    }
}

/// The built-in sky (sun, landmarks, ground) as a 512 x 256 lat-long map.
fn sky() -> EnvMap {
    Procedural::Sky.render(Projection::LatLong, 256, 1, &crate::Orientation::default())
}

#[test]
fn ggx_lobes_match_the_brute_force_integral_over_every_source_texel() {
    let map = sky();
    let src = texels(&map);
    let tree = Tree::new(&map, TREE_MAX_NODES);
    let dirs = probe_dirs(&src, 300, 60);
    // the filament schedule's alphas at 5 levels, and the linear schedule's at 9
    let mut alphas = vec![0.018, 0.086, 0.25, 1.0];
    alphas.extend((1..9).map(|k| Schedule::Linear.alpha(k, 9)));
    for alpha in alphas {
        let e = errors(&tree, &src, &dirs, &Ggx::new(alpha));
        println!(
            "alpha {alpha:.4}: mean {:.4} % p99 {:.4} % max {:.4} % channel {:.4} % bias {:+.4} %",
            100.0 * e.mean,
            100.0 * e.p99,
            100.0 * e.max,
            100.0 * e.channel,
            100.0 * e.bias
        );
        assert!(e.mean <= 0.0025, "alpha {alpha}: mean {}", e.mean);
        assert!(e.p99 <= 0.01, "alpha {alpha}: p99 {}", e.p99);
        assert!(e.max <= 0.015, "alpha {alpha}: max {}", e.max);
        assert!(e.channel <= 0.02, "alpha {alpha}: channel {}", e.channel);
        assert!(e.bias.abs() <= 0.001, "alpha {alpha}: bias {}", e.bias);
    }
}

#[test]
fn a_sun_ten_thousand_times_the_sky_is_integrated_without_fireflies() {
    let sun = DVec3::new(0.3, 0.6, -0.74).normalize();
    let texel = std::f64::consts::PI / 256.0;
    let map = point_map(Projection::LatLong, 256, |d| {
        let sky = 0.5 + 0.3 * d.y.max(0.0);
        let v = if d.angle_between(sun) < 1.6 * texel {
            sky * 1e4
        } else {
            sky
        };
        Vec4::new(v as f32, (0.9 * v) as f32, (0.8 * v) as f32, 1.0)
    });
    let src = texels(&map);
    let dirs = probe_dirs(&src, 300, 60);
    // one node a texel, and nodes of 2 x 2 texels for the lobes ten of them wide (a source
    // of 8192 rows gets nodes of 4 x 4 texels a tenth of the sharpest lobe's width)
    let cases: [(u64, &[f64]); 2] = [
        (TREE_MAX_NODES, &[0.018, 0.086, 0.25, 1.0]),
        (1 << 15, &[0.25, 1.0]),
    ];
    for (nodes, alphas) in cases {
        let tree = Tree::new(&map, nodes);
        for &alpha in alphas {
            let e = errors(&tree, &src, &dirs, &Ggx::new(alpha));
            println!(
                "sun, {nodes} nodes, alpha {alpha}: max {:.4} %",
                100.0 * e.max
            );
            assert!(e.max <= 0.02, "{nodes} nodes, alpha {alpha}: max {}", e.max);
        }
    }
}

/// Sum of radiance times solid angle over a cube level.
fn energy(img: &Image, n: u32) -> DVec3 {
    let mut e = DVec3::ZERO;
    for face in 0..6u8 {
        for j in 0..n {
            for i in 0..n {
                let t = img.get(i, face as u32 * n + j);
                let omega = Projection::Cube.texel_solid_angle(face, i, j, n, n);
                e += DVec3::new(t.x as f64, t.y as f64, t.z as f64) * omega;
            }
        }
    }
    e
}

#[test]
fn every_level_keeps_the_energy_and_a_constant_map_stays_constant() {
    let map = sky();
    let input = texels(&map)
        .iter()
        .fold(DVec3::ZERO, |e, &(_, omega, l)| e + l * omega);
    let opts = PrefilterOptions {
        size: 32,
        levels: 6,
        schedule: Schedule::Linear,
        ..Default::default()
    };
    let out = prefilter(&map, &opts, &|_| {}).unwrap();
    assert_eq!(out.map.levels().len(), 6);
    for (k, img) in out.map.levels().iter().enumerate() {
        let e = energy(img, 32 >> k);
        for c in 0..3 {
            let ratio = e[c] / input[c];
            assert!(
                (ratio - 1.0).abs() <= 0.001,
                "level {k} channel {c}: {ratio}"
            );
        }
    }
    let grey = point_map(Projection::LatLong, 64, |_| Vec4::new(0.25, 0.5, 2.0, 1.0));
    let flat = prefilter(&grey, &opts, &|_| {}).unwrap();
    for img in &flat.map.levels()[1..] {
        for t in img.texels() {
            let d = (t.truncate() - glam::Vec3::new(0.25, 0.5, 2.0))
                .abs()
                .max_element();
            assert!(d < 1e-5, "{t}");
        }
    }
}

#[test]
fn the_filament_schedule_is_cmgens() {
    let want = [0.0, 0.00759, 0.0337, 0.0858, 0.179, 0.35, 1.0];
    for (k, w) in want.iter().enumerate() {
        let a = Schedule::Filament.alpha(k as u32, 7);
        assert!((a - w).abs() < 5e-4, "level {k}: {a}");
    }
    assert_eq!(Schedule::Linear.alpha(2, 5), 0.25);
    assert_eq!(full_chain(256), 9);
    assert_eq!(prefilter_rows(4, 3), 6 * (4 + 2 + 1));
}

/// For every texel on a cube edge of `level`: the change across the edge to the texel on the
/// other face, per radian, against the largest change per radian to the texels next to either
/// of the two inside their faces (the interior gradient there). Returns the largest ratio.
fn worst_seam_ratio(map: &EnvMap, level: usize) -> f64 {
    let (n, _) = map.face_size(level);
    let img = &map.levels()[level];
    let at = |face: u8, i: u32, j: u32| img.get(i, face as u32 * n + j).truncate().as_dvec3();
    let dir = |face: u8, i: u32, j: u32| {
        Projection::Cube
            .coord_to_dir(TexCoord::centre(face, i, j, n, n))
            .unwrap()
    };
    // the change per radian from texel a to its neighbours within the face
    let inner = |face: u8, i: u32, j: u32| {
        let mut g = 0.0f64;
        for (di, dj) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
            let (ci, cj) = (i as i64 + di, j as i64 + dj);
            if ci < 0 || cj < 0 || ci >= n as i64 || cj >= n as i64 {
                continue;
            }
            let (ci, cj) = (ci as u32, cj as u32);
            let step = (at(face, i, j) - at(face, ci, cj)).abs().max_element();
            g = g.max(step / dir(face, i, j).angle_between(dir(face, ci, cj)));
        }
        g
    };
    let mut worst = 0.0f64;
    for face in 0..6u8 {
        for t in 0..n {
            for (i, j, du, dv) in [
                (0, t, -1.0, 0.0),
                (n - 1, t, 1.0, 0.0),
                (t, 0, 0.0, -1.0),
                (t, n - 1, 0.0, 1.0),
            ] {
                let c = TexCoord::centre(face, i, j, n, n);
                let out =
                    crate::cube::face_st_to_dir(face, c.u + du / n as f64, c.v + dv / n as f64);
                let o = Projection::Cube.dir_to_coord(out).unwrap();
                let (oi, oj) = (
                    ((o.u * n as f64) as u32).min(n - 1),
                    ((o.v * n as f64) as u32).min(n - 1),
                );
                let across = (at(face, i, j) - at(o.face, oi, oj)).abs().max_element()
                    / dir(face, i, j).angle_between(dir(o.face, oi, oj));
                let interior = inner(face, i, j).max(inner(o.face, oi, oj));
                if interior > 1e-9 {
                    worst = worst.max(across / interior);
                }
            }
        }
    }
    worst
}

#[test]
fn no_level_has_a_seam_across_a_cube_edge() {
    // a smooth environment (the sky's checkered ground is finer than the small levels' texels,
    // so neighbours there differ by the pattern, not by a gradient)
    let map =
        Procedural::Smooth.render(Projection::LatLong, 256, 1, &crate::Orientation::default());
    let opts = PrefilterOptions {
        size: 32,
        levels: 6,
        schedule: Schedule::Linear,
        ..Default::default()
    };
    let out = prefilter(&map, &opts, &|_| {}).unwrap();
    for level in 1..6 {
        let ratio = worst_seam_ratio(&out.map, level);
        println!("level {level}: worst step across an edge over the interior gradient {ratio:.3}");
        // finite steps of a gradient that turns: a few percent over 1 (a seam would be several)
        if (32 >> level) >= 4 {
            assert!(ratio <= 1.1, "level {level}: {ratio}");
        }
    }
}

#[test]
fn clamping_reports_the_energy_it_takes_away() {
    let sun = DVec3::new(0.3, 0.6, -0.74).normalize();
    let mut map = point_map(Projection::LatLong, 64, |d| {
        let v = if d.angle_between(sun) < 0.1 {
            100.0
        } else {
            1.0
        };
        Vec4::new(v, v, v, 1.0)
    });
    let src = texels(&map);
    let (all, sun_part): (f64, f64) = src.iter().fold((0.0, 0.0), |(a, s), &(_, o, l)| {
        (
            a + l.x * o,
            if l.x > 50.0 { s + (l.x - 10.0) * o } else { s },
        )
    });
    let c = clamp(&mut map, 10.0);
    assert!(c.texels > 0);
    assert!(
        (c.removed - sun_part / all).abs() < 1e-9,
        "{} {}",
        c.removed,
        sun_part / all
    );
    assert!(map.base().texels().iter().all(|t| t.x <= 10.0));
}

#[test]
fn a_sun_lands_where_it_is() {
    let sun = DVec3::new(0.3, 0.6, -0.74).normalize();
    let texel = std::f64::consts::PI / 512.0;
    let map = point_map(Projection::LatLong, 512, |d| {
        let v = if d.angle_between(sun) < 1.6 * texel {
            1e4
        } else {
            1.0
        };
        Vec4::new(v, v, v, 1.0)
    });
    let opts = PrefilterOptions {
        size: 128,
        levels: 5,
        schedule: Schedule::Filament,
        ..Default::default()
    };
    let out = prefilter(&map, &opts, &|_| {}).unwrap();
    for level in 1..4 {
        // the mean direction of the sun's light in the level (the sky of 1 taken out)
        let n = 128u32 >> level;
        let img = &out.map.levels()[level];
        let mut mean = DVec3::ZERO;
        for face in 0..6u8 {
            for j in 0..n {
                for i in 0..n {
                    let c = TexCoord::centre(face, i, j, n, n);
                    let d = Projection::Cube.coord_to_dir(c).unwrap();
                    let omega = Projection::Cube.texel_solid_angle(face, i, j, n, n);
                    let v = img.get(i, face as u32 * n + j).x as f64 - 1.0;
                    mean += d * v * omega;
                }
            }
        }
        let off = mean.normalize().angle_between(sun);
        let texels = off / Projection::Cube.centre_texel_angle(n);
        println!("level {level}: centroid {texels:.4} texels from the sun");
        assert!(texels <= 0.05, "level {level}: {texels}");
    }
}

#[test]
fn irradiance_matches_the_exact_cosine_integral() {
    let sun = sun_direction_test();
    // 294912 texels: the hierarchy's finest nodes are blocks of 4 x 4
    let map = point_map(Projection::LatLong, 384, |d| {
        let sky = 0.4 + 0.6 * d.y.max(0.0);
        let v = if d.angle_between(sun) < 0.04 {
            200.0
        } else {
            sky
        };
        Vec4::new(v as f32, (0.8 * sky) as f32, 0.5, 1.0)
    });
    let src = texels(&map);
    let irr = irradiance(&map, 16, &crate::Orientation::default(), &|_| {}).unwrap();
    let mut worst = 0.0f64;
    for face in 0..6u8 {
        for j in 0..16 {
            for i in (j % 2..16).step_by(2) {
                let n = Projection::Cube
                    .coord_to_dir(TexCoord::centre(face, i, j, 16, 16))
                    .unwrap();
                let want = reference(&src, n, &Cosine, false);
                let t = irr.texel(0, face, i, j);
                let got = DVec3::new(t.x as f64, t.y as f64, t.z as f64);
                for c in 0..3 {
                    worst = worst.max((got[c] - want[c]).abs() / want[c]);
                }
            }
        }
    }
    println!("irradiance: max error {:.4} %", 100.0 * worst);
    assert!(worst <= 0.005, "{worst}");
}

fn sun_direction_test() -> DVec3 {
    DVec3::new(-0.5, 0.7, 0.2).normalize()
}

#[test]
fn sh9_is_the_exact_projection_and_its_irradiance_the_cosine_integral() {
    // a map that is exactly a sum of the nine basis functions
    let want: [DVec3; 9] = std::array::from_fn(|k| {
        DVec3::new(
            1.0 + k as f64,
            0.5 - 0.1 * k as f64,
            if k == 0 { 3.0 } else { 0.2 },
        )
    });
    let band = |d: DVec3| -> Vec4 {
        let y = sh::basis(d);
        let v: DVec3 = (0..9).map(|k| want[k] * y[k]).sum();
        v.as_vec3().extend(1.0)
    };
    let map = point_map(Projection::Cube, 64, band);
    let got = sh(&map, &crate::Orientation::default());
    for (k, w) in want.iter().enumerate() {
        for c in 0..3 {
            let e = (got.radiance[k][c] - w[c]).abs() / w.abs().max_element();
            assert!(
                e < 1e-3,
                "coefficient {k} channel {c}: {} vs {}",
                got.radiance[k][c],
                want[k][c]
            );
        }
    }
    // the exact projection: the discrete sum over the texels, computed independently
    let src = texels(&map);
    for k in [0usize, 3, 6, 8] {
        let mut s = DVec3::ZERO;
        for &(d, omega, l) in &src {
            s += l * sh::basis(d)[k] * omega;
        }
        let e = (got.radiance[k] - s).abs().max_element() / s.abs().max_element();
        assert!(e < 1e-4, "coefficient {k}: {e}");
    }
    // the irradiance form against the cosine integral of the same band-limited map
    for d in [
        DVec3::X,
        DVec3::new(0.3, -0.8, 0.5).normalize(),
        DVec3::NEG_Z,
    ] {
        let exact = reference(&src, d, &Cosine, false);
        let e = (got.irradiance_at(d) - exact).abs().max_element() / exact.abs().max_element();
        assert!(e < 2e-3, "{d}: {e}");
    }
}

/// A composite Gauss-Legendre rule on `[lo, hi]`: `panels` panels of 24 points.
fn composite(lo: f64, hi: f64, panels: usize) -> Vec<(f64, f64)> {
    let (x, w) = lut::gauss_legendre(24);
    let step = (hi - lo) / panels as f64;
    let mut out = Vec::new();
    for p in 0..panels {
        let a = lo + p as f64 * step;
        for (&xi, &wi) in x.iter().zip(&w) {
            out.push((a + 0.5 * step * (xi + 1.0), 0.5 * step * wi));
        }
    }
    out
}

/// `(A, B)` by a composite Gauss-Legendre rule over the hemisphere of `l` (cos theta, phi):
/// an integral in another variable than the table's, which integrates over half vectors.
fn dfg_quadrature(nv: f64, roughness: f64) -> (f64, f64) {
    let a2 = roughness.powi(4);
    let v = DVec3::new((1.0 - nv * nv).sqrt(), 0.0, nv);
    let (mut a, mut b) = (0.0, 0.0);
    let phis = composite(0.0, 2.0 * std::f64::consts::PI, 32);
    for (ct, wc) in composite(0.0, 1.0, 16) {
        let st = (1.0 - ct * ct).sqrt();
        for &(phi, wp) in &phis {
            let l = DVec3::new(st * phi.cos(), st * phi.sin(), ct);
            let h = (v + l).normalize();
            let nh2 = h.z * h.z;
            let dd = a2 / (std::f64::consts::PI * (nh2 * (a2 - 1.0) + 1.0).powi(2));
            let f = dd * lut::visibility(nv, ct, a2) * ct;
            let fc = (1.0 - v.dot(h)).powi(5);
            a += (1.0 - fc) * f * wc * wp;
            b += fc * f * wc * wp;
        }
    }
    (a, b)
}

#[test]
fn the_dfg_table_matches_a_quadrature_at_texel_centres() {
    let n = 16;
    let lut = dfg_lut(n, LutKind::SplitSum);
    let multi = dfg_lut(n, LutKind::Multiscatter);
    let mut worst = 0.0f64;
    for j in 0..n {
        let r = (j as f64 + 0.5) / n as f64;
        for i in 0..n {
            let nv = (i as f64 + 0.5) / n as f64;
            let t = lut.get(i, j);
            let m = multi.get(i, j);
            assert!((m.x - t.y).abs() < 1e-6 && (m.y - (t.x + t.y)).abs() < 1e-6);
            // the quadrature resolves lobes of roughness 0.3 and up; below, the lobe is a
            // mirror and A + B = 1, B = Fc(n . v)
            let (a, b) = if r >= 0.3 {
                dfg_quadrature(nv, r)
            } else {
                continue;
            };
            worst = worst
                .max((t.x as f64 - a).abs())
                .max((t.y as f64 - b).abs());
        }
    }
    println!("DFG: largest difference {worst:.2e}");
    assert!(worst <= 1e-3, "{worst}");
    // the smoothest row is a mirror: A = 1 - Fc, B = Fc with Fc = (1 - n.v)^5
    let fine = dfg_lut(64, LutKind::SplitSum);
    for i in [8u32, 32, 60] {
        let nv = (i as f64 + 0.5) / 64.0;
        let fc = (1.0 - nv).powi(5);
        let t = fine.get(i, 0);
        assert!((t.x as f64 - (1.0 - fc)).abs() < 2e-3, "{i}: {}", t.x);
        assert!((t.y as f64 - fc).abs() < 2e-3, "{i}: {}", t.y);
    }
}

#[test]
fn a_turned_environment_is_integrated_about_its_source_directions() {
    let map = sky();
    let turn = crate::Orientation::from_yaw_pitch_roll(180.0, 0.0, 0.0).with_mirror_x(true);
    let opts = PrefilterOptions {
        size: 8,
        levels: 3,
        ..Default::default()
    };
    let plain = prefilter(&map, &opts, &|_| {}).unwrap();
    let turned = prefilter(
        &map,
        &PrefilterOptions {
            orientation: turn,
            ..opts
        },
        &|_| {},
    )
    .unwrap();
    // yaw 180 then mirror x flips z: +Z of the turned map is -Z of the plain one, mirrored
    // left to right within the face (level 0 resampled turned, the others integrated)
    for level in 0..3 {
        let n = 8u32 >> level;
        for j in 0..n {
            for i in 0..n {
                let a = turned.map.texel(level, 4, i, j);
                let b = plain.map.texel(level, 5, n - 1 - i, j);
                assert!(
                    (a - b).abs().max_element() < 1e-4,
                    "level {level} ({i}, {j}): {a} {b}"
                );
            }
        }
    }
    let s = sh(&map, &turn);
    let p = sh(&map, &crate::Orientation::default());
    // z flips: the coefficients odd in z change sign
    for (k, sign) in [
        (0, 1.0),
        (1, 1.0),
        (2, -1.0),
        (3, 1.0),
        (5, -1.0),
        (7, -1.0),
        (8, 1.0),
    ] {
        assert!(
            (s.radiance[k] - p.radiance[k] * sign).abs().max_element() < 1e-9,
            "{k}"
        );
    }
}

#[test]
fn windowing_the_sh_smooths_and_its_error_is_measured() {
    let map = sky();
    let o = crate::Orientation::default();
    let exact = sh(&map, &o);
    assert_eq!(exact.windowed(1e9).radiance, exact.radiance);
    let w = exact.windowed(3.0);
    assert_eq!(w.radiance[0], exact.radiance[0]);
    // band 1 times (1 + cos(pi / 3)) / 2 = 0.75, band 2 times 0.25
    assert!(
        (w.radiance[2] - exact.radiance[2] * 0.75)
            .abs()
            .max_element()
            < 1e-12
    );
    assert!(
        (w.radiance[6] - exact.radiance[6] * 0.25)
            .abs()
            .max_element()
            < 1e-12
    );
    let cube = irradiance(&map, 16, &o, &|_| {}).unwrap();
    let (mean, max) = exact.irradiance_error(&cube);
    let (wmean, wmax) = w.irradiance_error(&cube);
    println!(
        "SH9 irradiance: {:.2} % mean, {:.2} % max; windowed {:.2} % / {:.2} %",
        100.0 * mean,
        100.0 * max,
        100.0 * wmean,
        100.0 * wmax
    );
    assert!(mean > 0.0 && max >= mean && wmax >= wmean);
}
