//! Tests of the TOML scene format (scene_file.rs).

use super::*;

const EXAMPLE: &str = r#"
[camera]
eye = [0, 1, 4]
target = [0, 0, 0]
up = [0, 1, 0]
fov = 40

[environment]
file = "sky.hdr"
from = "latlong"
rotate = [90, 0, 0]

[[object]]
mesh = "teapot"
translate = [0, 0, 0]
rotate = [0, 30, 0]
scale = 1.0
[object.material]
color = [0.8, 0.1, 0.1]
blend = "mix:0.8"
fresnel = false

[[object]]
mesh = "plane"
name = "floor"
translate = [0, -0.5, 0]
scale = [4, 1, 4]
[object.material]
color = [0.5, 0.5, 0.5]
mirror = false
blend = "pbr"
roughness = 0.6
metallic = 0
"#;

#[test]
fn the_documented_example_parses() {
    let s = parse(EXAMPLE, Path::new("scenes/demo.toml")).unwrap();
    assert_eq!(s.objects.len(), 2);
    let camera = s.camera.unwrap();
    assert_eq!(camera.eye, Vec3::new(0.0, 1.0, 4.0));
    assert_eq!(camera.fov_y_deg, 40.0);
    assert_eq!((camera.width, camera.height), (1024, 1024));
    assert_eq!(s.image_size, Some((1024, 1024)));
    let env = s.environment.as_ref().unwrap();
    assert_eq!(env.path, "scenes/sky.hdr");
    assert_eq!(env.from, Some(mirrorball_io::Layout::LatLong));
    assert_eq!(env.rotate, [90.0, 0.0, 0.0]);
    let teapot = &s.objects[0];
    assert_eq!(teapot.name, "teapot");
    assert_eq!(teapot.material.blend, Blend::Mix(0.8));
    assert_eq!(
        (teapot.material.metallic, teapot.material.roughness),
        (1.0, 1.0)
    );
    assert_eq!(teapot.material.base_color, Vec4::new(0.8, 0.1, 0.1, 1.0));
    // rotate = [0, 30, 0]: 30 degrees about +Y takes +X towards -Z.
    let x = teapot.transform.transform_vector3(Vec3::X);
    let expect = Vec3::new(30f32.to_radians().cos(), 0.0, -30f32.to_radians().sin());
    assert!((x - expect).length() < 1e-6, "{x}");
    let floor = &s.objects[1];
    assert_eq!(floor.name, "floor");
    assert!(!floor.material.mirror);
    assert_eq!(floor.material.blend, Blend::Pbr);
    assert_eq!(
        (floor.material.metallic, floor.material.roughness),
        (0.0, 0.6)
    );
    let b = floor.mesh.bounds().transformed(&floor.transform);
    assert_eq!(
        (b.min, b.max),
        (Vec3::new(-4.0, -0.5, -4.0), Vec3::new(4.0, -0.5, 4.0))
    );
}

#[test]
fn unknown_keys_are_named_with_their_line() {
    let text = EXAMPLE.replace("color = [0.8", "colour = [0.8");
    let e = parse(&text, Path::new("scene.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("scene.toml: line 19: unknown field `colour`"),
        "{e}"
    );
    assert!(e.contains("expected one of"), "{e}");
    let e = parse("[camera]\neye = [0, 0, 1]\nzoom = 2\n", Path::new("s.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("s.toml: line 3: unknown field `zoom`"), "{e}");
    let e = parse("[lights]\n", Path::new("s.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `lights`"), "{e}");
}

#[test]
fn bad_values_are_explained() {
    let e = parse("[camera]\neye = [0, 0, 0]\n", Path::new("s.toml"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "s.toml: [camera]: the eye and the target are the same point"
    );
    let e = parse(
        "[[object]]\nmesh = \"cube\"\nscale = 0\n",
        Path::new("s.toml"),
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        e,
        "s.toml: line 2: [[object]] 1 (cube): scale must be finite and not zero"
    );
    let text = "[[object]]\nmesh = \"cube\"\n[object.material]\nblend = \"shiny\"\n";
    let e = parse(text, Path::new("s.toml")).unwrap_err().to_string();
    assert!(
        e.starts_with("s.toml: line 2: [[object]] 1 (cube): unknown blend 'shiny'"),
        "{e}"
    );
    for (value, shown) in [("1.5", "1.5"), ("nan", "NaN"), ("-0.25", "-0.25")] {
        let text = format!("[[object]]\nmesh = \"cube\"\n[object.material]\nroughness = {value}\n");
        let e = parse(&text, Path::new("s.toml")).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "s.toml: line 2: [[object]] 1 (cube): roughness {shown} is not a number from \
                 0 to 1"
            )
        );
    }
    let text = "[[object]]\nmesh = \"cube\"\n[object.material]\nmetallic_roughness = \"mr.png\"\n";
    let e = parse(text, Path::new("dir/s.toml"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "dir/s.toml: line 4: [[object]] 1 (cube) metallic_roughness: texture dir/mr.png: the \
         file does not exist"
    );
    let text = "[[object]]\nmesh = \"cube\"\n[object.material]\ntexture = \"wood.png\"\n";
    let e = parse(text, Path::new("dir/s.toml"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "dir/s.toml: line 4: [[object]] 1 (cube) texture: texture dir/wood.png: the file \
         does not exist"
    );
    let e = parse(
        "[[object]]\nmesh = \"bunny.obj\"\n",
        Path::new("dir/s.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("dir/s.toml: line 2: [[object]] 1 (bunny.obj): dir/bunny.obj: "),
        "{e}"
    );
    let e = parse(
        "[[object]]\nmesh = \"cube\"\n\n[[object]]\nmesh = \"sphere:99999999\"\n",
        Path::new("s.toml"),
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        e,
        "s.toml: line 5: [[object]] 2 (sphere:99999999): built-in mesh 'sphere:99999999': \
         expected a whole number from 2 to 2048 after ':'"
    );
    let e = parse(
        "[environment]\nfile = \"a.hdr\"\nfrom = \"sideways\"\n",
        Path::new("s.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("s.toml: line 3: [environment] from: "), "{e}");
    let e = parse("[camera\n", Path::new("s.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("s.toml: line 1: "), "{e}");
}

#[test]
fn without_a_camera_the_scene_is_framed() {
    let s = parse(
        "[[object]]\nmesh = \"sphere:8\"\ntranslate = [5, 0, 0]\n",
        Path::new("s.toml"),
    )
    .unwrap();
    assert!(s.camera.is_none());
    assert_eq!(s.image_size, Some((1024, 1024)));
    let r = s.resolve(&crate::Overrides::default()).unwrap();
    assert!((r.camera.target - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-5);
    assert_eq!((r.camera.width, r.camera.height), (1024, 1024));
    assert!(s.environment.is_none());
    let env = parse(
        "[environment]\nfile = \"builtin:sky\"\n",
        Path::new("a/s.toml"),
    )
    .unwrap();
    assert_eq!(env.environment.unwrap().path, "builtin:sky");
}
