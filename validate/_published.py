"""What the published-sample scripts share: the three 4 x 4 samples with their designs, one row
per FE result (with the measured and the paper's FE pcr beside it) and the YAML they write."""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from pathlib import Path

import yaml

from sponge_fab.design import Design, load_design

ROOT = Path(__file__).resolve().parents[1]


def samples() -> Iterator[tuple[dict, Design]]:
    """(published sample record, its template's design), from ``validate/published.yaml``."""
    published = yaml.safe_load((ROOT / "validate" / "published.yaml").read_text())["samples"]
    for sample in published:
        yield sample, load_design(ROOT / "templates" / sample["template"])


def row(sample: dict, res, t0: float, head: dict, tail: dict | None = None) -> dict:
    """One result row: the sample, ``head`` (what was varied), the FE answer, ``tail`` (extra
    readings), the wall time since ``t0`` and the published values; printed as it comes."""
    out = {
        "sample": sample["id"],
        **head,
        "pcr_kpa": round(res.pcr_kpa, 4),
        "n": res.modes[0].n,
        "pattern": res.array_pattern,
        **(tail or {}),
        "unreached": len(res.unreached),
        "dofs": res.dofs,
        "seconds": round(time.perf_counter() - t0, 1),
        "measured_kpa": sample["pcr_experiment"],
        "paper_fe_kpa": sample["pcr_fe"],
    }
    print(out, flush=True)
    return out


def write(rows: list[dict], name: str) -> None:
    """``validate/<name>`` as ``{"rows": rows}``."""
    (ROOT / "validate" / name).write_text(yaml.safe_dump({"rows": rows}, sort_keys=False))


def table(header: list[str], lines: Iterable[list[str]]) -> None:
    """Print a Markdown table: ``header``, then one row per item of ``lines`` (its cells as text)."""
    print("\n| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for cells in lines:
        print("| " + " | ".join(cells) + " |")


def relative(r: dict, key: str = "measured_kpa") -> str:
    """A row's pcr against ``r[key]`` as a signed percentage."""
    return f"{100 * (r['pcr_kpa'] / r[key] - 1):+.1f} %"
