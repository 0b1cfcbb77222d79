"""``analyse(design)``: the FE validation of a design, as one :class:`FEResult`.

Coverage by construction: the cells are grouped by their analytical pcr (the actuation groups of
``sponge_fab.analytical``), and each group gets its FE answer from a spectral window around its
own pressure, solved on the same mesh and the same assembled forms. The first window holds mode 1
and is checked: no buckling pressure may lie below its shift. A group whose cells are all moved by
modes already computed needs no window of its own. Every cell then takes its pcr, lobes, share and
orientation from ONE mode: the lowest computed mode that moves it. A cell no window reaches is
reported as unreached with its reason (a failed check), never silently. The mesh-convergence
evidence is mode 1 solved once more at the next coarser level (and at the next finer one when
that change is larger than ACCEPT_CHANGE), by a window just below the mode-1 pressure (with the
same Cholesky proof).
"""

from __future__ import annotations

import time
from functools import partial

from sponge_fab import progress
from sponge_fab.analytical import predict
from sponge_fab.analytical.predict import GROUP_REL_TOL, actuation_groups
from sponge_fab.choices import MESH_CHECKS, WALLS
from sponge_fab.design import Design
from sponge_fab.errors import DesignError, StageError
from sponge_fab.mesh import FIDELITIES, fidelity_table
from sponge_fab.solve.buckling import FIRST_SHIFTS, ShiftTooHigh
from sponge_fab.solve.model import ModelRun, build_model
from sponge_fab.solve.modes import PATTERN_MAJORITY, CellMode, classify, participating
from sponge_fab.solve.result import RATIO_FLAG, Convergence, FECell, FEMode, FEResult, MeshLevel, Window

# A mode is "collective" when at least this fraction of the cells take part in it.
COLLECTIVE = 0.75
# Modes within this fraction of mode 1 form the first buckling group (the analytical model's
# actuation-group tolerance): near-degenerate modes combine freely, so the group, not one vector
# of it, is what the array does at pcr.
GROUP_TOL = GROUP_REL_TOL
LOADS = ("follower", "dead")
FE_MODELS = ("shell", "solid")
# Modes per window: the first window also gives the evidence on mode 1's group (near-degenerate
# modes, lowest mode per lobe count), so it holds more.
FIRST_WINDOW_MODES = 12
WINDOW_MODES = 8
# Shifts as fractions of a group's analytical pcr: the first window's trial shifts are the engine's
# FIRST_SHIFTS (solve.buckling). A group window sits a little below its group so that its lowest
# modes are inside.
GROUP_SHIFT = 0.9
# A window that reaches no cell of its group is tried once more, lower and wider; while some cells
# of a group are still unmoved, further windows follow at these fractions of its analytical pcr.
RETRY_SHIFT = 0.7
RETRY_MODES = 16
UPPER_SHIFTS = (1.05, 1.2, 1.4)
# Beyond those, windows tile the spectrum upwards from the highest pressure found (as for the
# first group) until every cell of the group is moved, up to this multiple of the group's
# analytical pcr: the clamped side walls hold a corner cell of the gripper at L = 46 mm 50 % above
# it (issue 39), and no template's cell lies beyond 1.6 x. At most MAX_TILE_WINDOWS of them.
SEARCH_LIMIT = 2.0
MAX_TILE_WINDOWS = 8
# Cells of the first group no mode of the first window moves get further windows, each centred at
# the upper end of the spectrum known so far (so they tile it without gaps), at most this many.
MAX_ABOVE_WINDOWS = 4
# The mesh check (docs/fe.md): mode 1 once more at the next coarser level. Convergence is
# monotone and each refinement step at least halves the error (measured on every template), so
# that change bounds the chosen mesh's error; while it is within ACCEPT_CHANGE (the tolerance
# within which modes count as one group) no finer mesh is solved, above it the next finer level is
# solved as well. ``finer`` asks for the next finer level only, ``both`` for both, ``off`` for
# none. The check solves mode 1 only, from a shift just below the chosen mesh's mode 1 (lower ones
# if the other mesh's mode 1 lies below it). One mode is enough: the Cholesky factor at the shift
# proves that no buckling pressure lies below it, so the nearest one above is that mesh's mode 1
# (one of a degenerate pair, with the same pressure).
ACCEPT_CHANGE = GROUP_REL_TOL
SUPPORTS = {"clamped": "side walls fixed", "free": "side walls free (3-2-1 support)"}
CHECK_SHIFTS = (0.97, 0.9, 0.75, 0.5, 0.3, 0.15)
CHECK_MODES = 1


