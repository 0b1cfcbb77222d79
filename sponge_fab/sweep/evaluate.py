"""What a worker does with design points: run the stages on each, return one row per cell.

Runs inside Dask workers (also callable directly). A point whose design was refused, or whose stage
raises, gives rows with ``status`` ``invalid`` / ``failed`` and the ``reason``; it never raises.
"""

from __future__ import annotations

import math
import os
import socket
import time
from typing import Any

import numpy as np

from sponge_fab.analytical import predict
from sponge_fab.analytical.shell import critical_pressures
from sponge_fab.choices import IMPERFECTION_H
from sponge_fab.design import Design
from sponge_fab.sweep.sampling import Point, validate_point

# Columns of every result row, in order (the varied keys follow as ``var_<key>``).
INPUT_COLUMNS = (
    "point",
    "point_key",
    "name",
    "rows",
    "cols",
    "d_mm",
    "R_mm",
    "L_mm",
    "t_mm",
    "a_mm",
    "E_kpa",
    "nu",
    "model",
    "cell_row",
    "cell_col",
    "h_mm",
)
RESULT_COLUMNS = (
    "analytical_pcr_kpa",
    "analytical_n",
    "analytical_m",
    "fe_pcr_kpa",
    "fe_n",
    "fe_mode1_pcr_kpa",
    "fe_pattern",
    "fe_array_pattern",
    "fe_dofs",
    "nl_pcr_kpa",
    "nl_pcr_rule",
    "nl_n",
    "nl_pattern",
    "nl_supports",
    "nl_dofs",
    "nl_imperfection_h",
    "molds_status",
    "molds_detail",
    "time_analytical_s",
    "time_fe_s",
    "time_nonlinear_s",
    "time_molds_s",
    "status",
    "reason",
    "worker",
)


def evaluate_batch(
    points: list[Point], stages: tuple[str, ...], options: dict[str, Any] | None = None
) -> list[dict]:
    """Rows of every point in ``points`` (see :func:`evaluate_point`). The analytical model runs
    once for all the batch's cells (:func:`critical_pressures`, the vectorised ``predict``)."""
    points = [validate_point(p) for p in points]
    ctx: dict[str, Any] = dict(options or {})
    if "analytical" in stages:
        t0 = time.perf_counter()
        ctx["analytical"] = batch_predict([p.design for p in points if p.design is not None])
        ctx["analytical_s"] = (time.perf_counter() - t0) / max(1, len(points))
    rows: list[dict] = []
    for p in points:
        rows.extend(evaluate_point(p, stages, ctx))
    return rows


def batch_predict(designs: list[Design]) -> dict[int, list[tuple[int, int, float, int, int]]]:
    """``predict`` of many designs at once: by ``id(design)``, (row, col, pcr kPa, n, m) per cell
    (pcr ``inf`` where no mode buckles)."""
    out: dict[int, list] = {}
    by_theory: dict[tuple[float, str], list[Design]] = {}
    for d in designs:
        by_theory.setdefault((d.material.nu, d.model), []).append(d)
    for (nu, model), group in by_theory.items():
        cells = [(d, c, (d.R, d.L, c.h, d.d, d.material.E_mpa)) for d in group for c in d.cells]
        unique = list(dict.fromkeys(args for _, _, args in cells))  # equal cells are solved once
        R, L, h, d_, E = np.array(unique).T
        pcr, n, m = critical_pressures(R, L, h, d_, E, nu, model)
        where = {args: k for k, args in enumerate(unique)}
        for d, c, args in cells:
            k = where[args]
            out.setdefault(id(d), []).append((c.row, c.col, 1000.0 * float(pcr[k]), int(n[k]), int(m[k])))
    return out


def evaluate_point(p: Point, stages: tuple[str, ...], options: dict[str, Any] | None = None) -> list[dict]:
    """One row per cell of point ``p`` with its inputs and the results of ``stages``.

    ``options``: ``fidelity`` (the ``fe`` stage's mesh level), ``nonlinear`` (that stage's
    options, :class:`~sponge_fab.sweep.spec.NonlinearStage` as a mapping), see
    :attr:`SweepSpec.options`."""
    ctx: dict[str, Any] = dict(options or {})
    p = validate_point(p)
    rows = _input_rows(p)
    if p.design is None:
        for r in rows:
            r.update(status="invalid", reason=p.error)
        return rows
    status, reason = "ok", None
    cells = {(r["cell_row"], r["cell_col"]): r for r in rows}
    for stage in stages:
        t0 = time.perf_counter()
        try:
            _STAGES[stage](p, cells, ctx)
        except Exception as exc:  # a failing point is recorded, never fatal for the sweep
            status, reason = "failed", f"{stage}: {type(exc).__name__}: {exc}".splitlines()[0]
        column = {
            "analytical": "time_analytical_s",
            "fe": "time_fe_s",
            "nonlinear": "time_nonlinear_s",
            "molds-check": "time_molds_s",
        }
        seconds = time.perf_counter() - t0 + (ctx.get("analytical_s", 0.0) if stage == "analytical" else 0.0)
        for r in rows:
            r[column[stage]] = seconds
        if status == "failed":
            break
    for r in rows:
        r.update(status=status, reason=reason)
    return rows


