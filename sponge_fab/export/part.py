"""What the exporters take: a named part (mesh + optional exact solid) and its metadata."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import cadquery as cq
import trimesh

from sponge_fab.export.checks import VOLUME_REL_TOL

CellKey = tuple[int, int]
CellData = Mapping[CellKey, Mapping[str, Any]]


@dataclass(frozen=True)
class Part:
    """One exported part.

    ``name`` is the file stem (``gripper4x2_body``), ``role`` what it is (``body``, ``mold_top``,
    ...), ``mesh`` its triangles (mm) for STL/3MF, ``solid`` its exact B-rep (mm) for STEP (None:
    no STEP), ``expected_volume_mm3`` the closed-form volume both must match within ``rel_tol``,
    ``shells`` the number of connected pieces the mesh must have (None: not checked),
    ``face_names`` optional names for the solid's faces (written into STEP), ``label`` the name
    other tools show for the object (the 3MF object, the slicer's object list: ``tray_core``,
    ``body``), ``print_settings`` the slicer settings a printed part needs (PrusaSlicer keys,
    written into the 3MF's ``Metadata/Slic3r_PE.config``; empty: none written).
    """

    name: str
    role: str
    mesh: trimesh.Trimesh
    expected_volume_mm3: float
    solid: cq.Shape | None = None
    face_names: Mapping[str, list[cq.Face]] = field(default_factory=dict)
    shells: int | None = None
    rel_tol: float = VOLUME_REL_TOL
    label: str = ""
    print_settings: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Metadata:
    """What every file of a design carries: the design name, a description, and per-cell data
    ``{(row, col): {"h_mm": 1.5, "pcr_kpa": ..., "n": ...}}`` (later stages add their
    predictions with :meth:`with_cell_data`)."""

    design_name: str
    description: str = ""
    cell_data: Mapping[CellKey, Mapping[str, Any]] = field(default_factory=dict)

    def with_cell_data(self, extra: CellData) -> Metadata:
        """A copy with ``extra`` merged into the per-cell data (extra wins on equal keys)."""
        merged = {k: dict(v) for k, v in self.cell_data.items()}
        for key, values in extra.items():
            merged.setdefault(key, {}).update(values)
        return Metadata(self.design_name, self.description, merged)

    def cells(self) -> list[dict[str, Any]]:
        """The per-cell data as a list of records ``{"row", "col", ...}``, row by row."""
        return [{"row": r, "col": c, **dict(v)} for (r, c), v in sorted(self.cell_data.items())]

    def cell_json_lines(self) -> list[str]:
        """One compact JSON object per cell (sorted keys, the records of :meth:`cells`), for file
        headers: ``{"col":1,"h_mm":1.5,"pcr_kpa_analytical":0.93,"row":0}``."""
        return [json.dumps(c, sort_keys=True, separators=(",", ":")) for c in self.cells()]

    def cells_json(self) -> str:
        """The per-cell data as compact JSON (sorted keys, so the files are reproducible)."""
        return json.dumps(self.cells(), sort_keys=True, separators=(",", ":"))


def predictions_cell_data(predictions: Iterable[Any], source: str) -> dict[CellKey, dict[str, Any]]:
    """Per-cell data from predictions that have ``row``, ``col``, ``pcr_kpa`` and
    ``buckling.n`` (e.g. :func:`sponge_fab.analytical.predict`), keyed ``pcr_kpa_<source>`` and
    ``n_<source>`` so that predictions from different models can sit side by side."""
    return {
        (p.row, p.col): {f"pcr_kpa_{source}": round(float(p.pcr_kpa), 6), f"n_{source}": int(p.buckling.n)}
        for p in predictions
    }
