"""Two mirror spheres over a floor, path traced by Mitsuba 3 as an independent reference for
`mirrorball render --mapping raytrace` (scripts/bench/data/two_spheres.toml's scene).

mirrorball's matte floor is unlit (its colour is what a ray that meets it returns), so here it
is an area emitter of that radiance with a black surface; the mirrors are perfect conductors
(`material: none`); the spheres are Mitsuba's exact spheres. The environment is a lat-long
EXR written with `--to-convention mitsuba`.

    python3 mitsuba_spheres.py ENV.exr OUT.exr [--half-size H] [--spp N] [--size W] [--variant V]

The llvm_ad_rgb variant needs LLVM 16 or later (Debian `libllvm19`, with
DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so; LLVM 15 aborts compiling its
kernels). --time prints the CPU and wall seconds of the render call alone (scene loading and
Python's start excluded), after one untimed warm-up render that compiles the kernels.
"""
import argparse
import time

import mitsuba as mi

p = argparse.ArgumentParser()
p.add_argument("env")
p.add_argument("out")
p.add_argument("--half-size", type=float, default=4.0, help="the floor's half-size (default 4)")
p.add_argument("--spp", type=int, default=64)
p.add_argument("--size", type=int, default=512)
p.add_argument("--max-depth", type=int, default=10, help="Mitsuba's path length (default 10)")
p.add_argument("--variant", default="scalar_rgb")
p.add_argument("--time", action="store_true", help="print the render call's CPU and wall time")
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
if a.time:
    mi.render(scene, spp=a.spp)
    cpu, wall = time.process_time(), time.perf_counter()
    image = mi.render(scene, spp=a.spp)
    if hasattr(image, "numpy"):
        image.numpy()  # the JIT variants evaluate lazily
    print(f"render: {time.process_time() - cpu:.3f} CPU s, {time.perf_counter() - wall:.3f} wall s")
else:
    image = mi.render(scene)
mi.util.write_bitmap(a.out, image)
