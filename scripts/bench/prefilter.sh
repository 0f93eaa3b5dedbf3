#!/usr/bin/env bash
# Prefiltering side by side with cmgen (Filament), one run, on the same 2048 x 1024 float EXR
# (the built-in sky): CPU seconds (user + system) and wall seconds of each, three runs, the
# median; then the errors of both against the brute-force integral over every source texel
# (examples/ibl_accuracy.rs) at cmgen's five levels. Writes scripts/bench/results/prefilter.md.
#
#   bash scripts/bench/prefilter.sh      (needs cmgen: apt-get install libfilament-tools)
set -euo pipefail
BENCH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$BENCH/../.." && pwd)"
MB="${MB:-$ROOT/target/release/mirrorball}"
source "$BENCH/benchlib.sh"
OUT="$BENCH/results/prefilter.md"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
(cd "$ROOT" && cargo build --release -q && cargo build --release -q --example ibl_accuracy)
ACC="$ROOT/target/release/examples/ibl_accuracy"
cd "$WORK"
"$MB" convert builtin:sky sky.exr --to latlong --size 1024 -q
# cmgen puts +Z at the lat-long's centre and mirrors: its faces of the input turned 180
# degrees are mirrorball's faces of the input
"$MB" convert sky.exr rolled.exr --to latlong --rotate 180,0,0 -q

# median of three runs of a command: "cpu_s wall_s"
timed() {
  local runs=()
  for k in 1 2 3; do
    wait_load
    /usr/bin/time -f "%U %S %e" -o t.txt "$@" > /dev/null 2>&1
    runs+=("$(awk '{ printf "%.2f %.2f", $1 + $2, $3 }' t.txt)")
  done
  printf '%s\n' "${runs[@]}" | sort -n | sed -n 2p
}

cm_ld=$(timed cmgen -q -s 256 -f exr --ibl-ld=cm_ld rolled.exr)
cm_irr=$(timed cmgen -q -s 32 -f exr --ibl-irradiance=cm_irr rolled.exr)
mb_ld=$(timed "$MB" prefilter sky.exr -o spec.ktx2 -q)
mb_ld5=$(timed "$MB" prefilter sky.exr -o 'mb5/{level}/{face}.exr' --levels 5 --schedule filament -q)
mb_irr=$(timed "$MB" prefilter sky.exr --diffuse 'irr/{face}.exr' --diffuse-size 32 -q)

{
  echo "# Prefiltering: mirrorball against cmgen $(dpkg-query -W -f='${Version}' libfilament-tools 2>/dev/null || echo '?')"
  echo
  echo "$(date -u +%F), $(nproc) cores, input: the built-in sky as a 2048 x 1024 float EXR; median of 3 runs."
  echo
  echo "| job | cmgen CPU-s / wall-s | mirrorball CPU-s / wall-s | CPU ratio |"
  echo "|---|---|---|---|"
  ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b / a }'; }
  set -- $cm_ld; c1=$1; w1=$2; set -- $mb_ld; c2=$1; w2=$2
  echo "| specular 256: cmgen 5 levels (256-16), mirrorball 9 (256-1) | $c1 / $w1 | $c2 / $w2 | $(ratio "$c1" "$c2") |"
  set -- $mb_ld5; c3=$1; w3=$2
  echo "| specular 256, mirrorball the same 5 levels | $c1 / $w1 | $c3 / $w3 | $(ratio "$c1" "$c3") |"
  set -- $cm_irr; c1=$1; w1=$2; set -- $mb_irr; c2=$1; w2=$2
  echo "| irradiance cube 32 | $c1 / $w1 | $c2 / $w2 | $(ratio "$c1" "$c2") |"
  echo
  echo "Errors against the brute-force integral over every source texel (luminance, relative;"
  echo "500 texels a level: 400 spread, the 100 nearest the sun):"
  echo
  echo "cmgen (default 1024 samples):"
  echo
  "$ACC" sky.exr "cm_ld/rolled/m{level}_{face}.exr" --faces px,nx,py,ny,pz,nz \
    --alphas 0,0.017949,0.085786,0.25,1 --levels 1,2,3,4
  echo
  echo "mirrorball (the same levels):"
  echo
  "$ACC" sky.exr "mb5/{level}/{face}.exr" --alphas 0,0.017949,0.085786,0.25,1 --levels 1,2,3,4
} | tee "$OUT"
