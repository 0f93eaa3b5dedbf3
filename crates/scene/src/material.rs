//! Materials: a base colour (optionally textured) and how the environment's reflection is
//! combined with it.
//!
//! [`Blend`] is the closed set of combinations from the lecture notes' shaders, with `surface`
//! the base colour at the hit (factor times texture) and `env` the environment in the
//! reflection direction:
//!
//! | blend | result | origin |
//! |-------|--------|--------|
//! | `env` | `env` | a perfect mirror: the environment alone |
//! | `add:K` | `surface + K env` | the sphere-map fragment shader, `color + env * 0.4` (default `K = 0.4`) |
//! | `mix:K` | `surface (1 - K) + env K` | the cube-map fragment shader, `mix(base, cube, 0.8)` (default `K = 0.8`) |
//! | `multiply` | `env * surface` | "env map * surface color = reflection mapping" |
//! | `pbr` | the glTF metallic-roughness model ([`mirrorball_core::ibl::brdf`]) | rough metal, plastic and matte surfaces lit by the environment |
//!
//! With `pbr`, the material's `metallic` and `roughness` (and their texture, glTF's blue and
//! green channels) apply; a material that is not a mirror is Lambertian alone, lit by the
//! environment's irradiance. As a plain blend of two colours (`Blend::apply`) `pbr` is the
//! mirror: renderers shade it with [`Material::pbr_at`] instead.
//!
//! With `fresnel`, a renderer weighs the reflection by Schlick's approximation with the blend's
//! weight as the reflectance at normal incidence (`K` for add and mix, 1 for env and
//! multiply): `w(cos) = K + (1 - K)(1 - cos)^5`.

use crate::texture::sample_bilinear_repeat;
use glam::{Vec2, Vec4};
use mirrorball_core::ibl::brdf::Pbr;
use mirrorball_core::Image;
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

/// The default `K` of `add`: the sphere-map shader's `env * 0.4`.
pub const ADD_DEFAULT: f32 = 0.4;
/// The default `K` of `mix`: the cube-map shader's `reflect_factor = 0.8`.
pub const MIX_DEFAULT: f32 = 0.8;

/// How the environment's reflection combines with the surface colour (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Blend {
    /// A perfect mirror: the environment alone (the default).
    #[default]
    Env,
    /// `surface + env * k`.
    Add(f32),
    /// `mix(surface, env, k)`, `k` in `[0, 1]`.
    Mix(f32),
    /// `env * surface`.
    Multiply,
    /// The glTF metallic-roughness model.
    Pbr,
}

impl Blend {
    /// Combines a surface colour and an environment sample (colour channels; alpha is the
    /// surface's). Without Fresnel weighting: see [`Blend::apply_weighted`].
    pub fn apply(self, surface: Vec4, env: Vec4) -> Vec4 {
        self.apply_weighted(surface, env, self.weight())
    }

    /// Like [`Blend::apply`] with the reflection weight `w` in place of `k` (1 for env and
    /// multiply scale the environment by `w`).
    pub fn apply_weighted(self, surface: Vec4, env: Vec4, w: f32) -> Vec4 {
        let (s, e) = (surface.truncate(), env.truncate());
        let c = match self {
            Blend::Env | Blend::Pbr => e * w,
            Blend::Add(_) => s + e * w,
            Blend::Mix(_) => s.lerp(e, w),
            Blend::Multiply => e * s * w,
        };
        c.extend(surface.w)
    }

    /// The reflection weight: `k` for add and mix, 1 for env and multiply.
    pub fn weight(self) -> f32 {
        match self {
            Blend::Env | Blend::Multiply | Blend::Pbr => 1.0,
            Blend::Add(k) | Blend::Mix(k) => k,
        }
    }

    /// Schlick's Fresnel weight for `cos_theta = -e . n` (clamped to `[0, 1]`), with
    /// [`Blend::weight`] as the reflectance at normal incidence.
    pub fn fresnel_weight(self, cos_theta: f32) -> f32 {
        let k = self.weight();
        let m = 1.0 - cos_theta.clamp(0.0, 1.0);
        k + (1.0 - k) * m * m * m * m * m
    }
}

impl fmt::Display for Blend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Blend::Env => f.write_str("env"),
            Blend::Add(k) => write!(f, "add:{k}"),
            Blend::Mix(k) => write!(f, "mix:{k}"),
            Blend::Multiply => f.write_str("multiply"),
            Blend::Pbr => f.write_str("pbr"),
        }
    }
}

