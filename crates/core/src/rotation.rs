//! Rotating and mirroring environments.
//!
//! A rotation given as yaw, pitch and roll in degrees is `R = Ry(yaw) Rx(pitch) Rz(roll)`, each
//! a right-handed turn about the world axis: positive yaw turns the environment
//! counter-clockwise seen from above (what was straight ahead at -Z moves to the left, towards
//! -X), positive pitch lifts what was ahead towards +Y, positive roll turns the scene
//! counter-clockwise as the default camera sees it. Rotating a map by `R` moves the content seen
//! in direction `a` to direction `R a`.
//!
//! Mirroring negates world X, for maps authored for a left-handed world (some DirectX-era
//! tools); mirrorball never guesses handedness, it only mirrors when asked.

use glam::{DMat3, DVec3};

/// How an environment is turned before use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orientation {
    /// `world_from_source`: the rotation applied to the environment.
    pub rotation: DMat3,
    /// Negate X of the source's own frame (opposite handedness).
    pub mirror_x: bool,
}

impl Default for Orientation {
    fn default() -> Self {
        Orientation {
            rotation: DMat3::IDENTITY,
            mirror_x: false,
        }
    }
}

impl Orientation {
    /// The rotation `Ry(yaw) Rx(pitch) Rz(roll)`, angles in degrees.
    pub fn from_yaw_pitch_roll(yaw: f64, pitch: f64, roll: f64) -> Self {
        let r = DMat3::from_rotation_y(yaw.to_radians())
            * DMat3::from_rotation_x(pitch.to_radians())
            * DMat3::from_rotation_z(roll.to_radians());
        Orientation {
            rotation: r,
            mirror_x: false,
        }
    }

    /// The same orientation, mirrored or not.
    pub fn with_mirror_x(mut self, mirror_x: bool) -> Self {
        self.mirror_x = mirror_x;
        self
    }

    /// True when nothing is turned or mirrored.
    pub fn is_identity(&self) -> bool {
        !self.mirror_x && self.rotation == DMat3::IDENTITY
    }

    /// The world direction of source direction `s`: the inverse of [`Orientation::source_dir`].
    #[inline]
    pub fn world_dir(&self, s: DVec3) -> DVec3 {
        let mut m = s;
        if self.mirror_x {
            m.x = -m.x;
        }
        self.rotation * m
    }

    /// The orientation that looks up `next`'s source direction of this one's:
    /// `self.followed_by(next).source_dir(d) == next.source_dir(self.source_dir(d))`.
    pub fn followed_by(&self, next: &Orientation) -> Orientation {
        // with F the mirror of X: F_n R_n^T F_s R_s^T = (F_n F_s) (F_s R_n F_s)^T R_s^T
        let f = if self.mirror_x {
            DMat3::from_diagonal(DVec3::new(-1.0, 1.0, 1.0))
        } else {
            DMat3::IDENTITY
        };
        Orientation {
            rotation: self.rotation * (f * next.rotation * f),
            mirror_x: self.mirror_x != next.mirror_x,
        }
    }

    /// The orientation that undoes this one: its `world_dir` is this one's `source_dir`.
    pub fn inverse(&self) -> Orientation {
        // (R F)^-1 = F R^T = (F R^T F) F
        let f = if self.mirror_x {
            DMat3::from_diagonal(DVec3::new(-1.0, 1.0, 1.0))
        } else {
            DMat3::IDENTITY
        };
        Orientation {
            rotation: f * self.rotation.transpose() * f,
            mirror_x: self.mirror_x,
        }
    }

    /// The direction to look up in the source for world direction `d`.
    #[inline]
    pub fn source_dir(&self, d: DVec3) -> DVec3 {
        let mut s = self.rotation.transpose() * d;
        if self.mirror_x {
            s.x = -s.x;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientations_compose_in_order() {
        let a = Orientation::from_yaw_pitch_roll(30.0, 10.0, -5.0).with_mirror_x(true);
        let b = Orientation::from_yaw_pitch_roll(-70.0, 45.0, 20.0);
        for (x, y) in [(a, b), (b, a), (a, a), (b, b)] {
            let d = DVec3::new(0.3, -0.5, 0.8).normalize();
            let want = y.source_dir(x.source_dir(d));
            let got = x.followed_by(&y).source_dir(d);
            assert!((want - got).length() < 1e-12, "{want} {got}");
            assert!((x.world_dir(x.source_dir(d)) - d).length() < 1e-12);
        }
    }

    #[test]
    fn yaw_moves_front_to_the_left() {
        let o = Orientation::from_yaw_pitch_roll(90.0, 0.0, 0.0);
        let moved = o.rotation * DVec3::NEG_Z;
        assert!((moved - DVec3::NEG_X).length() < 1e-12, "{moved}");
        // the world direction -X now shows what the source had at -Z
        assert!((o.source_dir(DVec3::NEG_X) - DVec3::NEG_Z).length() < 1e-12);
    }

    #[test]
    fn pitch_lifts_front() {
        let o = Orientation::from_yaw_pitch_roll(0.0, 90.0, 0.0);
        assert!((o.rotation * DVec3::NEG_Z - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn mirror_negates_x() {
        let o = Orientation::default().with_mirror_x(true);
        assert_eq!(
            o.source_dir(DVec3::new(1.0, 2.0, 3.0)),
            DVec3::new(-1.0, 2.0, 3.0)
        );
    }
}
