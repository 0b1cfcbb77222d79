"""Monte Carlo of fabrication error: how far each cell's pcr spreads, and how likely each pressure
window stays open, when h, R, L, t and E are off by the process profile's tolerances.

Each tolerance (``molds/<process>.yaml``, block ``tolerances``) is one standard deviation of a
normal error with a stated source, drawn per ``cell`` (h, R), per ``part`` (L, t: one print) or
per ``batch`` (E, relative: one elastomer mix). Windows are those of
:func:`sponge_fab.planning.pressure_windows` (groups by nominal analytical pcr): window k is open at
pressure p when every cell of groups 1..k has buckled (pcr < p) and no cell of the later groups has
(pcr > p). The set-point is the pressure that maximises that probability over the samples.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import numpy as np

from sponge_fab.analytical import predict
from sponge_fab.analytical.shell import critical_pressures
from sponge_fab.design import Design
from sponge_fab.errors import DesignError
from sponge_fab.planning import pressure_windows
from sponge_fab.profiles import load_profile, profile_names

FE_FIDELITY = "coarse"
GRID_POINTS = 1024  # candidate set-points between the lowest and highest sampled window edge
OPEN_LEVEL = 0.9  # the band of set-points reported with P(open) >= this


@dataclass(frozen=True)
class Tolerance:
    """One tolerance: quantity, standard deviation (``unit`` mm, or a fraction for E), how it is
    drawn (``per`` cell / part / batch) and where the number comes from."""

    name: str
    sd: float
    unit: str
    per: str
    source: str

    def as_dict(self) -> dict:
        return {"name": self.name, "sd": self.sd, "unit": self.unit, "per": self.per, "source": self.source}


def load_tolerances(process: str) -> dict[str, Tolerance]:
    """The ``tolerances`` block of process profile ``process``, keyed h, R, L, t, E.

    Raises :class:`DesignError` naming the profile when it is unknown or its block is missing or wrong.
    """
    if process not in profile_names():
        raise DesignError(
            f"--process = {process!r}: unknown process profile; known: {', '.join(profile_names())}"
        )
    block = load_profile(process).tolerances  # validated with the profile
    if block is None:
        raise DesignError(f"process profile {process!r}: no 'tolerances' block (molds/{process}.yaml)")
    out = {}
    for key, entry in block:
        name, unit = key.split("_")
        out[name] = Tolerance(name, entry.sd, "fraction" if unit == "rel" else unit, entry.per, entry.source)
    return out


@dataclass(frozen=True)
class Draws:
    """Sampled geometry: ``h``, ``R`` (S, rows, cols) mm; ``L``, ``t`` (S,) mm; ``E`` (S,) MPa."""

    h: np.ndarray
    R: np.ndarray
    L: np.ndarray
    t: np.ndarray
    E: np.ndarray


def draw(
    design: Design, tol: dict[str, Tolerance], samples: int, seed: int, r_per_cell: bool = True
) -> Draws:
    """Normal errors around the design's nominal values (``R`` per part when not ``r_per_cell``)."""
    rng = np.random.default_rng(seed)
    shape = (samples, design.rows, design.cols)
    h = np.asarray(design.h)[None] + tol["h"].sd * rng.standard_normal(shape)
    r_shape = shape if r_per_cell else (samples, 1, 1)
    R = design.R + tol["R"].sd * rng.standard_normal(r_shape) * np.ones(shape)
    L = design.L + tol["L"].sd * rng.standard_normal(samples)
    t = design.t + tol["t"].sd * rng.standard_normal(samples)
    E = design.material.E_mpa * (1.0 + tol["E"].sd * rng.standard_normal(samples))
    return Draws(h, R, L, t, E)


def analytical_pcr_kpa(design: Design, d: Draws, keep: np.ndarray) -> np.ndarray:
    """Analytical pcr (kPa) of every sample and cell, shape (S, rows * cols), row by row; NaN for
    the samples not in ``keep`` (a boolean mask: those with a physical geometry)."""
    cells = design.rows * design.cols
    out = np.full((d.h.shape[0], cells), np.nan)
    L, E = np.repeat(d.L[keep], cells), np.repeat(d.E[keep], cells)
    pcr, _, _ = critical_pressures(
        d.R[keep].ravel(), L, d.h[keep].ravel(), design.d, E, design.material.nu, design.model
    )
    out[keep] = 1000.0 * pcr.reshape(-1, cells)
    return out


