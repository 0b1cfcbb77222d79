"""Check that a build folder is complete: ``python .ci/check_manifest.py OUT [--fe]``.

Complete means: every file the manifest lists is on disk with its size and SHA-256, nothing else
is there, no check failed, every cell has an analytical pcr and lobe count and, with ``--fe``, an
FE pcr and lobe count from a build that ran the FE stage. Prints one line; exits 1 on the first gap.
"""

import hashlib
import json
import math
import sys
from pathlib import Path


def fail(message: str) -> None:
    sys.exit(f"manifest check: {message}")


def main(argv: list[str]) -> None:
    out = Path(argv[0])
    want_fe = "--fe" in argv[1:]
    path = out / "manifest.json"
    if not path.is_file():
        fail(f"{path} is missing")
    m = json.loads(path.read_text(encoding="utf-8"))
    listed = {f["path"]: f for f in m["files"]}
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {"manifest.json"}
    if on_disk != set(listed):
        fail(f"files on disk and in the manifest differ: {sorted(on_disk ^ set(listed))}")
    for rel, f in listed.items():
        data = (out / rel).read_bytes()
        if len(data) != f["bytes"] or hashlib.sha256(data).hexdigest() != f["sha256"]:
            fail(f"{rel} does not match its manifest entry")
    failed = [c["name"] for c in m["build"]["checks"] if c["status"] == "fail"]
    if failed:
        fail(f"checks failed: {failed}")
    if want_fe and not m["build"]["options"]["fe"]:
        fail("the FE stage did not run")
    models = ("analytical", "fe") if want_fe else ("analytical",)
    for cell in m["cells"]:
        for model in models:
            rec = cell.get(model) or {}
            pcr, n = rec.get("pcr_kpa"), rec.get("n")
            if not (isinstance(pcr, float) and math.isfinite(pcr) and pcr > 0 and isinstance(n, int)):
                fail(f"cell ({cell['row']}, {cell['col']}) has no {model} pcr and n: {rec}")
    parts = ", ".join(p["name"] for p in m["parts"])
    print(
        f"manifest check: {len(listed)} files match, {len(m['build']['checks'])} checks, none failed, "
        f"{len(m['cells'])} cells with {' and '.join(models)} pcr and n; parts: {parts}"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
