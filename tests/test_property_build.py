"""Every design the model accepts builds its body and molds; every one it refuses is refused with
exit 2 (a DesignError) before any CAD. Designs are drawn across the whole design space (tests/design_space.py)
with a fixed seed, so a run is repeatable."""

from __future__ import annotations

from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings

from tests.design_space import BUILT, REFUSED, REFUSED_BY_MOLD_RULES, build_or_refuse, designs


def _run(examples: int) -> Counter:
    counts: Counter = Counter()

    @settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(designs())
    def one(data: dict) -> None:
        counts[build_or_refuse(data)] += 1

    one()
    return counts


def _check(counts: Counter, report) -> None:
    report(
        f"property build ({sum(counts.values())} designs): {counts[BUILT]} accepted and built, "
        f"{counts[REFUSED]} refused by validation, {counts[REFUSED_BY_MOLD_RULES]} by the mold rules "
        "(both before any CAD), 0 refused late or failed"
    )
    assert counts[BUILT] > 0 and counts[REFUSED] > 0  # both sides of the rules were exercised


def test_random_designs_build_or_are_refused(report):
    _check(_run(50), report)


@pytest.mark.slow
@pytest.mark.soak  # about 25 min on a free machine: `pytest -m soak`; CI runs the 50-design test
def test_a_thousand_random_designs_build_or_are_refused(report):
    _check(_run(1000), report)


@pytest.mark.parametrize(("a", "fitting"), [(3.3, "barb"), (3.3, "push-fit"), (5.1, "barb")])
def test_no_near_coincident_vertices_where_the_boss_meets_the_wall(a, fitting, templates, tmp_path):
    """Issue 16: with ``a: 3.3`` the boss left vertex pairs nanometres apart on the wall's outer
    face; float32 STL merged them and the file read back with open edges."""
    import numpy as np
    from scipy.spatial import cKDTree

    from sponge_fab.design import load_design
    from sponge_fab.export import export_body
    from sponge_fab.geometry import body_mesh

    design = load_design(templates / "gripper4x2.yaml").replace(a=a, inlet={"fitting": fitting})
    verts = body_mesh(design).vertices
    gaps, _ = cKDTree(verts).query(verts, k=2)
    assert gaps[:, 1].min() > 1e-3  # mm: no two vertices closer than a micrometre
    assert len(np.unique(verts.astype(np.float32), axis=0)) == len(verts)
    export_body(design, tmp_path / "o", formats=("stl", "3mf"))  # read back as volumes
