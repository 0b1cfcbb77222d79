"""Files of a nonlinear inflation, written while the path runs (so a failed step keeps them):

* ``pv.csv``: one row per converged state (step, dV in mm^3 and ml, dV/V0, p in kPa, Newton
  iterations, factorisations), rewritten after every step;
* ``pv_states.pvd`` with ``pv_states/step_NNNN.vtu``: the tetrahedra (corner vertices, reference
  geometry with the imperfection) with the displacement ``u`` (mm) and ``|u|`` as point data and
  the step's ``dv_mm3`` / ``p_kpa`` as field data; the time value of each step is dV in ml;
* ``pv.png``: pressure against dV/V0 in the style of the paper's Fig. 2, with pcr marked and the
  analytical pcr dashed;
* ``inflate.json``: the result as ``--json`` prints it.

Each file is written under a temporary name and renamed.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import ngsolve as ngs  # noqa: E402
import numpy as np  # noqa: E402

from sponge_fab.errors import StageError  # noqa: E402
from sponge_fab.solve.inflate import InflationProblem, InflationResult, PathPoint  # noqa: E402
from sponge_fab.solve.output import _atomic, write_vtu  # noqa: E402

CSV_HEADER = "step,dv_mm3,dv_ml,dv_over_v0,p_kpa,newton_iterations,factorisations"
SERIES = "pv_states"


class PathWriter:
    """Writes ``pv.csv`` and the ParaView series into ``out_dir`` as the states arrive (the
    ``on_step`` callback of :func:`sponge_fab.solve.inflate.inflate`)."""

    def __init__(self, out_dir: Path) -> None:
        self.out = Path(out_dir)
        self.rows: list[str] = []
        self.entries: list[str] = []
        self._cells: np.ndarray | None = None
        self._points: np.ndarray | None = None
        self.paths: list[Path] = []

    def __call__(self, k: int, point: PathPoint, problem: InflationProblem) -> None:
        try:
            self._write(k, point, problem)
        except OSError as exc:
            raise StageError(f"inflate: cannot write into {self.out}: {exc.strerror or exc}") from None

    def _write(self, k: int, point: PathPoint, problem: InflationProblem) -> None:
        if self._cells is None:
            mesh = problem.space.body.mesh
            self._cells = np.array([[v.nr for v in el.vertices] for el in mesh.Elements(ngs.VOL)])
            pts = np.array([p.p for p in mesh.ngmesh.Points()])[: mesh.nv]
            if problem.deformation is not None:
                vd = _vertex_dofs(problem.deformation.space, mesh.nv)
                pts = pts + problem.deformation.vec.FV().NumPy()[vd]
            self._points = pts
        v0 = problem.v0_mm3
        self.rows.append(
            f"{k},{point.dv_mm3:.6f},{point.dv_mm3 / 1000:.9f},{point.dv_mm3 / v0:.9f},"
            f"{point.p_kpa:.9f},{point.iterations},{point.factorisations}"
        )
        csv = self.out / "pv.csv"
        text = "\n".join([CSV_HEADER, *self.rows]) + "\n"
        _atomic(csv, lambda p: p.write_text(text))
        disp = problem.vertex_displacement()
        vtu = self.out / SERIES / f"step_{k:04d}.vtu"
        mesh = meshio.Mesh(
            self._points,
            [("tetra", self._cells)],
            point_data={"u": disp, "u_magnitude": np.linalg.norm(disp, axis=1)},
            field_data={"dv_mm3": np.array([point.dv_mm3]), "p_kpa": np.array([point.p_kpa])},
        )
        _atomic(vtu, partial(write_vtu, mesh=mesh))
        self.entries.append(
            f'    <DataSet timestep="{point.dv_mm3 / 1000:.9g}" part="0" file="{SERIES}/{vtu.name}"/>'
        )
        pvd_text = (
            '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
            + "\n".join(self.entries)
            + "\n  </Collection>\n</VTKFile>\n"
        )
        _atomic(self.out / f"{SERIES}.pvd", lambda p: p.write_text(pvd_text))
        for path in (csv, self.out / f"{SERIES}.pvd", vtu):
            if path not in self.paths:
                self.paths.append(path)


def _vertex_dofs(fes: ngs.FESpace, nv: int) -> np.ndarray:
    return np.array([fes.GetDofNrs(ngs.NodeId(ngs.VERTEX, v))[:3] for v in range(nv)], dtype=int)


def result_dict(result: InflationResult, analytical_kpa: float) -> dict:
    """The ``--json`` record (issue 11's shape; what is not computed yet is null, and ``notes``
    says so)."""
    notes = [
        *result.notes,
        "cells: min_width_mm (the pore's widths at mid-height against pressure) and contact_kpa "
        "(contact onsets) are not computed yet (null)",
    ]
    at = result.pattern_at
    if result.stopped:
        notes.insert(0, f"stopped early: {result.stopped}")
    return {
        "design": result.design,
        "model": "solid (neo-Hookean, mixed u-p, P3/P1disc), volume controlled",
        "supports": result.supports,
        "fidelity": result.fidelity,
        "dofs": result.dofs,
        "v0_mm3": result.v0_mm3,
        "linear_slope_kpa_per_ml": 1e6 / result.compliance_mm3_per_mpa,
        "analytical_pcr_kpa": analytical_kpa,
        "pcr_kpa": result.pcr_kpa,
        "pcr_rule": None if result.pcr is None else result.pcr.rule,
        "pcr_dv_ml": None if result.pcr is None or result.pcr.dv_mm3 is None else result.pcr.dv_mm3 / 1000,
        "pattern": result.pattern,
        "pattern_at": None if at is None else {"dv_ml": at.dv_mm3 / 1000, "p_kpa": at.p_kpa},
        "steps": [{"dv_ml": pt.dv_mm3 / 1000, "p_kpa": pt.p_kpa} for pt in result.points],
        "cells": [
            {
                "row": c.row,
                "col": c.col,
                "n": c.n,
                "share": c.share,
                "orientation_deg": c.orientation_deg,
                "min_width_mm": None,
                "contact_kpa": None,
            }
            for c in result.cells
        ],
        "imperfection": result.imperfection,
        "stopped": result.stopped or None,
        "timings_s": result.timings_s,
        "notes": notes,
    }


def plot_pv(result: InflationResult, analytical_kpa: float, path: Path) -> None:
    """Pressure (kPa) against dV/V0, markers at the computed states (the paper's Fig. 2 style)."""
    x = np.array([pt.dv_mm3 for pt in result.points]) / result.v0_mm3
    y = np.array([pt.p_kpa for pt in result.points])
    fig, ax = plt.subplots(figsize=(5.0, 3.6))
    ax.plot(x, y, "o-", ms=3.5, lw=1.2, color="tab:blue", label="nonlinear FE (solid)")
    ax.axhline(analytical_kpa, ls="--", lw=1.0, color="0.4", label=f"analytical {analytical_kpa:.2f} kPa")
    if result.pcr_kpa is not None and result.pcr is not None and result.pcr.dv_mm3 is not None:
        ax.plot(
            [result.pcr.dv_mm3 / result.v0_mm3],
            [result.pcr_kpa],
            "s",
            ms=7,
            mfc="none",
            color="tab:red",
            label=f"pcr {result.pcr_kpa:.3f} kPa ({result.pcr.rule})",
        )
    ax.set_xlabel("ΔV / V0")
    ax.set_ylabel("p (kPa)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    title = f"{result.design}: {result.supports}"
    if result.stopped:
        title += " (stopped early)"
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    _atomic(path, lambda p: fig.savefig(p, dpi=150, format="png"))
    plt.close(fig)


def write_summary(result: InflationResult, analytical_kpa: float, out_dir: Path) -> list[Path]:
    """``pv.png`` and ``inflate.json`` into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    png, js = out_dir / "pv.png", out_dir / "inflate.json"
    try:
        plot_pv(result, analytical_kpa, png)
        text = json.dumps(result_dict(result, analytical_kpa), indent=2)
        _atomic(js, lambda p: p.write_text(text))
    except OSError as exc:
        raise StageError(f"inflate: cannot write into {out_dir}: {exc.strerror or exc}") from None
    return [png, js]


__all__ = ["CSV_HEADER", "SERIES", "PathWriter", "plot_pv", "result_dict", "write_summary"]
