"""``OUT/manifest.json``: what was written (parts, files, sha256), for which design, and the
derived figures. Later stages add their parts and per-cell predictions before it is written.

``files`` lists every file in the folder except the manifest itself (parts, ``casting.md``,
``report.html``, ``report_files/*``, ``fe/*``), as ``{"path": relative POSIX path, "sha256"}``
sorted by path: it is read from the folder when the manifest is written, so nothing can be missed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sponge_fab import __version__
from sponge_fab.design import Design
from sponge_fab.export.atomic import MANIFEST_NAME, SCHEMA, write_manifest
from sponge_fab.export.part import CellData, Metadata
from sponge_fab.export.writers import PartRecord
from sponge_fab.geometry.volumes import derived


@dataclass
class Manifest:
    """The manifest of one output folder. Build it with :meth:`for_design`, then
    :meth:`add_part` each written part, :meth:`add_cell_data` predictions, :meth:`add_derived`
    figures, and :meth:`write` it last."""

    design: Design
    metadata: Metadata
    derived: dict[str, float] = field(default_factory=dict)
    parts: list[PartRecord] = field(default_factory=list)
    sections: dict[str, Any] = field(default_factory=dict)  # stage sections, e.g. "casting"

    @classmethod
    def for_design(cls, design: Design, cell_data: CellData | None = None) -> Manifest:
        """An empty manifest for ``design``: per-cell wall thickness ``h_mm`` plus ``cell_data``,
        and the closed-form derived figures of :func:`sponge_fab.geometry.derived`."""
        base = {(c.row, c.col): {"h_mm": c.h} for c in design.cells}
        meta = Metadata(design.name, design.description, base).with_cell_data(cell_data or {})
        return cls(design, meta, dict(derived(design)))

    def add_part(self, record: PartRecord) -> None:
        """List a written part; its name must be new."""
        if any(p.name == record.name for p in self.parts):
            raise ValueError(f"part {record.name!r} is already in the manifest")
        self.parts.append(record)

    def add_cell_data(self, cell_data: CellData) -> None:
        """Merge per-cell figures ``{(row, col): {"pcr_kpa": ..., "n": ...}}`` (they also go into
        the files written after this call)."""
        self.metadata = self.metadata.with_cell_data(cell_data)

    def add_derived(self, figures: dict[str, float]) -> None:
        """Add derived figures (units in the key names, e.g. ``pcr_min_kpa``)."""
        self.derived.update(figures)

    def add_section(self, name: str, data: Any) -> None:
        """Add a top-level section written by a later stage (e.g. ``casting``); names are unique."""
        reserved = ("schema", "sponge_fab", "design", "parts", "derived", "cells", "files")
        if name in self.sections or name in reserved:
            raise ValueError(f"manifest section {name!r} already exists")
        self.sections[name] = data

    def as_dict(self) -> dict[str, Any]:
        """The manifest as plain JSON-ready data."""
        return {
            **self.sections,
            "schema": SCHEMA,
            "sponge_fab": __version__,
            "design": self.design.model_dump(mode="json"),
            "parts": [p.as_dict() for p in self.parts],
            "derived": dict(self.derived),
            "cells": self.metadata.cells(),
        }

    def write(self, out_dir: Path) -> Path:
        """Write ``out_dir/manifest.json`` (sorted keys, indented) and return its path. Write it
        last: its ``files`` list names every other file in ``out_dir`` with its SHA-256, which is
        how a later run recognises the folder as an earlier output it may replace."""
        return write_manifest(Path(out_dir), self.as_dict())


def read_manifest(out_dir: Path) -> dict[str, Any]:
    """The manifest of an output folder as plain data."""
    return json.loads((Path(out_dir) / MANIFEST_NAME).read_text())
