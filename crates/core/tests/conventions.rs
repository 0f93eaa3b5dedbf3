//! Every row of the shared reference table `tests/data/vectors.json` (directions and their
//! texture coordinates under each projection, computed independently of mirrorball) is
//! reproduced within 1e-6.

use glam::DVec3;
use mirrorball_core::{cube, reflect, Projection, TexCoord};
use serde_json::Value;

fn table() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/vectors.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("vectors.json")).unwrap()
}

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-6,
        "{what}: got {got}, want {want} (off by {:e})",
        (got - want).abs()
    );
}

fn dir(row: &Value) -> DVec3 {
    let d = row["dir"].as_array().unwrap();
    DVec3::new(
        d[0].as_f64().unwrap(),
        d[1].as_f64().unwrap(),
        d[2].as_f64().unwrap(),
    )
}

#[test]
fn every_row_is_reproduced() {
    let t = table();
    let rows = t["rows"].as_array().unwrap();
    assert!(rows.len() >= 64, "the table has {} rows", rows.len());
    for (k, row) in rows.iter().enumerate() {
        let d = dir(row);
        let tag = format!("row {k} dir {d}");

        let c = &row["cube"];
        let got = Projection::Cube.dir_to_coord(d).unwrap();
        assert_eq!(
            got.face as u64,
            c["face"].as_u64().unwrap(),
            "{tag}: cube face"
        );
        assert_eq!(
            cube::FACE_NAMES[got.face as usize],
            c["face_name"].as_str().unwrap()
        );
        close(&format!("{tag}: cube s"), got.u, c["s"].as_f64().unwrap());
        close(&format!("{tag}: cube t"), got.v, c["t"].as_f64().unwrap());

        let l = &row["latlong"];
        let got = Projection::LatLong.dir_to_coord(d).unwrap();
        close(
            &format!("{tag}: latlong u"),
            got.u,
            l["u"].as_f64().unwrap(),
        );
        close(
            &format!("{tag}: latlong v"),
            got.v,
            l["v"].as_f64().unwrap(),
        );

        for (name, p) in [
            ("sphere", Projection::Sphere),
            ("angular", Projection::Angular),
        ] {
            let want = &row[name];
            let got = p.dir_to_coord(d);
            if want.is_null() {
                assert!(
                    got.is_none(),
                    "{tag}: {name} should be undefined, got {got:?}"
                );
                continue;
            }
            let got = got.unwrap_or_else(|| panic!("{tag}: {name} undefined"));
            // the table's t grows upwards, image v downwards
            close(
                &format!("{tag}: {name} s"),
                got.u,
                want["s"].as_f64().unwrap(),
            );
            close(
                &format!("{tag}: {name} t"),
                1.0 - got.v,
                want["t"].as_f64().unwrap(),
            );
        }

        let o = &row["octahedral"];
        let got = Projection::Octahedral.dir_to_coord(d).unwrap();
        close(
            &format!("{tag}: octahedral u"),
            got.u,
            o["u"].as_f64().unwrap(),
        );
        close(
            &format!("{tag}: octahedral v"),
            got.v,
            o["v"].as_f64().unwrap(),
        );

        // the seed's shader formula agrees with the projection
        if !row["sphere"].is_null() {
            let st = reflect::sphere_map_st(d.as_vec3());
            close(
                &format!("{tag}: shader s"),
                st.x as f64,
                row["sphere"]["s"].as_f64().unwrap(),
            );
        }
    }
}

#[test]
fn cube_texel_centres_match() {
    let t = table();
    let rows = t["cube_texel_centres_N4"].as_array().unwrap();
    assert_eq!(rows.len(), 96);
    for row in rows {
        let face = row["face"].as_u64().unwrap() as u8;
        let i = row["i"].as_u64().unwrap() as f64;
        let j = row["j"].as_u64().unwrap() as f64;
        let want = dir(row);
        let got = Projection::Cube
            .coord_to_dir(TexCoord {
                face,
                u: (i + 0.5) / 4.0,
                v: (j + 0.5) / 4.0,
            })
            .unwrap();
        for k in 0..3 {
            close(
                &format!("face {face} ({i}, {j}) component {k}"),
                got[k],
                want[k],
            );
        }
    }
}

#[test]
fn seed_cube_example() {
    // r = (5, -1, 2) selects +X with (s, t) = (0.3, 0.6) under the GPU face table
    let (f, s, t) = reflect::cube_face_st(glam::Vec3::new(5.0, -1.0, 2.0));
    assert_eq!(f, 0);
    close("s", s as f64, 0.3);
    close("t", t as f64, 0.6);
}
