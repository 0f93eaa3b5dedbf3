#!/usr/bin/env bash
# Ray tracing throughput: mirrorball render --mapping raytrace at 512x512, 16 spp.
#
#   bash scripts/bench/rays.sh            (from anywhere)
#
# Scenes: two_spheres (data/two_spheres.toml: two mirror spheres, radius 1, at x = -1.1 and
# +1.1 over a matte floor, builtin:sky) and teapot (no --scene/--mesh: the built-in teapot).
# Per scene one untimed run, then RUNS (default 5) runs of
#   MIRRORBALL_TIMING=1 mirrorball render [--scene data/two_spheres.toml] --mapping raytrace \
#     --size 512x512 --spp 16 -o out/rays/SCENE.png -q
# (median of the timing line's M rays/s: every ray cast, camera and reflection, over the trace
# time), then one profiled run per scene:
#   perf record -e cpu-clock -F 2000 -g -o /tmp/rays_SCENE.data mirrorball render ...
#   perf report -v -i /tmp/rays_SCENE.data --no-children --sort symbol -g none
# (the whole process: loading the scene and building the environment included; -v adds a
# sample address to each symbol, which addr2line turns into the mirrorball function inlined
# there for the closures perf names core::ops::function::...::call_mut), and a second profiled
# run with `perf record -D MS` (sampling starts MS = the median load time + 40 ms after the
# exec): the trace phase alone.
# Environment: RUNS, MIRRORBALL, MAXLOAD (2.5), LOAD_WAIT (900 s), PERF=0 to skip perf.
# Results: results/rays_runs.tsv, results/rays_perf_SCENE[_trace].txt, results/rays.json.
set -euo pipefail

BENCH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$BENCH/../.." && pwd)"
RUNS="${RUNS:-5}"
MB="${MIRRORBALL:-$ROOT/target/release/mirrorball}"
PY="$BENCH/.venv/bin/python"
# shellcheck source=benchlib.sh
. "$BENCH/benchlib.sh"
cd "$BENCH"

mkdir -p results out/rays
wait_load
FACTS="$(mktemp)"
trap 'rm -f "$FACTS"' EXIT
{
  bench_facts
  echo "loadavg_start=$(loadavg)"
  echo "runs=$RUNS"
  echo "date=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "perf_version=$(perf --version 2>/dev/null || echo missing)"
} >"$FACTS"
echo "load average at start: $(loadavg) (on $(nproc) cpus)"

scene_args() {
  case "$1" in
    two_spheres) echo "--scene data/two_spheres.toml" ;;
    teapot) echo "" ;;
  esac
}
COMMON=(--mapping raytrace --size 512x512 --spp 16 -q)

: >results/rays_runs.tsv
for scene in two_spheres teapot; do
  # shellcheck disable=SC2046
  set -- $(scene_args "$scene")
  echo "mirrorball $scene: $* ${COMMON[*]}"
  mb_time /dev/null warmup "$@" "${COMMON[@]}" -o "out/rays/$scene.png"
  for _ in $(seq "$RUNS"); do
    mb_time results/rays_runs.tsv "$scene" "$@" "${COMMON[@]}" -o "out/rays/$scene.png"
  done
  grep -P "^$scene\t" results/rays_runs.tsv | cut -f3 | sed 's/^/  /'
done

# perf_profile SCENE SUFFIX DELAY_MS: profile one run (perf -D: start sampling DELAY_MS after
# the exec, 0 = from the start) into results/rays_perf_SCENE[SUFFIX].txt
perf_profile() {
  local scene="$1" suffix="$2" delay="$3" data="/tmp/rays_$1$2.data" ok=0 _
  local dargs=()
  if [ "$delay" != 0 ]; then dargs=(-D "$delay"); fi
  # shellcheck disable=SC2046
  set -- $(scene_args "$scene")
  for _ in 1 2 3; do
    if [ -x "$MB" ] && perf record -q "${dargs[@]}" -e cpu-clock -F 2000 -g -o "$data" "$MB" render \
      "$@" "${COMMON[@]}" -o "out/rays/$scene.png" 2>/dev/null; then
      ok=1
      break
    fi
    echo "  perf record failed for $scene (binary being rebuilt?): retry in 10 s" >&2
    sleep 10
  done
  if [ "$ok" = 1 ]; then
    perf report -v -i "$data" --no-children --sort symbol -g none 2>/dev/null |
      grep -v '^#' | grep -v '^$' >"results/rays_perf_$scene$suffix.txt" || true
    perf_args+=(--perf "$scene${suffix/_/:}=results/rays_perf_$scene$suffix.txt")
  fi
}

perf_args=()
if [ "${PERF:-1}" != 0 ] && command -v perf >/dev/null; then
  for scene in two_spheres teapot; do
    perf_profile "$scene" "" 0
    # the trace phase alone: start sampling 40 ms after the median load time
    perf_profile "$scene" _trace "$(( $("$PY" timing_summary.py load-ms --runs results/rays_runs.tsv "$scene") + 40 ))"
  done
else
  echo "perf skipped" >&2
fi

{
  echo "loadavg_end=$(loadavg)"
  if [ -x "$MB" ]; then echo "mirrorball_sha256_end=$(sha256sum "$MB" | cut -c1-16)"; fi
} >>"$FACTS"
"$PY" timing_summary.py rays --runs results/rays_runs.tsv "${perf_args[@]}" --binary "$MB" \
  --facts "$FACTS" --out results/rays.json
echo "load average at end: $(loadavg)"
