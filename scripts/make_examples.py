#!/usr/bin/env python3
"""Makes the inputs in examples/ that the README's commands read.

    python3 scripts/make_examples.py [path/to/mirrorball]

Needs numpy and Pillow. Everything is procedural, so the files are the same on every run:
studio.hdr (a photo studio as a lat-long, three soft boxes), photo.jpg (a mirror ball on a
table, photographed off centre, for `--disc`), knot.obj (a trefoil knot with normals),
tiles.png (the floor texture of scene.toml) and probe.exr (studio.hdr as an angular probe,
made by mirrorball itself). scene.toml and tour.txt are written by hand.
"""

import math
import os
import subprocess
import sys

import numpy as np
from PIL import Image

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
OUT = os.path.join(ROOT, "examples")


def smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def soft_box(d, centre, right, up, half_w, half_h, soft):
    """1 inside a rectangle seen in direction `centre`, fading to 0 over `soft` (in tangent units)."""
    c = np.asarray(centre, float)
    c /= np.linalg.norm(c)
    r = np.asarray(right, float)
    r -= c * np.dot(r, c)
    r /= np.linalg.norm(r)
    u = np.cross(r, c)
    if np.dot(u, up) < 0:
        u = -u
    along = d @ c
    x = np.where(along > 1e-3, (d @ r) / np.maximum(along, 1e-3), 1e9)
    y = np.where(along > 1e-3, (d @ u) / np.maximum(along, 1e-3), 1e9)
    inside_x = 1 - smoothstep(half_w - soft, half_w + soft, np.abs(x))
    inside_y = 1 - smoothstep(half_h - soft, half_h + soft, np.abs(y))
    return inside_x * inside_y


def studio(d):
    """Radiance (linear RGB) arriving from unit directions d[..., 3] (+Y up, camera down -Z)."""
    y = d[..., 1]
    wall = 0.10 + 0.22 * smoothstep(-0.1, 0.9, y)
    rgb = np.stack([wall * 1.00, wall * 0.98, wall * 0.95], axis=-1)
    # a grey floor with a faint grid, darker toward the horizon's shadow line
    t = np.where(y < -1e-3, -1.0 / np.minimum(y, -1e-3), 0.0)
    fx, fz = d[..., 0] * t, d[..., 2] * t
    grid = ((np.abs((fx % 1.0) - 0.5) > 0.47) | (np.abs((fz % 1.0) - 0.5) > 0.47)).astype(float)
    floor = 0.06 + 0.03 * grid * np.exp(-t / 3.0)  # faded with distance: no aliasing at the horizon
    is_floor = smoothstep(0.0, -0.04, y)
    rgb = rgb * (1 - is_floor[..., None]) + (floor[..., None] * np.array([1.0, 0.97, 0.93])) * is_floor[..., None]
    # a red backdrop panel behind the camera and a blue one at -X, so turns are easy to see
    panel = soft_box(d, [0.1, 0.15, 1.0], [1, 0, 0], [0, 1, 0], 0.5, 0.35, 0.02)
    rgb += panel[..., None] * np.array([0.45, 0.05, 0.04])
    panel = soft_box(d, [-1.0, 0.1, -0.3], [0, 0, -1], [0, 1, 0], 0.25, 0.45, 0.02)
    rgb += panel[..., None] * np.array([0.03, 0.08, 0.35])
    # key (warm, large, front right above), fill (cool, left), strip (overhead)
    key = soft_box(d, [0.8, 0.55, -0.6], [0.6, 0, 0.8], [0, 1, 0], 0.30, 0.22, 0.03)
    fill = soft_box(d, [-0.9, 0.3, 0.4], [0.4, 0, 0.9], [0, 1, 0], 0.20, 0.30, 0.05)
    strip = soft_box(d, [0.0, 1.0, -0.15], [1, 0, 0], [0, 0, -1], 0.08, 0.60, 0.02)
    rgb += key[..., None] * np.array([14.0, 12.5, 10.5])
    rgb += fill[..., None] * np.array([3.0, 3.4, 4.0])
    rgb += strip[..., None] * np.array([9.0, 9.0, 9.0])
    return rgb


def latlong_dirs(w, h):
    """Texel-centre directions of a lat-long map, -Z at the centre and +X at u = 0.75."""
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    phi = 2 * math.pi * (u - 0.5)
    theta = math.pi * v
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    return np.stack(
        [st * np.sin(phi)[None, :], np.broadcast_to(ct, (h, w)), -st * np.cos(phi)[None, :]], axis=-1
    )