impl FromStr for Blend {
    type Err = String;

    /// `env`, `add`, `add:K` (K >= 0), `mix`, `mix:K` (K in [0, 1]), `multiply` or `pbr`, in
    /// any case.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        let (name, k) = match lower.split_once(':') {
            Some((n, k)) => (n, Some(k)),
            None => (lower.as_str(), None),
        };
        let expected = "expected env, add[:K], mix[:K], multiply or pbr";
        let factor = |default: f32, max: f32| -> Result<f32, String> {
            let Some(k) = k else { return Ok(default) };
            match k.trim().parse::<f32>() {
                Ok(v) if v.is_finite() && (0.0..=max).contains(&v) => Ok(v),
                _ if max == 1.0 => Err(format!("blend '{s}': K must be a number from 0 to 1")),
                _ => Err(format!("blend '{s}': K must be a number of at least 0")),
            }
        };
        let no_factor = |b: Blend| match k {
            None => Ok(b),
            Some(_) => Err(format!(
                "blend '{s}': '{name}' takes no factor ({expected})"
            )),
        };
        match name {
            "env" => no_factor(Blend::Env),
            "multiply" => no_factor(Blend::Multiply),
            "pbr" => no_factor(Blend::Pbr),
            "add" => factor(ADD_DEFAULT, f32::MAX).map(Blend::Add),
            "mix" => factor(MIX_DEFAULT, 1.0).map(Blend::Mix),
            _ => Err(format!("unknown blend '{s}' ({expected})")),
        }
    }
}

/// A surface's material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Linear-light RGBA base colour (glTF's `baseColorFactor`); multiplies the texture.
    pub base_color: Vec4,
    /// Base colour texture (linear light), sampled at the mesh's texture coordinates.
    pub base_texture: Option<Arc<Image>>,
    /// How the reflection combines with the base colour.
    pub blend: Blend,
    /// Weigh the reflection by Schlick's Fresnel term (see the module docs).
    pub fresnel: bool,
    /// Whether the surface reflects at all. A non-mirror is matte: it shows its base colour
    /// alone, whatever the blend (a floor, a backdrop); with `pbr` it is Lambertian, lit by
    /// the environment.
    pub mirror: bool,
    /// Metalness for `pbr`, 0 to 1 (glTF's `metallicFactor`, default 1); multiplies the
    /// texture's blue channel.
    pub metallic: f32,
    /// Perceptual roughness for `pbr`, 0 to 1 (glTF's `roughnessFactor`, default 1;
    /// `alpha = roughness^2`); multiplies the texture's green channel.
    pub roughness: f32,
    /// glTF's metallic-roughness texture (linear): green roughness, blue metalness.
    pub metallic_roughness_texture: Option<Arc<Image>>,
}

impl Default for Material {
    /// White, untextured, a perfect mirror (`Blend::Env`), no Fresnel.
    fn default() -> Self {
        Material {
            base_color: Vec4::ONE,
            base_texture: None,
            blend: Blend::Env,
            fresnel: false,
            mirror: true,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
        }
    }
}

impl Material {
    /// The base colour at texture coordinates `uv`: `base_color` times the bilinear, repeating
    /// texture sample (`v = 0` the top row of the image; see [`crate::texture`]).
    #[inline]
    pub fn base_color_at(&self, uv: Vec2) -> Vec4 {
        match &self.base_texture {
            Some(t) => self.base_color * sample_bilinear_repeat(t, uv),
            None => self.base_color,
        }
    }

    /// The material model at texture coordinates `uv` (for `pbr`).
    #[inline]
    pub fn pbr_at(&self, uv: Vec2) -> Pbr {
        let (mut metallic, mut roughness) = (self.metallic, self.roughness);
        if let Some(t) = &self.metallic_roughness_texture {
            let s = sample_bilinear_repeat(t, uv);
            roughness *= s.y;
            metallic *= s.z;
        }
        Pbr {
            base: self.base_color_at(uv).truncate(),
            metallic: metallic.clamp(0.0, 1.0),
            roughness: roughness.clamp(0.0, 1.0),
            specular: self.mirror,
        }
    }

