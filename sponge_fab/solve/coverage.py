"""FE runs that reach every cell: a stiff group's first mode can lie above many modes of a soft
group (the gripper's thick row above a dozen modes of its thin row), so the number of computed
modes is raised until every cell takes part in at least one of them."""

from __future__ import annotations

from dataclasses import replace

from sponge_fab.design import Design
from sponge_fab.solve.analyse import analyse
from sponge_fab.solve.model import ModelRun
from sponge_fab.solve.result import FEResult

MODE_COUNTS = (12, 32, 64)


def analyse_every_cell(
    design: Design, fidelity: str = "default", periodic: bool = False, convergence: bool = True,
    mode_counts: tuple[int, ...] = MODE_COUNTS,
) -> tuple[FEResult, ModelRun]:
    """:func:`analyse` with the fewest of ``mode_counts`` modes for which every cell has an FE pcr
    (after the last count a cell not reached keeps ``pcr_kpa`` None). The mesh-convergence run,
    which concerns mode 1 only, is made once, with the first count."""
    result, run = analyse(design, fidelity=fidelity, periodic=periodic, n_modes=mode_counts[0],
                          convergence=convergence)
    first_convergence = result.convergence
    for n_modes in mode_counts[1:]:
        if all(c.pcr_kpa is not None for c in result.cells):
            break
        result, run = analyse(design, fidelity=fidelity, periodic=periodic, n_modes=n_modes,
                              convergence=False)
    return replace(result, convergence=first_convergence), run


def cell_pcr_kpa(design: Design, fidelity: str = "coarse") -> dict[tuple[int, int], float]:
    """FE pcr (kPa) of every cell it reaches: its lowest computed mode that moves it."""
    result, _ = analyse_every_cell(design, fidelity=fidelity, convergence=False)
    return {(c.row, c.col): c.pcr_kpa for c in result.cells if c.pcr_kpa is not None}
