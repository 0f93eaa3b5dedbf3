#!/usr/bin/env python3
"""Medians of mirrorball's MIRRORBALL_TIMING lines, for render.sh and rays.sh.

    timing_summary.py render --runs RUNS.tsv --llvmpipe render_llvmpipe.json --facts F.txt --out render.json
    timing_summary.py rays   --runs RUNS.tsv --perf LABEL=report.txt ... --facts F.txt --out rays.json

RUNS.tsv rows (benchlib.sh mb_time): label, wall microseconds, the timing line
`load 486.4 ms, prepare 104.5 ms, trace 94.9 ms, 1048576 rays, 11.05 M rays/s, 99224 triangles`.
F.txt: KEY=VALUE lines (machine, binary, load averages), copied into the JSON.
"""
import argparse
import json
import re
import statistics
import subprocess
import sys

UNIT = {"s": 1e3, "ms": 1.0, "us": 1e-3, "µs": 1e-3, "ns": 1e-6}
PHASE = re.compile(r"(load|prepare|trace) ([0-9.]+) (s|ms|us|µs|ns)\b")
RAYS = re.compile(r"([0-9]+) rays, ([0-9.]+) M rays/s, ([0-9]+) triangles")

# mode -> (label in RUNS.tsv, llvmpipe mode)
RENDER_MODES = [
    ("sphere-per-vertex", "sphere-per-vertex"),
    ("sphere-per-pixel", "sphere-per-pixel"),
    ("cube-per-pixel", "cube-per-pixel"),
]


def parse_runs(path):
    runs = {}
    for row in open(path):
        label, wall_us, line = row.rstrip("\n").split("\t", 2)
        r = {"wall_ms": int(wall_us) / 1e3, "line": line}
        for name, value, unit in PHASE.findall(line):
            r[name + "_ms"] = float(value) * UNIT[unit]
        m = RAYS.search(line)
        if m:
            r["rays"] = int(m.group(1))
            r["mrays_per_s"] = float(m.group(2))
            r["triangles"] = int(m.group(3))
        runs.setdefault(label, []).append(r)
    return runs


def medians(rs):
    out = {"runs": len(rs)}
    for k in ("wall_ms", "load_ms", "prepare_ms", "trace_ms", "mrays_per_s"):
        vals = [r[k] for r in rs if k in r]
        if vals:
            out[k] = statistics.median(vals)
            out[k + "_min"] = min(vals)
            out[k + "_max"] = max(vals)
    for k in ("rays", "triangles"):
        vals = sorted({r[k] for r in rs if k in r})
        if vals:
            out[k] = vals[0] if len(vals) == 1 else vals
    out["lines"] = [r["line"] for r in rs]
    out["wall_all_ms"] = [r["wall_ms"] for r in rs]
    return out


def facts(path):
    d = {}
    if path:
        for line in open(path):
            if "=" in line:
                k, v = line.rstrip("\n").split("=", 1)
                d[k] = v
    return d


