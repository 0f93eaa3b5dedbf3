//! A pinhole camera: where it stands, where it looks, its vertical field of view and its image
//! size, with the view and projection matrices and the primary rays of a ray caster.
//!
//! Frames: the camera's eye space is the OpenGL one (right-handed, the camera at the origin
//! looking down -Z, +X to the right of the image, +Y up the image). `eye_from_world` is
//! glam's right-handed look-at (`glam::camera::rh::view::look_at_mat4(eye, target, up)`, the
//! `Mat4::look_at_rh` of earlier glam versions); `world_from_eye` is its inverse.
//!
//! Pixels: pixel `(i, j)` is column `i` from the left, row `j` from the top, and covers the
//! square `[i, i + 1] x [j, j + 1]` of pixel space; its centre is `(i + 0.5, j + 0.5)`.
//! A pixel-space point `(px, py)` maps to normalised device coordinates
//! `x = 2 px / width - 1`, `y = 1 - 2 py / height` (so the top row is `+y`), and the ray
//! through it has the eye-space direction `(x tan(fov_y / 2) aspect, y tan(fov_y / 2), -1)`,
//! `aspect = width / height`. The field of view is vertical, as glTF's `yfov` and the
//! perspective matrices take it.
//!
//! Projection: [`Camera::proj_matrix`] is glam's right-handed perspective with NDC depth 0 at
//! the near plane to 1 at the far plane and NDC y up (`glam::camera::rh::proj::directx::
//! perspective`, the `Mat4::perspective_rh` of earlier glam versions; what wgpu expects), so that `clip_from_world =
//! proj_matrix * view_matrix` maps the point seen through `(px, py)` to the same `(x, y)`.

use crate::{Aabb, Ray, SceneError};
use glam::{Mat4, Vec3, Vec4};

/// A pinhole camera with a vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The eye's position, in world space.
    pub eye: Vec3,
    /// The point the camera looks at.
    pub target: Vec3,
    /// The world direction that is up in the image (need not be perpendicular to the view).
    pub up: Vec3,
    /// The vertical field of view, in degrees (0 to 180, exclusive).
    pub fov_y_deg: f32,
    /// The image width, in pixels.
    pub width: u32,
    /// The image height, in pixels.
    pub height: u32,
}

impl Default for Camera {
    /// At `(0, 0, 4)` looking at the origin with +Y up, 40 degrees, 1024 x 1024 (the unit sphere
    /// fills most of the frame).
    fn default() -> Self {
        Camera {
            eye: Vec3::new(0.0, 0.0, 4.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 40.0,
            width: 1024,
            height: 1024,
        }
    }
}

impl Camera {
    /// A camera looking at the middle of `bounds` along -Z (from +Z), slightly from above,
    /// far enough back that the bounding sphere fits the vertical field of view with a margin.
    pub fn framing(bounds: &Aabb, fov_y_deg: f32, width: u32, height: u32) -> Camera {
        let (centre, radius) = if bounds.is_empty() {
            (Vec3::ZERO, 1.0)
        } else {
            (bounds.center(), bounds.radius().max(1e-6))
        };
        let half_v = fov_y_deg.clamp(1.0, 179.0).to_radians() * 0.5;
        let aspect = width.max(1) as f32 / height.max(1) as f32;
        let half = half_v.min((half_v.tan() * aspect).atan());
        let distance = 1.1 * radius / half.sin();
        let dir = Vec3::new(0.0, 0.25, 1.0).normalize();
        Camera {
            eye: centre + dir * distance,
            target: centre,
            up: Vec3::Y,
            fov_y_deg,
            width,
            height,
        }
    }

    /// Checks that the camera defines a view: finite values, eye and target apart, `up` not
    /// along the view direction, a field of view strictly between 0 and 180 degrees and a
    /// non-empty image. `context` (e.g. `scene.toml: [camera]`) starts the message.
    pub fn validate(&self, context: &str) -> Result<(), SceneError> {
        let bad = |message: &str| {
            Err(SceneError::Invalid {
                context: context.to_string(),
                message: message.to_string(),
            })
        };
        if !(self.eye.is_finite() && self.target.is_finite() && self.up.is_finite()) {
            return bad("eye, target and up must be finite");
        }
        let forward = self.target - self.eye;
        if forward.length() <= 1e-6 * self.eye.length().max(1.0) {
            return bad("the eye and the target are the same point");
        }
        if forward
            .normalize()
            .cross(self.up.normalize_or_zero())
            .length()
            < 1e-4
        {
            return bad("up is parallel to the view direction (or zero)");
        }
        if !(self.fov_y_deg > 0.0 && self.fov_y_deg < 180.0) {
            return bad("fov must be between 0 and 180 degrees");
        }
        if self.width == 0 || self.height == 0 {
            return bad("the image must be at least 1 x 1 pixels");
        }
        Ok(())
    }

