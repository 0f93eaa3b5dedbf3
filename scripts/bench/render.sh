#!/usr/bin/env bash
# One 1024x1024 frame of a 99,224-triangle sphere: mirrorball's render (trace time) beside the
# lecture's GLSL shaders on Mesa llvmpipe (render_llvmpipe.py), in one run.
#
#   bash scripts/bench/render.sh            (from anywhere)
#
# Environment: RUNS (mirrorball runs per mode, default 7), LP_WARMUP (5), LP_FRAMES (30),
# MIRRORBALL (default target/release/mirrorball), MAXLOAD (2.5) and LOAD_WAIT (900 s): wait
# for the 1-minute load average to fall to MAXLOAD before starting.
# mirrorball, per mode, one untimed run then RUNS runs of
#   MIRRORBALL_TIMING=1 mirrorball render --mesh sphere:158 --size 1024x1024 --spp 1 \
#     --eye 0,0,3.2 --target 0,0,0 --fov 40 --mapping MODE [--per-vertex] -o out/render/r.png -q
# (median of the timing line's `trace`, the per-frame ray casting and shading of every pixel,
# and of the wall time of the whole process); then render_llvmpipe.py (median ms per frame,
# frames ended by glFinish). Ratio = llvmpipe ms / mirrorball trace ms.
# Results: results/render_runs.tsv (every mirrorball timing line), results/render_llvmpipe.json,
#          results/render.json (medians, ratios, machine, load averages).
set -euo pipefail

BENCH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$BENCH/../.." && pwd)"
RUNS="${RUNS:-7}"
MB="${MIRRORBALL:-$ROOT/target/release/mirrorball}"
PY="$BENCH/.venv/bin/python"
# shellcheck source=benchlib.sh
. "$BENCH/benchlib.sh"
cd "$BENCH"

if ! "$PY" -c "import moderngl" 2>/dev/null; then
  echo "moderngl missing in $PY: run bash scripts/bench/setup.sh first" >&2
  exit 1
fi
mkdir -p results out/render
wait_load
FACTS="$(mktemp)"
trap 'rm -f "$FACTS"' EXIT
{
  bench_facts
  echo "loadavg_start=$(loadavg)"
  echo "runs=$RUNS"
  echo "date=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
} >"$FACTS"
echo "load average at start: $(loadavg) (on $(nproc) cpus)"

FRAME=(--mesh sphere:158 --size 1024x1024 --spp 1 --eye 0,0,3.2 --target 0,0,0 --fov 40
  -o out/render/r.png -q)
: >results/render_runs.tsv
for mode in sphere-per-vertex sphere-per-pixel cube-per-pixel; do
  case "$mode" in
    sphere-per-vertex) flags=(--mapping sphere --per-vertex) ;;
    sphere-per-pixel) flags=(--mapping sphere) ;;
    cube-per-pixel) flags=(--mapping cube) ;;
  esac
  echo "mirrorball $mode: ${flags[*]}"
  mb_time /dev/null warmup "${FRAME[@]}" "${flags[@]}"
  for _ in $(seq "$RUNS"); do
    mb_time results/render_runs.tsv "$mode" "${FRAME[@]}" "${flags[@]}"
  done
  grep -P "^$mode\t" results/render_runs.tsv | cut -f3 | sed 's/^/  /'
done

echo
echo "Mesa llvmpipe (load average $(loadavg)):"
"$PY" render_llvmpipe.py --warmup "${LP_WARMUP:-5}" --frames "${LP_FRAMES:-30}" \
  --json results/render_llvmpipe.json --png-dir out/render/llvmpipe

{
  echo "loadavg_end=$(loadavg)"
  if [ -x "$MB" ]; then echo "mirrorball_sha256_end=$(sha256sum "$MB" | cut -c1-16)"; fi
} >>"$FACTS"
"$PY" timing_summary.py render --runs results/render_runs.tsv --llvmpipe results/render_llvmpipe.json \
  --facts "$FACTS" --out results/render.json
echo "load average at end: $(loadavg)"
