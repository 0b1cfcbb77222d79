"""Mesh room: mid-surface geometry of the cavity wall with named regions, and its surface mesh."""

from sponge_fab.mesh.meshing import FIDELITIES, ShellMesh, fidelity_table, maxh_for, mesh_surface
from sponge_fab.mesh.surfaces import REGION_PATTERNS, MidSurface, cavity_surface, cell_name, tube_surface

__all__ = [
    "FIDELITIES",
    "REGION_PATTERNS",
    "MidSurface",
    "ShellMesh",
    "cavity_surface",
    "cell_name",
    "fidelity_table",
    "maxh_for",
    "mesh_surface",
    "tube_surface",
]
