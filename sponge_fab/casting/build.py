"""The casting stage's entry point: ``build_molds(design) -> MoldSet`` (parts on the bed)."""

from __future__ import annotations

from dataclasses import replace

from sponge_fab.casting.checks import place_on_bed
from sponge_fab.casting.layout import check_moldable
from sponge_fab.casting.model import MoldSet
from sponge_fab.casting.strategy import DEFAULT_STRATEGY, STRATEGIES
from sponge_fab.design import Design
from sponge_fab.errors import DesignError
from sponge_fab.profiles import ProcessProfile, load_profile


def resolve_profile(design: Design, process: str | None = None) -> ProcessProfile:
    """The process profile to use: ``process`` if given, else ``design.process`` (an unknown name
    raises :class:`DesignError` listing the known ones)."""
    return load_profile(process or design.process)


def build_molds(design: Design, process: str | None = None, strategy: str = DEFAULT_STRATEGY) -> MoldSet:
    """The molds of ``design``: parts in cast pose (body coordinates, mm) with print poses that
    fit the process's bed, and the pours. Raises :class:`DesignError` for an unknown strategy or
    process, a part too large for the bed, or an inlet the strategy cannot mold."""
    if strategy not in STRATEGIES:
        raise DesignError(f"strategy {strategy!r}: unknown; choose from {', '.join(STRATEGIES)}")
    profile = resolve_profile(design, process)
    check_moldable(design, profile)  # the rules numbers decide, before the parts are made
    molds = STRATEGIES[strategy](design, profile)
    return replace(molds, parts=tuple(place_on_bed(p, profile) for p in molds.parts))
