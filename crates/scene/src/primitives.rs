//! Built-in meshes, named as a scene file or the command line spells them.
//!
//! | name | mesh |
//! |------|------|
//! | `sphere[:N]` | UV sphere of radius 1 about the origin, `N` rings from pole to pole and `2N` segments around (default 64); exact normals (the normal is the position) |
//! | `torus[:N]` | torus about the Y axis, ring radius 0.7 and tube radius 0.3 (fits the unit sphere), `2N` segments around the ring and `N` around the tube (default 48) |
//! | `cube` | the cube `[-1, 1]^3`, 24 vertices with flat normals, each face textured with the whole image |
//! | `plane` | the square `[-1, 1]^2` in the XZ plane at `y = 0`, normal +Y |
//! | `teapot[:N]` | the Utah teapot, `N x N` quads per Bezier patch (default 12); see [`crate::teapot`] |
//!
//! Every built-in has texture coordinates with `v = 0` at the top row of the image:
//! - the sphere is textured like a lat-long map seen from outside: `u = 0.5 + atan2(x, -z) / 2 pi`,
//!   `v = acos(y) / pi` (the conventions' lat-long formula applied to the normal);
//! - the torus has `u` around the ring (the same angle as the sphere's) and `v` around the tube,
//!   from the outer equator upwards;
//! - each cube face shows the image upright seen from outside (the +Y face with -Z at its
//!   top, the -Y face with +Z at its top); the plane is the +Y face.
//!
//! The sphere's poles are single points repeated along the top and bottom rows (one per
//! segment, for the texture seam); the triangles touching a pole are emitted once, not as
//! degenerate quads, so `sphere:N` has `2N * 2N - 4N` triangles.

use crate::{teapot, Mesh, SceneError};
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// Default number of rings of `sphere`.
pub const SPHERE_DEFAULT_RINGS: u32 = 64;
/// Default tube segments of `torus`.
pub const TORUS_DEFAULT_SEGMENTS: u32 = 48;
/// The largest `N` accepted for `sphere:N` and `torus:N` (16.8 million triangles).
pub const MAX_SEGMENTS: u32 = 2048;

/// A built-in mesh with its parameter, parsed from its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Builtin {
    Sphere(u32),
    Torus(u32),
    Cube,
    Plane,
    Teapot(u32),
}

impl Builtin {
    /// The built-in `name` names, `None` when it names none, `Some(Err)` when its parameter is
    /// malformed or out of range.
    fn parse(name: &str) -> Option<Result<Builtin, SceneError>> {
        let (base, param) = match name.split_once(':') {
            Some((b, p)) => (b, Some(p)),
            None => (name, None),
        };
        let bad = |message: String| SceneError::Builtin {
            name: name.to_string(),
            message,
        };
        let count = |default: u32, min: u32, max: u32| -> Result<u32, SceneError> {
            match param {
                None => Ok(default),
                Some(p) => match p.trim().parse::<u32>() {
                    Ok(n) if (min..=max).contains(&n) => Ok(n),
                    _ => Err(bad(format!(
                        "expected a whole number from {min} to {max} after ':'"
                    ))),
                },
            }
        };
        let no_param = |b: Builtin| -> Result<Builtin, SceneError> {
            match param {
                None => Ok(b),
                Some(_) => Err(bad(format!("'{base}' takes no parameter"))),
            }
        };
        Some(match base.to_ascii_lowercase().as_str() {
            "sphere" => count(SPHERE_DEFAULT_RINGS, 2, MAX_SEGMENTS).map(Builtin::Sphere),
            "torus" => count(TORUS_DEFAULT_SEGMENTS, 3, MAX_SEGMENTS).map(Builtin::Torus),
            "cube" => no_param(Builtin::Cube),
            "plane" => no_param(Builtin::Plane),
            "teapot" => {
                count(teapot::DEFAULT_DIVISIONS, 1, teapot::MAX_DIVISIONS).map(Builtin::Teapot)
            }
            _ => return None,
        })
    }

    /// How many triangles the mesh has (see each mesh's function).
    fn triangles(self) -> u64 {
        match self {
            Builtin::Sphere(n) => 4 * n as u64 * n as u64 - 4 * n as u64,
            Builtin::Torus(n) => 4 * n as u64 * n as u64,
            Builtin::Cube => 12,
            Builtin::Plane => 2,
            Builtin::Teapot(n) => 2 * teapot::PATCH_COUNT as u64 * n as u64 * n as u64,
        }
    }

    fn mesh(self) -> Mesh {
        match self {
            Builtin::Sphere(n) => sphere(n),
            Builtin::Torus(n) => torus(n),
            Builtin::Cube => cube(),
            Builtin::Plane => plane(),
            Builtin::Teapot(n) => teapot::teapot(n),
        }
    }
}

