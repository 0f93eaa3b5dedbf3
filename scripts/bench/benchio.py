"""Tiny image I/O for the benchmark scripts (numpy only, no third-party codecs).

- Radiance HDR (RGBE): read flat and new-style RLE scanlines; write flat or RLE.
  Decoding follows Ward's rgbe.c / stb_image / OpenCV: value = mantissa * 2^(e - 136)
  (no +0.5 offset). Encoding truncates, as rgbe.c does.
- PFM (portable float map, little endian, stored bottom row first on disk).
- EXR: written through `oiiotool` (OpenImageIO) from a temporary PFM, read back through
  `oiiotool` to a temporary float TIFF (read with tifffile), so float32 values survive exactly.

Images in memory are float32 arrays of shape (H, W, 3), top row first.
"""
import os
import subprocess
import tempfile

import numpy as np


# ---------------------------------------------------------------- Radiance HDR
def _rgbe_encode(img):
    img = np.ascontiguousarray(img, dtype=np.float32)
    h, w, _ = img.shape
    out = np.zeros((h, w, 4), np.uint8)
    v = img.max(axis=2).astype(np.float64)
    ok = v >= 1e-32
    m, e = np.frexp(v)
    scale = np.where(ok, m * 256.0 / np.where(ok, v, 1.0), 0.0)
    rgb = np.clip(img.astype(np.float64) * scale[..., None], 0, 255)
    out[..., :3] = np.where(ok[..., None], rgb.astype(np.uint8), 0)
    out[..., 3] = np.where(ok, e + 128, 0).astype(np.uint8)
    return out


def _rgbe_decode(rgbe):
    e = rgbe[..., 3].astype(np.int32)
    f = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0).astype(np.float32)
    return rgbe[..., :3].astype(np.float32) * f[..., None]


def _rle_channel(buf):
    """Encode one channel of one scanline (uint8 array) with Radiance RLE packets."""
    n = buf.size
    out = bytearray()
    # runs of identical bytes, found with numpy; only runs >= 4 become run packets
    change = np.flatnonzero(np.diff(buf)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [n]))
    long_runs = np.flatnonzero(ends - starts >= 4)
    pos = 0

    def literal(a, b):
        while a < b:
            k = min(128, b - a)
            out.append(k)
            out.extend(buf[a:a + k].tobytes())
            a += k

    for r in long_runs:
        s, e = int(starts[r]), int(ends[r])
        literal(pos, s)
        val = int(buf[s])
        while s < e:  # run packets: count 128 + k, k in 1..127
            k = min(127, e - s)
            out.append(128 + k)
            out.append(val)
            s += k
        pos = e
    literal(pos, n)
    return out


def write_hdr(path, img, rle=True):
    img = np.asarray(img, dtype=np.float32)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    img = img[..., :3]
    h, w, _ = img.shape
    rgbe = _rgbe_encode(img)
    with open(path, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n")
        f.write(("-Y %d +X %d\n" % (h, w)).encode())
        if not rle or w < 8 or w > 0x7FFF:
            f.write(rgbe.tobytes())
            return
        for j in range(h):
            row = bytearray((2, 2, (w >> 8) & 0xFF, w & 0xFF))
            for c in range(4):
                row += _rle_channel(rgbe[j, :, c])
            f.write(row)


def read_hdr(path):
    with open(path, "rb") as f:
        data = f.read()
    pos = 0
    # header lines until an empty line, then the resolution line
    while True:
        nl = data.index(b"\n", pos)
        line = data[pos:nl]
        pos = nl + 1
        if line.strip() == b"":
            break
        if line.startswith(b"FORMAT=") and b"32-bit_rle_rgbe" not in line:
            raise ValueError("%s: unsupported HDR format %r" % (path, line))
    nl = data.index(b"\n", pos)
    res = data[pos:nl].split()
    pos = nl + 1
    if len(res) != 4 or res[0] != b"-Y" or res[2] != b"+X":
        raise ValueError("%s: unsupported orientation %r" % (path, res))
    h, w = int(res[1]), int(res[3])
    buf = np.frombuffer(data, np.uint8, offset=pos)
    rgbe = np.empty((h, w, 4), np.uint8)
    p = 0
    for j in range(h):
        if 8 <= w <= 0x7FFF and buf[p] == 2 and buf[p + 1] == 2 and not (buf[p + 2] & 0x80):
            if (int(buf[p + 2]) << 8 | int(buf[p + 3])) != w:
                raise ValueError("%s: bad scanline width" % path)
            p += 4
            for c in range(4):
                x = 0
                line = rgbe[j, :, c]
                while x < w:
                    k = int(buf[p])
                    if k > 128:
                        k -= 128
                        line[x:x + k] = buf[p + 1]
                        p += 2
                    else:
                        line[x:x + k] = buf[p + 1:p + 1 + k]
                        p += 1 + k
                    x += k
        else:  # flat scanline (old-style RLE is not supported)
            rgbe[j] = buf[p:p + 4 * w].reshape(w, 4)
            p += 4 * w
    return _rgbe_decode(rgbe)


# ---------------------------------------------------------------- PFM
def write_pfm(path, img):
    img = np.asarray(img, dtype="<f4")
    h, w = img.shape[:2]
    with open(path, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        f.write(np.ascontiguousarray(img[::-1, :, :3]).tobytes())


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        dims = f.readline().split()
        while len(dims) < 2:
            dims += f.readline().split()
        w, h = int(dims[0]), int(dims[1])
        scale = float(f.readline().strip())
        dt = "<f4" if scale < 0 else ">f4"
        ch = 3 if kind == b"PF" else 1
        a = np.frombuffer(f.read(), dt, count=w * h * ch).reshape(h, w, ch)
    a = a[::-1].astype(np.float32)
    return np.repeat(a, 3, axis=2) if ch == 1 else a


# ---------------------------------------------------------------- EXR via oiiotool
def read_exr(path):
    # OpenImageIO reads PFM but cannot write it: go through an uncompressed float TIFF
    import tifffile  # installed with scikit-image (a skylibs dependency)
    with tempfile.TemporaryDirectory() as d:
        tmp = os.path.join(d, "t.tif")
        subprocess.run(["oiiotool", path, "--ch", "R,G,B", "-d", "float", "--compression", "none",
                        "-o", tmp], check=True, stdout=subprocess.DEVNULL)
        return np.asarray(tifffile.imread(tmp), dtype=np.float32)


def write_exr(path, img, compression="zip"):
    with tempfile.TemporaryDirectory() as d:
        tmp = os.path.join(d, "t.pfm")
        write_pfm(tmp, img)
        subprocess.run(["oiiotool", "--nosoftwareattrib", tmp, "--attrib", "DateTime", "2000:01:01 00:00:00",
                        "-d", "float", "--compression", compression,
                        "-o", path], check=True, stdout=subprocess.DEVNULL)


def read_image(path):
    ext = os.path.splitext(path)[1].lower()
    if ext == ".hdr":
        return read_hdr(path)
    if ext == ".pfm":
        return read_pfm(path)
    if ext in (".exr", ".psd", ".tif", ".tiff"):
        return read_exr(path)  # anything OpenImageIO reads
    if ext == ".npy":
        return np.load(path).astype(np.float32)[..., :3]
    raise ValueError("unsupported image type: " + path)
