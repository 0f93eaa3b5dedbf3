//! Primary visibility by rasterization: which triangle each camera sample sees, found by
//! projecting the triangles onto the image instead of tracing the sample's ray through the
//! BVH.
//!
//! The result is the ray caster's, bit for bit. A sample the rasterizer is sure of (inside one
//! triangle by at least [`MARGIN`] pixels, the nearest by a clear depth) has its hit computed
//! by the very triangle test the BVH runs, on that triangle alone. A sample it is not sure of
//! (near an edge of any triangle covering it, or two covering triangles at nearly the same
//! depth) is traced through the BVH as before, and so is every sample of a frame with a
//! triangle at or behind the eye's plane. A sample no triangle comes near is a miss.
//!
//! The image is split into bands of rows; each band bins the triangles whose bounds overlap
//! it and walks them in their order, so the result does not depend on the number of threads.
//! The faces of a closed mesh that turn away from an eye outside it are culled, as a GPU culls
//! back faces ([`mirrorball_scene::Closure`]): the ray caster would meet one of the mesh's
//! fronts first, and a sample near where fronts meet backs is near a front's edge, so traced.

use glam::{Vec2, Vec3};
use mirrorball_scene::ray::intersect_triangle;
use mirrorball_scene::{Aabb, Hit, PrimaryRays, Ray, RenderScene};

/// How far inside a triangle's edges, in pixels, a sample must be for the rasterizer to be
/// sure it is covered; the projection and the ray generation agree to about 1e-4 pixels.
pub(crate) const MARGIN: f32 = 2e-3;

/// Two covering triangles whose depths are within this share of each other leave the sample
/// to the BVH.
const DEPTH_TIE: f32 = 1e-4;

/// Rows of a band.
pub(crate) const BAND: u32 = 16;

/// A triangle of a closed mesh is culled when the cosine between its normal and the view of
/// it is past this: it faces clearly away (nearly edge-on triangles are rasterized as ever).
const BACK: f32 = 1e-4;

/// The sign that turns object `object`'s triangle normals outward when its back faces can be
/// culled: its mesh is closed and the eye lies outside its bounds, so every ray from the eye
/// meets one of its fronts before any face turned away. `None` otherwise.
fn culling(scene: &RenderScene, object: u32, eye: Vec3) -> Option<f32> {
    let sign = scene.closure(object).sign()?;
    let bounds = Aabb::from_points(&scene.mesh(object).positions);
    (!bounds.contains(eye)).then_some(sign)
}

/// What the rasterizer knows of a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Seen {
    /// No triangle comes near it.
    Miss,
    /// It is inside this triangle (an index of [`Projected`]), the nearest.
    Triangle(u32),
    /// Trace it.
    Unsure,
}

/// The scene's triangles on the image: per triangle its object and index, its vertices in
/// pixels with their view depths, and its pixel bounds.
pub(crate) struct Projected {
    ids: Vec<(u32, u32)>,
    screen: Vec<[Vec2; 3]>,
    depth: Vec<[f32; 3]>,
    bounds: Vec<[f32; 4]>,
    /// Per band, the triangles whose bounds overlap it, in order.
    bins: Vec<Vec<u32>>,
}

impl Projected {
    /// The triangles of `scene` projected through `rays` onto a `w` x `h` image, or `None`
    /// when a triangle reaches the eye's plane (its projection would wrap).
    pub(crate) fn new(scene: &RenderScene, rays: &PrimaryRays, w: u32, h: u32) -> Option<Self> {
        let n = rays.dx.cross(rays.dy);
        let n = if n.dot(rays.corner) < 0.0 { -n } else { n };
        let (cn, dx2, dy2) = (
            rays.corner.dot(n),
            rays.dx.dot(rays.dx),
            rays.dy.dot(rays.dy),
        );
        let forward = n.normalize();
        let project = |p: Vec3| -> Option<(Vec2, f32)> {
            let q = p - rays.origin;
            let qn = q.dot(n);
            // at or behind the eye's plane (or not a number): the frame is traced instead
            if qn.is_nan() || qn <= 1e-6 * q.length() * n.length() {
                return None;
            }
            let on = q * (cn / qn) - rays.corner;
            Some((
                Vec2::new(on.dot(rays.dx) / dx2, on.dot(rays.dy) / dy2),
                q.dot(forward),
            ))
        };
        let bands = h.div_ceil(BAND) as usize;
        let mut out = Projected {
            ids: Vec::new(),
            screen: Vec::new(),
            depth: Vec::new(),
            bounds: Vec::new(),
            bins: vec![Vec::new(); bands],
        };
        for object in 0..scene.len() as u32 {
            let mesh = scene.mesh(object);
            let cull = culling(scene, object, rays.origin);
            for (t, tri) in mesh.indices.iter().enumerate() {
                let mut s = [Vec2::ZERO; 3];
                let mut z = [0.0; 3];
                for k in 0..3 {
                    (s[k], z[k]) = project(mesh.positions[tri[k] as usize])?;
                }
                if let Some(sign) = cull {
                    let [a, b, c] = tri.map(|v| mesh.positions[v as usize]);
                    let (n, q) = ((b - a).cross(c - a), a - rays.origin);
                    if sign * n.dot(q) > BACK * n.length() * q.length() {
                        continue;
                    }
                }
                let lo = s[0].min(s[1]).min(s[2]) - Vec2::splat(MARGIN);
                let hi = s[0].max(s[1]).max(s[2]) + Vec2::splat(MARGIN);
                if hi.x < 0.0 || hi.y < 0.0 || lo.x > w as f32 || lo.y > h as f32 {
                    continue;
                }
                let k = out.ids.len() as u32;
                let b0 = (lo.y.max(0.0) / BAND as f32) as usize;
                let b1 = ((hi.y.min(h as f32) / BAND as f32) as usize).min(bands - 1);
                for bin in &mut out.bins[b0..=b1] {
                    bin.push(k);
                }
                out.ids.push((object, t as u32));
                out.screen.push(s);
                out.depth.push(z);
                out.bounds.push([lo.x, lo.y, hi.x, hi.y]);
            }
        }
        Some(out)
    }