    /// `width / height`.
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height.max(1) as f32
    }

    /// The unit view direction, from the eye to the target.
    pub fn forward(&self) -> Vec3 {
        (self.target - self.eye).normalize()
    }

    /// The camera's orthonormal basis in world space: right (+X of eye space), up (+Y) and
    /// back (+Z, opposite to the view direction).
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let back = -self.forward();
        let right = self.up.cross(back).normalize();
        let up = back.cross(right);
        (right, up, back)
    }

    /// `eye_from_world`: glam's right-handed look-at from `eye` to `target` with `up`.
    pub fn view_matrix(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up)
    }

    /// The same as [`Camera::view_matrix`], named by its frames.
    pub fn eye_from_world(&self) -> Mat4 {
        self.view_matrix()
    }

    /// `world_from_eye`, the inverse of the view matrix: its columns are the camera's right, up
    /// and back axes and the eye position.
    pub fn world_from_eye(&self) -> Mat4 {
        let (r, u, b) = self.basis();
        Mat4::from_cols(
            r.extend(0.0),
            u.extend(0.0),
            b.extend(0.0),
            Vec4::new(self.eye.x, self.eye.y, self.eye.z, 1.0),
        )
    }

    /// `clip_from_eye`: the right-handed perspective of `fov_y_deg` and `aspect()`, NDC depth 0
    /// (near) to 1 (far), NDC y up.
    pub fn proj_matrix(&self, near: f32, far: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(
            self.fov_y_deg.to_radians(),
            self.aspect(),
            near,
            far,
        )
    }

    /// Near and far distances that hold `bounds` (its bounding sphere): the far plane just past
    /// the sphere, the near plane just before it but no closer than `far / 10000` (for depth
    /// precision). For empty bounds, `(0.01, 1000)`.
    pub fn near_far(&self, bounds: &Aabb) -> (f32, f32) {
        if bounds.is_empty() {
            return (0.01, 1000.0);
        }
        let d = (bounds.center() - self.eye).length();
        let r = bounds.radius();
        let far = (d + r) * 1.01 + 1e-3;
        let near = ((d - r) * 0.99).max(far * 1e-4);
        (near, far)
    }

    /// `clip_from_world` for a scene within `bounds`: `proj_matrix(near_far(bounds)) *
    /// view_matrix()`.
    pub fn clip_from_world(&self, bounds: &Aabb) -> Mat4 {
        let (near, far) = self.near_far(bounds);
        self.proj_matrix(near, far) * self.view_matrix()
    }

    /// Precomputed primary rays (see [`PrimaryRays`]).
    pub fn primary_rays(&self) -> PrimaryRays {
        let (right, up, back) = self.basis();
        let tan_half = (self.fov_y_deg.to_radians() * 0.5).tan();
        let (w, h) = (self.width.max(1) as f32, self.height.max(1) as f32);
        let dx = right * (2.0 * tan_half * self.aspect() / w);
        let dy = -up * (2.0 * tan_half / h);
        let corner = -back - right * (tan_half * self.aspect()) + up * tan_half;
        PrimaryRays {
            origin: self.eye,
            corner,
            dx,
            dy,
        }
    }

    /// The ray from the eye through the pixel-space point `(px, py)` (pixel `(i, j)` is centred
    /// at `(i + 0.5, j + 0.5)`, `j` from the top), with a unit direction. For many rays, use
    /// [`Camera::primary_rays`] once and [`PrimaryRays::ray`] per pixel.
    pub fn primary_ray(&self, px: f32, py: f32) -> Ray {
        self.primary_rays().ray(px, py)
    }
}

/// The primary rays of a camera, with the per-pixel steps precomputed: the direction through
/// `(px, py)` is `normalize(corner + px dx + py dy)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimaryRays {
    /// The eye.
    pub origin: Vec3,
    /// The (unnormalised) direction through the image's top-left corner, pixel-space `(0, 0)`.
    pub corner: Vec3,
    /// The change of direction per pixel to the right.
    pub dx: Vec3,
    /// The change of direction per pixel down.
    pub dy: Vec3,
}

