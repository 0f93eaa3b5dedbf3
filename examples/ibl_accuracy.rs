//! Errors of prefiltered specular levels (any tool's) against the brute-force integral over
//! every texel of the source: `sum L K omega / sum K omega` with `K = D_GGX(h) (n . l)`,
//! n = v = r, at sampled texels of each level (random ones and the ones nearest the source's
//! brightest texel). Prints one row per level: luminance relative error mean / p95 / max, its
//! mean (bias), the worst single channel, and the level's energy over the source's.
//!
//! ```sh
//! cargo run --release --example ibl_accuracy -- SOURCE.exr 'spec/{level}/{face}.exr' \
//!     --alphas 0,0.018,0.086,0.25,1 --levels 1,2,3,4 [--faces px,nx,py,ny,pz,nz] [--samples 500]
//! ```
//! `{face}` takes the names of `--faces` (default posx negx posy negy posz negz); the faces
//! must follow mirrorball's face table (turn or mirror a tool's output first).

use glam::DVec3;
use mirrorball_core::{EnvMap, Projection, TexCoord};
use mirrorball_io::ReadOptions;
use rayon::prelude::*;

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1).cloned())
}

fn lum(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The GGX lobe about r weighted by n . l, as a function of x = r . l.
fn kernel(alpha: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let u = 1.0 + (a2 - 1.0) * (1.0 + x) * 0.5;
    a2 / (std::f64::consts::PI * u * u) * x
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!(
            "usage: ibl_accuracy SOURCE PATTERN --alphas A0,A1,.. --levels K,.. [--faces ..]"
        );
        std::process::exit(2);
    }
    let opts = ReadOptions {
        layout: None,
        max_texels: u64::MAX,
        disc: None,
    };
    let src = mirrorball_io::read_env(&args[0], &opts).expect("source");
    let alphas: Vec<f64> = arg(&args, "--alphas")
        .expect("--alphas")
        .split(',')
        .map(|a| a.parse().expect("alpha"))
        .collect();
    let levels: Vec<usize> = arg(&args, "--levels")
        .unwrap_or_else(|| "1,2,3,4".into())
        .split(',')
        .map(|a| a.parse().expect("level"))
        .collect();
    let faces: Vec<String> = arg(&args, "--faces")
        .unwrap_or_else(|| "posx,negx,posy,negy,posz,negz".into())
        .split(',')
        .map(String::from)
        .collect();
    let samples: usize = arg(&args, "--samples").map_or(500, |s| s.parse().expect("samples"));
    let texels = source_texels(&src);
    let input: DVec3 = texels.iter().map(|&(_, o, l)| l * o).sum();
    let brightest = texels
        .iter()
        .max_by(|a, b| lum(a.2).total_cmp(&lum(b.2)))
        .map(|t| t.0)
        .unwrap_or(DVec3::Y);
    println!("| level (alpha) | mean | p95 | max | bias | worst channel | energy out / in |");
    println!("|---|---|---|---|---|---|---|");
    for &level in &levels {
        let pattern = args[1].replace("{level}", &level.to_string());
        let mut imgs = Vec::new();
        for f in &faces {
            let p = pattern.replace("{face}", f);
            imgs.push(mirrorball_io::read_image(std::path::Path::new(&p), u64::MAX).expect(&p));
        }
        let n = imgs[0].width();
        let alpha = alphas[level];
        // energy of the level: every texel times its solid angle
        let mut energy = DVec3::ZERO;
        for (f, img) in imgs.iter().enumerate() {
            for j in 0..n {
                for i in 0..n {
                    let t = img.get(i, j);
                    let o = Projection::Cube.texel_solid_angle(f as u8, i, j, n, n);
                    energy += DVec3::new(t.x as f64, t.y as f64, t.z as f64) * o;
                }
            }
        }
        let picks = pick_texels(n, samples, brightest);
        let errs: Vec<(f64, f64)> = picks
            .par_iter()
            .map(|&(f, i, j)| {
                let r = Projection::Cube
                    .coord_to_dir(TexCoord::centre(f, i, j, n, n))
                    .unwrap();
                let (mut s, mut w) = (DVec3::ZERO, 0.0);
                for &(d, o, l) in &texels {
                    let k = kernel(alpha, r.dot(d)) * o;
                    s += l * k;
                    w += k;
                }
                let want = s / w;
                let t = imgs[f as usize].get(i, j);
                let got = DVec3::new(t.x as f64, t.y as f64, t.z as f64);
                let e = (lum(got) - lum(want)) / lum(want);
                let c = (0..3)
                    .map(|c| (got[c] - want[c]).abs() / want[c].max(1e-9))
                    .fold(0.0, f64::max);
                (e, c)
            })
            .collect();
        let mut abs: Vec<f64> = errs.iter().map(|e| e.0.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let m = abs.len();
        let mean = abs.iter().sum::<f64>() / m as f64;
        let bias = errs.iter().map(|e| e.0).sum::<f64>() / m as f64;
        let worst = errs.iter().map(|e| e.1).fold(0.0, f64::max);
        let ratio = energy / input;
        println!(
            "| {level} ({alpha:.3}) | {:.2} % | {:.2} % | {:.2} % | {:+.2} % | {:.2} % | {:.4} {:.4} {:.4} |",
            100.0 * mean,
            100.0 * abs[m * 95 / 100],
            100.0 * abs[m - 1],
            100.0 * bias,
            100.0 * worst,
            ratio.x,
            ratio.y,
            ratio.z
        );
    }
}

/// Every texel of the source: direction, solid angle, radiance.
fn source_texels(map: &EnvMap) -> Vec<(DVec3, f64, DVec3)> {
    let p = map.projection();
    let nf = if p == Projection::Cube { 6 } else { 1 };
    let (w, h) = map.face_size(0);
    let mut v = Vec::with_capacity((w * h * nf) as usize);
    for f in 0..nf as u8 {
        for j in 0..h {
            for i in 0..w {
                let o = p.texel_solid_angle(f, i, j, w, h);
                if let Some(d) = p.coord_to_dir(TexCoord::centre(f, i, j, w, h)) {
                    let t = map.texel(0, f, i, j);
                    v.push((d, o, DVec3::new(t.x as f64, t.y as f64, t.z as f64)));
                }
            }
        }
    }
    v
}

/// `samples` texels of a cube level of face `n`: four fifths spread by a fixed sequence, one
/// fifth the ones nearest `bright`.
fn pick_texels(n: u32, samples: usize, bright: DVec3) -> Vec<(u8, u32, u32)> {
    let mut all: Vec<(u8, u32, u32)> = (0..6u8)
        .flat_map(|f| (0..n).flat_map(move |j| (0..n).map(move |i| (f, i, j))))
        .collect();
    let total = all.len();
    let spread = samples * 4 / 5;
    let mut picks: Vec<(u8, u32, u32)> = (0..spread.min(total))
        .map(|k| all[(k as u64 * 2_654_435_761 % total as u64) as usize])
        .collect();
    all.sort_by(|a, b| {
        let d = |t: &(u8, u32, u32)| {
            Projection::Cube
                .coord_to_dir(TexCoord::centre(t.0, t.1, t.2, n, n))
                .unwrap()
                .dot(bright)
        };
        d(b).total_cmp(&d(a))
    });
    picks.extend(all.into_iter().take(samples - spread));
    picks
}
