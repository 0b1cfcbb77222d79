"""A sweep's output folder: one small Parquet file per finished task in ``OUT/points/`` (written as
results arrive, so a killed sweep loses only the points in flight), ``OUT/sweep.json`` (marks the
folder as a sweep output), and the consolidated ``results.parquet`` / ``results.csv``.

Folder rule: ``OUT`` must be new, empty, or an earlier sweep output. ``--resume`` adds to it and
deletes nothing. Starting afresh on an earlier sweep output removes the files a sweep writes, and
only when the folder holds nothing else and the results and plots are as the sweep wrote them
(``sweep.json`` lists them with their SHA-256): a file of yours there, or an edited
``results.csv``, is refused with one line, and nothing is touched.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
from pathlib import Path

from sponge_fab.errors import DesignError
from sponge_fab.sweep.evaluate import INPUT_COLUMNS, RESULT_COLUMNS

MARKER = "sweep.json"
POINTS = "points"
RESULTS = "results"
PLOTS = "plots"

_TYPES = {
    "point": "int64",
    "rows": "int64",
    "cols": "int64",
    "cell_row": "int64",
    "cell_col": "int64",
    "analytical_n": "int64",
    "analytical_m": "int64",
    "fe_n": "int64",
    "fe_dofs": "int64",
    "nl_n": "int64",
    "nl_dofs": "int64",
    "nl_pcr_rule": "string",
    "nl_pattern": "string",
    "nl_supports": "string",
    "point_key": "string",
    "name": "string",
    "model": "string",
    "fe_pattern": "string",
    "fe_array_pattern": "string",
    "molds_status": "string",
    "molds_detail": "string",
    "status": "string",
    "reason": "string",
    "worker": "string",
}


OWN = (
    MARKER,
    f"{POINTS}/*.parquet",
    f"{POINTS}/.*.tmp",
    f"{PLOTS}/*.png",
    f"{RESULTS}.parquet",
    f"{RESULTS}.csv",
)


def _own(rel: str) -> bool:
    return any(fnmatch.fnmatchcase(rel, pattern) for pattern in OWN)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_out(out: Path, resume: bool) -> None:
    """Refuse an ``OUT`` that may not be written (module doc; exit 2, nothing touched)."""
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise DesignError(f"-o {out}: exists and is not a folder")
    if not out.is_dir() or not any(out.iterdir()):
        return
    if not (out / MARKER).is_file():
        raise DesignError(
            f"-o {out}: folder is not empty and holds no {MARKER}, so it is not an earlier "
            "sweep output; choose an empty or new folder"
        )
    if resume:
        return
    try:
        listed = json.loads((out / MARKER).read_text()).get("files", {})
    except (OSError, ValueError, AttributeError):
        listed = {}
    for path in sorted(out.rglob("*")):
        rel = path.relative_to(out).as_posix()
        if path.is_dir() and not path.is_symlink() and rel in (POINTS, PLOTS):
            continue
        if path.is_symlink() or not path.is_file() or not _own(rel):
            raise DesignError(
                f"-o {out}: holds {rel!r}, which a sweep does not write, so starting afresh would "
                "mix it with new results; move it, choose a new folder, or add --resume"
            )
        if rel in listed and _sha256(path) != listed[rel]:
            raise DesignError(
                f"-o {out}: {rel!r} was changed since the sweep wrote it, so starting afresh would "
                "lose the change; move it, choose a new folder, or add --resume"
            )


def own_outputs(out: Path) -> dict[str, str]:
    """The results and plots in ``out`` with their SHA-256 (``sweep.json``'s ``files``), so that a
    later fresh start sees an edit to any of them."""
    names = [
        f"{RESULTS}.parquet",
        f"{RESULTS}.csv",
        *(f"{PLOTS}/{p.name}" for p in (out / PLOTS).glob("*.png")),
    ]
    return {rel: _sha256(out / rel) for rel in sorted(names) if (out / rel).is_file()}


def start(out: Path, resume: bool, record: dict) -> dict[str, list[dict]]:
    """Prepare ``out`` and return the rows already finished there, by point key (empty unless
    ``resume``). Without ``resume`` an earlier sweep's own files are removed first."""
    check_out(out, resume)
    out.mkdir(parents=True, exist_ok=True)
    if not resume:
        _remove_own_files(out)
    (out / POINTS).mkdir(exist_ok=True)
    write_json(out / MARKER, record)
    return finished(out) if resume else {}


def _remove_own_files(out: Path) -> None:
    for pattern in OWN:
        for f in out.glob(pattern):
            f.unlink()


def finished(out: Path) -> dict[str, list[dict]]:
    """Rows of every point recorded in ``out/points/``, keyed by point key."""
    import pyarrow.parquet as pq

    done: dict[str, list[dict]] = {}
    for f in sorted((out / POINTS).glob("*.parquet")):
        try:
            rows = pq.read_table(f).to_pylist()
        except (OSError, ValueError):
            continue  # a file cut short by a kill: its points are simply run again
        for r in rows:
            done.setdefault(r["point_key"], []).append(r)
    return done


def write_rows(out: Path, rows: list[dict], varied: list[str]) -> Path:
    """Record the rows of finished points as one Parquet file in ``out/points/`` (atomic rename)."""
    import pyarrow.parquet as pq

    keys = sorted({r["point_key"] for r in rows})
    name = hashlib.sha256(",".join(keys).encode()).hexdigest()[:16]
    path = out / POINTS / f"{name}.parquet"
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(_table(rows, varied), tmp)
    os.replace(tmp, path)
    return path


def _table(rows: list[dict], varied: list[str]):
    import pyarrow as pa

    names = [*INPUT_COLUMNS, *(f"var_{k}" for k in varied), *RESULT_COLUMNS]
    schema = pa.schema([(n, pa.type_for_alias(_TYPES.get(n, "float64"))) for n in names])
    return pa.Table.from_pylist(rows, schema=schema)


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1, default=str))
    os.replace(tmp, path)


def write_results(out: Path, rows: list[dict], varied: list[str]) -> tuple[Path, Path]:
    """Write ``rows`` as ``results.parquet`` and ``results.csv``; returns both paths."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    table = _table(rows, varied)
    parquet, csv = out / f"{RESULTS}.parquet", out / f"{RESULTS}.csv"
    pq.write_table(table, parquet)
    pacsv.write_csv(table, csv)
    return parquet, csv
