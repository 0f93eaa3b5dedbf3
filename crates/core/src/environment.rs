//! The environment a render reflects: a map placed in the world, and the maps made from it.
//!
//! The source map keeps its own projection; its [`Orientation`] turns it into the world. The
//! sphere map of a view is made by resampling the source into eye space: texel directions of
//! the sphere map are eye-space reflection vectors, turned to world space by `world_from_eye`
//! before the source is read. Cube and lat-long maps are made in world space.

use crate::{resample, EnvMap, Filter, Orientation, Projection, ResampleOptions};
use glam::{Mat3, Vec3, Vec4};

/// An environment map placed in the world.
#[derive(Clone, Debug)]
pub struct Environment {
    map: EnvMap,
    orientation: Orientation,
    /// `source_from_world` in single precision (mirroring included), for lookups.
    source_from_world: Mat3,
    identity: bool,
    /// The map's [`EnvMap::content_hash`], once asked for.
    hash: std::sync::OnceLock<u64>,
}

impl Environment {
    /// Places `map` in the world turned by `orientation`; builds its mip chain if it has none.
    ///
    /// ```
    /// use mirrorball_core::{Environment, Orientation, Procedural, Projection};
    /// let sky = Procedural::Sky.render(Projection::LatLong, 64, 1, &Orientation::default());
    /// let env = Environment::new(sky, Orientation::from_yaw_pitch_roll(90.0, 0.0, 0.0));
    /// let up = env.lookup(glam::Vec3::Y);
    /// assert!(up.x > 0.0 && up.w == 1.0);
    /// assert_eq!(env.cube_map(16).face_size(0), (16, 16));
    /// ```
    pub fn new(mut map: EnvMap, orientation: Orientation) -> Self {
        if map.levels().len() == 1 {
            map.build_mips();
        }
        let mut m = orientation.rotation.transpose().as_mat3();
        if orientation.mirror_x {
            m = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0)) * m;
        }
        Environment {
            map,
            orientation,
            source_from_world: m,
            identity: orientation.is_identity(),
            hash: std::sync::OnceLock::new(),
        }
    }

    /// The source map's [`EnvMap::content_hash`], computed once.
    pub fn content_hash(&self) -> u64 {
        *self.hash.get_or_init(|| self.map.content_hash())
    }

    /// The source map.
    pub fn map(&self) -> &EnvMap {
        &self.map
    }

    /// How the source is turned into the world.
    pub fn orientation(&self) -> Orientation {
        self.orientation
    }

    /// The same map turned by `orientation` instead.
    pub fn reoriented(&self, orientation: Orientation) -> Environment {
        Environment::new(self.map.clone(), orientation)
    }

    /// Radiance arriving from world direction `d` (bilinear, no intermediate map).
    #[inline]
    pub fn lookup(&self, d: Vec3) -> Vec4 {
        if self.map.projection() == Projection::LatLong {
            let s = if self.identity {
                d
            } else {
                self.source_from_world * d
            };
            return self.map.sample_latlong_dir(s.normalize_or_zero());
        }
        let s = self.orientation.source_dir(d.as_dvec3());
        self.map.sample(s, Filter::Bilinear)
    }

    /// The sphere map (GL_SPHERE_MAP) of the environment for a view turned by
    /// `world_from_eye` (a rotation), at `size` texels. A source that is already a sphere map
    /// is used as it is: a sphere map is valid for the view it was made for, whatever view
    /// then uses it.
    pub fn sphere_map(&self, world_from_eye: Mat3, size: u32) -> EnvMap {
        if self.map.projection() == Projection::Sphere && self.orientation.is_identity() {
            return self.map.clone();
        }
        let world_from_eye = world_from_eye.as_dmat3();
        // source_dir(d_eye) = M R_env^T (world_from_eye d_eye), so the rotation handed to the
        // resampler is eye_from_world R_env
        let orientation = Orientation {
            rotation: world_from_eye.transpose() * self.orientation.rotation,
            mirror_x: self.orientation.mirror_x,
        };
        let opts = ResampleOptions {
            filter: Filter::Bilinear,
            orientation,
        };
        resample(&self.map, Projection::Sphere, size, &opts, &|_| {})
    }

    /// A world-space cube map of the environment with `size`-texel faces and a full mip chain.
    /// A source that is already a cube map in world orientation is used as it is.
    pub fn cube_map(&self, size: u32) -> EnvMap {
        self.world_map(Projection::Cube, size)
    }

    /// A world-space lat-long map of the environment, `2 height` x `height` texels, with a full
    /// mip chain. A source that is already a lat-long map in world orientation is used as it is.
    pub fn latlong_map(&self, height: u32) -> EnvMap {
        self.world_map(Projection::LatLong, height)
    }

    fn world_map(&self, to: Projection, size: u32) -> EnvMap {
        if self.map.projection() == to && self.orientation.is_identity() {
            return self.map.clone();
        }
        let opts = ResampleOptions {
            filter: Filter::Bilinear,
            orientation: self.orientation,
        };
        resample(&self.map, to, size, &opts, &|_| {}).with_mips()
    }
}
