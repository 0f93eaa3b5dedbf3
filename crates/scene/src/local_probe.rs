//! Local probes: cube maps captured at a point of the scene, read with parallax correction.
//!
//! Environment mapping takes the colour from the reflection's direction alone, as if the
//! surroundings were infinitely far away. A local probe also knows roughly where they are:
//! a proxy, a box or a sphere standing for the walls around it. The reflection ray from the
//! shaded point `p` in direction `r` is intersected with the proxy (the far side: `p` is
//! inside it), and the probe's cube map is read in the direction from the probe's position
//! to that hit. Where the walls are the proxy, that is exactly what a ray traced from `p`
//! sees, up to the cube map's resampling.
//!
//! Each probe lights the points inside its influence volume (a box), with a weight that
//! rises from 0 on the box's faces to 1 at `blend_distance` inside them. At a point, the
//! probes' colours are averaged by weight; where the weights add up to less than 1, the
//! global environment makes up the rest. Every weight is continuous, so the result is too,
//! across every border.

use glam::Vec3;

/// The shape a probe's surroundings are taken to have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Proxy {
    /// An axis-aligned box, seen from inside.
    Box {
        /// The corner with the smallest coordinates.
        min: Vec3,
        /// The corner with the largest coordinates.
        max: Vec3,
    },
    /// A sphere, seen from inside.
    Sphere {
        /// Its centre.
        centre: Vec3,
        /// Its radius, above 0.
        radius: f32,
    },
}

impl Proxy {
    /// The distance along the ray `p + t r` (`r` a unit vector) at which it leaves the proxy,
    /// or `None` when it does not (a point outside, looking away).
    pub fn exit(&self, p: Vec3, r: Vec3) -> Option<f32> {
        let t = match *self {
            Proxy::Box { min, max } => {
                let mut t = f32::INFINITY;
                for a in 0..3 {
                    if r[a] != 0.0 {
                        let (t0, t1) = ((min[a] - p[a]) / r[a], (max[a] - p[a]) / r[a]);
                        t = t.min(t0.max(t1));
                    }
                }
                t
            }
            Proxy::Sphere { centre, radius } => {
                let oc = p - centre;
                let b = oc.dot(r);
                let disc = b * b - (oc.length_squared() - radius * radius);
                if disc < 0.0 {
                    return None;
                }
                -b + disc.sqrt()
            }
        };
        (t.is_finite() && t > 0.0).then_some(t)
    }

    /// Whether `p` lies inside (or on) the proxy.
    pub fn contains(&self, p: Vec3) -> bool {
        match *self {
            Proxy::Box { min, max } => p.cmpge(min).all() && p.cmple(max).all(),
            Proxy::Sphere { centre, radius } => p.distance(centre) <= radius,
        }
    }

    /// The smallest box around the proxy.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            Proxy::Box { min, max } => (min, max),
            Proxy::Sphere { centre, radius } => (centre - radius, centre + radius),
        }
    }
}

/// A probe of a scene file's `[[probe]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalProbe {
    /// Its name, for messages and file names (`probe 1` when the entry has none).
    pub name: String,
    /// Where its cube map is captured.
    pub position: Vec3,
    /// The surroundings' shape.
    pub proxy: Proxy,
    /// The box of the points it lights (the proxy's box by default).
    pub influence: (Vec3, Vec3),
    /// How far inside the influence box the weight reaches 1 (0: a step at the faces).
    pub blend_distance: f32,
    /// The file its maps are read from instead of being ray traced (a KTX2 prefiltered chain
    /// or any cube map; a `{face}` pattern names six faces), resolved against the scene
    /// file's folder; see [`LocalProbe::read_file`].
    pub file: Option<String>,
}

