"""Geometry stage: the SPoNGe body as pure functions of the design, and its closed-form volumes.

* :mod:`~sponge_fab.geometry.volumes`: closed-form body and cavity volumes, derived figures;
* :mod:`~sponge_fab.geometry.mesh`: the body (and cavity) as a manifold3d mesh, for STL/3MF;
* :mod:`~sponge_fab.geometry.cad`: the body as an exact CadQuery solid, for STEP;
* :mod:`~sponge_fab.geometry.faces`: names for the exact body's faces;
* :mod:`~sponge_fab.geometry.layout`, :mod:`~sponge_fab.geometry.inlet`: where things sit.
"""

from sponge_fab.geometry.cad import body_solid
from sponge_fab.geometry.cad import cavity as cavity_solid
from sponge_fab.geometry.faces import face_names
from sponge_fab.geometry.layout import CHORD_TOL_MM, body_bounds, inlet_frame, pores, segments
from sponge_fab.geometry.mesh import body_manifold, body_mesh, cavity_mesh, to_trimesh
from sponge_fab.geometry.mesh import cavity as cavity_manifold
from sponge_fab.geometry.volumes import body_volume_mm3, cavity_volume_mm3, derived

__all__ = [
    "CHORD_TOL_MM",
    "body_bounds",
    "body_manifold",
    "body_mesh",
    "body_solid",
    "body_volume_mm3",
    "cavity_manifold",
    "cavity_mesh",
    "cavity_solid",
    "cavity_volume_mm3",
    "derived",
    "face_names",
    "inlet_frame",
    "pores",
    "segments",
    "to_trimesh",
]
