"""Casting stage: two-part molds that print and cast the body, the pours and the steps.

* :mod:`~sponge_fab.casting.build`: ``build_molds(design) -> MoldSet`` (the entry point);
* :mod:`~sponge_fab.casting.strategy`: casting strategies (``two-pour``);
* :mod:`~sponge_fab.casting.tray`, :mod:`~sponge_fab.casting.top_plate`: the parts of molds A, B;
* :mod:`~sponge_fab.casting.layout`, :mod:`~sponge_fab.casting.features`: where and what features are;
* :mod:`~sponge_fab.casting.checks`: interference, clearance, enclosed volume, withdrawal, bed;
* :mod:`~sponge_fab.casting.plan`: volumes, elastomer amounts and casting steps;
* :mod:`~sponge_fab.casting.export`: files, manifest entries and ``casting.md``.
"""

# The names below are loaded on first use: the mold rules of :mod:`~sponge_fab.casting.layout`
# (numbers only) are read before any CAD, without the mesh kernel that the parts need.
from sponge_fab._lazy import lazy_getattr

TYPE_CHECKING = False
if TYPE_CHECKING:
    from sponge_fab.casting.build import build_molds, resolve_profile
    from sponge_fab.casting.checks import Check, run_all
    from sponge_fab.casting.export import export_molds, write_molds
    from sponge_fab.casting.model import MOLD_ROLE, MoldPart, MoldSet, Pour
    from sponge_fab.casting.strategy import DEFAULT_STRATEGY, STRATEGIES

_LAZY = {
    "build_molds": "sponge_fab.casting.build",
    "resolve_profile": "sponge_fab.casting.build",
    "Check": "sponge_fab.casting.checks",
    "run_all": "sponge_fab.casting.checks",
    "export_molds": "sponge_fab.casting.export",
    "write_molds": "sponge_fab.casting.export",
    "MOLD_ROLE": "sponge_fab.casting.model",
    "MoldPart": "sponge_fab.casting.model",
    "MoldSet": "sponge_fab.casting.model",
    "Pour": "sponge_fab.casting.model",
    "DEFAULT_STRATEGY": "sponge_fab.casting.strategy",
    "STRATEGIES": "sponge_fab.casting.strategy",
}
__getattr__ = lazy_getattr(__name__, _LAZY)

__all__ = [
    "DEFAULT_STRATEGY",
    "MOLD_ROLE",
    "STRATEGIES",
    "Check",
    "MoldPart",
    "MoldSet",
    "Pour",
    "build_molds",
    "export_molds",
    "resolve_profile",
    "run_all",
    "write_molds",
]
