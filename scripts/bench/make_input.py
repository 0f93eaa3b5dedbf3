#!/usr/bin/env python3
"""Write the deterministic benchmark environment (a lat-long sky) into scripts/bench/data/.

  data/in.hdr   2048x1024 Radiance HDR (RGBE, new-style RLE; --flat for flat scanlines)
  data/in.exr   the same pixels as 32-bit float EXR (ZIP), converted from the decoded HDR
                with oiiotool, so both files hold identical values
  data/in.pfm   the same pixels as PFM (float32, for scripts)

Lat-long convention (CONVENTIONS.md): texel centre u = (i + 0.5)/W, v = (j + 0.5)/H,
phi = 2 pi (u - 0.5), theta = pi v, d = (sin theta sin phi, cos theta, -sin theta cos phi).

Content: a sky gradient, a ground plane with a checker, sinusoidal "clouds", a sun
(disc value ~50, plus a glow) and six small coloured markers on the axes
(+X red, -X cyan, +Y white, -Y magenta, +Z blue, -Z yellow) to check face orientation.
Fully analytic: no random numbers, the same bytes on every run.
"""
import argparse
import os
import shutil
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import benchio  # noqa: E402


def latlong_dirs(w, h):
    u = (np.arange(w, dtype=np.float64) + 0.5) / w
    v = (np.arange(h, dtype=np.float64) + 0.5) / h
    phi = 2 * np.pi * (u[None, :] - 0.5)
    theta = np.pi * v[:, None]
    st = np.sin(theta)
    x = st * np.sin(phi)
    y = np.cos(theta) * np.ones_like(phi)
    z = -st * np.cos(phi)
    return x, y, z


def environment(w=2048, h=1024):
    x, y, z = latlong_dirs(w, h)
    img = np.zeros((h, w, 3), np.float64)

    # sky: zenith blue to a bright hazy horizon
    up = np.clip(y, 0, 1)
    zen = np.array([0.10, 0.25, 0.80])
    hor = np.array([0.90, 0.90, 0.95])
    t = up[..., None] ** 0.5
    sky = hor * (1 - t) + zen * t
    # clouds: a few sinusoids over the direction, only in the sky
    az = np.arctan2(x, -z)
    el = np.arcsin(np.clip(y, -1, 1))
    c = (np.sin(7 * az + 3 * np.sin(2 * el)) * np.sin(11 * el + 2 * np.cos(3 * az))
         + 0.5 * np.sin(23 * az - 17 * el))
    cloud = np.clip(c - 0.3, 0, None) * np.clip(y * 4, 0, 1)
    sky = sky * (1 - 0.6 * cloud[..., None]) + 1.2 * cloud[..., None]

    # ground: brown with a checker in azimuth and in 1/tan(elevation)
    down = np.clip(-y, 1e-6, 1)
    r = np.sqrt(x * x + z * z) / down  # distance on a plane one unit below the eye
    px, pz = x / down, z / down
    checker = ((np.floor(px * 0.5) + np.floor(pz * 0.5)) % 2)[..., None]
    ground = np.array([0.22, 0.17, 0.12]) * (0.6 + 0.4 * checker)
    ground = ground * np.exp(-0.02 * r)[..., None] + np.array([0.5, 0.5, 0.55]) * (
        1 - np.exp(-0.02 * r)[..., None])

    blend = np.clip((y + 0.01) / 0.02, 0, 1)[..., None]
    img = ground * (1 - blend) + sky * blend

    # sun: elevation ~37 degrees, between -Z and +X
    s = np.array([0.55, 0.6, -0.58])
    s /= np.linalg.norm(s)
    cosang = np.clip(x * s[0] + y * s[1] + z * s[2], -1, 1)
    ang = np.arccos(cosang)
    disc = np.clip((np.radians(1.5) - ang) / np.radians(0.15), 0, 1)
    img += disc[..., None] * np.array([50.0, 47.0, 42.0])
    img += np.exp(-ang / 0.08)[..., None] * np.array([3.0, 2.6, 2.0])

    # axis markers, 3 degrees wide
    markers = [((1, 0, 0), (2.0, 0.0, 0.0)), ((-1, 0, 0), (0.0, 2.0, 2.0)),
               ((0, 1, 0), (2.0, 2.0, 2.0)), ((0, -1, 0), (2.0, 0.0, 2.0)),
               ((0, 0, 1), (0.0, 0.0, 2.0)), ((0, 0, -1), (2.0, 2.0, 0.0))]
    for (ax, col) in markers:
        a = np.arccos(np.clip(x * ax[0] + y * ax[1] + z * ax[2], -1, 1))
        m = np.clip((np.radians(3.0) - a) / np.radians(0.3), 0, 1)[..., None]
        img = img * (1 - m) + np.array(col) * m
    return img.astype(np.float32)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(HERE, "data"))
    ap.add_argument("--width", type=int, default=2048)
    ap.add_argument("--flat", action="store_true", help="write flat (uncompressed) HDR scanlines")
    ap.add_argument("--no-exr", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    img = environment(a.width, a.width // 2)
    hdr = os.path.join(a.out, "in.hdr")
    benchio.write_hdr(hdr, img, rle=not a.flat)
    dec = benchio.read_hdr(hdr)  # exactly what every tool will see
    benchio.write_pfm(os.path.join(a.out, "in.pfm"), dec)
    print("wrote %s (%dx%d, max %.2f, mean %.3f)" % (hdr, dec.shape[1], dec.shape[0], dec.max(), dec.mean()))
    if not a.no_exr:
        if shutil.which("oiiotool") is None:
            print("oiiotool not found: skipping in.exr", file=sys.stderr)
        else:
            exr = os.path.join(a.out, "in.exr")
            benchio.write_exr(exr, dec, compression="zip")
            back = benchio.read_exr(exr)
            assert np.array_equal(back, dec), "EXR round trip changed values"
            print("wrote %s (float32, zip; identical to the decoded HDR)" % exr)


if __name__ == "__main__":
    main()
