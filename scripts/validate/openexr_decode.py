"""Decodes EXR files with OpenEXR's own library (the PyPI `OpenEXR` module) and writes each
as raw little-endian float32 RGBA, rows top to bottom, after a "W H\\n" line, for the tests
to hold against mirrorball's decoder (tests/openexr.rs).

    python3 -m pip install OpenEXR numpy && python3 openexr_decode.py IN.exr OUT.raw ...
"""
import sys

import numpy as np
import OpenEXR


def decode(path):
    with OpenEXR.File(path, separate_channels=True) as f:
        channels = f.channels()
        first = next(iter(channels.values())).pixels
        h, w = first.shape[:2]
        out = np.ones((h, w, 4), dtype=np.float32)
        for k, name in enumerate("RGBA"):
            if name in channels:
                out[..., k] = channels[name].pixels.astype(np.float32)
        return out


if __name__ == "__main__":
    args = sys.argv[1:]
    for src, dst in zip(args[0::2], args[1::2]):
        px = decode(src)
        with open(dst, "wb") as out:
            out.write(f"{px.shape[1]} {px.shape[0]}\n".encode())
            out.write(px.astype("<f4").tobytes())
