//! KTX2 files: what mirrorball writes reads back texel for texel, parses with the `ktx2`
//! crate (the reader Bevy uses) with the fields the specification and `ktx validate` ask for,
//! and hostile files are refused before anything is allocated for their texels.

use glam::Vec4;
use mirrorball_core::{EnvMap, Projection};
use mirrorball_io::ktx2::{decode, encode, Texture};
use mirrorball_io::GpuFormat;
use std::path::Path;

/// A cube map with a full chain of distinct texels (values from 1/64 to 1000).
fn cube(n: u32) -> EnvMap {
    let map = EnvMap::from_fn(Projection::Cube, n, &|_| {}, |face, i, j, w, _| {
        let k = (face as u32 * w * w + j * w + i) as f32;
        Vec4::new(
            1.0 / 64.0 + k,
            0.5 + (k * 0.37) % 3.0,
            1000.0 / (1.0 + k),
            0.75,
        )
    });
    map.with_mips()
}

/// The texels as the format stores them (what a file must give back exactly).
fn stored(format: GpuFormat, texels: &[Vec4]) -> Vec<Vec4> {
    let mut b = Vec::new();
    format.encode(texels, &mut b);
    format.decode(&b)
}

#[test]
fn cube_maps_round_trip_in_every_format_with_and_without_zstd() {
    let map = cube(16);
    for format in GpuFormat::ALL.into_iter().filter(|f| !f.is_block()) {
        for zstd in [false, true] {
            let mut tex = Texture::from_cube(&map, format);
            tex.zstd = zstd;
            tex.set_text("mirrorball.schedule", "linear");
            let bytes = encode(&tex);
            let back = decode(&bytes, Path::new("t.ktx2"), u64::MAX).unwrap();
            assert_eq!(back.format, format);
            assert_eq!(back.zstd, zstd);
            assert_eq!(back.levels.len(), 5);
            assert_eq!(back.text("mirrorball.schedule"), Some("linear"));
            assert_eq!(back.text("KTXorientation"), Some("rd"));
            for (k, faces) in back.levels.iter().enumerate() {
                assert_eq!(faces.len(), 6);
                for (f, img) in faces.iter().enumerate() {
                    let want = stored(format, map.face(k, f as u8).texels());
                    assert_eq!(&want[..], img.texels(), "{format:?} level {k} face {f}");
                }
            }
            let cube = back.to_cube().unwrap();
            assert_eq!(cube.levels().len(), 5);
        }
    }
}

#[test]
fn files_parse_with_the_ktx2_crate_as_the_specification_lays_them_out() {
    let map = cube(8);
    for format in GpuFormat::ALL {
        for zstd in [false, true] {
            let mut tex = Texture::from_cube(&map, format);
            tex.zstd = zstd;
            let bytes = encode(&tex);
            let r = ktx2::Reader::new(&bytes[..]).unwrap();
            let h = r.header();
            assert_eq!(
                h.format.map(|f| f.value()),
                Some(mirrorball_io::ktx2::vk_format(format))
            );
            assert_eq!((h.pixel_width, h.pixel_height, h.pixel_depth), (8, 8, 0));
            assert_eq!((h.layer_count, h.face_count, h.level_count), (0, 6, 4));
            assert_eq!(h.supercompression_scheme.is_some(), zstd);
            let texel = format.texel_bytes();
            let mut last_offset = u64::MAX;
            for (k, level) in r.levels().enumerate() {
                let n = 8u32 >> k;
                let bytes_n = 6 * format.image_bytes(n, n) as usize;
                assert_eq!(level.uncompressed_byte_length as usize, bytes_n);
                if !zstd {
                    assert_eq!(level.data.len(), bytes_n);
                }
                let offset = level.data.as_ptr() as u64 - bytes.as_ptr() as u64;
                // level data run from the smallest level up, aligned to the texel and 4
                assert!(offset < last_offset, "level {k}");
                if !zstd {
                    assert_eq!(offset % texel.max(4) as u64, 0, "level {k}");
                }
                last_offset = offset;
            }
            // the value is NUL-terminated, as the specification asks
            let writer = r.writer().map(|w| w.trim_end_matches('\0'));
            assert_eq!(
                writer,
                Some(concat!("mirrorball ", env!("CARGO_PKG_VERSION")))
            );
            let keys: Vec<String> = r.key_value_data().map(|(k, _)| k.to_string()).collect();
            let mut sorted = keys.clone();
            sorted.sort();
            assert_eq!(keys, sorted);
            assert!(keys.contains(&"KTXorientation".to_string()));
            // the descriptor: total size then its block size, RGBSDA, BT.709, linear
            let dfd_offset = u32::from_le_bytes(bytes[48..52].try_into().unwrap()) as usize;
            let dfd_len = u32::from_le_bytes(bytes[52..56].try_into().unwrap()) as usize;
            assert_eq!(dfd_offset, 80 + 24 * 4);
            let word = |k: usize| {
                u32::from_le_bytes(
                    bytes[dfd_offset + 4 * k..dfd_offset + 4 * k + 4]
                        .try_into()
                        .unwrap(),
                )
            };
            assert_eq!(word(0) as usize, dfd_len);
            assert_eq!(word(2) >> 16, dfd_len as u32 - 4);
            let model = if format.is_block() { 133 } else { 1 };
            assert_eq!(word(3), 0x0001_0100 | model);
            assert_eq!(word(5) as usize, texel);
        }
    }
}