def fe_pcr_kpa(
    design: Design, d: Draws, scheduler: str | None = None, workers: int | None = None
) -> tuple[np.ndarray, list[str]]:
    """FE (coarse) pcr (kPa) of every sample and cell through Dask, shape (S, rows * cols); NaN
    where a sample's design is refused or its FE run fails. Returns the array and the failures."""
    from distributed import as_completed

    from sponge_fab.sweep.cluster import dask_client

    designs: list[Design | None] = []
    out, failures = np.full((d.h.shape[0], design.rows * design.cols), np.nan), []
    for k in range(d.h.shape[0]):
        try:
            designs.append(
                design.replace(
                    actuation=None,
                    h=[list(map(float, row)) for row in d.h[k]],
                    R=float(d.R[k, 0, 0]),
                    L=float(d.L[k]),
                    t=float(d.t[k]),
                    material={**design.material.model_dump(), "E_mpa": float(d.E[k])},
                )
            )
        except DesignError as exc:
            designs.append(None)
            failures.append(f"sample {k}: {exc}")
    with dask_client(scheduler, workers) as (client, _info):
        futures = {client.submit(_fe_sample, dz, pure=False): k for k, dz in enumerate(designs) if dz}
        for fut in as_completed(futures):
            k = futures[fut]
            try:
                cells = fut.result()
            except Exception as exc:  # recorded, the other samples go on
                failures.append(f"sample {k}: {type(exc).__name__}: {exc}".splitlines()[0])
                continue
            for (i, j), p in cells.items():
                out[k, i * design.cols + j] = p
    return out, failures


def _fe_sample(design: Design) -> dict[tuple[int, int], float]:
    import ngsolve

    from sponge_fab.solve.coverage import cell_pcr_kpa

    ngsolve.SetNumThreads(1)
    return cell_pcr_kpa(design, fidelity=FE_FIDELITY)


@dataclass(frozen=True)
class CellSpread:
    """A cell's nominal pcr and the 5th, 50th and 95th percentiles over the samples (kPa)."""

    row: int
    col: int
    nominal_kpa: float
    p05_kpa: float
    p50_kpa: float
    p95_kpa: float

    def as_dict(self) -> dict:
        return {
            "row": self.row,
            "col": self.col,
            "nominal_kpa": round(self.nominal_kpa, 6),
            "pcr_kpa": {
                "p05": round(self.p05_kpa, 6),
                "p50": round(self.p50_kpa, 6),
                "p95": round(self.p95_kpa, 6),
            },
        }


@dataclass(frozen=True)
class WindowOdds:
    """Window between groups ``lower_group`` and ``upper_group`` (0-based): the largest probability
    that it is open, the set-point (kPa) where it is reached, and the set-points with
    P(open) >= OPEN_LEVEL (None if there are none)."""

    lower_group: int
    upper_group: int
    p_open: float
    setpoint_kpa: float
    band90_kpa: tuple[float, float] | None

    def as_dict(self) -> dict:
        return {
            "lower_group": self.lower_group,
            "upper_group": self.upper_group,
            "p_open": round(self.p_open, 6),
            "setpoint_kpa": round(self.setpoint_kpa, 6),
            "p90_band_kpa": None if self.band90_kpa is None else [round(x, 6) for x in self.band90_kpa],
        }


@dataclass(frozen=True)
class ToleranceResult:
    """What :func:`tolerance_summary` found: per-cell spreads, per-window odds, the inputs used."""

    design: str
    samples: int
    seed: int
    process: str
    model: str
    tolerances: tuple[Tolerance, ...]
    cells: tuple[CellSpread, ...]
    windows: tuple[WindowOdds, ...]
    notes: tuple[str, ...]

    def as_dict(self) -> dict:
        """JSON-ready record (pressures in kPa)."""
        return {
            "design": self.design,
            "samples": self.samples,
            "seed": self.seed,
            "process": self.process,
            "model": self.model,
            "cells": [c.as_dict() for c in self.cells],
            "windows": [w.as_dict() for w in self.windows],
            "tolerances": [t.as_dict() for t in self.tolerances],
            "notes": list(self.notes),
        }

    def table(self) -> tuple[list[str], list[list[str]]]:
        """The windows as a table for the report: header and rows of text."""
        head = ["window", "P(open)", "set-point (kPa)", f"P(open) >= {OPEN_LEVEL:g} (kPa)"]
        rows = [
            [
                f"{w.lower_group + 1}-{w.upper_group + 1}",
                f"{w.p_open:.3f}",
                f"{w.setpoint_kpa:.3f}",
                "none" if w.band90_kpa is None else f"{w.band90_kpa[0]:.3f}-{w.band90_kpa[1]:.3f}",
            ]
            for w in self.windows
        ]
        return head, rows

    def html_fragment(self) -> str:
        """A self-contained ``<section>`` for the build report (window table, tolerances, notes)."""
        head, rows = self.table()
        th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
        tols = "".join(
            f"<li>{html.escape(t.name)}: sd {t.sd:g} {html.escape(t.unit)} per {t.per} - "
            f"{html.escape(t.source)}</li>"
            for t in self.tolerances
        )
        notes = "".join(f"<li>{html.escape(n)}</li>" for n in self.notes)
        windows = (
            f"<table><tr>{th}</tr>{body}</table>"
            if rows
            else "<p>One group of cells: no pressure window.</p>"
        )
        return (
            f"<section id='tolerance'><h2>Fabrication tolerance</h2><p>{self.samples} Monte Carlo "
            f"samples ({html.escape(self.model)}, process {html.escape(self.process)}, seed {self.seed})"
            f": probability that each window stays open at its best set-point.</p>{windows}"
            f"<ul>{tols}</ul>" + (f"<ul>{notes}</ul>" if notes else "") + "</section>"
        )


