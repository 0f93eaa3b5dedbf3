#!/usr/bin/env bash
# Frame time of the material model's shader variant against the mirror's, on the same GPU
# (lavapipe here), interleaved in one run: a sphere filling most of a 1024x768 frame,
#   mirrorball render --gpu --mesh sphere:64 --fov 22 --size 1024x768 --frames 101 \
#     --blend env | --blend pbr --roughness R --metallic M
# for a rough metal (roughness 0.5, a level of the chain), a rough dielectric (roughness 0.55:
# a level of its own, diffuse light from the irradiance cube) and a textureless dielectric
# with SH9 diffuse; RUNS processes each (default 5), each printing the median of 100 frames
# after the first; the figure is the median over the processes, and the ratio is pbr ms over
# mirror ms (at most 1.3 asked). Writes scripts/bench/results/pbr_frame.md.
#
#   bash scripts/bench/pbr_frame.sh
set -euo pipefail
BENCH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$BENCH/../.." && pwd)"
MB="${MB:-$ROOT/target/release/mirrorball}"
RUNS="${RUNS:-5}"
source "$BENCH/benchlib.sh"
OUT="$BENCH/results/pbr_frame.md"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
common=(render --gpu --mesh sphere:64 --fov 22 --size 1024x768 --frames 101 -o f.png)
median_ms() {
  sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'
}
frame() {
  "$MB" "${common[@]}" "$@" 2>&1 | sed -n 's/.*frames: median \([0-9.]*\) ms.*/\1/p'
}
wait_load
"$MB" render -q --blend pbr --size 16x16 -o warm.png   # the lighting baked and cached once
declare -A ms
cases=("env" "pbr --roughness 0.5 --metallic 1" "pbr --roughness 0.55 --metallic 0" \
       "pbr --roughness 0.5 --metallic 0 --diffuse sh")
for k in $(seq "$RUNS"); do
  for c in "${cases[@]}"; do
    # shellcheck disable=SC2086
    ms["$c"]+="$(frame --blend $c) "
  done
done
device="$("$MB" "${common[@]}" --blend env 2>&1 | sed -n 's/^gpu \(.*\) (Vulkan).*/\1/p')"
{
  echo "# Material model against mirror, frame time ($device, $(date -u +%F))"
  echo
  echo "| shader variant | median ms | ratio to the mirror |"
  echo "|---|---|---|"
  base="$(echo "${ms[env]}" | tr ' ' '\n' | grep . | median_ms)"
  for c in "${cases[@]}"; do
    m="$(echo "${ms[$c]}" | tr ' ' '\n' | grep . | median_ms)"
    echo "| --blend $c | $m | $(awk -v a="$m" -v b="$base" 'BEGIN { printf "%.2f", a / b }') |"
  done
  echo
  echo "Each: the median over $RUNS processes of each process's median of 100 frames."
} | tee "$OUT"