def analyse(
    design: Design,
    fidelity: str = "default",
    periodic: bool = False,
    mesh_check: str = "auto",
    load: str = "follower",
    max_pcr_kpa: float | None = None,
    model: str = "shell",
    walls: str = "clamped",
) -> tuple[FEResult, ModelRun]:
    """FE buckling of ``design``; returns the result and the solved run (for the output files).

    ``model``: ``shell`` (mid-surface shell) or ``solid`` (tetrahedra of the body,
    :mod:`sponge_fab.solve.solid_model`); both get the same spectral windows per group and the
    same one-mode mesh check.

    ``mesh_check``: ``auto`` (mode 1 at the next coarser level; the next finer one as well when
    the change exceeds ACCEPT_CHANGE), ``finer``, ``both``, or ``off`` (then
    ``result.convergence`` is None);
    ``walls="free"`` holds the body by a force-free 3-2-1 support instead of clamping its side
    walls (shell model, not periodic): the two limits of how a real sample is held;
    ``load="dead"`` drops the follower-pressure load stiffness; ``max_pcr_kpa`` is the search
    limit: groups whose analytical pcr lies above it get no window (their cells are unreached).
    """
    if fidelity not in FIDELITIES:
        raise DesignError(f"--fidelity = {fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    if load not in LOADS:
        raise DesignError(f"--load = {load!r}: must be one of {', '.join(LOADS)}")
    if max_pcr_kpa is not None and not max_pcr_kpa > 0:
        raise DesignError(f"--max-pcr-kpa = {max_pcr_kpa!r}: must be a pressure above 0 kPa")
    if model not in FE_MODELS:
        raise DesignError(f"--model = {model!r}: must be one of {', '.join(FE_MODELS)}")
    if mesh_check not in MESH_CHECKS:
        raise DesignError(f"--mesh-check = {mesh_check!r}: must be one of {', '.join(MESH_CHECKS)}")
    if walls not in WALLS:
        raise DesignError(f"--walls = {walls!r}: must be one of {', '.join(WALLS)}")
    if walls == "free" and (periodic or model == "solid"):
        raise DesignError(
            "--walls = 'free': only for the shell model of the whole array (the periodic supercell "
            "has no walls; the solid model clamps them)"
        )
    build, levels = _model(model)
    if walls == "free":
        build = partial(build, walls="free")
    t0 = time.perf_counter()
    predictions = {(c.row, c.col): c for c in predict(design)}
    follower = load == "follower"
    groups = _groups(predictions, periodic)
    if max_pcr_kpa is not None and groups[0][0] > max_pcr_kpa:
        raise DesignError(
            f"--max-pcr-kpa = {max_pcr_kpa:g}: below the lowest analytical pcr "
            f"({groups[0][0]:.3f} kPa); nothing would be searched"
        )
    run = build(design, fidelity, periodic, follower)
    windows, unreached = _solve_windows(run, groups, max_pcr_kpa)
    if model == "solid":
        _check_not_spurious(design, run, groups[0][0])
    run.forms.release()  # before the refined model is built: the peak memory is one model's
    pcr_kpa = [float(p) * 1000.0 for p in run.pcr_mpa]
    modes = tuple(_mode(p, r) for p, r in zip(pcr_kpa, run.readings, strict=True))
    cells = _cells(predictions, run.readings, pcr_kpa, periodic, unreached)
    timings = {**run.seconds, "total": time.perf_counter() - t0}
    conv = None
    if mesh_check != "off":
        t1 = time.perf_counter()
        chosen = MeshLevel(fidelity, pcr_kpa[0], run.ndof)
        conv = _mesh_check(design, chosen, run.pcr_mpa[0], levels, build, mesh_check, periodic, follower)
        timings["mesh_check_total"] = time.perf_counter() - t1
    notes = _notes(modes, len(cells), _wall_of(design, periodic))
    if periodic and len({h for row in design.h for h in row}) > 1:
        notes = (
            f"periodic supercell: all four cells use h = {design.h[0][0]:g} mm of cell (0, 0); "
            "the design's other wall thicknesses are not in this model",
        ) + notes
    group, array_pattern = first_group(modes, run.readings, len(cells))
    result = FEResult(
        design=design.name,
        model=model,
        supports="periodic 2x2" if periodic else SUPPORTS[walls],
        fidelity=fidelity,
        dofs=run.ndof,
        modes=modes,
        cells=cells,
        timings_s=timings,
        convergence=conv,
        notes=notes,
        group_modes=group,
        array_pattern=array_pattern,
        load=load,
        windows=windows,
    )
    return result, run


def _model(model: str):
    """(the function that meshes and assembles a model, its fidelity table)."""
    if model == "solid":
        from sponge_fab.mesh.solid import solid_fidelity_table
        from sponge_fab.solve.solid_model import build_solid_model

        return build_solid_model, solid_fidelity_table()
    return build_model, fidelity_table()


def _mesh_check(design, chosen: MeshLevel, pcr1_mpa: float, levels, build, how, periodic, follower):
    """Mode 1 at the next coarser level and/or the next finer one (module doc, docs/fe.md)."""
    cfg = levels[chosen.fidelity]

    def solve(level: str, label: str) -> MeshLevel | None:
        """Mode 1 at ``level``; None when it lies below every trial shift."""
        with progress.step(f"mesh check: mode 1 at the {label} mesh ({level})"):
            other = build(design, level, periodic, follower)
            try:
                other.first_window([f * pcr1_mpa for f in CHECK_SHIFTS], CHECK_MODES)
            except ShiftTooHigh:
                return None
            finally:
                other.forms.release()
        return MeshLevel(level, float(other.pcr_mpa[0]) * 1000.0, other.ndof)

    far = f"buckles below {CHECK_SHIFTS[-1]:.0%} of this mesh's mode 1 ({chosen.pcr_kpa:.4g} kPa)"
    coarser = None
    failed = ""
    if how in ("auto", "both") and cfg.get("coarser"):
        coarser = solve(cfg["coarser"], "next coarser")
        if coarser is None:
            failed = (
                f"The next coarser mesh ({cfg['coarser']}) {far}, far from converged, so the next "
                "finer mesh was solved."
            )
        elif how == "auto" and abs((chosen.pcr_kpa - coarser.pcr_kpa) / chosen.pcr_kpa) <= ACCEPT_CHANGE:
            rule = (
                f"The change from the next coarser mesh is within {100 * ACCEPT_CHANGE:g} %, so no "
                "finer mesh was solved."
            )
            return Convergence(chosen, coarser=coarser, rule=rule)
    finer = solve(cfg["refine"], "next finer")
    if finer is None:
        raise StageError(
            f"FE mesh check on {design.name}: the next finer mesh ({cfg['refine']}) {far}; the "
            f"{chosen.fidelity} mesh is far from converged: choose a finer --fidelity"
        )
    if failed:
        rule = failed
    elif how == "finer":
        rule = "The next finer mesh was asked for (--mesh-check finer)."
    elif coarser is None:
        rule = (
            f"The {chosen.fidelity} level of this model has no coarser one, so the next finer mesh "
            "was solved."
        )
    elif how == "both":
        rule = "Both neighbouring meshes were asked for (--mesh-check both)."
    else:
        rule = (
            f"The change from the next coarser mesh exceeds {100 * ACCEPT_CHANGE:g} %, so the next "
            "finer mesh was solved as well."
        )
    return Convergence(chosen, coarser=coarser, finer=finer, rule=rule)


def _check_not_spurious(design: Design, run: ModelRun, pcr_kpa: float) -> None:
    """A solid mode 1 far below the analytical estimate is a spurious mode of too coarse a mesh."""
    from sponge_fab.solve.solid_model import SPURIOUS_FRACTION

    if 1000.0 * run.pcr_mpa[0] < SPURIOUS_FRACTION * pcr_kpa:
        raise StageError(
            f"solid FE on {design.name}: mode 1 at {1000 * run.pcr_mpa[0]:.4g} kPa is below "
            f"{SPURIOUS_FRACTION:.0%} of the analytical estimate: a spurious mode (mesh too coarse "
            "for the wall?); try a finer --fidelity"
        )


def _groups(predictions, periodic: bool) -> list[tuple[float, tuple]]:
    """(analytical pcr in kPa, cells) per actuation group, ascending; the 2 x 2 periodic supercell
    repeats cell (0, 0), so it is one group."""
    if periodic:
        return [(predictions[(0, 0)].pcr_kpa, ((0, 0), (0, 1), (1, 0), (1, 1)))]
    return [(g.pcr_min_kpa, g.cells) for g in actuation_groups(list(predictions.values()))]


def _moved(run: ModelRun) -> set[tuple[int, int]]:
    return {(c.row, c.col) for reading in run.readings for c in participating(reading)}


def _solve_windows(run: ModelRun, groups, max_pcr_kpa: float | None):
    """One window per group that the modes computed so far do not reach yet; returns the windows
    and {cell: reason} for the cells none reaches."""
    windows: list[Window] = []
    unreached: dict[tuple[int, int], str] = {}
    for g, (pcr_kpa, cells) in enumerate(groups):
        if run.windows and set(cells) <= _moved(run):
            continue
        if max_pcr_kpa is not None and pcr_kpa > max_pcr_kpa:
            for key in cells:
                unreached[key] = (
                    f"the analytical pcr of its group, {pcr_kpa:.3f} kPa, lies above the FE "
                    f"search limit of {max_pcr_kpa:g} kPa; no window was solved"
                )
            continue
        if not run.windows:
            shift = run.first_window([f * pcr_kpa / 1000.0 for f in FIRST_SHIFTS], FIRST_WINDOW_MODES)
            found = list(range(len(run.pcr_mpa)))
            # no buckling pressure lies below the first shift (proved), so every mode up to the
            # highest found is known
            complete = float(run.pcr_mpa.max())
            # cells of the first group still unmoved (e.g. the inner cells of an array, held by
            # their neighbours): windows tile the spectrum upwards from where it is known
            shift, found = _tile_upwards(
                run,
                windows,
                cells,
                shift,
                found,
                complete,
                max_pcr_kpa,
                MAX_ABOVE_WINDOWS,
                f" for group {g + 1}, above the modes found",
                2,
            )
        else:
            shift = GROUP_SHIFT * pcr_kpa / 1000.0
            found = run.solve_window(shift, WINDOW_MODES, f" for group {g + 1}")
            if not set(cells) & _moved(run):
                windows.append(_pending(run, shift, found, cells))
                shift = RETRY_SHIFT * pcr_kpa / 1000.0
                found = run.solve_window(shift, RETRY_MODES, f" for group {g + 1}, lower and wider")
            for step, fraction in enumerate(UPPER_SHIFTS):
                if set(cells) <= _moved(run):
                    break
                # some cells of the group still unmoved (their own modes lie higher, e.g. a cell
                # surrounded by others): further windows above the group's analytical pcr
                if max_pcr_kpa is not None and fraction * pcr_kpa > max_pcr_kpa:
                    break
                windows.append(_pending(run, shift, found, cells))
                shift = fraction * pcr_kpa / 1000.0
                found = run.solve_window(shift, RETRY_MODES, f" for group {g + 1}, above ({step + 2})")
            # still some unmoved: tile upwards from the last window, up to SEARCH_LIMIT x pcr
            limit = min(SEARCH_LIMIT * pcr_kpa, max_pcr_kpa if max_pcr_kpa is not None else float("inf"))
            top = _complete_to(shift, [float(run.pcr_mpa[k]) for k in found])
            shift, found = _tile_upwards(
                run,
                windows,
                cells,
                shift,
                found,
                top,
                limit,
                MAX_TILE_WINDOWS,
                f" for group {g + 1}, above",
                len(UPPER_SHIFTS) + 2,
            )
        windows.append(_pending(run, shift, found, cells))
    moved = _moved(run)
    for pcr_kpa, cells in groups:
        for key in cells:
            if key not in moved and key not in unreached:
                lo, hi = (1000.0 * min(w[1] for w in run.windows), 1000.0 * max(w[2] for w in run.windows))
                unreached[key] = (
                    f"no computed mode moves it: the windows found pressures from {lo:.3f} "
                    f"to {hi:.3f} kPa (its analytical pcr {pcr_kpa:.3f} kPa; the search goes up to "
                    f"{SEARCH_LIMIT:g} x that, {SEARCH_LIMIT * pcr_kpa:.3f} kPa, or --max-pcr-kpa)"
                )
    numbered = []
    for w in windows:
        nums = tuple(sorted(int(_index(run, p)) + 1 for p in w.modes))
        ps = [run.pcr_mpa[n - 1] * 1000.0 for n in nums]
        numbered.append(Window(w.shift_kpa, min(ps, default=0.0), max(ps, default=0.0), nums, w.group))
    return tuple(numbered), unreached


def _tile_upwards(
    run: ModelRun,
    windows: list,
    cells,
    shift: float,
    found: list[int],
    complete: float,
    limit_kpa: float | None,
    steps: int,
    label: str,
    first_number: int,
) -> tuple[float, list[int]]:
    """Windows that tile the spectrum upwards until every cell of ``cells`` is moved: each is
    centred at ``complete`` (MPa), the upper end of the spectrum known so far, so no mode between
    two windows is skipped, and asks again for the known modes just below its shift plus
    RETRY_MODES. Stops when the last window found nothing, the whole spectrum is known, the known
    spectrum passes ``limit_kpa`` or after ``steps`` windows; progress names them ``label (k)``
    from ``first_number``. Returns the last window's shift and modes (the caller records that
    window)."""
    for step in range(steps):
        if set(cells) <= _moved(run) or not found or complete == float("inf"):
            break
        if limit_kpa is not None and 1000.0 * complete > limit_kpa:
            break
        windows.append(_pending(run, shift, found, cells))
        low = min(float(run.pcr_mpa[k]) for k in found)
        shift = complete
        again = int(((run.pcr_mpa >= low) & (run.pcr_mpa <= shift)).sum())
        found = run.solve_window(shift, RETRY_MODES + again, f"{label} ({first_number + step})")
        complete = max(complete, _complete_to(shift, [float(run.pcr_mpa[k]) for k in found]))
    return shift, found


def _complete_to(shift: float, pressures: list[float]) -> float:
    """The upper end (MPa) of the interval in which a converged shift-invert window at ``shift``
    has found every buckling pressure. The window returns the pressures p with the largest
    ``mu = p / |p - s|``; with ``m`` the smallest of those, every pressure with mu >= m lies in
    ``[m s / (m + 1), m s / (m - 1)]``, so none in that interval was missed."""
    mu = min(p / abs(p - shift) for p in pressures if p != shift) if pressures else 0.0
    return mu * shift / (mu - 1.0) if mu > 1.0 else float("inf")


def _pending(run: ModelRun, shift: float, found: list[int], cells) -> Window:
    """A window whose modes are held as pressures (MPa): mode numbers change as later windows
    merge in, so they are numbered at the end."""
    pressures = tuple(float(run.pcr_mpa[k]) for k in found)  # numbered in _solve_windows
    return Window(1000.0 * shift, 0.0, 0.0, pressures, tuple(cells))  # type: ignore[arg-type]


def _index(run: ModelRun, p: float) -> int:
    return min(range(len(run.pcr_mpa)), key=lambda k: abs(run.pcr_mpa[k] - p))


def _mode(pcr_kpa: float, reading: list[CellMode]) -> FEMode:
    part = participating(reading)
    counts: dict[int, int] = {}
    for c in part:
        counts[c.n] = counts.get(c.n, 0) + 1
    n = max(counts, key=lambda k: counts[k])
    return FEMode(pcr_kpa, classify(reading), n, tuple((c.row, c.col) for c in part))


def _cells(predictions, readings, pcr_kpa, periodic: bool, unreached) -> tuple[FECell, ...]:
    """Per cell: the lowest mode that moves it, every reading taken from that one mode."""
    mode1 = {(c.row, c.col) for c in participating(readings[0])}
    out = []
    for pos, c1 in enumerate(readings[0]):
        key = (c1.row, c1.col)
        ana = predictions[(0, 0)] if periodic else predictions[key]
        k = next((k for k, r in enumerate(readings) if r[pos] in participating(r)), None)
        if k is None:
            out.append(
                FECell(
                    c1.row,
                    c1.col,
                    None,
                    None,
                    None,
                    None,
                    None,
                    ana.pcr_kpa,
                    ana.buckling.n,
                    None,
                    False,
                    c1.n,
                    c1.share,
                    key in mode1,
                    unreached.get(key, "no computed mode moves it"),
                )
            )
            continue
        c = readings[k][pos]
        ratio = pcr_kpa[k] / ana.pcr_kpa
        out.append(
            FECell(
                c.row,
                c.col,
                pcr_kpa[k],
                k + 1,
                c.n,
                c.share,
                c.orientation_deg,
                ana.pcr_kpa,
                ana.buckling.n,
                ratio,
                abs(ratio - 1.0) > RATIO_FLAG,
                c1.n,
                c1.share,
                key in mode1,
            )
        )
    return tuple(out)


def _wall_of(design, periodic: bool) -> dict[tuple[int, int], float]:
    """Each modelled cell's wall thickness h (mm); the periodic supercell repeats cell (0, 0)."""
    if periodic:
        return {(i, j): design.h[0][0] for i in range(2) for j in range(2)}
    return {(c.row, c.col): c.h for c in design.cells}


def _notes(
    modes: tuple[FEMode, ...], n_cells: int, wall_of: dict[tuple[int, int], float] | None = None
) -> tuple[str, ...]:
    notes = []
    m1 = modes[0]
    close = [m for m in modes[1:] if m.pcr_kpa <= m1.pcr_kpa * 1.02]
    if close:
        walls = sorted({(wall_of or {}).get((c[0], c[1]), -1.0) for m in (m1, *close) for c in m.cells})
        span = (
            f"{len(close) + 1} modes lie within 2 % of mode 1 ({m1.pcr_kpa:.3f}-{close[-1].pcr_kpa:.3f} kPa)"
        )
        if len(walls) == 1 and walls[0] > 0:  # one designed group: its cells are meant to go together
            notes.append(
                f"{span} and move only cells of one wall thickness (h = {walls[0]:g} mm), which "
                "are designed to buckle together: which of them go first, and their pattern, are "
                "chosen by small differences (or after buckling)"
            )
        else:
            notes.append(
                f"{span}: the cells buckle almost together and the pattern is chosen by small "
                "differences (or after buckling)"
            )
    collective = next((m for m in modes if len(m.cells) >= COLLECTIVE * n_cells), None)
    if collective is not None:
        notes.append(
            f"first collective mode (>= {COLLECTIVE:.0%} of cells): {collective.pcr_kpa:.3f} "
            f"kPa, {collective.pattern}, n = {collective.n}"
        )
    by_n: dict[int, FEMode] = {}
    for m in modes:
        by_n.setdefault(m.n, m)
    if len(by_n) > 1:
        notes.append(
            "lowest mode per lobe count: "
            + ", ".join(f"n = {n}: {m.pcr_kpa:.3f} kPa ({m.pattern})" for n, m in sorted(by_n.items()))
        )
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
