"""Benchmark: start-up time of the command line, each run in a fresh interpreter (child process).

Targets (issue 13): ``sponge-fab --help`` within 3x the time of ``python -c "import numpy, scipy"``,
and ``sponge-fab predict`` on a template within 1.5 s on an idle machine. Each command is run
``--repeat`` times (default 5) interleaved with the baseline, and the median is reported, so that the
ratios hold on a shared machine even when the absolute times do not.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

from _bench import ROOT

TEMPLATE = ROOT / "sponge_fab" / "templates" / "gripper4x2.yaml"
COMMANDS = {
    "baseline: python -c 'import numpy, scipy'": [sys.executable, "-c", "import numpy, scipy"],
    "sponge-fab --help": [sys.executable, "-m", "sponge_fab", "--help"],
    "sponge-fab --version": [sys.executable, "-m", "sponge_fab", "--version"],
    "sponge-fab predict gripper4x2": [sys.executable, "-m", "sponge_fab", "predict", str(TEMPLATE)],
}


def _time(cmd: list[str]) -> float:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    for cmd in COMMANDS.values():  # warm the file cache once, not timed
        _time(cmd)
    times: dict[str, list[float]] = {k: [] for k in COMMANDS}
    for _ in range(args.repeat):
        for name, cmd in COMMANDS.items():
            times[name].append(_time(cmd))
    base = statistics.median(next(iter(times.values())))
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"{name:42s} median {med:6.2f} s  ({med / base:4.2f} x baseline)")
    print(f"os.getloadavg(): {', '.join(f'{v:.2f}' for v in os.getloadavg())} (2 cores, shared)")


if __name__ == "__main__":
    main()
