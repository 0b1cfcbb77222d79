"""Every mesh or solid that leaves the tool is a volume of the expected size, or an error."""

from __future__ import annotations

from dataclasses import dataclass

import cadquery as cq
import trimesh

from sponge_fab.errors import StageError

# Largest relative difference allowed between a tessellated volume and its closed form.
VOLUME_REL_TOL = 0.005


@dataclass(frozen=True)
class VolumeCheck:
    """What a check measured: volume (mm^3), its relative error, and the number of shells."""

    volume_mm3: float
    rel_error: float
    shells: int


def check_mesh(
    mesh: trimesh.Trimesh,
    expected_volume_mm3: float,
    what: str,
    rel_tol: float = VOLUME_REL_TOL,
    shells: int | None = None,
) -> VolumeCheck:
    """Check that ``mesh`` is a volume (watertight, consistently wound, positive volume) within
    ``rel_tol`` of ``expected_volume_mm3``, with ``shells`` connected pieces if given.

    Raises :class:`StageError` naming ``what`` and the failed rule.
    """
    if len(mesh.faces) == 0:
        raise StageError(f"{what}: the mesh has no triangles")
    if not mesh.is_watertight:
        raise StageError(f"{what}: the mesh is not watertight (open edges)")
    if not mesh.is_winding_consistent:
        raise StageError(f"{what}: the mesh's triangles are not consistently wound")
    volume = float(mesh.volume)
    if volume <= 0:
        raise StageError(f"{what}: the mesh volume is {volume:g} mm^3 (inside out?); must be > 0")
    n_shells = int(mesh.body_count)
    if shells is not None and n_shells != shells:
        raise StageError(f"{what}: the mesh has {n_shells} separate pieces, expected {shells}")
    return VolumeCheck(volume, _compare(volume, expected_volume_mm3, what, rel_tol), n_shells)


def check_solid(
    solid: cq.Shape,
    expected_volume_mm3: float,
    what: str,
    rel_tol: float = VOLUME_REL_TOL,
    brep_check: bool = True,
) -> VolumeCheck:
    """Check that ``solid`` is one B-rep solid within ``rel_tol`` of the expected volume, and
    (``brep_check``) that OCC's BRepCheck finds it valid.

    Raises :class:`StageError` naming ``what`` and the failed rule.
    """
    solids = solid.Solids()
    if len(solids) != 1:
        raise StageError(f"{what}: the shape holds {len(solids)} solids, expected exactly one")
    if brep_check and not solids[0].isValid():
        raise StageError(f"{what}: the CAD kernel reports the solid as invalid")
    volume = float(solids[0].Volume())
    if volume <= 0:
        raise StageError(f"{what}: the solid's volume is {volume:g} mm^3; must be > 0")
    return VolumeCheck(volume, _compare(volume, expected_volume_mm3, what, rel_tol), 1)


def _compare(volume: float, expected: float, what: str, rel_tol: float) -> float:
    rel = volume / expected - 1.0
    if abs(rel) > rel_tol:
        raise StageError(
            f"{what}: volume {volume:.6g} mm^3 differs from the expected {expected:.6g} mm^3 by "
            f"{100 * rel:+.3f} %; allowed ±{100 * rel_tol:g} %"
        )
    return rel
