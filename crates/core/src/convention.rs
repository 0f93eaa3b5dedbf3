//! Other tools' orientations: where each puts a lat-long map's centre and how it samples cube
//! faces, as turns between its files and mirrorball's world.
//!
//! mirrorball's world is right-handed with +Y up; a lat-long map's centre column looks at -Z
//! with +X to its right, and cube faces follow the OpenGL/Vulkan/KTX face table. Every tool
//! below is taken in the same world (Y up, right-handed: Unity's left-handed +Z is -Z here,
//! Blender's +Z up is +Y as its glTF exporter turns it), and differs only in how its files
//! map onto it:
//!
//! | convention | lat-long centre (right of it) | cube faces |
//! |---|---|---|
//! | mirrorball | -Z (+X) | the KTX table |
//! | three, blender, unity | +X (+Z) | three: sampled at (-x, y, z); unity: at (x, y, -z); blender: none |
//! | cmgen, mitsuba | +Z (-X) | the KTX table (Mitsuba has none) |
//! | bevy | (reads cube maps only) | sampled at (x, y, -z) |
//! | openexr | +Z (-X) | sampled at (x, y, -z), +Z and -Z stored the other way round |
//!
//! OpenEXR's environment maps (ImfEnvmap, `exrenvmap`, files with the `envmap` attribute) show
//! each cube face as seen from the centre, where the KTX table's faces are mirror images: its
//! faces are the KTX table's of the world mirrored in z, with +Z and -Z exchanged (measured
//! with exrenvmap on a map of its own directions: tests/openexr.rs). OpenEXR also places its lat-long
//! and cube texels corner to corner (pixel `x` at `x / (w - 1)` of the turn, not
//! `(x + 0.5) / w`); mirrorball reads them at its own texel centres, at most half a texel
//! away, at the map's edges.
//!
//! Sphere maps, angular probes and octahedral maps are mirrorball's in every convention.

use crate::{EnvMap, Orientation, Projection};
use std::fmt;
use std::str::FromStr;

/// A tool whose files are oriented its own way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Convention {
    /// mirrorball's own (nothing turned).
    #[default]
    Mirrorball,
    /// three.js (r187): lat-long centre +X; cube textures sampled at (-x, y, z).
    Three,
    /// Blender's world (equirectangular environment texture): lat-long centre +X.
    Blender,
    /// Filament's cmgen: lat-long centre +Z.
    Cmgen,
    /// Bevy: cube maps sampled at (x, y, -z).
    Bevy,
    /// Unity's panoramic skybox and cube maps, in its left-handed world.
    Unity,
    /// Mitsuba 3's `envmap` emitter: lat-long centre +Z.
    Mitsuba,
    /// OpenEXR's environment maps (`envmap` attribute, `exrenvmap`): lat-long centre +Z;
    /// cube faces seen from the centre, in a vertical strip.
    OpenExr,
}

const NAMES: [&str; 8] = [
    "mirrorball",
    "three",
    "blender",
    "cmgen",
    "bevy",
    "unity",
    "mitsuba",
    "openexr",
];

impl Convention {
    /// Every convention, in a fixed order.
    pub const ALL: [Convention; 8] = [
        Convention::Mirrorball,
        Convention::Three,
        Convention::Blender,
        Convention::Cmgen,
        Convention::Bevy,
        Convention::Unity,
        Convention::Mitsuba,
        Convention::OpenExr,
    ];

    /// The name as the command line spells it.
    pub fn name(self) -> &'static str {
        NAMES[self as usize]
    }

    /// The turn from a file of this tool's in `projection` to mirrorball's world: reading
    /// such a file with this orientation shows what the tool shows.
    pub fn world_from_file(self, projection: Projection) -> Orientation {
        use Convention as C;
        // centre +X: the file's -Z lands on +X, its +X on +Z
        let centre_x = Orientation::from_yaw_pitch_roll(-90.0, 0.0, 0.0);
        let centre_z = Orientation::from_yaw_pitch_roll(180.0, 0.0, 0.0);
        // (x, y, -z): a turn of 180 degrees after mirroring x
        let flip_z = centre_z.with_mirror_x(true);
        let mirror_x = Orientation::default().with_mirror_x(true);
        match (projection, self) {
            (Projection::LatLong, C::Three | C::Blender | C::Unity) => centre_x,
            (Projection::LatLong, C::Cmgen | C::Mitsuba | C::OpenExr) => centre_z,
            (Projection::Cube, C::Three) => mirror_x,
            (Projection::Cube, C::Bevy | C::Unity | C::OpenExr) => flip_z,
            _ => Orientation::default(),
        }
    }

    /// Whether [`Convention::stored_faces`] changes a map of `projection`.
    pub fn swaps_faces(self, projection: Projection) -> bool {
        self == Convention::OpenExr && projection == Projection::Cube
    }

    /// The faces of a cube map in this convention stored where mirrorball keeps them, or
    /// mirrorball's stored where this convention keeps them (the same exchange both ways):
    /// OpenEXR's +Z and -Z change places, any other map is returned as it is. Reading applies
    /// this to the file's faces before [`Convention::world_from_file`]'s turn; writing, to the
    /// resampled faces.
    pub fn stored_faces(self, map: EnvMap) -> EnvMap {
        if self.swaps_faces(map.projection()) {
            map.with_faces_swapped(4, 5)
        } else {
            map
        }
    }

    /// The turn from mirrorball's world to this tool's file: the inverse of
    /// [`Convention::world_from_file`].
    pub fn file_from_world(self, projection: Projection) -> Orientation {
        self.world_from_file(projection).inverse()
    }
}

