"""Kill test: interrupt ``sponge-fab build --no-fe`` with SIGINT, SIGTERM and SIGKILL at several
points of its run, then run the next build, and count:

* OUT intact after the signal: the earlier output byte-identical, or a complete new output (its
  manifest lists every file, each with its SHA-256);
* the next build succeeds, and leaves no temporaries (``.sfab-*``) beside OUT.

Usage: ``python validate/kill_test.py [DESIGN] [--fractions 0.02,0.2,...] [--signals SIGINT,...]``.
The signal times are fractions of one measured uninterrupted build, so they land in start-up,
the body and molds stages, the export and the report; on a shared machine the stage each one hits
varies.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGKILL": signal.SIGKILL}


def tree(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (relative path -> sha256)."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def complete(out: Path) -> bool:
    """OUT is a whole sponge-fab output: its manifest lists exactly the other files, hashes match."""
    try:
        files = json.loads((out / "manifest.json").read_text())["files"]
    except (OSError, ValueError, KeyError):
        return False
    listed = {e["path"]: e["sha256"] for e in files}
    on_disk = tree(out)
    on_disk.pop("manifest.json", None)
    return on_disk == listed


def temporaries(parent: Path) -> list[str]:
    return sorted(n for n in os.listdir(parent) if n.startswith(".sfab-") or n.endswith((".partial", ".old")))


def build(design: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "sponge_fab", "build", str(design), "-o", str(out), "--no-fe"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"},
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", default=str(ROOT / "templates" / "fluidic2x1.yaml"))
    ap.add_argument("--fractions", default="0.01,0.15,0.4,0.7,0.9,0.98")
    ap.add_argument("--signals", default=",".join(SIGNALS), help="e.g. SIGINT,SIGKILL")
    args = ap.parse_args()
    design = Path(args.design).resolve()
    fractions = [float(f) for f in args.fractions.split(",")]
    work = Path(tempfile.mkdtemp(prefix="kill_test_"))
    out = work / "out"
    t0 = time.perf_counter()
    proc = build(design, out)
    _, err = proc.communicate()
    if proc.returncode != 0:
        print(f"the first build failed: {err.strip()}", file=sys.stderr)
        return 1
    full = time.perf_counter() - t0
    print(f"one build --no-fe: {full:.1f} s (shared machine); signals at {fractions} of it")
    counts = {
        "trials": 0,
        "out_intact_after_signal": 0,
        "earlier_kept": 0,
        "new_complete": 0,
        "exit_as_expected": 0,
        "temporaries_right_after_signal": 0,
        "next_build_ok": 0,
        "temporaries_after_next_build": 0,
        "tracebacks": 0,
    }
    for name in args.signals.split(","):
        sig = SIGNALS[name]
        for frac in fractions:
            earlier = tree(out)
            proc = build(design, out)
            time.sleep(frac * full)
            proc.send_signal(sig)
            _, err = proc.communicate()
            code = proc.returncode
            kept, new = tree(out) == earlier if out.is_dir() else False, complete(out)
            left = temporaries(work)
            expected = {"SIGINT": (130, 0), "SIGTERM": (143, 0), "SIGKILL": (-9, 0)}[name]
            counts["trials"] += 1
            counts["out_intact_after_signal"] += kept or new
            counts["earlier_kept"] += kept
            counts["new_complete"] += new and not kept
            counts["exit_as_expected"] += code in expected
            counts["temporaries_right_after_signal"] += bool(left)
            counts["tracebacks"] += "Traceback" in err
            nxt = build(design, out)
            _, err2 = nxt.communicate()
            ok = nxt.returncode == 0 and complete(out)
            counts["next_build_ok"] += ok
            left_after = temporaries(work)
            counts["temporaries_after_next_build"] += bool(left_after)
            state = "earlier" if kept else "new" if new else "BROKEN"
            after = "ok" if ok else "FAILED: " + err2.strip()[-200:]
            note = " [traceback]" if "Traceback" in err else ""
            if code not in expected:
                note += f" stderr: {err.strip()[-120:]!r}"
            print(
                f"{name:7s} at {frac:4.2f}: exit {code:4d}, OUT {state}, temporaries {len(left)} -> "
                f"{len(left_after)} after the next build ({after}){note}",
                flush=True,
            )
    print(json.dumps(counts))
    bad = (
        counts["out_intact_after_signal"] < counts["trials"]
        or counts["next_build_ok"] < counts["trials"]
        or counts["temporaries_after_next_build"]
        or counts["tracebacks"]
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
