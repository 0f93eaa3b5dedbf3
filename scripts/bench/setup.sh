#!/usr/bin/env bash
# Install the benchmark peers on a fresh Debian/Ubuntu machine; safe to run again.
#
#   bash scripts/bench/setup.sh          (as root, or with sudo available)
#
# apt: libfilament-tools (cmgen), openexr (exrenvmap), openimageio-tools (oiiotool, iinfo,
#      idiff), hyperfine, libegl1 + libgl1-mesa-dri (Mesa llvmpipe through EGL, for
#      render_llvmpipe.py), linux-perf (perf, for rays.sh), libllvm19 (Mitsuba 3's llvm_ad_rgb
#      variant, for the path tracing comparison: LLVM 15 cannot compile its kernels).
# venv scripts/bench/.venv: py360convert skylibs numpy imageio moderngl (with glcontext), mitsuba
#      (run with DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so), and
#      opencv-python-headless when it installs (py360convert then uses cv2.remap instead of
#      scipy).
# Then writes the test inputs (scripts/bench/data/) with make_input.py.
# Set PIN=1 to install the exact versions recorded in BENCHMARKS.md (pip packages only).
set -euo pipefail

BENCH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi

APT_PKGS=(libfilament-tools openexr openimageio-tools hyperfine libegl1 libgl1-mesa-dri linux-perf libllvm19)
missing=()
for p in "${APT_PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  $SUDO apt-get update
  for p in "${missing[@]}"; do
    if ! DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y "$p"; then
      echo "warning: apt package $p did not install; its benchmark rows will be skipped" >&2
    fi
  done
else
  echo "apt packages already installed: ${APT_PKGS[*]}"
fi

PYTHON="${PYTHON:-python3}"
if [ ! -x "$BENCH/.venv/bin/python" ]; then
  "$PYTHON" -m venv "$BENCH/.venv"
fi
PIP="$BENCH/.venv/bin/pip"
if [ "${PIN:-0}" = 1 ]; then
  "$PIP" install py360convert==1.0.4 skylibs==0.7.7 numpy==2.4.6 imageio==2.38.2 scipy==1.17.1 \
    moderngl==5.13.0 glcontext==3.1.0
  "$PIP" install opencv-python-headless==5.1.0.95 ||
    echo "warning: opencv-python-headless did not install; py360convert will use scipy" >&2
else
  "$PIP" install py360convert skylibs numpy imageio moderngl
  "$PIP" install mitsuba || echo "warning: mitsuba did not install; no path tracing comparison" >&2
  "$PIP" install opencv-python-headless ||
    echo "warning: opencv-python-headless did not install; py360convert will use scipy" >&2
fi
"$BENCH/.venv/bin/python" - <<'EOF'
import importlib.metadata as md
import py360convert.utils as pu
for p in ["py360convert", "skylibs", "numpy", "scipy", "imageio", "opencv-python-headless",
          "moderngl", "glcontext", "mitsuba"]:
    try:
        print("%-24s %s" % (p, md.version(p)))
    except md.PackageNotFoundError:
        print("%-24s (not installed)" % p)
print("py360convert resamples with", "cv2.remap" if pu.cv2 is not None else "scipy map_coordinates")
try:
    import moderngl
    ctx = moderngl.create_standalone_context(backend="egl")
    print("OpenGL through EGL:", ctx.info["GL_RENDERER"], "|", ctx.info["GL_VERSION"])
except Exception as e:  # render.sh then stops with a message
    print("warning: no EGL OpenGL context (render_llvmpipe.py will not run):", e)
EOF
for t in cmgen exrenvmap oiiotool iinfo idiff hyperfine perf; do
  printf '%-10s %s\n' "$t" "$(command -v "$t" || echo MISSING)"
done

if [ ! -f "$BENCH/data/in.hdr" ] || [ ! -f "$BENCH/data/in.exr" ]; then
  "$BENCH/.venv/bin/python" "$BENCH/make_input.py"
fi
