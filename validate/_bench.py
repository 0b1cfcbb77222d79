"""What the benchmarks share: run a measurement in a fresh interpreter (so ru_maxrss is that
run's own peak) and read the JSON record it prints last."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_child(code: str, *args: object, root: Path = ROOT) -> dict:
    """Run ``code`` with ``args`` in a new Python from ``root`` (default: this project, so its
    sponge_fab is the one imported; another checkout benchmarks that version); return its last
    JSON line."""
    res = subprocess.run(
        [sys.executable, "-c", code, *map(str, args)], cwd=root, capture_output=True, text=True, check=True
    )
    return json.loads(res.stdout.strip().splitlines()[-1])
