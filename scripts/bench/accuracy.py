#!/usr/bin/env python3
"""Round-trip accuracy of lat-long -> cube -> lat-long for the peer tools.

The input is a smooth analytic environment, defined on directions (CONVENTIONS.md lat-long:
u = 0.5 + atan2(x, -z)/(2 pi), v = acos(y)/pi, texel centres at (i + 0.5)/W):

    R = 0.5 + 0.4 x + 0.3 y z + 0.2 y^2
    G = 0.5 + 0.4 y + 0.3 z x + 0.2 z^2      (the same polynomial, axes cycled)
    B = 0.5 + 0.4 z + 0.3 x y + 0.2 x^2

sampled at the 2048x1024 lat-long texel centres. Every tool converts it to 512-texel cube
faces and back to a 2048x1024 lat-long; the result is compared with the analytic function at
the output texel centres (the convention), so misplaced texels count as error.

Columns:
  rt mean rel   mean over pixels and channels of |out - ref| / ref  (round trip)
  rt max abs    max |out - ref|
  rt px>0.05    pixels (of 2,097,152) with any channel off by more than 0.05
  face ...      the same for the cube faces alone (one way), against the analytic function at
                the face texel centres of the CONVENTIONS face table, after mapping the tool's
                faces onto that table (see "orientation")
  orientation   how each tool face maps to the CONVENTIONS table, found by matching every face
                under the 8 rotations/flips against the analytic function

Tools: a numpy reference (bilinear, texel centres, seamless cube, wrapping lat-long; a floor
for what bilinear resampling can do), py360convert (with OpenCV remap if cv2 is installed,
and with its scipy path), skylibs, cmgen (--no-mirror, and default) through its output files
(cmgen has no cube -> lat-long mode, so its faces go back through the reference sampler).

mirrorball hook: --mirrorball-latlong FILE reads mirrorball's round-trip lat-long (EXR, PFM,
HDR or .npy) and --mirrorball-faces 'PATTERN{face}.exr' its cube faces; make them from
data/analytic.exr (written by every run of this script), from scripts/bench/:
    ../../target/release/mirrorball convert data/analytic.exr 'out/mb_acc/{face}.exr' --to cube --size 512 --quiet
    ../../target/release/mirrorball convert 'out/mb_acc/{face}.exr' out/mb_acc/rt.exr --to latlong --size 1024 --quiet
    .venv/bin/python accuracy.py --mirrorball-faces 'out/mb_acc/{face}.exr' --mirrorball-latlong out/mb_acc/rt.exr
(mirrorball's own numbers come from its tests; this is a cross-check with the same metric.)

cmgen orientation (found by the matching above, checked with the axis markers of
data/in.hdr): cmgen reads a lat-long with +Z at the image centre (CONVENTIONS turned 180
degrees about +Y). With its default mirroring its files then follow the CONVENTIONS face table
for that lat-long, so for a CONVENTIONS lat-long its default output is the CONVENTIONS cube
turned 180 degrees about +Y (posx=nx, negx=px, posz=nz, negz=pz, posy/negy = py/ny rotated
180 degrees); --no-mirror gives the mirror image (every face flipped, pz and nz swapped).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import benchio  # noqa: E402

W, H, N = 2048, 1024, 512
FACES = ["posx", "negx", "posy", "negy", "posz", "negz"]


# ------------------------------------------------------------------ analytic environment
def analytic(x, y, z):
    r = 0.5 + 0.4 * x + 0.3 * y * z + 0.2 * y * y
    g = 0.5 + 0.4 * y + 0.3 * z * x + 0.2 * z * z
    b = 0.5 + 0.4 * z + 0.3 * x * y + 0.2 * x * x
    return np.stack([r, g, b], axis=-1)


def latlong_dirs(w, h):
    u = (np.arange(w, dtype=np.float64) + 0.5) / w
    v = (np.arange(h, dtype=np.float64) + 0.5) / h
    phi = 2 * np.pi * (u[None, :] - 0.5)
    theta = np.pi * v[:, None]
    st = np.sin(theta)
    return st * np.sin(phi), np.cos(theta) * np.ones_like(phi), -st * np.cos(phi)


def face_dirs(face, n):
    """Unit directions of the texel centres of one face, CONVENTIONS face table."""
    c = (np.arange(n, dtype=np.float64) + 0.5) / n * 2 - 1
    sc, tc = np.meshgrid(c, c)  # sc varies along columns (i), tc along rows (j)
    one = np.ones_like(sc)
    d = {
        "posx": (one, -tc, -sc),
        "negx": (-one, -tc, sc),
        "posy": (sc, one, tc),
        "negy": (sc, -one, -tc),
        "posz": (sc, -tc, one),
        "negz": (-sc, -tc, -one),
    }[face]
    l = np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    return d[0] / l, d[1] / l, d[2] / l


def face_coords(x, y, z):
    """CONVENTIONS face selection (ties X, Y, Z) -> (face index, s, t)."""
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    isx = (ax >= ay) & (ax >= az)
    isy = ~isx & (ay >= az)
    isz = ~isx & ~isy
    f = np.where(isx, np.where(x >= 0, 0, 1), np.where(isy, np.where(y >= 0, 2, 3), np.where(z >= 0, 4, 5)))
    sc = np.select([f == 0, f == 1, f == 2, f == 3, f == 4, f == 5], [-z, z, x, x, x, -x])
    tc = np.select([f == 0, f == 1, f == 2, f == 3, f == 4, f == 5], [-y, -y, z, -z, -y, -y])
    ma = np.select([isx, isy, isz], [ax, ay, az])
    return f, (sc / ma + 1) / 2, (tc / ma + 1) / 2


# ------------------------------------------------------------------ reference samplers
def bilerp(img, px, py):
    """Bilinear lookup in img (h, w, c) at continuous pixel coords (texel centre = integer)."""
    x0 = np.floor(px).astype(np.int64)
    y0 = np.floor(py).astype(np.int64)
    fx = (px - x0)[..., None]
    fy = (py - y0)[..., None]
    a = img[y0, x0]
    b = img[y0, x0 + 1]
    c = img[y0 + 1, x0]
    d = img[y0 + 1, x0 + 1]
    return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy


def sample_latlong(img, x, y, z):
    """Bilinear, wrapping in u, continuous across the poles (rows past a pole are the
    first/last row turned by half a turn)."""
    h, w = img.shape[:2]
    pad = np.empty((h + 2, w + 1, img.shape[2]), np.float64)
    pad[1:-1, :w] = img
    pad[0, :w] = np.roll(img[0], w // 2, axis=0)
    pad[-1, :w] = np.roll(img[-1], w // 2, axis=0)
    pad[:, w] = pad[:, 0]
    u = 0.5 + np.arctan2(x, -z) / (2 * np.pi)
    v = np.arccos(np.clip(y, -1, 1)) / np.pi
    px = np.mod(u * w - 0.5, w)
    py = np.clip(v * h - 0.5, -1, h) + 1
    py = np.minimum(py, h + 0.999999)
    return bilerp(pad, px, py)


def ref_e2c(img, n):
    return {f: sample_latlong(img, *face_dirs(f, n)) for f in FACES}


def _padded_faces(faces):
    """Faces with a one-texel border taken from the neighbouring faces (seamless)."""
    n = faces["posx"].shape[0]
    stack = np.stack([faces[f] for f in FACES]).astype(np.float64)
    clamped = [np.pad(stack[k], ((1, 1), (1, 1), (0, 0)), mode="edge") for k in range(6)]
    out = []
    c = (np.arange(-1, n + 1, dtype=np.float64) + 0.5) / n * 2 - 1
    sc, tc = np.meshgrid(c, c)
    border = np.zeros(sc.shape, bool)
    border[0, :] = border[-1, :] = border[:, 0] = border[:, -1] = True
    for k, f in enumerate(FACES):
        p = clamped[k].copy()
        s, t = sc[border], tc[border]
        one = np.ones_like(s)
        d = {"posx": (one, -t, -s), "negx": (-one, -t, s), "posy": (s, one, t),
             "negy": (s, -one, -t), "posz": (s, -t, one), "negz": (-s, -t, -one)}[f]
        ff, ss, tt = face_coords(*d)
        vals = np.empty((s.size, 3))
        for m in range(6):
            sel = ff == m
            if sel.any():
                px = np.clip(ss[sel] * n - 0.5, 0, n - 1) + 1
                py = np.clip(tt[sel] * n - 0.5, 0, n - 1) + 1
                vals[sel] = bilerp(clamped[m], np.minimum(px, n + 0.999999), np.minimum(py, n + 0.999999))
        p[border] = vals
        out.append(p)
    return out


def ref_c2e(faces, w, h):
    n = faces["posx"].shape[0]
    padded = _padded_faces(faces)
    x, y, z = latlong_dirs(w, h)
    f, s, t = face_coords(x, y, z)
    out = np.empty((h, w, 3))
    for m in range(6):
        sel = f == m
        px = np.clip(s[sel] * n - 0.5, -1, n) + 1
        py = np.clip(t[sel] * n - 0.5, -1, n) + 1
        out[sel] = bilerp(padded[m], np.minimum(px, n + 0.999999), np.minimum(py, n + 0.999999))
    return out


def check_conventions(path):
    """Reproduce the reference rows of tests/data/vectors.json (cube face/s/t, lat-long u/v,
    cube texel centres) with the functions above; returns the largest deviation."""
    import json as _json
    d = _json.load(open(path))
    worst = 0.0
    for r in d["rows"]:
        v = np.array(r["dir"], np.float64)
        x, y, z = v / np.linalg.norm(v)
        f, s, t = face_coords(np.array(x), np.array(y), np.array(z))
        if int(f) != r["cube"]["face"]:
            raise AssertionError("face mismatch for %s" % r["dir"])
        worst = max(worst, abs(float(s) - r["cube"]["s"]), abs(float(t) - r["cube"]["t"]))
        u = 0.5 + np.arctan2(x, -z) / (2 * np.pi)
        du = abs(u - r["latlong"]["u"])
        worst = max(worst, min(du, 1 - du), abs(np.arccos(y) / np.pi - r["latlong"]["v"]))
    for r in d.get("cube_texel_centres_N4", []):
        x, y, z = face_dirs(FACES[r["face"]], 4)
        got = np.array([x[r["j"], r["i"]], y[r["j"], r["i"]], z[r["j"], r["i"]]])
        worst = max(worst, float(np.abs(got - r["dir"]).max()))
    if worst > 1e-6:
        raise AssertionError("accuracy.py disagrees with %s by %g" % (path, worst))
    return worst


# ------------------------------------------------------------------ metrics
def metrics(out, ref):
    out = np.asarray(out, np.float64)[..., :3]
    err = np.abs(out - ref)
    return {
        "mean_rel": float(np.mean(err / np.abs(ref))),
        "max_abs": float(err.max()),
        "px_over_0.05": int(np.count_nonzero(err.max(axis=-1) > 0.05)),
        "pixels": int(err.shape[0] * err.shape[1]),
    }


DIHEDRAL = [
    ("identity", lambda a: a),
    ("rot90", lambda a: np.rot90(a, 1)),
    ("rot180", lambda a: np.rot90(a, 2)),
    ("rot270", lambda a: np.rot90(a, 3)),
    ("flip-h", lambda a: a[:, ::-1]),
    ("flip-v", lambda a: a[::-1, :]),
    ("transpose", lambda a: np.transpose(a, (1, 0, 2))),
    ("anti-transpose", lambda a: np.rot90(a, 2).transpose(1, 0, 2)),
]


def match_faces(tool_faces, n):
    """Map a tool's faces {name: array} onto the CONVENTIONS table: for every convention
    face pick the tool face and rotation/flip closest to the analytic function."""
    refs = {f: analytic(*face_dirs(f, n)) for f in FACES}
    mapped, desc = {}, {}
    for f in FACES:
        best = None
        for name, img in tool_faces.items():
            for tname, op in DIHEDRAL:
                a = op(np.asarray(img, np.float64)[..., :3])
                if a.shape[:2] != (n, n):
                    continue
                e = float(np.mean(np.abs(a - refs[f])))
                if best is None or e < best[0]:
                    best = (e, name, tname, a)
        mapped[f] = best[3]
        desc[f] = "%s=%s%s" % (f, best[1], "" if best[2] == "identity" else "(" + best[2] + ")")
    return mapped, desc


def face_metrics(mapped, n):
    out = np.concatenate([mapped[f] for f in FACES], axis=1)
    ref = np.concatenate([analytic(*face_dirs(f, n)) for f in FACES], axis=1)
    return metrics(out, ref)


# ------------------------------------------------------------------ tools
def run_reference(img):
    faces = ref_e2c(img, N)
    return faces, ref_c2e(faces, W, H), None


def run_py360(img, use_cv2):
    import py360convert
    import py360convert.utils as pu
    saved = pu.cv2
    if not use_cv2:
        pu.cv2 = None
    elif saved is None:
        return None
    for fn in (pu.EquirecSampler.from_cubemap, pu.CubeFaceSampler.from_equirec):
        fn.cache_clear()
    try:
        e = img.astype(np.float32)
        faces = py360convert.e2c(e, N, "bilinear", "dict")
        rt = py360convert.c2e(faces, H, W, "bilinear", "dict")
    finally:
        pu.cv2 = saved
        for fn in (pu.EquirecSampler.from_cubemap, pu.CubeFaceSampler.from_equirec):
            fn.cache_clear()
    return faces, rt, "e2c/c2e(..., 'bilinear', 'dict')"


def run_skylibs(img):
    from envmap import EnvironmentMap
    e = EnvironmentMap(img.astype(np.float64), "latlong")
    e.convertTo("cube", 4 * N)  # targetDim = rows of the 3N x 4N vertical cross
    cross = e.data.copy()
    # cells of skylibs' cross (envmap/projections.py cube2world)
    cells = {"up": (0, 1), "left": (1, 0), "forward": (1, 1), "right": (1, 2),
             "down": (2, 1), "backward": (3, 1)}
    faces = {k: cross[r * N:(r + 1) * N, c * N:(c + 1) * N] for k, (r, c) in cells.items()}
    e.convertTo("latlong", H)
    return faces, e.data, "convertTo('cube', %d) then convertTo('latlong', %d)" % (4 * N, H)


def run_cmgen(analytic_exr, mirror):
    if shutil.which("cmgen") is None:
        return None
    with tempfile.TemporaryDirectory() as d:
        cmd = ["cmgen", "-q", "-s", str(N), "-f", "psd", "-c", "32", "--extract=" + d, analytic_exr]
        if not mirror:
            cmd.insert(1, "--no-mirror")
        subprocess.run(cmd, check=True)
        stem = os.path.splitext(os.path.basename(analytic_exr))[0]
        names = ["px", "nx", "py", "ny", "pz", "nz"]
        faces = {k: benchio.read_image(os.path.join(d, stem, k + ".psd")) for k in names}
    return faces, None, " ".join(cmd[:-2] + ["--extract=DIR", "analytic.exr"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mirrorball-latlong", help="mirrorball's round-trip lat-long (2048x1024)")
    ap.add_argument("--mirrorball-faces", help="mirrorball's cube faces, a pattern with {face}")
    ap.add_argument("--json", default=os.path.join(HERE, "results", "accuracy.json"))
    ap.add_argument("--only", help="comma list: reference,py360-cv2,py360-scipy,skylibs,cmgen,cmgen-mirror")
    a = ap.parse_args()

    vec = os.path.join(HERE, "..", "..", "tests", "data", "vectors.json")
    if os.path.exists(vec):
        print("conventions check against tests/data/vectors.json: max deviation %.1e" % check_conventions(vec))
    x, y, z = latlong_dirs(W, H)
    ref = analytic(x, y, z)
    img = ref.astype(np.float32)
    data = os.path.join(HERE, "data")
    os.makedirs(data, exist_ok=True)
    aexr = os.path.join(data, "analytic.exr")
    benchio.write_pfm(os.path.join(data, "analytic.pfm"), img)
    if shutil.which("oiiotool"):
        benchio.write_exr(aexr, img)
    ref32 = ref.astype(np.float32).astype(np.float64)  # what the tools were given

    runs = [
        ("reference", "numpy reference (bilinear, texel centres)", lambda: run_reference(img)),
        ("py360-cv2", "py360convert (cv2.remap)", lambda: run_py360(img, True)),
        ("py360-scipy", "py360convert (scipy)", lambda: run_py360(img, False)),
        ("skylibs", "skylibs", lambda: run_skylibs(img)),
        ("cmgen", "cmgen --no-mirror (c2e: reference)", lambda: run_cmgen(aexr, False)),
        ("cmgen-mirror", "cmgen default (c2e: reference)", lambda: run_cmgen(aexr, True)),
    ]
    only = set(a.only.split(",")) if a.only else None
    rows = []
    for key, label, fn in runs:
        if only and key not in only:
            continue
        try:
            r = fn()
        except Exception as ex:  # report and go on
            print("%s: failed: %s" % (label, ex), file=sys.stderr)
            continue
        if r is None:
            print("%s: not available, skipped" % label, file=sys.stderr)
            continue
        faces, rt, how = r
        mapped, desc = match_faces(faces, N)
        row = {"tool": label, "key": key, "how": how, "face": face_metrics(mapped, N),
               "orientation": " ".join(desc[f] for f in FACES)}
        if rt is None and key.startswith("cmgen"):
            rt = ref_c2e(mapped, W, H)
        row["roundtrip"] = metrics(rt, ref32) if rt is not None else None
        rows.append(row)
        print("done: %s" % label, file=sys.stderr, flush=True)

    if a.mirrorball_faces:
        faces = {f: benchio.read_image(a.mirrorball_faces.replace("{face}", f)) for f in FACES}
        mapped, desc = match_faces(faces, N)
        rows.append({"tool": "mirrorball", "key": "mirrorball", "how": a.mirrorball_faces,
                     "face": face_metrics(mapped, N), "orientation": " ".join(desc[f] for f in FACES),
                     "roundtrip": None})
    if a.mirrorball_latlong:
        rt = benchio.read_image(a.mirrorball_latlong)
        m = metrics(rt, ref32)
        mb = [r for r in rows if r["key"] == "mirrorball"]
        if mb:
            mb[0]["roundtrip"] = m
        else:
            rows.append({"tool": "mirrorball", "key": "mirrorball", "how": a.mirrorball_latlong,
                         "face": None, "orientation": "", "roundtrip": m})

    def fmt(m):
        if m is None:
            return "%10s %10s %9s" % ("-", "-", "-")
        return "%10.3e %10.3e %9d" % (m["mean_rel"], m["max_abs"], m["px_over_0.05"])

    print()
    print("lat-long %dx%d -> cube %d -> lat-long %dx%d, smooth analytic environment" % (W, H, N, W, H))
    print("%-42s %10s %10s %9s | %10s %10s %9s" % ("tool", "rt meanrel", "rt maxabs", "rt >0.05",
                                                   "face mrel", "face mabs", "face>0.05"))
    for r in rows:
        print("%-42s %s | %s" % (r["tool"], fmt(r["roundtrip"]), fmt(r["face"])))
    print()
    for r in rows:
        print("%-42s orientation: %s" % (r["tool"], r["orientation"]))
    os.makedirs(os.path.dirname(a.json), exist_ok=True)
    with open(a.json, "w") as f:
        json.dump({"input": "analytic %dx%d" % (W, H), "face_size": N, "rows": rows}, f, indent=1)
    print("\nwrote " + os.path.relpath(a.json))


if __name__ == "__main__":
    main()
