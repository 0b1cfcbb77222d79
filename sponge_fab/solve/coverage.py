"""The FE stage's per-cell answer for other rooms (the planner's ``--check-fe``): every cell's
FE pcr from :func:`~sponge_fab.solve.analyse.analyse`, whose spectral windows reach every group
by construction."""

from __future__ import annotations

from sponge_fab.design import Design
from sponge_fab.solve.analyse import analyse


def cell_pcr_kpa(design: Design, fidelity: str = "coarse") -> dict[tuple[int, int], float]:
    """FE pcr (kPa) of every cell it reaches: the lowest computed mode that moves it (a cell no
    window reaches is absent; the caller reports it)."""
    result, _ = analyse(design, fidelity=fidelity, mesh_check="off")
    return {(c.row, c.col): c.pcr_kpa for c in result.cells if c.pcr_kpa is not None}