def window_odds(pcr_kpa: np.ndarray, groups: list[list[int]]) -> list[WindowOdds]:
    """For each window between consecutive ``groups`` (lists of column indices into ``pcr_kpa``,
    shape (S, cells)): the best set-point and its probability of the window being open.

    Samples with a NaN in the cells concerned are left out.
    """
    out = []
    for k in range(len(groups) - 1):
        lower = [c for g in groups[: k + 1] for c in g]
        upper = [c for g in groups[k + 1 :] for c in g]
        lo, hi = pcr_kpa[:, lower].max(axis=1), pcr_kpa[:, upper].min(axis=1)
        keep = np.isfinite(lo) & np.isfinite(hi)
        lo, hi = lo[keep], hi[keep]
        grid = np.geomspace(lo.min(), max(hi.max(), lo.min() * 1.0001), GRID_POINTS)
        p = np.concatenate(
            [
                ((lo[None] < x[:, None]) & (x[:, None] < hi[None])).mean(axis=1)
                for x in np.array_split(grid, max(1, grid.size * lo.size // 4_000_000))
            ]
        )
        best = np.flatnonzero(p == p.max())
        setpoint = float(np.sqrt(grid[best[0]] * grid[best[-1]]))
        high = np.flatnonzero(p >= OPEN_LEVEL)
        band = (float(grid[high[0]]), float(grid[high[-1]])) if high.size else None
        out.append(WindowOdds(k, k + 1, float(np.mean((lo < setpoint) & (setpoint < hi))), setpoint, band))
    return out


def tolerance_summary(
    design: Design,
    samples: int = 2000,
    seed: int = 0,
    process: str | None = None,
    fe: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    tolerances: dict[str, Tolerance] | None = None,
) -> ToleranceResult:
    """Monte Carlo of ``samples`` fabricated copies of ``design`` (analytical model, or FE with
    ``fe``); ``tolerances`` overrides the process profile's (``process`` defaults to the design's)."""
    if samples < 1:
        raise DesignError(f"--samples = {samples}: must be at least 1")
    process = process or design.process
    tol = tolerances or load_tolerances(process)
    notes: list[str] = []
    d = draw(design, tol, samples, seed, r_per_cell=not fe)
    invalid = np.any((d.h <= 0) | (d.h >= d.R), axis=(1, 2)) | (d.E <= 0) | (d.L <= 0)
    if invalid.any():
        notes.append(
            f"{int(invalid.sum())} of {samples} samples drew a wall h <= 0 or >= R, or E <= 0, "
            "or L <= 0 (tolerances too wide for this design); they are left out"
        )
    if fe:
        from sponge_fab.sweep.cluster import require_dask

        require_dask()
        pcr, failures = fe_pcr_kpa(design, d, scheduler, workers)
        model = f"FE {FE_FIDELITY}"
        notes.append(
            "FE samples: R is drawn once per sample (the FE model has one R for all cells); "
            "nominal_kpa is the analytical pcr of the nominal design"
        )
        if failures:
            notes.append(f"{len(failures)} FE samples failed and are left out; first: {failures[0]}")
    else:
        pcr = analytical_pcr_kpa(design, d, ~invalid)
        model = f"analytical ({design.model})"
        notes.append(
            "the analytical model does not depend on the plate thickness t (its tolerance "
            "acts on FE samples only)"
        )
    pcr[invalid] = np.nan
    valid = np.all(np.isfinite(pcr), axis=1)
    if not valid.any():
        raise DesignError(f"{design.name}: no sample gave a buckling pressure for every cell")
    plan = pressure_windows(design)
    index = {(c.row, c.col): c.row * design.cols + c.col for c in design.cells}
    groups = [[index[rc] for rc in g.cells] for g in plan.groups]
    nominal = {(c.row, c.col): c.pcr_kpa for c in predict(design)}
    cells = []
    for c in design.cells:
        col = pcr[valid, index[(c.row, c.col)]]
        p05, p50, p95 = np.percentile(col, [5, 50, 95])
        cells.append(CellSpread(c.row, c.col, nominal[(c.row, c.col)], float(p05), float(p50), float(p95)))
    windows = window_odds(pcr[valid], groups)
    if int(valid.sum()) < samples:
        notes.append(f"statistics over {int(valid.sum())} of {samples} samples")
    n_ok = int(valid.sum())
    for w in windows:
        if w.p_open in (0.0, 1.0):
            notes.append(
                f"window {w.lower_group + 1}-{w.upper_group + 1}: no sample "
                f"{'closed' if w.p_open == 1.0 else 'opened'} it; at 95 % confidence P(open) is "
                f"{'above' if w.p_open == 1.0 else 'below'} {abs(w.p_open - 3.0 / n_ok):.4f}"
            )
        else:
            notes.append(
                f"window {w.lower_group + 1}-{w.upper_group + 1}: sampling error of P(open) "
                f"about +-{math.sqrt(w.p_open * (1 - w.p_open) / n_ok):.3f} (1 sd)"
            )
    return ToleranceResult(
        design.name,
        samples,
        seed,
        process,
        model,
        tuple(tol.values()),
        tuple(cells),
        tuple(windows),
        tuple(notes),
    )