def write_flat_hdr(path, rgb):
    """Radiance RGBE, no run-length encoding (mirrorball re-writes it run-length encoded)."""
    h, w, _ = rgb.shape
    m = np.max(rgb, axis=-1)
    e = np.where(m > 1e-32, np.floor(np.log2(np.maximum(m, 1e-32))) + 1, -128)
    scale = np.where(m > 1e-32, 256.0 / np.exp2(e), 0.0)
    mant = np.clip(np.floor(rgb * scale[..., None]), 0, 255).astype(np.uint8)
    ex = np.where(m > 1e-32, e + 128, 0).astype(np.uint8)
    data = np.concatenate([mant, ex[..., None]], axis=-1)
    with open(path, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n")
        f.write(f"-Y {h} +X {w}\n".encode())
        f.write(data.tobytes())


def photo(path, w=480, h=360, cx=212.0, cy=170.0, r=118.0):
    """A mirror ball on a wooden table, 8 samples a pixel, the ball's disc at (cx, cy), radius r."""
    rng = np.random.default_rng(7)
    ys, xs = np.mgrid[0:h, 0:w].astype(float)
    acc = np.zeros((h, w, 3))
    offsets = [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75), (0.5, 0.1), (0.1, 0.5), (0.9, 0.5), (0.5, 0.9)]
    for ox, oy in offsets:
        sx = (xs + ox - cx) / r
        sy = (cy - (ys + oy)) / r
        q = sx * sx + sy * sy
        ball = q < 1.0
        nz = np.sqrt(np.clip(1 - q, 0, 1))
        n = np.stack([sx, sy, nz], axis=-1)
        e = np.array([0.0, 0.0, -1.0])
        ndote = n @ e
        refl = e[None, None, :] - 2 * n * ndote[..., None]
        mirror = studio(refl) * 0.9
        # the background: a warm table below a grey wall, with grain
        table = (ys + oy) > 0.62 * h
        wood = 0.18 + 0.04 * np.sin((xs + ox) * 0.21 + np.sin((ys + oy) * 0.05) * 3.0)
        bg = np.where(table[..., None], wood[..., None] * np.array([1.0, 0.62, 0.36]), np.array([0.22, 0.22, 0.24]))
        acc += np.where(ball[..., None], mirror, bg)
    rgb = acc / len(offsets)
    rgb += rng.normal(0.0, 0.004, rgb.shape)
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * np.power(np.clip(rgb, 0.0031308, None), 1 / 2.4) - 0.055)
    Image.fromarray(np.clip(srgb * 255 + 0.5, 0, 255).astype(np.uint8)).save(path, quality=92)


def knot(path, n_along=120, n_around=12, tube=0.22):
    """A trefoil knot tube, about 2.4 units wide, with per-vertex normals."""

    def centre(t):
        return np.array([math.sin(t) + 2 * math.sin(2 * t), math.cos(t) - 2 * math.cos(2 * t), -math.sin(3 * t)]) * 0.4

    verts, norms = [], []
    for i in range(n_along):
        t = 2 * math.pi * i / n_along
        p = centre(t)
        tangent = centre(t + 1e-4) - centre(t - 1e-4)
        tangent /= np.linalg.norm(tangent)
        side = np.cross(tangent, [0.0, 0.0, 1.0])
        side /= np.linalg.norm(side)
        up = np.cross(side, tangent)
        for j in range(n_around):
            a = 2 * math.pi * j / n_around
            nrm = side * math.cos(a) + up * math.sin(a)
            verts.append(p + tube * nrm)
            norms.append(nrm)
    with open(path, "w") as f:
        f.write("# A trefoil knot (scripts/make_examples.py), %d triangles\n" % (2 * n_along * n_around))
        for v in verts:
            f.write("v %.5f %.5f %.5f\n" % tuple(v))
        for v in norms:
            f.write("vn %.5f %.5f %.5f\n" % tuple(v))
        for i in range(n_along):
            for j in range(n_around):
                a = i * n_around + j + 1
                b = ((i + 1) % n_along) * n_around + j + 1
                c = ((i + 1) % n_along) * n_around + (j + 1) % n_around + 1
                d = i * n_around + (j + 1) % n_around + 1
                f.write("f %d//%d %d//%d %d//%d\n" % (a, a, b, b, c, c))
                f.write("f %d//%d %d//%d %d//%d\n" % (a, a, c, c, d, d))


def tiles(path, size=256, n=8):
    ys, xs = np.mgrid[0:size, 0:size]
    cell = size // n
    checker = ((xs // cell) + (ys // cell)) % 2
    grout = ((xs % cell) < 3) | ((ys % cell) < 3)
    rgb = np.where(checker[..., None] == 1, np.array([200, 190, 170]), np.array([90, 70, 60]))
    rgb = np.where(grout[..., None], np.array([40, 40, 40]), rgb)
    Image.fromarray(rgb.astype(np.uint8)).save(path)


def main():
    mirrorball = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target", "release", "mirrorball")
    os.makedirs(OUT, exist_ok=True)
    flat = os.path.join(OUT, "studio_flat.hdr")
    write_flat_hdr(flat, studio(latlong_dirs(512, 256)).astype(np.float32))
    studio_hdr = os.path.join(OUT, "studio.hdr")
    subprocess.run([mirrorball, "-q", "convert", flat, studio_hdr, "--to", "latlong"], check=True)
    os.remove(flat)
    subprocess.run(
        [mirrorball, "-q", "convert", studio_hdr, os.path.join(OUT, "probe.exr"), "--to", "angular",
         "--size", "256", "--half"],
        check=True,
    )
    photo(os.path.join(OUT, "photo.jpg"))
    knot(os.path.join(OUT, "knot.obj"))
    tiles(os.path.join(OUT, "tiles.png"))


if __name__ == "__main__":
    main()