/// The built-in mesh called `name`, or `None` when `name` names no built-in (it may then be a
/// file). `Some(Err)` for a built-in whose parameter is malformed or out of range.
///
/// ```
/// let m = mirrorball_scene::builtin_mesh("sphere:16").unwrap().unwrap();
/// assert_eq!(m.triangle_count(), 2 * 16 * 32 - 2 * 32);
/// assert!(mirrorball_scene::builtin_mesh("teapot.obj").is_none());
/// ```
pub fn builtin_mesh(name: &str) -> Option<Result<Mesh, SceneError>> {
    Builtin::parse(name).map(|b| b.map(Builtin::mesh))
}

/// The number of triangles of the built-in mesh called `name`, from its parameter alone
/// (nothing is built): `None` when `name` names no built-in, `Some(Err)` as for
/// [`builtin_mesh`].
///
/// ```
/// assert_eq!(mirrorball_scene::builtin_triangles("sphere:2048").unwrap().unwrap(), 16_769_024);
/// ```
pub fn builtin_triangles(name: &str) -> Option<Result<u64, SceneError>> {
    Builtin::parse(name).map(|b| b.map(Builtin::triangles))
}

/// The names of the built-in meshes, for help texts.
pub const BUILTIN_NAMES: &str = "sphere[:N], torus[:N], cube, plane, teapot[:N]";

/// The unit direction of lat-long coordinates `(u, v)` (CONVENTIONS.md's inverse):
/// `phi = 2 pi (u - 1/2)`, `theta = pi v`, `d = (sin theta sin phi, cos theta, -sin theta cos phi)`.
fn latlong_direction(u: f32, v: f32) -> Vec3 {
    let (sp, cp) = (TAU * (u - 0.5)).sin_cos();
    let (st, ct) = (PI * v).sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// A UV sphere of radius 1: `rings` rings from +Y to -Y and `2 * rings` segments around.
pub fn sphere(rings: u32) -> Mesh {
    let rings = rings.max(2);
    let around = 2 * rings;
    let cols = around + 1;
    let mut positions = Vec::with_capacity(((rings + 1) * cols) as usize);
    let mut uvs = Vec::with_capacity(positions.capacity());
    for i in 0..=rings {
        let v = i as f32 / rings as f32;
        for j in 0..=around {
            let u = j as f32 / around as f32;
            let p = if i == 0 {
                Vec3::Y
            } else if i == rings {
                Vec3::NEG_Y
            } else {
                latlong_direction(u, v).normalize()
            };
            positions.push(p);
            uvs.push(Vec2::new(u, v));
        }
    }
    let mut indices = Vec::with_capacity((2 * rings * around - 2 * around) as usize);
    for i in 0..rings {
        for j in 0..around {
            let a = i * cols + j; // (i, j)
            let b = a + cols; // (i + 1, j): one ring down
            let c = b + 1; // (i + 1, j + 1)
            let d = a + 1; // (i, j + 1): one segment on
            if i != 0 {
                indices.push([a, d, b]);
            }
            if i != rings - 1 {
                indices.push([d, c, b]);
            }
        }
    }
    Mesh {
        normals: positions.clone(),
        positions,
        uvs,
        indices,
    }
}

/// A torus about the Y axis, ring radius 0.7, tube radius 0.3: `2 * segments` segments around
/// the ring and `segments` around the tube.
pub fn torus(segments: u32) -> Mesh {
    const RING: f32 = 0.7;
    const TUBE: f32 = 0.3;
    let segments = segments.max(3);
    let around = 2 * segments;
    let cols = around + 1;
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    for i in 0..=segments {
        let v = i as f32 / segments as f32;
        let (sp, cp) = (TAU * v).sin_cos();
        for j in 0..=around {
            let u = j as f32 / around as f32;
            let (sa, ca) = (TAU * (u - 0.5)).sin_cos();
            let w = Vec3::new(sa, 0.0, -ca);
            let n = (w * cp + Vec3::Y * sp).normalize();
            positions.push(w * RING + n * TUBE);
            normals.push(n);
            uvs.push(Vec2::new(u, v));
        }
    }
    let mut indices = Vec::with_capacity((2 * segments * around) as usize);
    for i in 0..segments {
        for j in 0..around {
            let a = i * cols + j;
            let b = a + cols; // one step round the tube
            let c = b + 1;
            let d = a + 1; // one step round the ring
            indices.push([a, b, d]);
            indices.push([b, c, d]);
        }
    }
    Mesh {
        positions,
        normals,
        uvs,
        indices,
    }
}

/// One square face: `n` its outward normal, `right` and `down` the directions of `+u` and
/// `+v` seen from outside. Appends 4 vertices and 2 triangles.
fn push_face(mesh: &mut Mesh, center: Vec3, n: Vec3, right: Vec3, down: Vec3) {
    let base = mesh.positions.len() as u32;
    for (s, t) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        let p = center + right * (2.0 * s - 1.0) + down * (2.0 * t - 1.0);
        mesh.positions.push(p);
        mesh.normals.push(n);
        mesh.uvs.push(Vec2::new(s, t));
    }
    // top-left, bottom-left, bottom-right, and top-left, bottom-right, top-right:
    // counter-clockwise seen from outside.
    mesh.indices.push([base, base + 3, base + 2]);
    mesh.indices.push([base, base + 2, base + 1]);
}

