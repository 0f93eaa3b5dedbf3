#!/usr/bin/env python3
"""The phases of render.sh's 1024x1024 frame for several mirrorball binaries, interleaved:

    python3 scripts/bench/frame_phases.py ROUNDS BINARY [BINARY ...]

Each round renders the 99k-triangle sphere once per mode (sphere map per vertex, per pixel,
cube map per pixel) with every binary, MIRRORBALL_TIMING=1. Prints the medians (fastest-slowest)
of the timing line's load, prepare and trace, and of the process's wall time, in ms.
"""
import os
import re
import statistics
import subprocess
import sys
import time

MODES = [["sphere", "--per-vertex"], ["sphere"], ["cube"]]
PHASES = ["load", "prepare", "trace", "wall"]


def run(binary: str, mode: list[str]) -> dict[str, float]:
    command = [binary, "render", "--mesh", "sphere:158", "--size", "1024x1024", "--spp", "1",
               "--eye", "0,0,3.2", "--target", "0,0,0", "--fov", "40", "--mapping", *mode,
               "-o", "/tmp/frame_phases.png", "-q"]
    start = time.perf_counter()
    done = subprocess.run(command, env={**os.environ, "MIRRORBALL_TIMING": "1"},
                          capture_output=True, text=True, check=True)
    wall = (time.perf_counter() - start) * 1e3
    found = {k: float(v) for k, v in
             re.findall(r"(load|prepare|trace) ([0-9.]+) ms", done.stdout + done.stderr)}
    found["wall"] = wall
    return found


def main() -> None:
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rounds, binaries = int(sys.argv[1]), sys.argv[2:]
    seen: dict[tuple[str, str, str], list[float]] = {}
    for _ in range(rounds):
        for mode in MODES:
            for b in binaries:
                for phase, ms in run(b, mode).items():
                    seen.setdefault((" ".join(mode), b, phase), []).append(ms)
    for mode in MODES:
        name = " ".join(mode)
        for b in binaries:
            cells = []
            for phase in PHASES:
                t = seen[(name, b, phase)]
                cells.append(f"{phase} {statistics.median(t):6.1f} ({min(t):.0f}-{max(t):.0f})")
            print(f"{name:20s} {b}: " + "  ".join(cells))


if __name__ == "__main__":
    main()
