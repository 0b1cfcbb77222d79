"""``analyse(design)``: the FE validation of a design, as one :class:`FEResult`.

Runs the model at the chosen fidelity and once more at the next finer level (mesh convergence),
reads mode 1 cell by cell, and compares each cell with the analytical model.
"""

from __future__ import annotations

from sponge_fab.analytical import predict
from sponge_fab.analytical.predict import GROUP_REL_TOL
from sponge_fab.design import Design
from sponge_fab.errors import DesignError
from sponge_fab.mesh import FIDELITIES, fidelity_table
from sponge_fab.solve.model import N_MODES, ModelRun, run_model
from sponge_fab.solve.modes import PATTERN_MAJORITY, CellMode, classify, participating
from sponge_fab.solve.result import RATIO_FLAG, Convergence, FECell, FEMode, FEResult

# A mode is "collective" when at least this fraction of the cells take part in it.
COLLECTIVE = 0.75
# Modes within this fraction of mode 1 form the first buckling group (the analytical model's
# actuation-group tolerance): near-degenerate modes combine freely, so the group, not one vector
# of it, is what the array does at pcr.
GROUP_TOL = GROUP_REL_TOL
MODELS = ("shell", "solid")
LOADS = ("follower", "dead")


def analyse(
    design: Design, fidelity: str = "default", periodic: bool = False, n_modes: int = N_MODES,
    convergence: bool = True, model: str = "shell", load: str = "follower",
) -> tuple[FEResult, ModelRun]:
    """FE buckling of ``design``; returns the result and the solved run (for the output files).

    ``convergence=False`` skips the refined run (then ``result.convergence`` is None);
    ``model``: ``shell`` (mid-surface shell) or ``solid`` (tetrahedra of the body,
    :mod:`sponge_fab.solve.solid_model`); ``load``: ``follower`` or ``dead`` cavity pressure.
    """
    if fidelity not in FIDELITIES:
        raise DesignError(f"--fidelity = {fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    if model not in MODELS:
        raise DesignError(f"--model = {model!r}: must be one of {', '.join(MODELS)}")
    if load not in LOADS:
        raise DesignError(f"--load = {load!r}: must be one of {', '.join(LOADS)}")
    solver = _solver(model, load)
    run = solver(design, fidelity, periodic, n_modes)
    pcr_kpa = [float(p) * 1000.0 for p in run.solution.pcr_mpa]
    modes = tuple(_mode(p, r) for p, r in zip(pcr_kpa, run.readings, strict=True))
    cells = _cells(design, run.readings, pcr_kpa, periodic)
    conv = None
    timings = {f"{k}": v for k, v in run.seconds.items()}
    if convergence:
        finer = fidelity_table()[fidelity]["refine"]
        ref = solver(design, finer, periodic, min(n_modes, 4))
        conv = Convergence(fidelity, pcr_kpa[0], run.solution.ndof, finer,
                           float(ref.solution.pcr_mpa[0]) * 1000.0, ref.solution.ndof)
        timings["refined_total"] = ref.seconds["total"]
    notes = _notes(modes, len(cells))
    if periodic and len({h for row in design.h for h in row}) > 1:
        notes = (f"periodic supercell: all four cells use h = {design.h[0][0]:g} mm of cell (0, 0); "
                 "the design's other wall thicknesses are not in this model",) + notes
    group, array_pattern = first_group(modes, run.readings, len(cells))
    result = FEResult(
        design=design.name, model=model, load=load,
        supports="periodic 2x2" if periodic else "side walls fixed",
        fidelity=fidelity, dofs=run.solution.ndof, modes=modes, cells=cells, timings_s=timings,
        convergence=conv, notes=notes, group_modes=group, array_pattern=array_pattern,
    )
    return result, run


def _solver(model: str, load: str):
    """``(design, fidelity, periodic, n_modes) -> run`` for the chosen model and load."""
    follower = load == "follower"
    if model == "solid":
        from sponge_fab.solve.solid_model import run_solid

        return lambda d, f, p, n: run_solid(d, f, p, n, follower=follower)
    return lambda d, f, p, n: run_model(d, f, p, n, follower=follower)


def _mode(pcr_kpa: float, reading: list[CellMode]) -> FEMode:
    part = participating(reading)
    counts: dict[int, int] = {}
    for c in part:
        counts[c.n] = counts.get(c.n, 0) + 1
    n = max(counts, key=counts.get)
    return FEMode(pcr_kpa, classify(reading), n, tuple((c.row, c.col) for c in part))


def _cells(design: Design, readings, pcr_kpa, periodic: bool) -> tuple[FECell, ...]:
    analytical = {(c.row, c.col): c.pcr_kpa for c in predict(design)}
    first: dict[tuple[int, int], float] = {}
    first_n: dict[tuple[int, int], int] = {}
    for p, reading in zip(pcr_kpa, readings, strict=True):
        for c in participating(reading):
            first.setdefault((c.row, c.col), p)
            first_n.setdefault((c.row, c.col), c.n)
    out = []
    mode1 = {(c.row, c.col) for c in participating(readings[0])}
    for c in readings[0]:
        key = (c.row, c.col)
        ana = analytical[(0, 0)] if periodic else analytical[key]
        pcr = first.get(key)
        ratio = pcr / ana if pcr is not None else None
        out.append(FECell(c.row, c.col, c.n, c.share, c.orientation_deg, key in mode1, pcr, ana, ratio,
                          ratio is not None and abs(ratio - 1.0) > RATIO_FLAG, first_n.get(key)))
    return tuple(out)


def _notes(modes: tuple[FEMode, ...], n_cells: int) -> tuple[str, ...]:
    notes = []
    m1 = modes[0]
    close = [m for m in modes[1:] if m.pcr_kpa <= m1.pcr_kpa * 1.02]
    if close:
        notes.append(f"{len(close) + 1} modes lie within 2 % of mode 1 ({m1.pcr_kpa:.3f}-"
                     f"{close[-1].pcr_kpa:.3f} kPa): the cells buckle almost together and the "
                     "pattern is chosen by small differences (or after buckling)")
    collective = next((m for m in modes if len(m.cells) >= COLLECTIVE * n_cells), None)
    if collective is not None:
        notes.append(f"first collective mode (>= {COLLECTIVE:.0%} of cells): {collective.pcr_kpa:.3f} "
                     f"kPa, {collective.pattern}, n = {collective.n}")
    by_n: dict[int, FEMode] = {}
    for m in modes:
        by_n.setdefault(m.n, m)
    if len(by_n) > 1:
        notes.append("lowest mode per lobe count: " + ", ".join(
            f"n = {n}: {m.pcr_kpa:.3f} kPa ({m.pattern})" for n, m in sorted(by_n.items())))
    return tuple(notes)


def first_group(modes: tuple[FEMode, ...], readings, n_cells: int) -> tuple[int, str]:
    """Number of modes in the first buckling group (within GROUP_TOL of mode 1) and its pattern:
    the pattern of the first collective mode of the group if there is one; otherwise, if
    PATTERN_MAJORITY of the cells moved by the group share one n, ``three-lobe`` / ``n-lobe``
    (n = 2 without a collective mode leaves the alignment undefined: ``mixed``), or ``localized``
    if the group moves fewer than COLLECTIVE of the cells; else ``mixed``."""
    group = [k for k, m in enumerate(modes) if m.pcr_kpa <= modes[0].pcr_kpa * (1 + GROUP_TOL)]
    for k in group:
        if len(modes[k].cells) >= COLLECTIVE * n_cells:
            return len(group), modes[k].pattern
    lobes: dict[tuple[int, int], int] = {}
    for k in group:
        for c in participating(readings[k]):
            lobes.setdefault((c.row, c.col), c.n)
    if len(lobes) < COLLECTIVE * n_cells:
        return len(group), "localized"
    values = list(lobes.values())
    n = max(set(values), key=values.count)
    if values.count(n) >= PATTERN_MAJORITY * len(values):
        return len(group), "three-lobe" if n == 3 else ("n-lobe" if n >= 4 else "mixed")
    return len(group), "mixed"
