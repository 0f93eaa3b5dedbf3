//! The file of a baked [`Lighting`] (the cache of prefiltered lighting): every level of the
//! chain, the levels made for one roughness, the irradiance cube and SH9, exactly as baked
//! (32-bit floats), with the key of what they were made from and a checksum.
//!
//! Layout, little endian: `MBLIGHT1`, the key (u64), the chain's levels and the exact levels
//! (u32 each); each chain level as its face edge (u32) and `6 n^2` RGBA f32 texels; each exact
//! level as its roughness (f32), face edge and texels; the irradiance cube likewise; the 27 SH
//! coefficients (f64); the [`Hasher64`] of everything before it (u64). A reader checks each
//! declared size against the bytes left before it allocates, and refuses a file of another
//! key or a wrong checksum.

use crate::IoError;
use glam::{DVec3, Vec4};
use mirrorball_core::ibl::{Lighting, Sh9};
use mirrorball_core::{EnvMap, Hasher64, Image, Projection};
use std::path::Path;

const MAGIC: &[u8; 8] = b"MBLIGHT1";

/// The largest face edge a file may declare.
const MAX_FACE: u32 = 1 << 13;

/// The bytes of `lighting` under `key`.
pub fn encode_lighting(lighting: &Lighting, key: u64) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&key.to_le_bytes());
    let levels = lighting.specular_levels();
    let exact = lighting.exact_levels();
    out.extend_from_slice(&(levels.len() as u32).to_le_bytes());
    out.extend_from_slice(&(exact.len() as u32).to_le_bytes());
    let cube = |out: &mut Vec<u8>, m: &EnvMap| {
        out.extend_from_slice(&m.face_size(0).0.to_le_bytes());
        for t in m.base().texels() {
            for v in t.to_array() {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    };
    for m in levels {
        cube(&mut out, m);
    }
    for (r, m) in exact {
        out.extend_from_slice(&r.to_le_bytes());
        cube(&mut out, m);
    }
    cube(&mut out, lighting.irradiance_map());
    for c in lighting.sh().radiance {
        for v in c.to_array() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    let sum = checksum(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

fn checksum(bytes: &[u8]) -> u64 {
    let mut h = Hasher64::new(bytes.len() as u64);
    for c in bytes.chunks(8) {
        let mut w = [0u8; 8];
        w[..c.len()].copy_from_slice(c);
        h.word(u64::from_le_bytes(w));
    }
    h.finish()
}

/// A reader of the file's fields that says where it ends early.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl Reader<'_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], IoError> {
        if self.bytes.len() - self.at < n {
            return Err(IoError::Truncated {
                path: self.path.to_path_buf(),
                what: format!("{what} ends early"),
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    fn u32(&mut self, what: &str) -> Result<u32, IoError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    fn f32(&mut self, what: &str) -> Result<f32, IoError> {
        Ok(f32::from_bits(self.u32(what)?))
    }

    fn corrupt(&self, message: String) -> IoError {
        IoError::Corrupt {
            path: self.path.to_path_buf(),
            message,
        }
    }

    /// A cube map level: its face edge, checked against the bytes left, then its texels.
    fn cube(&mut self, what: &str) -> Result<EnvMap, IoError> {
        let n = self.u32(what)?;
        if n == 0 || n > MAX_FACE {
            return Err(self.corrupt(format!("{what} declares a face of {n} texels")));
        }
        let texels = 6 * n as usize * n as usize;
        let need = texels * 16;
        if self.bytes.len() - self.at < need {
            return Err(IoError::Truncated {
                path: self.path.to_path_buf(),
                what: format!("{what} ({n} texels a face) ends early"),
            });
        }
        let data = self.take(need, what)?;
        let texels: Vec<Vec4> = data
            .chunks_exact(16)
            .map(|c| {
                let f = |k: usize| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().expect("4"));
                Vec4::new(f(0), f(1), f(2), f(3))
            })
            .collect();
        if texels.iter().any(|t| !t.is_finite()) {
            return Err(self.corrupt(format!("{what} holds a non-finite texel")));
        }
        let image = Image::from_texels(n, 6 * n, texels).expect("6 n^2 texels");
        EnvMap::new(Projection::Cube, image).map_err(|e| self.corrupt(format!("{what}: {e}")))
    }
}

/// The lighting in `bytes` (read from `path`), if it was made under `key`.
pub fn decode_lighting(bytes: &[u8], key: u64, path: &Path) -> Result<Lighting, IoError> {
    let mut r = Reader { bytes, at: 0, path };
    if r.take(8, "the header")? != MAGIC {
        return Err(r.corrupt("not a mirrorball lighting file".into()));
    }
    if bytes.len() < 16 {
        return Err(r.corrupt("no key".into()));
    }
    let (body, sum) = bytes.split_at(bytes.len() - 8);
    if checksum(body) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
        return Err(r.corrupt("the checksum does not match".into()));
    }
    let k = u64::from_le_bytes(r.take(8, "the key")?.try_into().expect("8 bytes"));
    if k != key {
        return Err(r.corrupt(format!("made for key {k:016x}, not {key:016x}")));
    }
    let (levels, exact) = (r.u32("the level count")?, r.u32("the exact count")?);
    if levels == 0 || levels > 32 || exact > 64 {
        return Err(r.corrupt(format!("{levels} levels and {exact} exact levels")));
    }
    let specular = (0..levels)
        .map(|k| r.cube(&format!("level {k}")))
        .collect::<Result<Vec<_>, _>>()?;
    let mut made = Vec::new();
    for k in 0..exact {
        let rough = r.f32("an exact level's roughness")?;
        if !(0.0..=1.0).contains(&rough) {
            return Err(r.corrupt(format!("exact level {k} has roughness {rough}")));
        }
        made.push((rough, r.cube(&format!("exact level {k}"))?));
    }
    let irradiance = r.cube("the irradiance cube")?;
    let mut radiance = [DVec3::ZERO; 9];
    for c in &mut radiance {
        let b = r.take(24, "the SH coefficients")?;
        let f = |k: usize| f64::from_le_bytes(b[8 * k..8 * k + 8].try_into().expect("8"));
        *c = DVec3::new(f(0), f(1), f(2));
    }
    if r.at != body.len() {
        return Err(r.corrupt(format!("{} bytes after the data", body.len() - r.at)));
    }
    Ok(Lighting::from_parts(specular, irradiance, Sh9 { radiance }).with_exact(made))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mirrorball_core::ibl::LightingOptions;
    use mirrorball_core::{Orientation, Procedural};

    #[test]
    fn lighting_round_trips_and_damage_is_refused() {
        let sky = Procedural::Sky.render(Projection::LatLong, 32, 1, &Orientation::default());
        let opts = LightingOptions {
            size: 32,
            irradiance_size: 8,
        };
        let l = Lighting::bake(&sky, Orientation::default(), &opts, &[0.3], &|_| {}).unwrap();
        let bytes = encode_lighting(&l, 7);
        let p = Path::new("cache.bin");
        let back = decode_lighting(&bytes, 7, p).unwrap();
        assert_eq!(encode_lighting(&back, 7), bytes);
        assert_eq!(back.exact_levels().len(), 1);
        assert!(decode_lighting(&bytes, 8, p)
            .unwrap_err()
            .to_string()
            .contains("key"));
        for cut in [0, 7, 20, bytes.len() / 2, bytes.len() - 1] {
            assert!(decode_lighting(&bytes[..cut], 7, p).is_err(), "{cut}");
        }
        let mut flipped = bytes.clone();
        flipped[100] ^= 1;
        let e = decode_lighting(&flipped, 7, p).unwrap_err().to_string();
        assert!(e.contains("checksum") && e.contains("cache.bin"), "{e}");
    }
}