def render(args):
    runs = parse_runs(args.runs)
    lp = json.load(open(args.llvmpipe)) if args.llvmpipe else None
    lp_by = {}
    if lp:
        for r in lp["results"]:
            lp_by[(r["mode"], r["cull_back_faces"])] = r
    rows = []
    for label, lp_mode in RENDER_MODES:
        if label not in runs:
            continue
        mb = medians(runs[label])
        row = {"mode": label, "mirrorball": mb}
        for cull, key in ((True, "llvmpipe"), (False, "llvmpipe_no_cull")):
            r = lp_by.get((lp_mode, cull))
            if r:
                row[key + "_ms"] = r["median_ms"]
                row[key + "_over_trace"] = r["median_ms"] / mb["trace_ms"]
                row[key + "_over_wall"] = r["median_ms"] / mb["wall_ms"]
        rows.append(row)
    out = {"facts": facts(args.facts), "llvmpipe": lp and {k: v for k, v in lp.items() if k != "results"},
           "rows": rows}
    if lp:
        out["llvmpipe_results"] = lp["results"]
    json.dump(out, open(args.out, "w"), indent=1)

    print()
    if lp:
        print("llvmpipe: %s | %s" % (lp["gl"]["GL_RENDERER"], lp["gl"]["GL_VERSION"]))
    print("| mode | llvmpipe ms | llvmpipe ms, no culling | mirrorball trace ms | ratio llvmpipe / trace | "
          "ratio, no culling | mirrorball wall ms |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for row in rows:
        mb = row["mirrorball"]
        f = lambda k, fmt: (fmt % row[k]) if k in row else "-"  # noqa: E731
        print("| %s | %s | %s | %.1f | %s | %s | %.0f |" % (
            row["mode"], f("llvmpipe_ms", "%.1f"), f("llvmpipe_no_cull_ms", "%.1f"), mb["trace_ms"],
            f("llvmpipe_over_trace", "%.2f"), f("llvmpipe_no_cull_over_trace", "%.2f"), mb["wall_ms"]))
    print("wrote", args.out)


PERF_LINE = re.compile(r"\s*([0-9.]+)%\s+(?:(0x[0-9a-f]+)\s+\S\s+)?\[(.)\]\s+(.*?)\s*(?:-\s+-\s*)?$")
MB_FN = re.compile(r"mirrorball_\w+(?:::[A-Za-z_]\w*)*")


def inlined_in(binary, addr):
    """The innermost mirrorball function addr2line names at addr (closures and inlined
    std adaptors show up in perf as core::ops::function::...::call_mut)."""
    try:
        text = subprocess.run(["addr2line", "-e", binary, "-f", "-i", "-C", addr],
                              capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.TimeoutExpired):
        return None
    for name in text.splitlines()[::2]:
        m = MB_FN.search(name)
        if m:
            return m.group(0)
    return None


def parse_perf(path, top, binary=None):
    """`perf report [-v] --no-children --sort symbol -g none` text -> entries, best first."""
    entries = []
    for line in open(path, errors="replace"):
        m = PERF_LINE.match(line)
        if not m:
            continue
        e = {"percent": float(m.group(1)), "where": "kernel" if m.group(3) == "k" else "user",
             "symbol": m.group(4).strip()}
        if m.group(2):
            e["sample_addr"] = m.group(2)
            if binary and not e["symbol"].startswith(("mirrorball", "__", "[")) and e["where"] == "user":
                inl = inlined_in(binary, m.group(2))
                if inl:
                    e["inlined_in"] = inl
        entries.append(e)
        if len(entries) >= top:
            break
    return entries


def rays(args):
    runs = parse_runs(args.runs)
    perf = {}
    for item in args.perf or []:
        label, path = item.split("=", 1)
        perf[label] = parse_perf(path, args.top, args.binary)
    rows = []
    for label, rs in runs.items():
        row = {"scene": label, "mirrorball": medians(rs)}
        if label in perf:
            row["perf_top"] = perf[label]
        if label + ":trace" in perf:
            row["perf_top_trace_phase"] = perf[label + ":trace"]
        rows.append(row)
    out = {"facts": facts(args.facts), "rows": rows}
    json.dump(out, open(args.out, "w"), indent=1)
    print()
    print("| scene | rays | median M rays/s | trace ms | wall ms | triangles |")
    print("|---|---:|---:|---:|---:|---:|")
    for row in rows:
        mb = row["mirrorball"]
        print("| %s | %s | %.2f | %.0f | %.0f | %s |" % (row["scene"], mb.get("rays"), mb["mrays_per_s"],
                                                     mb["trace_ms"], mb["wall_ms"], mb.get("triangles")))
    for row in rows:
        for key, what in (("perf_top", "whole process"), ("perf_top_trace_phase", "after the load phase")):
            if key not in row:
                continue
            print("\nperf, %s (%s, cpu-clock):" % (row["scene"], what))
            for e in row[key]:
                extra = " (at a sample: inlined in %s)" % e["inlined_in"] if "inlined_in" in e else ""
                print("  %6.2f%%  %s%s" % (e["percent"], e["symbol"], extra))
    print("wrote", args.out)


def load_ms(args):
    """Print the median load time (ms, rounded up) of one label: rays.sh's perf -D delay."""
    rs = parse_runs(args.runs).get(args.label, [])
    vals = [r["load_ms"] for r in rs if "load_ms" in r]
    print(int(statistics.median(vals) + 0.999) if vals else 0)


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("load-ms")
    c.add_argument("--runs", required=True)
    c.add_argument("label")
    a = sub.add_parser("render")
    a.add_argument("--runs", required=True)
    a.add_argument("--llvmpipe")
    a.add_argument("--facts")
    a.add_argument("--out", required=True)
    b = sub.add_parser("rays")
    b.add_argument("--runs", required=True)
    b.add_argument("--perf", action="append", help="LABEL=perf report text")
    b.add_argument("--top", type=int, default=12)
    b.add_argument("--binary", help="the profiled binary: name the mirrorball function inlined at "
                   "each closure's sample address (addr2line)")
    b.add_argument("--facts")
    b.add_argument("--out", required=True)
    args = ap.parse_args()
    {"render": render, "rays": rays, "load-ms": load_ms}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
