//! A scene file's `[[probe]]` entries (SCENE_FORMAT.md, "Probes"), read and checked: each
//! error names the scene file, the entry's line and the entry.

use crate::local_probe::{LocalProbe, Proxy};
use crate::SceneError;
use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ProbeSpec {
    name: Option<String>,
    position: Spanned<[f32; 3]>,
    #[serde(rename = "box")]
    boxed: Option<BoxSpec>,
    sphere: Option<SphereSpec>,
    influence: Option<BoxSpec>,
    blend_distance: Option<f32>,
    file: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxSpec {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SphereSpec {
    centre: [f32; 3],
    radius: f32,
}

/// The probes of `specs`, checked; `line_of` gives the line of a byte offset of the file, and
/// their files are resolved against `base`, the scene file's folder.
pub(crate) fn probes(
    specs: &[ProbeSpec],
    file: &str,
    base: &std::path::Path,
    line_of: &dyn Fn(usize) -> usize,
) -> Result<Vec<LocalProbe>, SceneError> {
    specs
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let name = s.name.clone().unwrap_or_else(|| format!("probe {}", k + 1));
            let context = format!(
                "{file}: line {}: [[probe]] {} ({name})",
                line_of(s.position.span().start),
                k + 1
            );
            probe(s, name, &context, base)
        })
        .collect()
}

fn bad(context: &str, message: String) -> SceneError {
    SceneError::Invalid {
        context: context.to_string(),
        message,
    }
}

fn finite(v: &[f32], what: &str, context: &str) -> Result<(), SceneError> {
    if v.iter()
        .all(|x| x.is_finite() && x.abs() <= crate::MAX_COORDINATE)
    {
        Ok(())
    } else {
        Err(bad(
            context,
            format!(
                "{what} must be finite numbers within {:e}",
                crate::MAX_COORDINATE
            ),
        ))
    }
}

/// A box's corners, refused when it has no volume.
fn corners(b: &BoxSpec, what: &str, context: &str) -> Result<(Vec3, Vec3), SceneError> {
    finite(&b.min, &format!("{what} min"), context)?;
    finite(&b.max, &format!("{what} max"), context)?;
    let (min, max) = (Vec3::from(b.min), Vec3::from(b.max));
    if min.cmpge(max).any() {
        return Err(bad(
            context,
            format!(
                "{what} has zero size: min {:?} must be below max {:?} on every axis",
                b.min, b.max
            ),
        ));
    }
    Ok((min, max))
}

fn probe(
    s: &ProbeSpec,
    name: String,
    context: &str,
    base: &std::path::Path,
) -> Result<LocalProbe, SceneError> {
    let position = *s.position.get_ref();
    finite(&position, "position", context)?;
    let position = Vec3::from(position);
    let proxy = match (&s.boxed, &s.sphere) {
        (Some(b), None) => {
            let (min, max) = corners(b, "the box", context)?;
            Proxy::Box { min, max }
        }
        (None, Some(sp)) => {
            finite(&sp.centre, "the sphere's centre", context)?;
            if !(sp.radius.is_finite() && sp.radius > 0.0) {
                return Err(bad(
                    context,
                    format!("the sphere's radius must be above 0 (it is {})", sp.radius),
                ));
            }
            Proxy::Sphere {
                centre: Vec3::from(sp.centre),
                radius: sp.radius,
            }
        }
        (None, None) => {
            return Err(bad(
                context,
                "a probe needs a proxy: box = { min = [..], max = [..] } or sphere = { centre \
                 = [..], radius = R }"
                    .to_string(),
            ))
        }
        (Some(_), Some(_)) => {
            return Err(bad(
                context,
                "a probe has one proxy: a box or a sphere, not both".to_string(),
            ))
        }
    };
    if !proxy.contains(position) {
        return Err(bad(
            context,
            format!(
                "the position {:?} is outside the probe's proxy: the probe must stand inside \
                 the walls it stands for",
                position.to_array()
            ),
        ));
    }
    let influence = match &s.influence {
        Some(b) => corners(b, "the influence volume", context)?,
        None => proxy.bounds(),
    };
    let blend_distance = s.blend_distance.unwrap_or(0.0);
    if !(blend_distance.is_finite() && blend_distance >= 0.0) {
        return Err(bad(
            context,
            format!("blend_distance must be 0 or more (it is {blend_distance})"),
        ));
    }
    let file = match s.file.as_deref() {
        Some("") => return Err(bad(context, "file is empty".to_string())),
        Some(f) => Some(base.join(f).to_string_lossy().into_owned()),
        None => None,
    };
    Ok(LocalProbe {
        name,
        position,
        proxy,
        influence,
        blend_distance,
        file,
    })
}
