"""Two mirror spheres over a floor, path traced by Mitsuba 3 as an independent reference for
`mirrorball render --mapping raytrace` (scripts/bench/data/two_spheres.toml's scene).

mirrorball's matte floor is unlit (its colour is what a ray that meets it returns), so here it
is an area emitter of that radiance with a black surface; the mirrors are perfect conductors
(`material: none`); the spheres are Mitsuba's exact spheres. The environment is a lat-long
EXR written with `--to-convention mitsuba`.

    python3 mitsuba_spheres.py ENV.exr OUT.exr [--half-size H] [--spp N] [--size W] [--variant V]
"""
import argparse

import mitsuba as mi

p = argparse.ArgumentParser()
p.add_argument("env")
p.add_argument("out")
p.add_argument("--half-size", type=float, default=4.0, help="the floor's half-size (default 4)")
p.add_argument("--spp", type=int, default=64)
p.add_argument("--size", type=int, default=512)
p.add_argument("--max-depth", type=int, default=10, help="Mitsuba's path length (default 10)")
p.add_argument("--variant", default="scalar_rgb")
a = p.parse_args()

mi.set_variant(a.variant)
T = mi.ScalarTransform4f
scene = mi.load_dict(
    {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": a.max_depth},
        "sensor": {
            "type": "perspective",
            "fov": 40,
            "fov_axis": "y",
            "to_world": T().look_at(origin=[0, 0.5, 4.5], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {
                "type": "hdrfilm",
                "width": a.size,
                "height": a.size,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": a.spp},
        },
        "env": {"type": "envmap", "filename": a.env},
        "left": {
            "type": "sphere",
            "center": [-1.1, 0, 0],
            "radius": 1.0,
            "bsdf": {"type": "conductor", "material": "none"},
        },
        "right": {
            "type": "sphere",
            "center": [1.1, 0, 0],
            "radius": 1.0,
            "bsdf": {"type": "conductor", "material": "none"},
        },
        # Mitsuba's rectangle spans [-1, 1]^2 in xy with normal +z: turned to face +y
        "floor": {
            "type": "rectangle",
            "to_world": T().translate([0, -1, 0]).rotate([1, 0, 0], -90).scale(a.half_size),
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0, 0, 0]}},
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}},
        },
    }
)
mi.util.write_bitmap(a.out, mi.render(scene))
