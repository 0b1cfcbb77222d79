"""FE-informed correction of an inverse design, and the hook to the FE stage.

The analytical model has a known error (``margin.py``); where an FE model of the whole array is
available, the inverse design is checked with it and corrected: the FE/analytical ratio at the
current design rescales each group's analytical target, the analytical problem is solved again, and
FE checks the new design, until FE is within a tolerance of the targets.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from sponge_fab.design import Design
from sponge_fab.errors import DesignError, StageError
from sponge_fab.planning.inverse import Inverse, Targets

FePcr = Callable[[Design], dict[tuple[int, int], float]]

# The FE stage's entry point this planner calls: module and function name (coarse mesh, one
# spectral window per group of cells, so every cell is reached).
FE_MODULE = "sponge_fab.solve.coverage"
FE_FUNCTION = "cell_pcr_kpa"


@dataclass(frozen=True)
class FeStep:
    """One FE check: FE pcr per group (kPa) and the analytical targets used to reach it."""

    fe_kpa: dict[str, float]
    analytical_target_kpa: dict[str, float]


@dataclass(frozen=True)
class FeCheck:
    """The corrected result, every FE check made, and whether FE ended within ``tol`` of the targets."""

    result: Inverse
    steps: tuple[FeStep, ...]
    converged: bool
    tol: float

    def as_dict(self) -> dict:
        return {
            "converged": self.converged,
            "tol": self.tol,
            "steps": [
                {
                    "fe_kpa": {k: round(v, 6) for k, v in s.fe_kpa.items()},
                    "analytical_target_kpa": {k: round(v, 6) for k, v in s.analytical_target_kpa.items()},
                }
                for s in self.steps
            ],
        }


def fe_corrected(
    solve: Callable[[Targets], Inverse],
    targets: Targets,
    fe_pcr: FePcr,
    tol: float = 0.02,
    max_steps: int = 4,
) -> FeCheck:
    """Correct an analytical inverse design with an FE model until FE hits the targets.

    ``solve`` maps targets to a design (``inverse_h`` or ``inverse_L`` with the base bound);
    ``fe_pcr(design)`` returns the FE pcr of each cell in kPa keyed by (row, col). Each step reads
    FE/analytical as a correction of the model at the current design and re-solves the analytical
    problem for target x analytical / FE (a group's FE pcr is its lowest cell's). Stops when every
    group's FE pcr is within ``tol`` of its target or after ``max_steps`` corrections.
    Raises :class:`DesignError` when a corrected target is out of reach.
    """
    current = targets
    result = solve(current)
    steps = []
    while True:
        fe = fe_pcr(result.design)
        fe_g = {}
        for g in targets.groups:
            known = [fe[rc] for rc in g.cells if fe.get(rc) is not None]
            if not known:
                raise StageError(
                    f"--check-fe: none of the computed FE modes moves group {g.label}; "
                    "its FE pcr is above the modes computed"
                )
            fe_g[g.label] = min(known)
        steps.append(FeStep(fe_g, {g.label: g.pcr_kpa for g in current.groups}))
        done = all(abs(fe_g[g.label] / g.pcr_kpa - 1) <= tol for g in targets.groups)
        if done or len(steps) > max_steps:
            return FeCheck(result, tuple(steps), done, tol)
        current = current.scaled({g.label: g.pcr_kpa / fe_g[g.label] for g in targets.groups})
        try:
            result = solve(current)
        except DesignError as exc:
            raise DesignError(
                f"after the FE correction (FE pcr {_fe_text(fe_g)}), the analytical "
                f"target moved out of reach: {exc}"
            ) from None


def _fe_text(fe_g: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.3f} kPa" for k, v in fe_g.items())


def solve_fe_pcr() -> FePcr:
    """The FE stage's ``cell_pcr_kpa(design) -> {(row, col): pcr_kpa}`` (each cell's lowest
    buckling pressure among the computed modes that move it; absent when no window reaches it).

    Raises :class:`StageError` (exit 1) when the FE stage is not part of this build or lacks it.
    """
    try:
        module = importlib.import_module(FE_MODULE)
    except ModuleNotFoundError as exc:
        if exc.name and FE_MODULE.startswith(exc.name):
            raise StageError(
                f"--check-fe: the FE stage ({FE_MODULE}) is not part of this build; "
                "run without --check-fe for the analytical result"
            ) from None
        raise StageError(f"--check-fe: the FE stage could not be loaded: {exc}") from None
    fn = getattr(module, FE_FUNCTION, None)
    if not callable(fn):
        raise StageError(f"--check-fe: {FE_MODULE} has no {FE_FUNCTION}(design)")
    return fn