    /// Checks the factors of `pbr`: metallic and roughness from 0 to 1 (NaN refused); the
    /// message names the key.
    pub fn check_factors(&self) -> Result<(), String> {
        for (key, v) in [("metallic", self.metallic), ("roughness", self.roughness)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{key} {v} is not a number from 0 to 1"));
            }
        }
        Ok(())
    }

    /// The shaded colour of a surface point: `base_color_at(uv)` combined with `env` by the
    /// blend (Fresnel-weighted at `cos_theta` when `fresnel` is set), or the base colour alone
    /// when the material is not a mirror. Alpha is 1.
    pub fn shade(&self, uv: Vec2, env: Vec4, cos_theta: f32) -> Vec4 {
        let surface = self.base_color_at(uv);
        let c = if !self.mirror {
            surface
        } else if self.fresnel {
            self.blend
                .apply_weighted(surface, env, self.blend.fresnel_weight(cos_theta))
        } else {
            self.blend.apply(surface, env)
        };
        c.truncate().extend(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blends_parse_and_print() {
        assert_eq!("env".parse::<Blend>().unwrap(), Blend::Env);
        assert_eq!("add:0.4".parse::<Blend>().unwrap(), Blend::Add(0.4));
        assert_eq!("add".parse::<Blend>().unwrap(), Blend::Add(0.4));
        assert_eq!("Mix:0.8".parse::<Blend>().unwrap(), Blend::Mix(0.8));
        assert_eq!("mix".parse::<Blend>().unwrap(), Blend::Mix(0.8));
        assert_eq!("multiply".parse::<Blend>().unwrap(), Blend::Multiply);
        for b in [
            Blend::Env,
            Blend::Add(1.5),
            Blend::Mix(0.25),
            Blend::Multiply,
        ] {
            assert_eq!(b.to_string().parse::<Blend>().unwrap(), b);
        }
        assert_eq!("PBR".parse::<Blend>().unwrap(), Blend::Pbr);
        assert_eq!(Blend::Pbr.to_string(), "pbr");
        for bad in [
            "mirror", "mix:2", "mix:x", "add:-1", "env:1", "add:nan", "pbr:1",
        ] {
            assert!(bad.parse::<Blend>().is_err(), "{bad}");
        }
        let e = "shiny".parse::<Blend>().unwrap_err();
        assert!(e.contains("shiny") && e.contains("multiply"), "{e}");
    }

    #[test]
    fn blends_follow_the_seed_shaders() {
        let s = Vec4::new(0.5, 0.25, 0.0, 1.0);
        let e = Vec4::new(1.0, 1.0, 0.5, 1.0);
        let rgb = |v: Vec4| v.truncate();
        assert_eq!(rgb(Blend::Env.apply(s, e)), rgb(e));
        assert!((rgb(Blend::Add(0.4).apply(s, e)) - (rgb(s) + rgb(e) * 0.4)).length() < 1e-6);
        assert!((rgb(Blend::Mix(0.8).apply(s, e)) - (rgb(s) * 0.2 + rgb(e) * 0.8)).length() < 1e-6);
        assert_eq!(rgb(Blend::Multiply.apply(s, e)), rgb(e) * rgb(s));
        // Fresnel: k head-on, 1 at grazing.
        assert!((Blend::Mix(0.1).fresnel_weight(1.0) - 0.1).abs() < 1e-6);
        assert!((Blend::Mix(0.1).fresnel_weight(0.0) - 1.0).abs() < 1e-6);
        assert_eq!(Blend::Env.fresnel_weight(0.3), 1.0);
    }

    #[test]
    fn textured_material_multiplies_the_factor() {
        let tex = Image::from_texels(1, 1, vec![Vec4::new(0.5, 1.0, 1.0, 1.0)]).unwrap();
        let m = Material {
            base_color: Vec4::new(1.0, 0.5, 1.0, 1.0),
            base_texture: Some(Arc::new(tex)),
            blend: Blend::Mix(0.5),
            ..Material::default()
        };
        assert_eq!(
            m.base_color_at(Vec2::new(0.3, 0.7)),
            Vec4::new(0.5, 0.5, 1.0, 1.0)
        );
        let c = m.shade(Vec2::ZERO, Vec4::ZERO, 1.0);
        assert!((c - Vec4::new(0.25, 0.25, 0.5, 1.0)).length() < 1e-6);
        let matte = Material {
            mirror: false,
            ..m.clone()
        };
        assert_eq!(
            matte.shade(Vec2::ZERO, Vec4::ONE, 1.0),
            Vec4::new(0.5, 0.5, 1.0, 1.0)
        );
    }
}
