"""Mesh room: mid-surface geometry of the cavity wall with named regions, and its surface mesh.

The names below are loaded on first use: the element sizes (:mod:`~sponge_fab.mesh.sizes`) and
the size bound (:mod:`~sponge_fab.mesh.budget`) are read before any command imports NGSolve.
"""

from sponge_fab._lazy import lazy_getattr

TYPE_CHECKING = False
if TYPE_CHECKING:
    from sponge_fab.mesh.meshing import FIDELITIES, ShellMesh, fidelity_table, maxh_for, mesh_surface
    from sponge_fab.mesh.surfaces import REGION_PATTERNS, MidSurface, cavity_surface, cell_name, tube_surface

_LAZY = {
    "FIDELITIES": "sponge_fab.choices",
    "ShellMesh": "sponge_fab.mesh.meshing",
    "fidelity_table": "sponge_fab.mesh.sizes",
    "maxh_for": "sponge_fab.mesh.meshing",
    "mesh_surface": "sponge_fab.mesh.meshing",
    "REGION_PATTERNS": "sponge_fab.mesh.surfaces",
    "MidSurface": "sponge_fab.mesh.surfaces",
    "cavity_surface": "sponge_fab.mesh.surfaces",
    "cell_name": "sponge_fab.mesh.surfaces",
    "tube_surface": "sponge_fab.mesh.surfaces",
}
__getattr__ = lazy_getattr(__name__, _LAZY)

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
