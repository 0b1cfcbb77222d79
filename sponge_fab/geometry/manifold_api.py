"""The manifold3d calls whose spelling differs between the supported majors (3.x and 4.x).

manifold3d 4.0 removed ``FillRule`` (the constructor reads contours by the positive rule; the
even-odd rule is the static ``CrossSection.even_odd``) and ``Manifold.compose`` (deprecated in
3.4; a union of disjoint solids is the same solid). Every other call the package makes is the same
in both. On 3.x these helpers make exactly the calls they replace, so its meshes, and the files
written from them, are unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence

import manifold3d as mf
import numpy as np

_HAS_FILL_RULE = hasattr(mf, "FillRule")  # 3.x
_HAS_COMPOSE = hasattr(mf.Manifold, "compose")  # 3.x


def section(contours: Sequence[np.ndarray], even_odd: bool = False) -> mf.CrossSection:
    """A cross-section from closed contours (mm), read by the positive or the even-odd rule."""
    polygons = [np.asarray(c, dtype=float) for c in contours]
    if _HAS_FILL_RULE:
        rule = mf.FillRule.EvenOdd if even_odd else mf.FillRule.Positive
        return mf.CrossSection(polygons, rule)
    return mf.CrossSection.even_odd(polygons) if even_odd else mf.CrossSection(polygons)


def disjoint_union(solids: Sequence[mf.Manifold]) -> mf.Manifold:
    """One solid of ``solids`` (meant to be disjoint): ``compose`` on 3.x, a batch union on 4.x."""
    solids = list(solids)
    if _HAS_COMPOSE:
        return mf.Manifold.compose(solids)
    if not solids:
        return mf.Manifold()
    return mf.Manifold.batch_boolean(solids, mf.OpType.Add)
