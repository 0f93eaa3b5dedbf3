#!/usr/bin/env python3
"""Merge hyperfine's JSON and inproc.py's JSON into results/convert.json and print a table of
medians with ratios to mirrorball (tool median / mirrorball median: > 1 means mirrorball is
faster). Called by convert.sh; also usable alone:

  summarize.py --hyperfine results/hyperfine_convert.json --inproc results/inproc.json \
               --out results/convert.json
"""
import argparse
import datetime
import importlib.metadata as md
import json
import os
import platform
import shutil
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))


def sh(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=20).stdout.strip()
    except Exception:
        return ""


def machine():
    model = ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return {"cpus": os.cpu_count(), "cpu_model": model, "mem_total": mem,
            "kernel": platform.release(), "os": sh(["sh", "-c", ". /etc/os-release; echo $PRETTY_NAME"]),
            "loadavg_at_start": os.environ.get("LOADAVG_START"),
            "loadavg_at_end": " ".join(open("/proc/loadavg").read().split()[:3]) if os.path.exists("/proc/loadavg") else None}


def versions(mirrorball):
    v = {}
    for pkg in ["libfilament-tools", "openexr", "openimageio-tools", "hyperfine"]:
        v[pkg] = sh(["dpkg-query", "-W", "-f=${Version}", pkg]) or None
    v["python"] = platform.python_version()
    for pkg in ["py360convert", "skylibs", "numpy", "scipy", "opencv-python-headless", "scikit-image", "imageio"]:
        try:
            v[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            v[pkg] = None
    if mirrorball and os.path.exists(mirrorball):
        v["mirrorball"] = sh([mirrorball, "--version"]) or "unknown"
        v["mirrorball_git"] = sh(["git", "-C", HERE, "rev-parse", "--short", "HEAD"])
    return v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hyperfine", default=os.path.join(HERE, "results", "hyperfine_convert.json"))
    ap.add_argument("--inproc", default=os.path.join(HERE, "results", "inproc.json"))
    ap.add_argument("--commands", default=os.path.join(HERE, "results", "convert_commands.tsv"),
                    help="name<TAB>command lines written by convert.sh")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "convert.json"))
    ap.add_argument("--mirrorball", default=os.environ.get("MIRRORBALL"))
    ap.add_argument("--machine-from", help="take date and machine (load averages) from an earlier "
                    "convert.json of the same run, when re-summarizing that run's raw files")
    a = ap.parse_args()

    commands = {}
    if os.path.exists(a.commands):
        for line in open(a.commands):
            if "\t" in line:
                k, v = line.rstrip("\n").split("\t", 1)
                commands[k] = v
    rows = []
    if os.path.exists(a.hyperfine):
        for r in json.load(open(a.hyperfine))["results"]:
            rows.append({"name": r.get("command_name") or r["command"], "kind": "file to file (hyperfine, wall)",
                         "command": commands.get(r["command"], r["command"]), "median_s": r["median"], "mean_s": r["mean"],
                         "stddev_s": r["stddev"], "min_s": r["min"], "max_s": r["max"],
                         "user_s": r["user"], "system_s": r["system"], "runs": len(r["times"])})
    if os.path.exists(a.inproc):
        for k, r in json.load(open(a.inproc))["results"].items():
            rows.append({"name": k, "kind": "in-process (perf_counter, no I/O)", "command": None,
                         "median_s": r["median"], "min_s": r["min"], "max_s": r["max"], "runs": len(r["runs"])})
    mb = next((r for r in rows if r["name"] == "mirrorball"), None)
    for r in rows:
        r["ratio_to_mirrorball"] = (r["median_s"] / mb["median_s"]) if mb else None

    out = {
        "benchmark": "lat-long 2048x1024 RGB float (data/in.hdr, data/in.exr) -> 512-texel cube faces",
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "machine": machine(),
        "versions": versions(a.mirrorball),
        "note": "all rows measured side by side in one run of convert.sh; compare ratios, not "
                "absolute times, across runs (shared, noisy machine)",
        "mirrorball": "measured" if mb else "pending (binary missing or failed)",
        "cwd": "scripts/bench (commands use data/ and out/ relative to it)",
        "rows": rows,
    }
    if a.machine_from:
        old = json.load(open(a.machine_from))
        out["date_utc"] = old["date_utc"]
        out["machine"] = old["machine"]
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(out, f, indent=1)

    print()
    print("lat-long 2048x1024 -> cube 512 (%s, %s cpus; medians)" % (out["machine"]["cpu_model"], out["machine"]["cpus"]))
    print("%-40s %-11s %9s %9s %9s  %s" % ("tool", "kind", "median s", "cpu s", "runs", "x mirrorball"))
    for r in rows:
        cpu = r.get("user_s", None)
        cpu = "%9.3f" % (r["user_s"] + r["system_s"]) if cpu is not None else "%9s" % "-"
        ratio = "%.2f" % r["ratio_to_mirrorball"] if r["ratio_to_mirrorball"] is not None else "pending"
        kind = "file" if r["kind"].startswith("file") else "in-process"
        print("%-40s %-11s %9.4f %s %9d  %s" % (r["name"], kind, r["median_s"], cpu, r["runs"], ratio))
    print("(x mirrorball = tool median / mirrorball file-to-file median; in-process rows exclude I/O)")
    print("wrote " + os.path.relpath(a.out))


if __name__ == "__main__":
    main()
