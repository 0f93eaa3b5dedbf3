//! Randomised round trips for every projection: direction -> coordinate -> direction, and
//! coordinate -> direction -> coordinate at texel centres.

use mirrorball_core::{Projection, TexCoord};
use mirrorball_testkit::Rng;

#[test]
fn direction_coordinate_direction() {
    let mut rng = Rng(7);
    for p in Projection::ALL {
        let mut worst = 0.0f64;
        for _ in 0..200_000 {
            let d = rng.dir();
            // the disc maps are singular at exactly -Z and lose precision right next to it
            if p.is_disc() && d.z < -0.999_999 {
                continue;
            }
            let c = p.dir_to_coord(d).unwrap();
            assert!(p.is_valid(c), "{p}: {d} -> {c:?} outside");
            let back = p.coord_to_dir(c).unwrap();
            let angle = d.angle_between(back);
            worst = worst.max(angle);
        }
        assert!(worst < 1e-5, "{p}: worst round trip error {worst:e} rad");
    }
}

#[test]
fn texel_centre_coordinate_direction_coordinate() {
    for p in Projection::ALL {
        for size in [1u32, 2, 5, 64] {
            let (w, h) = match p {
                Projection::Cube => (size, size),
                _ => {
                    let (w, h) = p.image_size(size);
                    (w, h)
                }
            };
            let faces = if p == Projection::Cube { 6 } else { 1 };
            for face in 0..faces {
                for j in 0..h {
                    for i in 0..w {
                        let c = TexCoord::centre(face, i, j, w, h);
                        let Some(d) = p.coord_to_dir(c) else {
                            assert!(p.is_disc(), "{p}: texel centre undefined");
                            continue;
                        };
                        assert!((d.length() - 1.0).abs() < 1e-12);
                        let back = p.dir_to_coord(d).unwrap();
                        // lat-long's poles have every u; compare directions there
                        let same = back.face == c.face
                            && (back.u - c.u).abs() < 1e-9
                            && (back.v - c.v).abs() < 1e-9;
                        assert!(same, "{p} size {size}: {c:?} -> {d} -> {back:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn solid_angles_cover_the_sphere() {
    for p in Projection::ALL {
        let size = 64;
        let (w, h) = match p {
            Projection::Cube => (size, size),
            _ => p.image_size(size),
        };
        let faces = if p == Projection::Cube { 6 } else { 1 };
        let mut total = 0.0;
        for face in 0..faces {
            for j in 0..h {
                for i in 0..w {
                    total += p.texel_solid_angle(face, i, j, w, h);
                }
            }
        }
        let err = (total / (4.0 * std::f64::consts::PI) - 1.0).abs();
        // disc maps lose the texels their rim cuts in half
        let tol = if p.is_disc() { 0.02 } else { 1e-3 };
        assert!(
            err < tol,
            "{p}: texel solid angles sum to {total} ({err:e} off 4 pi)"
        );
    }
}
