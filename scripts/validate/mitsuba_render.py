"""Renders a mirror sphere in a lat-long environment with Mitsuba 3 (PyPI `mitsuba`, the
scalar_rgb variant) and writes the image as EXR: the camera of tests/conventions.rs (eye
(0, 0, 3) looking at the origin, 40 degrees vertical, 256 x 256).

    python3 -m pip install mitsuba && python3 mitsuba_render.py ENV.exr OUT.exr
"""
import sys

import mitsuba as mi

mi.set_variant("scalar_rgb")
env, out = sys.argv[1], sys.argv[2]
camera = mi.ScalarTransform4f().look_at(origin=[0, 0, 3], target=[0, 0, 0], up=[0, 1, 0])
scene = mi.load_dict(
    {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 2},
        "sensor": {
            "type": "perspective",
            "fov": 40,
            "fov_axis": "y",
            "to_world": camera,
            "film": {
                "type": "hdrfilm",
                "width": 256,
                "height": 256,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": 16},
        },
        "env": {"type": "envmap", "filename": env},
        "ball": {"type": "sphere", "radius": 1.0, "bsdf": {"type": "conductor", "material": "none"}},
    }
)
mi.util.write_bitmap(out, mi.render(scene))