def _input_rows(p: Point) -> list[dict]:
    raw = p.raw
    mat = raw["material"]
    common = {
        "point": p.index,
        "point_key": p.key,
        "name": raw["name"],
        "rows": raw["rows"],
        "cols": raw["cols"],
        "d_mm": raw["d"],
        "R_mm": raw["R"],
        "L_mm": raw["L"],
        "t_mm": raw["t"],
        "a_mm": raw["a"],
        "E_kpa": mat["E_mpa"] * 1000.0,
        "nu": mat["nu"],
        "model": raw["model"],
        **{f"var_{k}": v for k, v in p.values.items()},
        **dict.fromkeys(RESULT_COLUMNS),
        "worker": socket.gethostname() + f":{os.getpid()}",
    }
    return [
        {**common, "cell_row": i, "cell_col": j, "h_mm": h}
        for i, row in enumerate(raw["h"])
        for j, h in enumerate(row)
    ]


def _analytical(p: Point, cells: dict[tuple[int, int], dict[str, Any]], ctx: dict[str, Any]) -> None:
    assert p.design is not None  # only valid points reach the stages
    found = ctx.get("analytical", {}).get(id(p.design))
    if found is None:
        found = [(c.row, c.col, c.pcr_kpa, c.buckling.n, c.buckling.m) for c in predict(p.design)]
    for row, col, pcr_kpa, n, m in found:
        if not math.isfinite(pcr_kpa):
            raise ValueError(
                f"cell ({row},{col}): no buckling mode under this load (the axial tension "
                "stabilises every mode)"
            )
        cells[(row, col)].update(analytical_pcr_kpa=pcr_kpa, analytical_n=n, analytical_m=m)


def _fe(p: Point, cells: dict[tuple[int, int], dict[str, Any]], ctx: dict) -> None:
    import ngsolve

    from sponge_fab.solve import analyse

    assert p.design is not None  # only valid points reach the stages
    ngsolve.SetNumThreads(1)
    # one spectral window per group of cells: every cell is reached by construction
    result, _ = analyse(p.design, fidelity=ctx.get("fidelity") or "coarse", mesh_check="off")
    for c in result.cells:
        cells[(c.row, c.col)].update(
            fe_pcr_kpa=c.pcr_kpa,
            fe_n=c.n,
            fe_mode1_pcr_kpa=result.pcr_kpa,
            fe_pattern=result.pattern,
            fe_array_pattern=result.array_pattern,
            fe_dofs=result.dofs,
        )
    missing = [c for c in result.cells if c.pcr_kpa is None]
    if missing:
        raise RuntimeError(
            "FE reached no mode moving cell "
            + "; ".join(f"({c.row},{c.col}): {c.unreached}" for c in missing)
        )


def _nonlinear(p: Point, cells: dict[tuple[int, int], dict[str, Any]], ctx: dict) -> None:
    """``sponge-fab inflate --stop-at-pcr`` on the point: pcr read from the pressure-volume path,
    the pattern and each cell's lobes just past it. On the periodic 2 x 2 cell a design cell
    (i, j) takes the reading of the cell (i mod 2, j mod 2) of the infinite array the cell
    models; the periodic cell has one wall thickness, so designs with several are refused."""
    import ngsolve

    from sponge_fab.solve.inflate import inflate

    assert p.design is not None  # only valid points reach the stages
    opts = ctx.get("nonlinear") or {}
    periodic = bool(opts.get("periodic", False))
    if periodic and len({h for row in p.design.h for h in row}) > 1:
        raise ValueError(
            "nonlinear.periodic: the periodic 2x2 cell has one wall thickness; this point has several"
        )
    ngsolve.SetNumThreads(1)
    result = inflate(
        p.design,
        fidelity=opts.get("fidelity", "coarse"),
        periodic=periodic,
        imperfection_h=float(opts.get("imperfection", IMPERFECTION_H)),
        stop_at_pcr=True,
    )
    if result.stopped:
        raise RuntimeError(f"the path stopped: {result.stopped}")
    if result.pcr_kpa is None:
        raise RuntimeError(f"no pcr on the path: {result.pcr.why if result.pcr else 'no points'}")
    by_cell = {(c.row, c.col): c.n for c in result.cells}
    for (i, j), r in cells.items():
        r.update(
            nl_pcr_kpa=result.pcr_kpa,
            nl_pcr_rule=result.pcr.rule if result.pcr else None,
            nl_n=by_cell.get((i % 2, j % 2) if periodic else (i, j)),
            nl_pattern=result.pattern,
            nl_supports=result.supports,
            nl_dofs=result.dofs,
            nl_imperfection_h=result.imperfection["amplitude_h"],
        )


def _molds(p: Point, cells: dict[tuple[int, int], dict[str, Any]], ctx: dict) -> None:
    from sponge_fab.casting import build_molds, run_all
    from sponge_fab.errors import DesignError

    assert p.design is not None  # only valid points reach the stages
    detail: str | None
    try:
        checks = run_all(p.design, build_molds(p.design))
    except DesignError as exc:  # e.g. the molds do not fit the printer's bed: a result, not a crash
        status, detail = "fail", str(exc)
    else:
        bad = [c for c in checks if c.status != "pass"]
        status = "fail" if any(c.status == "fail" for c in bad) else ("warn" if bad else "pass")
        detail = "; ".join(f"{c.name} {c.subject}: {c.status}" for c in bad) or None
    for r in cells.values():
        r.update(molds_status=status, molds_detail=detail)


_STAGES = {"analytical": _analytical, "fe": _fe, "nonlinear": _nonlinear, "molds-check": _molds}