impl LocalProbe {
    /// The direction to read the probe's cube map in for the reflection `r` (unit) at `p`:
    /// from the probe's position to where the ray leaves the proxy (`r` itself when
    /// `parallax` is off, or the ray does not leave it).
    pub fn lookup_dir(&self, p: Vec3, r: Vec3, parallax: bool) -> Vec3 {
        if !parallax {
            return r;
        }
        match self.proxy.exit(p, r) {
            Some(t) => {
                let d = p + t * r - self.position;
                if d.length_squared() > 0.0 {
                    d.normalize()
                } else {
                    r
                }
            }
            None => r,
        }
    }

    /// The weight of the probe at `p`: 0 outside the influence box, rising linearly to 1 at
    /// `blend_distance` inside its faces.
    pub fn weight(&self, p: Vec3) -> f32 {
        let (min, max) = self.influence;
        let inside = (p - min).min(max - p).min_element();
        if inside < 0.0 {
            0.0
        } else if self.blend_distance <= 0.0 {
            1.0
        } else {
            (inside / self.blend_distance).min(1.0)
        }
    }
}

/// The weights of `probes` at `p` (in their order) and the weight left to the global
/// environment: the probes' weights scaled to add up to 1 where they add up to more.
pub fn blend_weights(probes: &[LocalProbe], p: Vec3, weights: &mut Vec<f32>) -> f32 {
    weights.clear();
    weights.extend(probes.iter().map(|q| q.weight(p)));
    let sum: f32 = weights.iter().sum();
    if sum > 1.0 {
        weights.iter_mut().for_each(|w| *w /= sum);
        0.0
    } else {
        1.0 - sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> LocalProbe {
        let (min, max) = (Vec3::new(-2.0, -1.0, -3.0), Vec3::new(2.0, 2.0, 3.0));
        LocalProbe {
            name: "room".into(),
            position: Vec3::ZERO,
            proxy: Proxy::Box { min, max },
            influence: (min, max),
            blend_distance: 0.5,
            file: None,
        }
    }

    #[test]
    fn the_lookup_points_at_where_the_ray_meets_the_walls() {
        let probe = room();
        // from (1, 0, 0) straight up: the ceiling at (1, 2, 0), seen from the origin
        let d = probe.lookup_dir(Vec3::X, Vec3::Y, true);
        assert!(
            (d - Vec3::new(1.0, 2.0, 0.0).normalize()).length() < 1e-6,
            "{d}"
        );
        assert_eq!(probe.lookup_dir(Vec3::X, Vec3::Y, false), Vec3::Y);
        // from the probe's own position nothing changes
        let r = Vec3::new(0.3, -0.4, 0.5).normalize();
        assert!((probe.lookup_dir(Vec3::ZERO, r, true) - r).length() < 1e-6);
        let sphere = LocalProbe {
            proxy: Proxy::Sphere {
                centre: Vec3::ZERO,
                radius: 2.0,
            },
            ..room()
        };
        let d = sphere.lookup_dir(Vec3::X, Vec3::Y, true);
        assert!(
            (d - Vec3::new(1.0, 3f32.sqrt(), 0.0).normalize()).length() < 1e-6,
            "{d}"
        );
    }

    #[test]
    fn weights_are_continuous_and_fall_back_to_the_environment() {
        let probe = room();
        assert_eq!(probe.weight(Vec3::new(0.0, 0.0, 10.0)), 0.0);
        assert_eq!(probe.weight(Vec3::ZERO), 1.0);
        // 0.25 inside the +X face, half the blend distance
        assert!((probe.weight(Vec3::new(1.75, 0.0, 0.0)) - 0.5).abs() < 1e-6);
        let mut w = Vec::new();
        let rest = blend_weights(
            std::slice::from_ref(&probe),
            Vec3::new(1.75, 0.0, 0.0),
            &mut w,
        );
        assert!((rest - 0.5).abs() < 1e-6);
        let rest = blend_weights(&[probe.clone(), probe], Vec3::ZERO, &mut w);
        assert_eq!((rest, w[0], w[1]), (0.0, 0.5, 0.5));
    }
}