impl PrimaryRays {
    /// The ray through the pixel-space point `(px, py)`, unit direction.
    #[inline]
    pub fn ray(&self, px: f32, py: f32) -> Ray {
        Ray::new(
            self.origin,
            (self.corner + self.dx * px + self.dy * py).normalize(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera {
            eye: Vec3::new(1.0, 2.0, 5.0),
            target: Vec3::new(0.0, 0.5, 0.0),
            up: Vec3::Y,
            fov_y_deg: 50.0,
            width: 640,
            height: 480,
        }
    }

    #[test]
    fn centre_ray_is_the_view_direction() {
        let c = cam();
        let r = c.primary_ray(320.0, 240.0);
        assert_eq!(r.origin, c.eye);
        assert!(
            (r.dir - c.forward()).length() < 1e-6,
            "{} vs {}",
            r.dir,
            c.forward()
        );
        assert!((r.dir.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn pixel_zero_goes_up_left() {
        let c = cam();
        let (right, up, _) = c.basis();
        let r = c.primary_ray(0.5, 0.5);
        assert!(r.dir.dot(right) < 0.0 && r.dir.dot(up) > 0.0, "{}", r.dir);
        // The top edge of the image is fov/2 above the view direction.
        let top = c.primary_ray(320.0, 0.0);
        let angle = top.dir.dot(c.forward()).acos().to_degrees();
        assert!((angle - 25.0).abs() < 1e-3, "{angle}");
        assert!(top.dir.dot(up) > 0.0);
    }

    #[test]
    fn a_default_camera_looks_down_minus_z() {
        let c = Camera {
            eye: Vec3::ZERO,
            target: Vec3::NEG_Z,
            ..Camera::default()
        };
        assert!((c.view_matrix() - Mat4::IDENTITY).abs_diff_eq(Mat4::ZERO, 1e-6));
        let (right, up, back) = c.basis();
        assert_eq!((right, up, back), (Vec3::X, Vec3::Y, Vec3::Z));
    }

    #[test]
    fn world_from_eye_inverts_the_view_matrix() {
        let c = cam();
        let m = c.world_from_eye() * c.view_matrix();
        assert!(m.abs_diff_eq(Mat4::IDENTITY, 1e-5), "{m}");
    }

    #[test]
    fn projection_agrees_with_primary_rays() {
        let c = cam();
        let bounds = Aabb::new(Vec3::splat(-2.0), Vec3::splat(2.0));
        let clip = c.clip_from_world(&bounds);
        for (px, py) in [(0.5, 0.5), (100.25, 400.0), (639.5, 10.0), (320.0, 240.0)] {
            let r = c.primary_ray(px, py);
            let p = clip * (r.origin + r.dir * 4.0).extend(1.0);
            let (x, y, z) = (p.x / p.w, p.y / p.w, p.z / p.w);
            let (ex, ey) = (2.0 * px / 640.0 - 1.0, 1.0 - 2.0 * py / 480.0);
            assert!(
                (x - ex).abs() < 1e-4 && (y - ey).abs() < 1e-4,
                "{x},{y} vs {ex},{ey}"
            );
            assert!((0.0..=1.0).contains(&z), "depth {z}");
        }
    }

    #[test]
    fn validate_rejects_degenerate_cameras() {
        let mut c = cam();
        c.validate("scene.toml: [camera]").unwrap();
        c.target = c.eye;
        let e = c.validate("scene.toml: [camera]").unwrap_err().to_string();
        assert_eq!(
            e,
            "scene.toml: [camera]: the eye and the target are the same point"
        );
        let mut c = cam();
        c.up = c.target - c.eye;
        assert!(c.validate("x").is_err());
        let mut c = cam();
        c.fov_y_deg = 180.0;
        assert!(c.validate("x").is_err());
    }

    #[test]
    fn framing_sees_the_whole_box() {
        let b = Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(3.0, 1.0, 1.0));
        let c = Camera::framing(&b, 40.0, 800, 400);
        let clip = c.clip_from_world(&b);
        for i in 0..8 {
            let p = Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            let q = clip * p.extend(1.0);
            assert!(
                (q.x / q.w).abs() < 1.0 && (q.y / q.w).abs() < 1.0,
                "{p} -> {q}"
            );
        }
    }
}
