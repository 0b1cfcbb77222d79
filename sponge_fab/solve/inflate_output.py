"""Files of a nonlinear inflation, written while the path runs (so a failed step keeps them):

* ``pv.csv``: one row per converged state (step, dV in mm^3 and ml, dV/V0, p in kPa, Newton
  iterations, factorisations, and ``volume_controlled``: 1 if the state lies on the path the
  experiment follows, 0 on a branch it jumps over after a snap-back), rewritten after every step;
* ``pv_states.pvd`` with ``pv_states/step_NNNN.vtu``: the tetrahedra (corner vertices, reference
  geometry with the imperfection) with the displacement ``u`` (mm) and ``|u|`` as point data and
  the step's ``dv_mm3`` / ``p_kpa`` as field data; the time value of each step is dV in ml;
* ``pv.png``: pressure against dV/V0 in the style of the paper's Fig. 2, with pcr marked and the
  analytical pcr dashed;
* ``pores.csv`` and ``pores.png``: each pore's smallest, largest and inscribed width at mid-height
  at every state, against the pressure, with the contact onsets of cells that hold an object
  (:mod:`sponge_fab.solve.pores`);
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
from sponge_fab.solve.inflate import (  # noqa: E402
    InflationProblem,
    InflationResult,
    PathPoint,
    vertex_dofs,
    volume_controlled,
)
from sponge_fab.solve.output import _atomic, write_vtu  # noqa: E402

CSV_HEADER = "step,dv_mm3,dv_ml,dv_over_v0,p_kpa,newton_iterations,factorisations,volume_controlled"
CONTACT_RULE = (
    "onset: the pressure at which the pore's inscribed width at mid-height (twice the distance from "
    "the pore's axis at rest to the deformed pore face) falls to the object's diameter, linear "
    "between states; no contact, friction or force is modelled"
)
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
        self._top = -np.inf  # the largest volume change so far (mm^3)

    def __call__(self, k: int, point: PathPoint, problem: InflationProblem) -> None:
        try:
            self._write(k, point, problem)
        except OSError as exc:
            raise StageError(f"inflate: cannot write into {self.out}: {exc.strerror or exc}") from None

    def _write(self, k: int, point: PathPoint, problem: InflationProblem) -> None:
        if self._cells is None:
            mesh = problem.space.body.mesh
            self._cells = np.array([[v.nr for v in el.vertices] for el in mesh.Elements(ngs.VOL)])
            pts = problem.space.body.rest_points()
            if problem.deformation is not None:
                vd = vertex_dofs(problem.deformation.space, mesh.nv)
                pts = pts + problem.deformation.vec.FV().NumPy()[vd]
            self._points = pts
        v0 = problem.v0_mm3
        on_path = point.jumped or point.dv_mm3 > self._top  # as inflate.volume_controlled, state by state
        self._top = max(self._top, point.dv_mm3)
        self.rows.append(
            f"{k},{point.dv_mm3:.6f},{point.dv_mm3 / 1000:.9f},{point.dv_mm3 / v0:.9f},"
            f"{point.p_kpa:.9f},{point.iterations},{point.factorisations},{int(on_path)}"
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


def _cells(result: InflationResult) -> list[dict]:
    """One record per pore: the lobe reading past pcr (None without pcr), the widths at every
    state (one entry per step) and, with an object, its diameter and contact onset."""
    reading = {(c.row, c.col): c for c in result.cells}
    out = []
    for (i, j), sections in sorted(result.pores.items()):
        c = reading.get((i, j))
        size, onset = result.objects.get((i, j), (None, None))
        out.append(
            {
                "row": i,
                "col": j,
                "n": None if c is None else c.n,
                "share": None if c is None else c.share,
                "orientation_deg": None if c is None else c.orientation_deg,
                "min_width_mm": [s.min_width_mm for s in sections],
                "max_width_mm": [s.max_width_mm for s in sections],
                "inscribed_mm": [s.inscribed_mm for s in sections],
                "object_diameter_mm": size,
                "contact_kpa": onset,
            }
        )
    return out


def result_dict(result: InflationResult, analytical_kpa: float) -> dict:
    """The ``--json`` record (issue 11's shape). ``cells[].min_width_mm`` / ``max_width_mm`` /
    ``inscribed_mm`` hold one value per step; ``contact_kpa`` is the contact onset of a cell with
    an object (None: not reached on the path, or no object given; ``notes`` says which)."""
    notes = list(result.notes)
    for (i, j), (size, onset) in sorted(result.objects.items()):
        if onset is None:
            smallest = min(s.inscribed_mm for s in result.pores[(i, j)])
            notes.append(
                f"cell ({i}, {j}): the pore does not reach the {size:g} mm object on this path "
                f"(smallest inscribed width {smallest:.2f} mm); inflate further (--to-volume)"
            )
    if not result.objects:
        notes.append("no actuation.object_diameter in the design: no contact onsets (contact_kpa null)")
    at = result.pattern_at
    if result.stopped:
        notes.insert(0, f"stopped early: {result.stopped}")
    return {
        "design": result.design,
        "design_key": result.design_key,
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
        "steps": [
            {"dv_ml": pt.dv_mm3 / 1000, "p_kpa": pt.p_kpa, "volume_controlled": bool(on)}
            for pt, on in zip(result.points, volume_controlled(result.points), strict=True)
        ],
        "snaps": [
            {
                "dv_ml": sn.dv_mm3 / 1000,
                "p_from_kpa": 1000 * sn.p_from_mpa,
                "p_to_kpa": 1000 * sn.p_to_mpa,
                "unstable_steps": sn.skipped,
                "computed": sn.computed,
            }
            for sn in result.snaps
        ],
        "jumps": result.jumps,
        "cells": _cells(result),
        "contact_rule": CONTACT_RULE,
        "imperfection": result.imperfection,
        "stopped": result.stopped or None,
        "timings_s": result.timings_s,
        "notes": notes,
    }


def plot_pv(result: InflationResult, analytical_kpa: float, path: Path) -> None:
    """Pressure (kPa) against dV/V0, markers at the computed states (the paper's Fig. 2 style)."""
    x = np.array([pt.dv_mm3 for pt in result.points]) / result.v0_mm3
    y = np.array([pt.p_kpa for pt in result.points])
    keep = volume_controlled(result.points)
    fig, ax = plt.subplots(figsize=(5.0, 3.6))
    if not keep.all():  # the whole equilibrium path, the unstable branches included
        ax.plot(x, y, "-", lw=0.7, color="0.6", zorder=1, label="equilibrium path (unstable parts)")
    # the volume-controlled path: the stable states, joined across each jump at fixed volume
    xs, ys = list(x[keep]), list(y[keep])
    for sn in reversed(result.snaps):
        at = int(np.searchsorted(xs, sn.dv_mm3 / result.v0_mm3, side="right"))
        xs.insert(at, sn.dv_mm3 / result.v0_mm3)
        ys.insert(at, 1000 * sn.p_to_mpa)
    ax.plot(xs, ys, "-", lw=1.2, color="tab:blue", zorder=2, label="nonlinear FE (solid), volume controlled")
    ax.plot(x[keep], y[keep], "o", ms=3.5, color="tab:blue", zorder=3)
    for sn in result.snaps:
        ax.annotate(
            "jump",
            (sn.dv_mm3 / result.v0_mm3, 1000 * sn.p_to_mpa),
            xytext=(4, -10),
            textcoords="offset points",
            fontsize=7,
            color="tab:blue",
        )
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


def write_pores_csv(result: InflationResult, path: Path) -> None:
    """``pores.csv``: one row per (step, pore): dV, p, smallest / largest / inscribed width (mm)."""
    rows = ["step,dv_ml,p_kpa,row,col,min_width_mm,max_width_mm,inscribed_mm"]
    for (i, j), sections in sorted(result.pores.items()):
        for k, (pt, sec) in enumerate(zip(result.points, sections, strict=True)):
            rows.append(
                f"{k},{pt.dv_mm3 / 1000:.9f},{pt.p_kpa:.9f},{i},{j},{sec.min_width_mm:.6f},"
                f"{sec.max_width_mm:.6f},{sec.inscribed_mm:.6f}"
            )
    text = "\n".join(rows) + "\n"
    _atomic(path, lambda p: p.write_text(text))


def plot_pores(result: InflationResult, path: Path) -> None:
    """Each pore's smallest and largest width at mid-height against the pressure, objects dashed
    with their contact onsets marked."""
    p = np.array([pt.p_kpa for pt in result.points])
    fig, ax = plt.subplots(figsize=(7.2, 3.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, ((i, j), sections) in enumerate(sorted(result.pores.items())):
        c = colours[k % len(colours)]
        label = f"pore ({i}, {j})"
        if (i, j) in result.objects:
            size, onset = result.objects[(i, j)]
            ax.axhline(size, ls="--", lw=0.8, color=c)
            if onset is not None:
                ax.plot([onset], [size], "v", ms=7, color=c)
            label += f": {size:g} mm object " + (
                f"at {onset:.2f} kPa" if onset is not None else "not reached"
            )
        ax.plot(p, [s.min_width_mm for s in sections], "-", lw=1.2, color=c, label=label)
        ax.plot(p, [s.max_width_mm for s in sections], ":", lw=1.2, color=c)
    if result.pcr_kpa is not None:
        ax.axvline(result.pcr_kpa, lw=0.8, color="0.5")
        ax.annotate(
            "pcr", (result.pcr_kpa, ax.get_ylim()[0]), xytext=(3, 3), textcoords="offset points", fontsize=8
        )
    ax.set_xlabel("p (kPa)")
    ax.set_ylabel("pore width at mid-height (mm)")
    ax.set_title(f"{result.design}: pore widths at mid-height, {result.supports}", fontsize=9)
    ax.plot([], [], "-", color="0.4", label="smallest width")
    ax.plot([], [], ":", color="0.4", label="largest width")
    if result.objects:
        ax.plot([], [], "--", lw=0.8, color="0.4", label="object diameter")
        ax.plot([], [], "v", color="0.4", label="contact onset")
    if len(result.pores) <= 8:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    _atomic(path, lambda q: fig.savefig(q, dpi=150, format="png"))
    plt.close(fig)


def write_summary(result: InflationResult, analytical_kpa: float, out_dir: Path) -> list[Path]:
    """``pv.png``, ``pores.csv``, ``pores.png`` and ``inflate.json`` into ``out_dir``; returns
    their paths."""
    out_dir = Path(out_dir)
    png, js = out_dir / "pv.png", out_dir / "inflate.json"
    paths = [png]
    try:
        plot_pv(result, analytical_kpa, png)
        if result.pores:
            paths += [out_dir / "pores.csv", out_dir / "pores.png"]
            write_pores_csv(result, paths[-2])
            plot_pores(result, paths[-1])
        text = json.dumps(result_dict(result, analytical_kpa), indent=2)
        _atomic(js, lambda p: p.write_text(text))
    except OSError as exc:
        raise StageError(f"inflate: cannot write into {out_dir}: {exc.strerror or exc}") from None
    return [*paths, js]


__all__ = [
    "CONTACT_RULE",
    "CSV_HEADER",
    "SERIES",
    "PathWriter",
    "plot_pores",
    "plot_pv",
    "result_dict",
    "write_summary",
]
