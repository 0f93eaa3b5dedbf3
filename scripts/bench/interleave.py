#!/usr/bin/env python3
"""Times shell commands side by side: each round runs every command once, in the order given,
so that a busy or quiet spell of the (shared) machine falls on all of them alike.

    python3 scripts/bench/interleave.py ROUNDS 'command 1' 'command 2' ...

Prints, per command, the median wall time in ms with the fastest and slowest run, and its
ratio to the first command's median. Wall time is Python's time.perf_counter around
subprocess.run; a command that fails stops the run.
"""
import statistics
import subprocess
import sys
import time


def main() -> None:
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rounds = int(sys.argv[1])
    commands = sys.argv[2:]
    times = [[] for _ in commands]
    for _ in range(rounds):
        for k, command in enumerate(commands):
            start = time.perf_counter()
            subprocess.run(command, shell=True, check=True)
            times[k].append((time.perf_counter() - start) * 1e3)
    first = statistics.median(times[0])
    for command, t in zip(commands, times):
        m = statistics.median(t)
        print(f"{m:8.1f} ms ({min(t):.1f}-{max(t):.1f})  first / it {first / m:5.2f}  {command}")


if __name__ == "__main__":
    main()