#[test]
fn the_descriptor_of_half_floats_is_the_one_ktx_software_writes() {
    let tex = Texture::from_cube(&cube(1), GpuFormat::Rgba16f);
    let bytes = encode(&tex);
    let words: Vec<u32> = bytes[104..104 + 92]
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let want = [
        0x5C,
        0,
        0x0058_0002,
        0x0001_0101,
        0,
        8,
        0, //
        0xC00F_0000,
        0,
        0xBF80_0000,
        0x3F80_0000, //
        0xC10F_0010,
        0,
        0xBF80_0000,
        0x3F80_0000, //
        0xC20F_0020,
        0,
        0xBF80_0000,
        0x3F80_0000, //
        0xCF0F_0030,
        0,
        0xBF80_0000,
        0x3F80_0000,
    ];
    assert_eq!(words, want);
    if GpuFormat::Bc6h.can_encode() {
        let bytes = encode(&Texture::from_cube(&cube(4), GpuFormat::Bc6h));
        let at = 80 + 24 * 3;
        let words: Vec<u32> = bytes[at..at + 44]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let want = [
            0x2C,
            0,
            0x0028_0002,
            0x0001_0185,
            0x0303,
            16,
            0, //
            0x807F_0000,
            0,
            0,
            0x3F80_0000,
        ];
        assert_eq!(words, want);
    }
}

#[test]
fn hostile_ktx2_files_are_refused_with_a_reason() {
    let map = cube(8);
    let good = encode(&Texture::from_cube(&map, GpuFormat::Rgba16f));
    let p = Path::new("bad.ktx2");
    // every truncation
    for len in (0..good.len()).step_by(7) {
        assert!(decode(&good[..len], p, u64::MAX).is_err(), "{len}");
    }
    let set = |at: usize, v: u32| {
        let mut b = good.clone();
        b[at..at + 4].copy_from_slice(&v.to_le_bytes());
        b
    };
    let msg = |b: Vec<u8>| decode(&b, p, 1 << 28).unwrap_err().to_string();
    // an absurd size: refused by the texel limit before any allocation
    assert!(msg(set(20, 1 << 30)).contains("limit") || msg(set(20, 1 << 30)).contains("square"));
    let huge = {
        let mut b = set(20, 1 << 20);
        b[24..28].copy_from_slice(&(1u32 << 20).to_le_bytes());
        b
    };
    assert!(msg(huge).contains("over the limit"));
    assert!(msg(set(12, 37)).contains("texel format 37 is not read"));
    assert!(msg(set(16, 1)).contains("typeSize"));
    assert!(msg(set(36, 5)).contains("faces"));
    assert!(msg(set(40, 9)).contains("levels"));
    assert!(msg(set(44, 1)).contains("supercompression scheme 1"));
    // a level's offset past the end of the file
    assert!(msg(set(80, 0xFFFF_FFF0)).contains("past the end"));
    // a level whose length does not match its size
    assert!(msg(set(88, 12)).contains("level 0 holds 12 bytes"));
    // zstd data that are not a frame
    let mut z = Texture::from_cube(&map, GpuFormat::Rgba16f);
    z.zstd = true;
    let mut zb = encode(&z);
    let off = u64::from_le_bytes(zb[80..88].try_into().unwrap()) as usize;
    zb[off] ^= 0xFF;
    let e = decode(&zb, p, u64::MAX).unwrap_err().to_string();
    assert!(e.contains("level 0"), "{e}");
}