/// The orientation to resample with when a file in `from`'s convention and projection is
/// turned by `user` (world from source) and written in `to`'s convention and projection.
pub fn turn(
    from: (Convention, Projection),
    user: &Orientation,
    to: (Convention, Projection),
) -> Orientation {
    to.0.file_from_world(to.1)
        .followed_by(user)
        .followed_by(&from.0.world_from_file(from.1))
}

impl fmt::Display for Convention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown convention name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownConvention(pub String);

impl fmt::Display for UnknownConvention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown convention '{}' (expected one of: {})",
            self.0,
            NAMES.join(", ")
        )
    }
}

impl std::error::Error for UnknownConvention {}

impl FromStr for Convention {
    type Err = UnknownConvention;

    /// Parses a name of [`Convention::ALL`] (ASCII case ignored; `filament` is `cmgen`,
    /// `exrenvmap` is `openexr`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase();
        let lower = match lower.as_str() {
            "filament" => "cmgen".into(),
            "exrenvmap" => "openexr".into(),
            _ => lower,
        };
        NAMES
            .iter()
            .position(|&n| n == lower)
            .map(|k| Convention::ALL[k])
            .ok_or_else(|| UnknownConvention(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn centres_and_samplers_land_where_the_table_says() {
        let ll = Projection::LatLong;
        let ahead = DVec3::new(0.0, 0.0, -1.0);
        let right = DVec3::X;
        // a lat-long file's centre column looks at its -Z, the column right of it at +X
        let three = Convention::Three.world_from_file(ll);
        assert!(close(three.world_dir(ahead), DVec3::X));
        assert!(close(three.world_dir(right), DVec3::Z));
        let mitsuba = Convention::Mitsuba.world_from_file(ll);
        assert!(close(mitsuba.world_dir(ahead), DVec3::Z));
        assert!(close(mitsuba.world_dir(right), -DVec3::X));
        let d = DVec3::new(0.3, -0.4, 0.5);
        let cube = Projection::Cube;
        // the face texel at direction g holds the world at (-gx, gy, gz) for three.js
        let t = Convention::Three.world_from_file(cube);
        assert!(close(t.world_dir(d), DVec3::new(-0.3, -0.4, 0.5)));
        let b = Convention::Bevy.world_from_file(cube);
        assert!(close(b.world_dir(d), DVec3::new(0.3, -0.4, -0.5)));
        for c in Convention::ALL {
            for p in [ll, cube, Projection::Sphere] {
                let o = c.world_from_file(p);
                assert!(
                    close(c.file_from_world(p).world_dir(o.world_dir(d)), d),
                    "{c}"
                );
            }
            assert_eq!(c.name().parse::<Convention>().unwrap(), c);
        }
        assert!(Convention::Cmgen
            .world_from_file(Projection::Sphere)
            .is_identity());
        assert_eq!("filament".parse::<Convention>(), Ok(Convention::Cmgen));
        let e = "maya".parse::<Convention>().unwrap_err().to_string();
        assert!(e.contains("maya") && e.contains("mitsuba"), "{e}");
    }

    #[test]
    fn turn_reads_through_the_input_and_writes_through_the_output() {
        let ll = Projection::LatLong;
        // a three.js lat-long written for Mitsuba: Mitsuba's centre (+Z) must show what
        // three.js showed at +Z, the column right of three.js's centre
        let o = turn(
            (Convention::Three, ll),
            &Orientation::default(),
            (Convention::Mitsuba, ll),
        );
        let ahead = DVec3::new(0.0, 0.0, -1.0);
        // the output file's centre reads the input file's direction right of its centre
        assert!(close(o.source_dir(ahead), DVec3::X));
        let same = turn(
            (Convention::Three, ll),
            &Orientation::default(),
            (Convention::Three, ll),
        );
        assert!(close(
            same.source_dir(DVec3::new(0.3, 0.2, -0.9)),
            DVec3::new(0.3, 0.2, -0.9)
        ));
    }
}
