"""The closed sets of values the command line and the library accept, in one light module (the
command line builds its help from these without importing the CAD kernel or the FE solver)."""

from __future__ import annotations

from typing import Literal, get_args

Fidelity = Literal["coarse", "default", "fine"]
FIDELITIES: tuple[str, ...] = get_args(Fidelity)

Model = Literal["donnell", "sanders"]
MODELS: tuple[str, ...] = get_args(Model)

Strategy = Literal["two-pour"]
STRATEGY_NAMES: tuple[str, ...] = get_args(Strategy)

Load = Literal["follower", "dead"]
LOADS: tuple[str, ...] = get_args(Load)

FEModel = Literal["shell", "solid"]
FE_MODELS: tuple[str, ...] = get_args(FEModel)

MeshCheck = Literal["auto", "finer", "both", "off"]
MESH_CHECKS: tuple[str, ...] = get_args(MeshCheck)

Walls = Literal["clamped", "free"]
WALLS: tuple[str, ...] = get_args(Walls)

# The nonlinear inflation's default imperfection: the amplitude of the linear buckling mode 1 laid
# onto the reference geometry, as a fraction of the thinnest wall h (docs/inflate.md says why).
IMPERFECTION_H = 0.05
# Its shape: mode 1 and the lowest mode of each other lobe count whose pcr lies within this fraction
# of mode 1's (0: mode 1 alone). Where two lobe counts compete (the L36 cell: three-lobe modes
# lowest, the two-lobe 2.9 % above) the path then chooses between them, not the seed.
SEED_WINDOW = 0.05


def check_choice(flag: str, value: str, allowed: tuple[str, ...]) -> None:
    """Refuse ``value`` for the option ``flag`` unless it is one of ``allowed`` (one line, exit 2)."""
    if value not in allowed:
        from sponge_fab.errors import DesignError

        raise DesignError(f"{flag} = {value!r}: must be one of {', '.join(allowed)}")


def check_build_options(fidelity: str, mesh_check: str, walls: str) -> None:
    """The build's closed-set options, checked before any work (the command line checks them before
    it imports the CAD kernel, :func:`sponge_fab.build.build` again for API callers)."""
    check_choice("--fidelity", fidelity, FIDELITIES)
    check_choice("--mesh-check", mesh_check, MESH_CHECKS)
    check_choice("--walls", walls, WALLS)