    /// What each sample of band `band` sees: `offsets(i, j, s)` gives sample `s` of pixel
    /// `(i, j)` within the pixel; the result is indexed `((j - j0) * w + i) * spp + s`.
    pub(crate) fn band(
        &self,
        band: u32,
        (w, h, spp): (u32, u32, u32),
        offsets: &(impl Fn(u32, u32, u32) -> (f32, f32) + Sync),
    ) -> Vec<Seen> {
        let j0 = band * BAND;
        let j1 = (j0 + BAND).min(h);
        let count = ((j1 - j0) * w * spp) as usize;
        let mut at_sample = Vec::with_capacity(count);
        for j in j0..j1 {
            for i in 0..w {
                for s in 0..spp {
                    let (ox, oy) = offsets(i, j, s);
                    at_sample.push(Vec2::new(i as f32 + ox, j as f32 + oy));
                }
            }
        }
        let mut seen = vec![Seen::Miss; count];
        // the nearest sure depth and the nearest depth of any other covering triangle
        let mut best = vec![f32::INFINITY; count];
        let mut other = vec![f32::INFINITY; count];
        for &k in &self.bins[band as usize] {
            let [lx, ly, hx, hy] = self.bounds[k as usize];
            let (i0, i1) = (
                (lx.floor().max(0.0)) as u32,
                (hx.ceil().min(w as f32)) as u32,
            );
            let (ja, jb) = (
                (ly.floor().max(j0 as f32)) as u32,
                (hy.ceil().min(j1 as f32)) as u32,
            );
            let [a, b, c] = self.screen[k as usize];
            let area = (b - a).perp_dot(c - a);
            if area == 0.0 || !area.is_finite() {
                // edge-on: its pixels are left to the BVH
                for j in ja..jb {
                    for i in i0..i1 {
                        let at = ((j - j0) * w + i) as usize * spp as usize;
                        seen[at..at + spp as usize].fill(Seen::Unsure);
                    }
                }
                continue;
            }
            let sign = area.signum();
            // each edge's distance in pixels: (p - from) x along / |along|, positive inside
            let edges = [(a, b), (b, c), (c, a)].map(|(p, q)| {
                let d = q - p;
                (p, d, sign / d.length())
            });
            let [za, zb, zc] = self.depth[k as usize].map(|z| 1.0 / z);
            let inv_area = 1.0 / area;
            for j in ja..jb {
                for i in i0..i1 {
                    let first = ((j - j0) * w + i) as usize * spp as usize;
                    for at in first..first + spp as usize {
                        let p = at_sample[at];
                        let e = edges.map(|(from, along, inv)| along.perp_dot(p - from) * inv);
                        let inner = e[0].min(e[1]).min(e[2]);
                        if inner < -MARGIN {
                            continue;
                        }
                        if inner < MARGIN {
                            seen[at] = Seen::Unsure;
                            continue;
                        }
                        // perspective-correct depth from the screen-space weights
                        let (wb, wc) = (
                            (p - a).perp_dot(c - a) * inv_area,
                            (b - a).perp_dot(p - a) * inv_area,
                        );
                        let inv_z = za * (1.0 - wb - wc) + zb * wb + zc * wc;
                        let z = 1.0 / inv_z;
                        if z < best[at] {
                            other[at] = best[at];
                            best[at] = z;
                            if seen[at] != Seen::Unsure {
                                seen[at] = Seen::Triangle(k);
                            }
                        } else {
                            other[at] = other[at].min(z);
                        }
                    }
                }
            }
        }
        for ((s, &z), &o) in seen.iter_mut().zip(&best).zip(&other) {
            if matches!(s, Seen::Triangle(_)) && o - z <= DEPTH_TIE * z {
                *s = Seen::Unsure;
            }
        }
        seen
    }