#[test]
fn dds_files_parse_with_ddsfile_as_cube_maps_with_every_level() {
    let map = cube(8);
    for format in GpuFormat::ALL.into_iter().filter(|f| !f.is_block()) {
        let tex = Texture::from_cube(&map, format);
        let bytes = mirrorball_io::dds::encode(&tex).unwrap();
        let dds = ddsfile::Dds::read(&bytes[..]).unwrap();
        assert_eq!(
            dds.get_dxgi_format(),
            Some(mirrorball_io::dds::dxgi_format(format))
        );
        assert_eq!((dds.get_width(), dds.get_height()), (8, 8));
        assert_eq!(dds.get_num_mipmap_levels(), 4);
        assert_eq!(dds.get_num_array_layers(), 6);
        assert!(dds
            .header10
            .as_ref()
            .unwrap()
            .misc_flag
            .contains(ddsfile::MiscFlag::TEXTURECUBE));
        // face 3 (-Y), level 1 starts after its 8x8 level 0
        let face = dds.get_data(3).unwrap();
        let texel = format.texel_bytes();
        let level1 = &face[64 * texel..(64 + 16) * texel];
        let want = stored(format, map.face(1, 3).texels());
        assert_eq!(format.decode(level1), want, "{format:?}");
    }
}

#[test]
fn ktx1_files_have_the_header_filament_reads() {
    let map = cube(4);
    let mut tex = Texture::from_cube(&map, GpuFormat::B10g11r11);
    tex.metadata.push(("sh".into(), b"1 2 3\n".to_vec()));
    let b = mirrorball_io::ktx1::encode(&tex).unwrap();
    let word = |k: usize| u32::from_le_bytes(b[12 + 4 * k..16 + 4 * k].try_into().unwrap());
    assert_eq!(&b[..12], &mirrorball_io::ktx1::MAGIC);
    // endianness, glType 0x8C3A as cmgen writes it, typeSize 1, RGB, internal and base 0x8C3A
    assert_eq!(
        (0..6).map(word).collect::<Vec<_>>(),
        [0x0403_0201, 0x8C3A, 1, 0x1907, 0x8C3A, 0x8C3A]
    );
    assert_eq!(
        (word(6), word(7), word(8), word(9), word(10), word(11)),
        (4, 4, 0, 0, 6, 3)
    );
    let kvd = word(12) as usize;
    assert_eq!(kvd % 4, 0);
    assert_eq!(&b[68..70], b"sh");
    // level 0: imageSize is one face's bytes, then six faces
    let at = 64 + kvd;
    assert_eq!(
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap()),
        4 * 4 * 4
    );
    let total = 64 + kvd + (4 + 6 * 64) + (4 + 6 * 16) + (4 + 6 * 4);
    assert_eq!(b.len(), total);
    assert!(mirrorball_io::ktx1::encode(&Texture::from_cube(&map, GpuFormat::Rgb9e5)).is_none());
}

#[test]
fn bc6h_keeps_the_texels_within_a_fifth_of_a_percent_in_every_container() {
    if !GpuFormat::Bc6h.can_encode() {
        eprintln!("built without the bc6h feature: nothing to check");
        return;
    }
    // what BC6H is for: a prefiltered chain (the built-in sky, sun and ground, 256 down to 1)
    let sky = mirrorball_core::Procedural::Sky.render(
        Projection::LatLong,
        512,
        1,
        &mirrorball_core::Orientation::default(),
    );
    let opts = mirrorball_core::ibl::PrefilterOptions {
        size: 256,
        levels: 9,
        ..Default::default()
    };
    let map = mirrorball_core::ibl::prefilter(&sky, &opts, &|_| {})
        .unwrap()
        .map;
    let tex = Texture::from_cube(&map, GpuFormat::Bc6h);
    let back = decode(&encode(&tex), Path::new("t.ktx2"), u64::MAX).unwrap();
    // the error of each texel's luminance, relative
    let lum = |t: &Vec4| 0.2126 * t.x as f64 + 0.7152 * t.y as f64 + 0.0722 * t.z as f64;
    let (mut sum, mut n) = (0.0f64, 0u64);
    for (k, faces) in back.levels.iter().enumerate() {
        let (mut ls, mut ln) = (0.0, 0);
        for (f, img) in faces.iter().enumerate() {
            for (a, b) in map.face(k, f as u8).texels().iter().zip(img.texels()) {
                let e = (lum(a) - lum(b)).abs() / lum(a);
                ls += e;
                ln += 1;
            }
        }
        println!("BC6H level {k}: mean {:.4} %", 100.0 * ls / ln as f64);
        sum += ls;
        n += ln;
    }
    let mean = sum / n as f64;
    println!("BC6H: mean relative error {:.4} %", 100.0 * mean);
    assert!(mean <= 0.002, "{mean}");
    // every level down to 1 x 1 takes whole blocks
    let r = ktx2::Reader::new(encode(&tex)).unwrap();
    assert_eq!(r.header().type_size, 1);
    let last = r.levels().last().unwrap();
    assert_eq!(last.uncompressed_byte_length, 6 * 16);
    // DDS and KTX1 hold the same blocks
    let dds = ddsfile::Dds::read(&mirrorball_io::dds::encode(&tex).unwrap()[..]).unwrap();
    assert_eq!(dds.get_dxgi_format(), Some(ddsfile::DxgiFormat::BC6H_UF16));
    let level0: Vec<u8> = {
        let mut v = Vec::new();
        GpuFormat::Bc6h.encode_image(&map.face(0, 2), &mut v);
        v
    };
    assert_eq!(&dds.get_data(2).unwrap()[..level0.len()], &level0[..]);
    let k1 = mirrorball_io::ktx1::encode(&tex).unwrap();
    assert_eq!(u32::from_le_bytes(k1[28..32].try_into().unwrap()), 0x8E8F);
}

