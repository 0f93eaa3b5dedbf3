//! The viewer's camera: an orbit around a target, turned by dragging and scripts, and the
//! camera it gives for a window size.

use glam::Vec3;
use mirrorball_scene::Camera;

/// The camera on its orbit around a target (+Y up).
#[derive(Clone, Copy, Debug)]
pub(super) struct Orbit {
    target: Vec3,
    pub(super) distance: f32,
    yaw: f32,
    pitch: f32,
    pub(super) fov: f32,
}

impl Orbit {
    pub(super) fn from_camera(c: &Camera) -> Orbit {
        let d = c.eye - c.target;
        let distance = d.length().max(1e-4);
        Orbit {
            target: c.target,
            distance,
            yaw: d.x.atan2(d.z),
            pitch: (d.y / distance).clamp(-1.0, 1.0).asin(),
            fov: c.fov_y_deg,
        }
    }

    pub(super) fn camera(&self, width: u32, height: u32) -> Camera {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        Camera {
            eye: self.target + dir * self.distance,
            target: self.target,
            up: Vec3::Y,
            fov_y_deg: self.fov,
            width: width.max(1),
            height: height.max(1),
        }
    }

    pub(super) fn turn(&mut self, yaw_deg: f32, pitch_deg: f32) {
        self.yaw += yaw_deg.to_radians();
        let limit = 89.0f32.to_radians();
        self.pitch = (self.pitch + pitch_deg.to_radians()).clamp(-limit, limit);
    }

    pub(super) fn pan(&mut self, right: f32, up: f32) {
        let c = self.camera(1, 1);
        let f = (c.target - c.eye).normalize();
        let r = f.cross(Vec3::Y).normalize_or_zero();
        let u = r.cross(f);
        self.target += (r * right + u * up) * self.distance;
    }
}