    /// The hit of `ray` that the rasterizer saw as `seen`, as the BVH would find it.
    #[inline]
    pub(crate) fn hit(&self, scene: &RenderScene, ray: &Ray, seen: Seen) -> Option<Hit> {
        match seen {
            Seen::Miss => None,
            Seen::Unsure => scene.intersect(ray, 0.0),
            Seen::Triangle(k) => {
                let (object, triangle) = self.ids[k as usize];
                let mesh = scene.mesh(object);
                let [a, b, c] = mesh.indices[triangle as usize].map(|v| mesh.positions[v as usize]);
                match intersect_triangle(ray, a, b - a, c - a, 0.0, f32::INFINITY) {
                    Some((t, u, v)) => Some(Hit {
                        t,
                        object,
                        triangle,
                        u,
                        v,
                    }),
                    None => scene.intersect(ray, 0.0),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat4;
    use mirrorball_scene::{primitives, Camera, Material};

    /// Every sample's rasterized hit equals the BVH's; returns how many triangles were
    /// rasterized, and the share of samples decided without the BVH.
    fn check(
        objects: Vec<(String, mirrorball_scene::Mesh, Material)>,
        camera: Camera,
    ) -> (usize, f64) {
        let mut scene = RenderScene::new(
            objects,
            camera,
            mirrorball_core::Environment::new(
                mirrorball_core::EnvMap::new(
                    mirrorball_core::Projection::LatLong,
                    mirrorball_core::Image::new(2, 1, glam::Vec4::ONE),
                )
                .unwrap(),
                mirrorball_core::Orientation::default(),
            ),
        )
        .unwrap();
        scene.probes.clear();
        let cam = scene.camera;
        let rays = cam.primary_rays();
        let p = Projected::new(&scene, &rays, cam.width, cam.height).expect("all in front");
        let spp = 4;
        let offset = |i, j, s| crate::sampler::pixel_offset(i, j, s, spp, 7);
        let (mut sure, mut total) = (0u32, 0u32);
        for band in 0..cam.height.div_ceil(BAND) {
            let seen = p.band(band, (cam.width, cam.height, spp), &offset);
            for (at, s) in seen.iter().enumerate() {
                let per_row = (cam.width * spp) as usize;
                let j = band * BAND + (at / per_row) as u32;
                let i = ((at % per_row) / spp as usize) as u32;
                let (ox, oy) = offset(i, j, (at % spp as usize) as u32);
                let ray = rays.ray(i as f32 + ox, j as f32 + oy);
                let ours = p.hit(&scene, &ray, *s);
                assert_eq!(ours, scene.intersect(&ray, 0.0), "pixel ({i}, {j}): {s:?}");
                sure += (*s != Seen::Unsure) as u32;
                total += 1;
            }
        }
        assert_eq!(total, cam.width * cam.height * spp);
        (p.ids.len(), sure as f64 / total as f64)
    }

    fn camera(eye: Vec3, target: Vec3) -> Camera {
        Camera {
            eye,
            target,
            up: Vec3::Y,
            fov_y_deg: 45.0,
            width: 97,
            height: 61,
        }
    }

    /// A sphere over a plane seen at an angle, samples at stratified offsets: every sample's
    /// hit is the BVH's, most are decided without it, and the sphere's far side is culled.
    #[test]
    fn rasterized_hits_are_the_ray_casters() {
        let floor = primitives::plane().transformed(
            &(Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0))
                * Mat4::from_scale(Vec3::splat(3.0))),
        );
        let ball = primitives::sphere(48);
        let balls = ball.indices.len();
        let (drawn, sure) = check(
            vec![
                ("ball".into(), ball, Material::default()),
                ("floor".into(), floor, Material::default()),
            ],
            camera(Vec3::new(0.4, 1.1, 3.3), Vec3::new(0.0, -0.2, 0.0)),
        );
        assert!(
            sure > 0.95,
            "{sure} of the samples decided by the rasterizer"
        );
        assert!(
            drawn * 10 < balls * 6,
            "{drawn} of the ball's {balls} triangles drawn"
        );
    }

    /// A closed mesh turned inside out, seen from outside: the faces culled are the far
    /// side's (their fronts face in, so toward the eye), and the hits are the BVH's.
    #[test]
    fn an_inverted_mesh_is_the_ray_casters() {
        let mut inverted = primitives::sphere(24);
        for t in &mut inverted.indices {
            t.swap(1, 2);
        }
        let n = inverted.indices.len();
        let (drawn, _) = check(
            vec![("inverted".into(), inverted, Material::default())],
            camera(Vec3::new(0.3, 0.8, 3.0), Vec3::ZERO),
        );
        assert!(drawn * 10 < n * 6, "{drawn} of {n} triangles drawn");
    }
}
