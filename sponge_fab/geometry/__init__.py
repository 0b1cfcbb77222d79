"""Geometry stage: the SPoNGe body as pure functions of the design, and its closed-form volumes.

* :mod:`~sponge_fab.geometry.volumes`: closed-form body and cavity volumes, derived figures;
* :mod:`~sponge_fab.geometry.mesh`: the body (and cavity) as a manifold3d mesh, for STL/3MF;
* :mod:`~sponge_fab.geometry.cad`: the body as an exact CadQuery solid, for STEP;
* :mod:`~sponge_fab.geometry.faces`: names for the exact body's faces;
* :mod:`~sponge_fab.geometry.layout`, :mod:`~sponge_fab.geometry.inlet`: where things sit.

Names are loaded on first use: the exact solid needs CadQuery (OCP, about 2 s to import), which the
FE stage and the renderer do not.
"""

from __future__ import annotations

from typing import Any

_LAZY = {
    "body_solid": ("sponge_fab.geometry.cad", "body_solid"),
    "cavity_solid": ("sponge_fab.geometry.cad", "cavity"),
    "face_names": ("sponge_fab.geometry.faces", "face_names"),
    "CHORD_TOL_MM": ("sponge_fab.geometry.layout", "CHORD_TOL_MM"),
    "body_bounds": ("sponge_fab.geometry.layout", "body_bounds"),
    "inlet_frame": ("sponge_fab.geometry.layout", "inlet_frame"),
    "pores": ("sponge_fab.geometry.layout", "pores"),
    "segments": ("sponge_fab.geometry.layout", "segments"),
    "body_manifold": ("sponge_fab.geometry.mesh", "body_manifold"),
    "body_mesh": ("sponge_fab.geometry.mesh", "body_mesh"),
    "cavity_mesh": ("sponge_fab.geometry.mesh", "cavity_mesh"),
    "to_trimesh": ("sponge_fab.geometry.mesh", "to_trimesh"),
    "cavity_manifold": ("sponge_fab.geometry.mesh", "cavity"),
    "body_volume_mm3": ("sponge_fab.geometry.volumes", "body_volume_mm3"),
    "cavity_volume_mm3": ("sponge_fab.geometry.volumes", "cavity_volume_mm3"),
    "derived": ("sponge_fab.geometry.volumes", "derived"),
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'sponge_fab.geometry' has no attribute {name!r}")
