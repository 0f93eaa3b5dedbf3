#!/usr/bin/env bash
# Frame time of `mirrorball render --gpu` (wgpu on Vulkan; lavapipe here) for the 1024x1024,
# 99,224-triangle sphere frame, beside the lecture's shaders on Mesa llvmpipe through moderngl
# (render_llvmpipe.py: RGBA8 as the lecture has it, and --hdr: 32-bit float environment textures
# and colour buffer, mirrorball's formats), in one run.
#
#   bash scripts/bench/gpu_frame.sh            (from anywhere; after scripts/bench/setup.sh)
#
# mirrorball, per mode, RUNS processes (default 5) of
#   mirrorball render --gpu --frames 31 --msaa 1 --background 0,0,0 --mesh sphere:158 \
#     --size 1024x1024 --eye 0,0,3.2 --target 0,0,0 --fov 40 --mapping MODE [--per-vertex] \
#     --blend add:0.4|mix:0.8 --texture out/gpu/color.png
# (the lecture's blends, sphere mapping `color + env*0.4`, cube mapping `mix(base, cube, 0.8)`,
# with llvmpipe's 512x512 base colour texture, saved by render_llvmpipe.py)
# each printing the median of 30 frames after the first (record, submit, wait for the GPU; no
# read back; back faces of the closed sphere culled; environment maps and target 32-bit float,
# the base colour texture 8-bit sRGB); the figure
# is the median over the processes. llvmpipe: medians of 30 frames after 5 warm-up, back faces
# culled. Ratio = mirrorball ms / llvmpipe ms (above 1: mirrorball slower).
# Results: results/gpu_frame.json, results/gpu_frame_llvmpipe.json,
#          results/gpu_frame_llvmpipe_hdr.json.
set -euo pipefail

BENCH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$BENCH/../.." && pwd)"
RUNS="${RUNS:-5}"
MB="${MIRRORBALL:-$ROOT/target/release/mirrorball}"
PY="$BENCH/.venv/bin/python"
# shellcheck source=benchlib.sh
. "$BENCH/benchlib.sh"
cd "$BENCH"
mkdir -p results out/gpu
wait_load
"$PY" render_llvmpipe.py --no-extra --frames 1 --warmup 0 --write-color-map out/gpu/color.png \
  >/dev/null
echo "load average at start: $(loadavg) (on $(nproc) cpus)"

RAW="$(mktemp)"
trap 'rm -f "$RAW"' EXIT
for mode in sphere-per-vertex sphere-per-pixel cube-per-pixel; do
  case "$mode" in
    sphere-per-vertex) flags=(--mapping sphere --per-vertex --blend add:0.4) ;;
    sphere-per-pixel) flags=(--mapping sphere --blend add:0.4) ;;
    cube-per-pixel) flags=(--mapping cube --blend mix:0.8) ;;
  esac
  flags+=(--texture out/gpu/color.png)
  for _ in $(seq "$RUNS"); do
    line="$("$MB" render --gpu --frames 31 --msaa 1 --background 0,0,0 --mesh sphere:158 \
      --size 1024x1024 --eye 0,0,3.2 --target 0,0,0 --fov 40 "${flags[@]}" \
      -o out/gpu/frame.png -q 2>&1 | grep 'more frames')"
    echo "$mode	$line" | tee -a "$RAW"
  done
done
"$PY" render_llvmpipe.py --no-extra --json results/gpu_frame_llvmpipe.json
"$PY" render_llvmpipe.py --no-extra --hdr --json results/gpu_frame_llvmpipe_hdr.json
"$PY" - "$RAW" <<'PY'
import json, re, statistics, sys
rows = [l.rstrip("\n").split("\t", 1) for l in open(sys.argv[1]) if l.strip()]
lp = {r["mode"]: r["median_ms"] for r in json.load(open("results/gpu_frame_llvmpipe.json"))["results"]}
lph = {r["mode"]: r["median_ms"] for r in json.load(open("results/gpu_frame_llvmpipe_hdr.json"))["results"]}
out = {"device": None, "modes": {}, "loadavg_end": open("/proc/loadavg").read().split()[:3]}
print("\n| mode | mirrorball --gpu ms | llvmpipe RGBA8 ms | ratio | llvmpipe RGBA32F ms | ratio |")
print("|---|---:|---:|---:|---:|---:|")
for mode in ["sphere-per-vertex", "sphere-per-pixel", "cube-per-pixel"]:
    lines = [l for m, l in rows if m == mode]
    meds = [float(re.search(r"median ([0-9.]+) ms", l).group(1)) for l in lines]
    out["device"] = re.match(r"gpu (.*?): first", lines[0]).group(1)
    m = statistics.median(meds)
    out["modes"][mode] = {"mirrorball_ms": m, "mirrorball_runs_ms": meds, "llvmpipe_rgba8_ms": lp[mode],
                          "llvmpipe_rgba32f_ms": lph[mode], "ratio_rgba8": m / lp[mode],
                          "ratio_rgba32f": m / lph[mode], "lines": lines}
    print("| %s | %.1f | %.1f | %.2fx | %.1f | %.2fx |" % (mode, m, lp[mode], m / lp[mode], lph[mode], m / lph[mode]))
json.dump(out, open("results/gpu_frame.json", "w"), indent=1)
print("\nwrote results/gpu_frame.json (%s)" % out["device"])
PY
echo "load average at end: $(loadavg)"
