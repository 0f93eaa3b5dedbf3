#!/usr/bin/env bash
# Lat-long 2048x1024 HDR -> 512-texel cube faces, file to file, for mirrorball and its peers.
#
#   bash scripts/bench/convert.sh            (from the repo root, or from anywhere)
#
# Environment: RUNS (default 7), WARMUP (default 1), MIRRORBALL (default target/release/mirrorball).
# Needs: bash scripts/bench/setup.sh (hyperfine, cmgen, exrenvmap, oiiotool, the Python venv).
# Every command is tried once first; a tool that is missing or fails is skipped with a message.
# Commands run in scripts/bench/ (data/ and out/ are relative to it). Results:
#   scripts/bench/results/hyperfine_convert.json  (hyperfine --export-json)
#   scripts/bench/results/convert_commands.tsv    (name, command: hyperfine keeps only the name)
#   scripts/bench/results/inproc.json             (in-process py360convert / skylibs timings)
#   scripts/bench/results/convert.json            (merged: machine, versions, medians, ratios)
set -euo pipefail

BENCH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$BENCH/../.." && pwd)"
RUNS="${RUNS:-7}"
WARMUP="${WARMUP:-1}"
MB="${MIRRORBALL:-$ROOT/target/release/mirrorball}"
PY="$BENCH/.venv/bin/python"
cd "$BENCH"

if [ ! -x "$PY" ]; then
  echo "no Python venv at $PY: run bash scripts/bench/setup.sh first" >&2
  exit 1
fi
if ! command -v hyperfine >/dev/null; then
  echo "hyperfine not installed: run bash scripts/bench/setup.sh first" >&2
  exit 1
fi
if [ ! -f data/in.hdr ] || [ ! -f data/in.exr ]; then
  "$PY" make_input.py
fi

mkdir -p results
LOADAVG_START="$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || true)"
export LOADAVG_START
echo "load average at start: $LOADAVG_START (on $(nproc) cpus)"
rm -rf out/convert
mkdir -p out/convert

names=()
cmds=()
# has_size W H FILE...: every FILE exists and is W x H (checked with iinfo when installed)
has_size() {
  local w="$1" h="$2" f
  shift 2
  for f in "$@"; do
    [ -s "$f" ] || { echo "  missing output: $f" >&2; return 1; }
    if command -v iinfo >/dev/null && ! iinfo "$f" 2>/dev/null | grep -Eq ": +$w x +$h,"; then
      echo "  not ${w}x${h}: $(iinfo "$f" 2>&1 | head -n 1)" >&2
      return 1
    fi
  done
}
# try NAME CMD CHECK: run CMD once (also a warm-up), then CHECK (a command testing the
# outputs); keep CMD for hyperfine only if both succeed
try() {
  local name="$1" cmd="$2" check="$3" rc=0
  bash -c "$cmd" >out/convert/last.log 2>&1 || rc=$?
  if [ "$rc" != 0 ]; then
    echo "skipped: $name (exit status $rc)" >&2
    tail -n 5 out/convert/last.log >&2 || true
  elif ! eval "$check"; then
    echo "skipped: $name (exit status 0 but the expected output files are not there)" >&2
  else
    names+=("$name")
    cmds+=("$cmd")
    echo "ok:      $name"
  fi
}
FACES6="posx negx posy negy posz negz"

# mirrorball: six HDR faces from a {face} pattern
if [ -x "$MB" ]; then
  rm -rf out/mb
  mkdir -p out/mb
  try "mirrorball" "$MB convert data/in.hdr 'out/mb/{face}.hdr' --to cube --size 512 --quiet" \
    'has_size 512 512 $(for f in $FACES6; do echo out/mb/$f.hdr; done)'
else
  echo "skipped: mirrorball ($MB not found; build it with cargo build --release)" >&2
fi

CMGEN_FACES="px nx py ny pz nz"
if command -v cmgen >/dev/null; then
  mkdir -p out/convert/cmgen out/convert/cmgen_nomirror
  try "cmgen" "cmgen -q -s 512 -f hdr --extract=out/convert/cmgen data/in.hdr" \
    'has_size 512 512 $(for f in $CMGEN_FACES; do echo out/convert/cmgen/in/$f.hdr; done)'
  try "cmgen --no-mirror" "cmgen -q -s 512 -f hdr --no-mirror --extract=out/convert/cmgen_nomirror data/in.hdr" \
    'has_size 512 512 $(for f in $CMGEN_FACES; do echo out/convert/cmgen_nomirror/in/$f.hdr; done)'
else
  echo "skipped: cmgen (apt-get install -y libfilament-tools)" >&2
fi

if command -v exrenvmap >/dev/null; then
  try "exrenvmap" "exrenvmap -li -c -w 512 data/in.exr out/convert/exrenvmap.exr" \
    'has_size 512 3072 out/convert/exrenvmap.exr'
  try "exrenvmap -f 1 1" "exrenvmap -li -c -w 512 -f 1 1 data/in.exr out/convert/exrenvmap_f11.exr" \
    'has_size 512 3072 out/convert/exrenvmap_f11.exr'
else
  echo "skipped: exrenvmap (apt-get install -y openexr)" >&2
fi

try "py360convert e2e" ".venv/bin/python py360_e2e.py data/in.hdr out/convert/py360" \
  'has_size 512 512 $(for f in F R B L U D; do echo out/convert/py360/$f.hdr; done)'

# hyperfine 1.15 stores only the -n name in its JSON: keep the commands beside it
: >results/convert_commands.tsv
for i in "${!names[@]}"; do
  printf '%s\t%s\n' "${names[$i]}" "${cmds[$i]}" >>results/convert_commands.tsv
done

if [ "${#names[@]}" -gt 0 ]; then
  args=()
  for i in "${!names[@]}"; do
    args+=(-n "${names[$i]}" "${cmds[$i]}")
  done
  hyperfine --runs "$RUNS" --warmup "$WARMUP" --style basic \
    --export-json results/hyperfine_convert.json "${args[@]}"
else
  echo "no file-to-file command ran" >&2
  rm -f results/hyperfine_convert.json
fi

echo
echo "in-process timings (median of $RUNS):"
"$PY" inproc.py data/in.hdr --runs "$RUNS" --json results/inproc.json

MIRRORBALL="$MB" "$PY" summarize.py --hyperfine results/hyperfine_convert.json \
  --inproc results/inproc.json --commands results/convert_commands.tsv --out results/convert.json