#[test]
fn dds_files_decode_with_image_dds_to_the_same_texels() {
    use image_dds::ddsfile::Dds;
    let map = cube(8);
    let mut checked = Vec::new();
    for format in GpuFormat::ALL {
        if !format.can_encode() {
            continue;
        }
        let tex = Texture::from_cube(&map, format);
        let bytes = mirrorball_io::dds::encode(&tex).unwrap();
        let dds = Dds::read(&bytes[..]).unwrap();
        let surface = match image_dds::Surface::from_dds(&dds) {
            Ok(s) => s,
            Err(e) => {
                println!("image_dds does not read {}: {e}", format.name());
                continue;
            }
        };
        assert_eq!((surface.width, surface.height), (8, 8));
        assert_eq!((surface.layers, surface.mipmaps), (6, 4));
        let rgba = surface.decode_rgbaf32().unwrap();
        // layer 2 (+Y), level 0: the first 64 texels of that layer's data
        let per_layer: usize = (0..4).map(|k| (8usize >> k).pow(2) * 4).sum();
        let got = &rgba.data[2 * per_layer..2 * per_layer + 64 * 4];
        let want = &back_texels(&tex, format)[..];
        for (k, w) in want.iter().enumerate() {
            for c in 0..3 {
                let g = got[4 * k + c];
                assert!(
                    (g - w[c]).abs() <= 1e-3 * w[c].abs().max(1.0),
                    "{format:?} {k}: {g} {w}"
                );
            }
        }
        checked.push(format.name());
    }
    println!("image_dds decodes: {checked:?}");
    assert!(checked.contains(&"rgba16f") && checked.contains(&"rgba32f"));
}

/// The texels of face 2, level 0 of `tex` as the format stores them.
fn back_texels(tex: &Texture, format: GpuFormat) -> Vec<Vec4> {
    let mut b = Vec::new();
    format.encode_image(&tex.levels[0][2], &mut b);
    format.decode_image(&b, 8, 8).texels().to_vec()
}

#[test]
fn a_cube_map_container_over_its_formats_range_is_refused_and_not_written() {
    let dir = tempfile::tempdir().unwrap();
    let map = cube(4);
    for ext in ["ktx2", "ktx", "dds"] {
        let p = dir.path().join(format!("c.{ext}"));
        let path = p.to_string_lossy().into_owned();
        // texels up to 1000 times 2^10 pass 65504, the largest half float
        let opts = mirrorball_io::WriteOptions {
            exposure: 10.0,
            ..Default::default()
        };
        let e =
            mirrorball_io::write_env(&map, &path, mirrorball_io::Layout::Faces, &opts).unwrap_err();
        assert!(e.to_string().contains("16-bit float (65504)"), "{e}");
        assert!(!p.exists());
        // within the range it is written, the exposure applied
        let opts = mirrorball_io::WriteOptions {
            exposure: 1.0,
            gpu_format: GpuFormat::Rgba32f,
            ..Default::default()
        };
        mirrorball_io::write_env(&map, &path, mirrorball_io::Layout::Faces, &opts).unwrap();
        if ext == "ktx2" {
            let back = mirrorball_io::read_ktx2(&p, u64::MAX).unwrap();
            let (a, b) = (back.levels[1][3].get(1, 0), map.face(1, 3).get(1, 0));
            assert_eq!(a.truncate(), b.truncate() * 2.0);
        }
    }
}
