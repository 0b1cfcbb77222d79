"""Kill test: interrupt ``sponge-fab build --no-fe`` with SIGINT, SIGTERM and SIGKILL at 20 delays
from 0.1 s to 5 s after its start (from its exec; start-up, the imports of the CAD kernel, the body and molds
stages), then run the next build, and count:

* segfaults (exit 139, or Python's "Fatal Python error") and lost signals (exit 0 without the
  "stopped after writing" line that says the signal came once the output was in place);
* OUT intact after the signal: the earlier output byte-identical, or a complete new output (its
  manifest lists every file, each with its SHA-256);
* the next build succeeds, and leaves no temporaries (``.sfab-*``) beside OUT.

Usage: ``python validate/kill_test.py [DESIGN] [--delays 0.1,0.5,...] [--signals SIGINT,...]
[--hog N]``. ``--hog N`` runs N busy processes beside it (a loaded machine: the signals then land
in other parts of the run than on a quiet one).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGKILL": signal.SIGKILL}
DELAYS = [0.1 + (5.0 - 0.1) * k / 19 for k in range(20)]  # 20 delays, 0.1 s to 5 s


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


START_UP = (  # the files a traceback passes through before sponge-fab's first handler is in
    "sponge_fab/__init__.py",
    "sponge_fab/_lazy.py",
    "sponge_fab/__main__.py",
    "sponge_fab/cli/__init__.py",  # only at its first line, the import of the signals module
    "sponge_fab/cli/signals.py",
)


def before_our_handlers(err: str) -> bool:
    """A KeyboardInterrupt traceback from the interpreter's own start-up (site, the package's
    first lines), before sponge-fab could handle anything: Python's default handler at work."""
    frames = re.findall(r'File "([^"]+)"', err)
    return "Traceback" in err and all("sponge_fab" not in f or f.endswith(START_UP) for f in frames)


def temporaries(parent: Path) -> list[str]:
    return sorted(n for n in os.listdir(parent) if n.startswith(".sfab-") or n.endswith((".partial", ".old")))


def started(proc: subprocess.Popen, timeout: float = 30.0) -> None:
    """Wait until the child runs Python (its command line is ours: it has exec'd). A signal sent
    between fork and exec reaches the copy of this script's own handler in the child and is lost
    when exec replaces it (seen once under load at 0.1 s), before sponge-fab exists; the delays
    count from here."""
    path = Path(f"/proc/{proc.pid}/cmdline")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if b"sponge_fab" in path.read_bytes():
                return
        except OSError:
            return  # no /proc here, or the child is gone: nothing to wait for
        time.sleep(0.001)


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
    ap.add_argument("design", nargs="?", default=str(ROOT / "templates" / "gripper4x2.yaml"))
    ap.add_argument("--delays", default=",".join(f"{d:.2f}" for d in DELAYS), help="seconds")
    ap.add_argument("--signals", default=",".join(SIGNALS), help="e.g. SIGINT,SIGKILL")
    ap.add_argument("--hog", type=int, default=0, help="busy processes beside the builds")
    args = ap.parse_args()
    # The children get SIGINT as a terminal's program does. A shell without job control starts a
    # background command (`python kill_test.py &`) with SIGINT ignored, and exec keeps an ignored
    # signal ignored: a SIGINT before sponge-fab's first handler (the first ~0.1 s) was then lost
    # (3 of 12 at 0.05-0.1 s under load) where from a terminal it ends the process.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    design = Path(args.design).resolve()
    delays = [float(f) for f in args.delays.split(",")]
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.hog)]
    try:
        return _run(design, delays, args.signals.split(","), args.hog)
    finally:
        for hog in hogs:
            hog.kill()


def _run(design: Path, delays: list[float], signals: list[str], hog: int) -> int:
    work = Path(tempfile.mkdtemp(prefix="kill_test_"))
    out = work / "out"
    t0 = time.perf_counter()
    proc = build(design, out)
    _, err = proc.communicate()
    if proc.returncode != 0:
        print(f"the first build failed: {err.strip()}", file=sys.stderr)
        return 1
    full = time.perf_counter() - t0
    print(f"one build --no-fe: {full:.1f} s ({hog} busy processes beside it); signals at {delays} s")
    counts = {
        "trials": 0,
        "segfaults": 0,
        "lost_signals": 0,
        "out_intact_after_signal": 0,
        "earlier_kept": 0,
        "new_complete": 0,
        "exit_as_expected": 0,
        "temporaries_right_after_signal": 0,
        "next_build_ok": 0,
        "temporaries_after_next_build": 0,
        "tracebacks": 0,
        "start_up_tracebacks": 0,  # Python's own, before sponge-fab's first line could act
    }
    for name in signals:
        sig = SIGNALS[name]
        for delay in delays:
            earlier = tree(out)
            proc = build(design, out)
            started(proc)
            time.sleep(delay)
            proc.send_signal(sig)
            _, err = proc.communicate()
            code = proc.returncode
            kept, new = tree(out) == earlier if out.is_dir() else False, complete(out)
            left = temporaries(work)
            # -2 / -15: killed by the signal's default action before the interpreter (or, for
            # SIGTERM, sponge-fab) installed a handler, with nothing written: as expected
            expected = {"SIGINT": (130, 0, -2), "SIGTERM": (143, 0, -15), "SIGKILL": (-9, 0)}[name]
            counts["trials"] += 1
            segfault = code in (139, -signal.SIGSEGV) or "Fatal Python error" in err
            lost = sig != signal.SIGKILL and code == 0 and "stopped after writing" not in err
            counts["segfaults"] += segfault
            counts["lost_signals"] += lost
            counts["out_intact_after_signal"] += kept or new
            counts["earlier_kept"] += kept
            counts["new_complete"] += new and not kept
            counts["exit_as_expected"] += code in expected
            counts["temporaries_right_after_signal"] += bool(left)
            early = before_our_handlers(err)
            counts["start_up_tracebacks"] += early
            counts["tracebacks"] += "Traceback" in err and not early
            nxt = build(design, out)
            _, err2 = nxt.communicate()
            ok = nxt.returncode == 0 and complete(out)
            counts["next_build_ok"] += ok
            left_after = temporaries(work)
            counts["temporaries_after_next_build"] += bool(left_after)
            state = "earlier" if kept else "new" if new else "BROKEN"
            state += " SEGFAULT" if segfault else " LOST SIGNAL" if lost else ""
            after = "ok" if ok else "FAILED: " + err2.strip()[-200:]
            note = " [start-up traceback]" if early else " [traceback]" if "Traceback" in err else ""
            if code not in expected:
                note += f" stderr: {err.strip()[-120:]!r}"
            print(
                f"{name:7s} at {delay:4.2f} s: exit {code:4d}, OUT {state}, temporaries {len(left)} -> "
                f"{len(left_after)} after the next build ({after}){note}",
                flush=True,
            )
    print(json.dumps(counts))
    bad = (
        counts["segfaults"]
        or counts["lost_signals"]
        or counts["out_intact_after_signal"] < counts["trials"]
        or counts["next_build_ok"] < counts["trials"]
        or counts["temporaries_after_next_build"]
        or counts["tracebacks"]
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
