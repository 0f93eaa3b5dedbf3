#!/usr/bin/env python3
"""py360convert end to end: read a lat-long HDR, e2c to 512-texel faces, write six HDR files.

usage: py360_e2e.py IN.hdr OUTDIR [--size 512] [--no-cv2]

File I/O uses OpenCV (cv2.imread / cv2.imwrite, C++ RGBE codec) when cv2 is installed, the
fastest reader available to a py360convert user here; otherwise the numpy codec of
benchio.py. With cv2 the pixels stay in OpenCV's BGR order (e2c works per channel).
--no-cv2 also makes py360convert use its scipy path instead of cv2.remap.
Face files: F R B L U D (py360convert's own names and orientation).
"""
import os
import sys

use_cv2 = "--no-cv2" not in sys.argv
args = [a for a in sys.argv[1:] if a != "--no-cv2"]
size = 512
if "--size" in args:
    k = args.index("--size")
    size = int(args[k + 1])
    del args[k:k + 2]
src, outdir = args

import numpy as np  # noqa: E402
import py360convert  # noqa: E402
import py360convert.utils as pu  # noqa: E402

cv2 = pu.cv2 if use_cv2 else None
if not use_cv2:
    pu.cv2 = None

if cv2 is not None:
    img = cv2.imread(src, cv2.IMREAD_UNCHANGED)
    if img is None:
        sys.exit("cannot read " + src)
else:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import benchio
    img = benchio.read_hdr(src)

faces = py360convert.e2c(img.astype(np.float32, copy=False), size, "bilinear", "dict")

os.makedirs(outdir, exist_ok=True)
for name, face in faces.items():
    path = os.path.join(outdir, name + ".hdr")
    if cv2 is not None:
        if not cv2.imwrite(path, np.ascontiguousarray(face)):
            sys.exit("cannot write " + path)
    else:
        benchio.write_hdr(path, face)
