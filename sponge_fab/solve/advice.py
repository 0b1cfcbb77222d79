"""Warnings a person can act on, from an :class:`FEResult`: where FE and the analytical model
disagree (lobe count, buckling pressure) and where FE found no answer, each in plain words: what
it means, which number to believe and why, and what could be changed."""

from __future__ import annotations

from sponge_fab.solve.result import RATIO_FLAG, FECell, FEResult


def _cells_text(cells: list[FECell], limit: int = 6) -> str:
    keys = ", ".join(f"({c.row},{c.col})" for c in cells[:limit])
    return keys + (f" and {len(cells) - limit} more" if len(cells) > limit else "")


def fe_warnings(result: FEResult) -> list[str]:
    """One warning per kind of disagreement (cells with the same disagreement share a line)."""
    out = []
    lobes: dict[tuple[int, int], list[FECell]] = {}
    for c in result.cells:
        if c.n is not None and c.n != c.analytical_n:
            lobes.setdefault((c.n, c.analytical_n), []).append(c)
    for (n_fe, n_ana), cells in sorted(lobes.items()):
        out.append(
            f"cells {_cells_text(cells)}: FE buckles them with n = {n_fe} lobes, the analytical model "
            f"predicts n = {n_ana}. Believe the FE lobe count: the analytical formula treats one "
            "cylinder between rigid plates, the FE model lets the plates bend with the cylinders "
            "and couples neighbouring cells. Lobe counts close in pressure swap with small "
            "changes; if the pattern matters, change h (or L) of these cells and validate again, "
            "and see the notes for the lowest mode of each lobe count."
        )
    for high in (True, False):
        cells = [c for c in result.flagged if c.ratio is not None and (c.ratio > 1.0) == high]
        ratios = [c.ratio for c in cells if c.ratio is not None]
        if not ratios:
            continue
        lo, hi = (f"{100 * (r - 1):+.0f}" for r in (min(ratios), max(ratios)))
        span = lo if lo == hi else f"{lo} to {hi}"
        out.append(
            f"cells {_cells_text(cells)}: the FE buckling pressure is {span} % from the analytical "
            f"one (beyond the ±{100 * RATIO_FLAG:.0f} % "
            f"threshold), e.g. FE {cells[0].pcr_kpa:.3f} kPa vs {cells[0].analytical_kpa:.3f} kPa. "
            "Believe the FE value: it models the whole array with its plates and walls, while the "
            "analytical formula is for one cell and sat up to ~20 % above the measured published "
            "samples. Pressure windows planned from the analytical model are "
            f"{'too low' if high else 'too high'} for these cells: rescale them by the FE/analytical "
            "ratio (plan --check-fe), or change h of these cells to move their FE pressure."
        )
    for c in result.unreached:
        out.append(
            f"cell ({c.row},{c.col}): no FE buckling pressure: {c.unreached}. The analytical "
            f"value ({c.analytical_kpa:.3f} kPa) is then unchecked; raise --max-pcr-kpa "
            "or validate at another fidelity."
        )
    return out