/// The cube `[-1, 1]^3` with flat normals: 24 vertices, 12 triangles.
pub fn cube() -> Mesh {
    let mut m = Mesh::default();
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::NEG_Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::NEG_Y),
        (Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::Z, Vec3::X, Vec3::NEG_Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::NEG_Y),
    ];
    for (n, right, down) in faces {
        push_face(&mut m, n, n, right, down);
    }
    m
}

/// The square `[-1, 1]^2` in the XZ plane at `y = 0`, normal +Y, `u` along +X and `v` along +Z.
pub fn plane() -> Mesh {
    let mut m = Mesh::default();
    push_face(&mut m, Vec3::ZERO, Vec3::Y, Vec3::X, Vec3::Z);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle with area winds counter-clockwise around its vertex normals.
    fn assert_winding_agrees(m: &Mesh, name: &str) {
        let mut checked = 0;
        for t in 0..m.triangle_count() {
            let f = m.face_normal(t);
            if f == Vec3::ZERO {
                continue;
            }
            for &i in &m.indices[t] {
                let n = m.normals[i as usize];
                assert!(
                    f.dot(n) > 0.0,
                    "{name}: triangle {t} faces {f}, vertex normal {n}"
                );
            }
            checked += 1;
        }
        assert!(checked > 0);
    }

    #[test]
    fn primitives_are_valid_with_unit_normals_and_uvs() {
        for name in [
            "sphere", "sphere:3", "torus", "torus:5", "cube", "plane", "teapot:4",
        ] {
            let m = builtin_mesh(name).unwrap().unwrap();
            m.validate(name).unwrap();
            assert_eq!(m.uvs.len(), m.vertex_count(), "{name}");
            for n in &m.normals {
                assert!((n.length() - 1.0).abs() < 1e-5, "{name}: normal {n}");
            }
            if name != "teapot:4" {
                assert_winding_agrees(&m, name);
            }
            let r = m.positions.iter().map(|p| p.length()).fold(0.0, f32::max);
            assert!(
                r <= 1.0 + 1e-5 || name == "cube" || name == "plane",
                "{name}: radius {r}"
            );
        }
    }

    #[test]
    fn sphere_normals_equal_positions() {
        let m = sphere(64);
        assert_eq!(m.normals, m.positions);
        for p in &m.positions {
            assert!((p.length() - 1.0).abs() < 1e-6);
        }
        assert_eq!(m.triangle_count(), 2 * 64 * 128 - 2 * 128);
        // uv follows the lat-long convention: u = 0.75 is +X, v = 0.5 the equator.
        let k = m
            .uvs
            .iter()
            .position(|uv| (uv.x - 0.75).abs() < 1e-6 && (uv.y - 0.5).abs() < 1e-6)
            .unwrap();
        assert!((m.positions[k] - Vec3::X).length() < 1e-5);
    }

    #[test]
    fn big_sphere_builds() {
        let m = builtin_mesh("sphere:256").unwrap().unwrap();
        assert_eq!(m.triangle_count(), 2 * 256 * 512 - 2 * 512);
        m.validate("sphere:256").unwrap();
    }

    #[test]
    fn triangle_counts_come_from_the_parameters() {
        for name in [
            "sphere", "sphere:2", "sphere:7", "torus", "torus:3", "torus:10", "cube", "plane",
            "teapot", "teapot:1", "teapot:5",
        ] {
            let built = builtin_mesh(name).unwrap().unwrap().triangle_count() as u64;
            assert_eq!(builtin_triangles(name).unwrap().unwrap(), built, "{name}");
        }
        assert_eq!(
            builtin_triangles("torus:2048").unwrap().unwrap(),
            4 * 2048 * 2048
        );
        assert_eq!(
            builtin_triangles("teapot:256").unwrap().unwrap(),
            64 * 256 * 256
        );
        assert!(builtin_triangles("sphere:99999999").unwrap().is_err());
        assert!(builtin_triangles("bunny.obj").is_none());
    }

    #[test]
    fn cube_and_plane_layout() {
        let c = cube();
        assert_eq!(c.vertex_count(), 24);
        assert_eq!(c.triangle_count(), 12);
        assert_eq!(c.bounds().min, Vec3::splat(-1.0));
        assert_eq!(c.bounds().max, Vec3::splat(1.0));
        let p = plane();
        assert_eq!(p.normals, vec![Vec3::Y; 4]);
        // The top-left of the image is the far-left corner seen from above (-X, -Z).
        assert_eq!(p.positions[0], Vec3::new(-1.0, 0.0, -1.0));
        assert_eq!(p.uvs[0], Vec2::ZERO);
    }

    #[test]
    fn names_parse() {
        assert!(builtin_mesh("bunny").is_none());
        assert!(builtin_mesh("model.obj").is_none());
        let e = builtin_mesh("sphere:x").unwrap().unwrap_err().to_string();
        assert!(e.contains("sphere:x") && e.contains("whole number"), "{e}");
        assert!(builtin_mesh("sphere:1").unwrap().is_err());
        assert!(builtin_mesh("cube:3").unwrap().is_err());
        assert!(builtin_mesh("Teapot:2").unwrap().is_ok());
    }
}
