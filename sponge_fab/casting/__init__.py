"""Casting stage: two-part molds that print and cast the body, the pours and the steps.

* :mod:`~sponge_fab.casting.build`: ``build_molds(design) -> MoldSet`` (the entry point);
* :mod:`~sponge_fab.casting.strategy`: casting strategies (``two-pour``);
* :mod:`~sponge_fab.casting.tray`, :mod:`~sponge_fab.casting.top_plate`: the parts of molds A, B;
* :mod:`~sponge_fab.casting.layout`, :mod:`~sponge_fab.casting.features`: where and what features are;
* :mod:`~sponge_fab.casting.checks`: interference, clearance, enclosed volume, withdrawal, bed;
* :mod:`~sponge_fab.casting.plan`: volumes, elastomer amounts and casting steps;
* :mod:`~sponge_fab.casting.export`: files, manifest entries and ``casting.md``.
"""

from sponge_fab.casting.build import build_molds, resolve_profile
from sponge_fab.casting.checks import Check, run_all
from sponge_fab.casting.export import export_molds, write_molds
from sponge_fab.casting.model import MOLD_ROLE, MoldPart, MoldSet, Pour
from sponge_fab.casting.strategy import DEFAULT_STRATEGY, STRATEGIES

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
