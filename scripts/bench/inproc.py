#!/usr/bin/env python3
"""In-process timings (no file I/O): median of --runs calls, time.perf_counter.

  py360convert  e2c(img, 512, 'bilinear', 'list'), with OpenCV's cv2.remap when cv2 is
                installed and with its scipy map_coordinates path (cv2 hidden from it).
                "cold": py360convert's lru caches (face grid, sampler maps) cleared before
                every call, so each call computes its coordinate maps, as a one-shot
                conversion does; "warm": the sampler built by the previous call is reused.
  skylibs       EnvironmentMap(img, 'latlong').convertTo('cube', 2048): targetDim is the
                number of rows of skylibs' 3N x 4N vertical cross, so 2048 gives 512-texel
                faces. The EnvironmentMap (a float64 copy) is built outside the timed part;
                only convertTo is timed. Extras: convertTo('sphere', 512), ('angular', 512).

usage: inproc.py IN.hdr [--runs 7] [--json results/inproc.json]
"""
import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import benchio  # noqa: E402


def clear_py360_caches(pu):
    for name in dir(pu):
        obj = getattr(pu, name)
        if hasattr(obj, "cache_clear"):
            obj.cache_clear()
    pu.EquirecSampler.from_cubemap.cache_clear()
    pu.CubeFaceSampler.from_equirec.cache_clear()


def timeit(fn, runs, setup=None):
    ts = []
    for _ in range(runs):
        arg = setup() if setup else None
        t0 = time.perf_counter()
        fn(arg)
        ts.append(time.perf_counter() - t0)
    return {"median": statistics.median(ts), "min": min(ts), "max": max(ts), "runs": ts}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--json", default=os.path.join(HERE, "results", "inproc.json"))
    a = ap.parse_args()
    img = benchio.read_image(a.input).astype(np.float32)
    n = a.size
    res = {}

    import py360convert
    import py360convert.utils as pu
    real_cv2 = pu.cv2
    variants = [("cv2", real_cv2)] if real_cv2 is not None else []
    variants.append(("scipy", None))
    for label, cv in variants:
        pu.cv2 = cv
        clear_py360_caches(pu)
        res["py360convert e2c %s cold" % label] = timeit(
            lambda _: py360convert.e2c(img, n, "bilinear", "list"), a.runs,
            setup=lambda: clear_py360_caches(pu))
        clear_py360_caches(pu)
        py360convert.e2c(img, n, "bilinear", "list")  # build the cached sampler
        res["py360convert e2c %s warm" % label] = timeit(
            lambda _: py360convert.e2c(img, n, "bilinear", "list"), a.runs)
        clear_py360_caches(pu)
    pu.cv2 = real_cv2

    from envmap import EnvironmentMap
    mk = lambda: EnvironmentMap(img, "latlong")  # noqa: E731
    res["skylibs convertTo cube %d" % (4 * n)] = timeit(lambda e: e.convertTo("cube", 4 * n), a.runs, setup=mk)
    res["skylibs convertTo sphere %d (extra)" % n] = timeit(lambda e: e.convertTo("sphere", n), a.runs, setup=mk)
    res["skylibs convertTo angular %d (extra)" % n] = timeit(lambda e: e.convertTo("angular", n), a.runs, setup=mk)

    for k, v in res.items():
        print("%-44s median %8.4f s  (min %.4f, max %.4f, %d runs)" % (k, v["median"], v["min"], v["max"], len(v["runs"])))
    os.makedirs(os.path.dirname(a.json), exist_ok=True)
    with open(a.json, "w") as f:
        json.dump({"input": a.input, "face_size": n, "cv2_available": real_cv2 is not None,
                   "results": res}, f, indent=1)


if __name__ == "__main__":
    main()
