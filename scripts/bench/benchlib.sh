# Helpers sourced by render.sh and rays.sh (bash). Expects BENCH, ROOT and MB to be set.
#
# wait_load              wait (up to LOAD_WAIT s, default 900) until the 1-minute load average
#                        is at most MAXLOAD (default 2.5); goes on with a warning after that
# mb_time OUT.tsv LABEL ARGS...
#                        run `MIRRORBALL_TIMING=1 $MB render ARGS...` once and append a row
#                        (label, wall microseconds, the stderr timing line) to OUT.tsv; retried (up to 6 times, 10 s apart) when the binary is
#                        missing or the run fails (the binary may be being rebuilt)

MAXLOAD="${MAXLOAD:-2.5}"
LOAD_WAIT="${LOAD_WAIT:-900}"

loadavg() { cut -d' ' -f1-3 /proc/loadavg; }

wait_load() {
  local waited=0 l1
  while :; do
    l1="$(cut -d' ' -f1 /proc/loadavg)"
    if awk -v l="$l1" -v m="$MAXLOAD" 'BEGIN { exit !(l <= m) }'; then
      return 0
    fi
    if [ "$waited" -ge "$LOAD_WAIT" ]; then
      echo "warning: load average $l1 still above $MAXLOAD after ${waited} s; going on" >&2
      return 0
    fi
    echo "load average $l1 > $MAXLOAD: waiting ($waited s so far)" >&2
    sleep 15
    waited=$((waited + 15))
  done
}

mb_time() {
  local out="$1" label="$2" try t0 t1 rc line
  shift 2
  local err
  err="$(mktemp)"
  for try in 1 2 3 4 5 6; do
    if [ ! -x "$MB" ]; then
      echo "  $MB missing (being rebuilt?): retry in 10 s" >&2
      sleep 10
      continue
    fi
    rc=0
    t0="$(date +%s%N)"
    MIRRORBALL_TIMING=1 "$MB" render "$@" 2>"$err" || rc=$?
    t1="$(date +%s%N)"
    line="$(grep -E '^load [0-9.]+ .*trace [0-9.]+ ' "$err" | tail -n 1 || true)"
    if [ "$rc" = 0 ] && [ -n "$line" ]; then
      # the timing line as it is; timing_summary.py parses it
      printf '%s\t%s\t%s\n' "$label" "$(( (t1 - t0) / 1000 ))" "$line" >>"$out"
      rm -f "$err"
      return 0
    fi
    echo "  run failed (exit $rc, try $try): $(tail -n 2 "$err" | tr '\n' ' ')" >&2
    sleep 10
  done
  rm -f "$err"
  echo "giving up on: $MB render $*" >&2
  return 1
}

# machine and binary facts, as KEY=VALUE lines for the summaries
bench_facts() {
  echo "cpus=$(nproc)"
  echo "cpu_model=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
  echo "kernel=$(uname -r)"
  echo "mirrorball=$MB"
  if [ -x "$MB" ]; then
    echo "mirrorball_mtime=$(date -u -r "$MB" +%Y-%m-%dT%H:%M:%SZ)"
    echo "mirrorball_sha256=$(sha256sum "$MB" | cut -c1-16)"
    echo "mirrorball_version=$("$MB" --version 2>/dev/null | head -n 1)"
  fi
  echo "git_head=$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null)"
  echo "git_dirty_files=$(git -C "$ROOT" status --porcelain --untracked-files=no 2>/dev/null | wc -l)"
}
