"""The one table of file formats: a writer and a read-back check per format, and ``write_part``.

Every file is checked twice: the part (mesh or solid) before it is written, and the file itself
after, read back with an independent reader (trimesh for STL/3MF, OCC for STEP) and compared
with the closed-form volume. A failed check raises :class:`StageError`; the caller's
:func:`~sponge_fab.export.atomic.atomic_output_dir` then discards the whole folder.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sponge_fab.errors import StageError
from sponge_fab.export.atomic import sha256_file
from sponge_fab.export.checks import check_mesh, check_solid
from sponge_fab.export.mesh_formats import read_mesh, write_3mf, write_stl
from sponge_fab.export.part import Metadata, Part
from sponge_fab.export.step import read_step, write_step


@dataclass(frozen=True)
class Format:
    """A file format: file suffix, writer, and a reader that returns the file's volume (mm^3)
    after checking it is a volume."""

    suffix: str
    write: Callable[[Part, Path, Metadata], None]
    read_volume: Callable[[Path, Part], float]
    needs_solid: bool = False


def _mesh_volume(path: Path, part: Part) -> float:
    what = f"{path.name} (read back)"
    return check_mesh(read_mesh(path), part.expected_volume_mm3, what, part.rel_tol, part.shells).volume_mm3


def _step_volume(path: Path, part: Part) -> float:
    # The solid passed BRepCheck before it was written; the file must give back the same solid:
    # one, with the same faces and volume. (BRepCheck again would cost more than linear time in
    # the cells: OCC checks every pair of a face's hole wires.)
    shape = read_step(path)
    what = f"{path.name} (read back)"
    check = check_solid(shape, part.expected_volume_mm3, what, part.rel_tol, brep_check=False)
    n_in, n_out = len(part.solid.Faces()) if part.solid is not None else 0, len(shape.Faces())
    if n_in != n_out:
        raise StageError(f"{what}: {n_out} faces, the written solid has {n_in}")
    if part.solid is not None and abs(check.volume_mm3 / part.solid.Volume() - 1) > 1e-6:
        raise StageError(
            f"{what}: volume {check.volume_mm3:.6g} mm^3 differs from the written "
            f"solid's {part.solid.Volume():.6g} mm^3"
        )
    return check.volume_mm3


FORMATS: dict[str, Format] = {
    "stl": Format(".stl", write_stl, _mesh_volume),
    "step": Format(".step", write_step, _step_volume, needs_solid=True),
    "3mf": Format(".3mf", write_3mf, _mesh_volume),
}
DEFAULT_FORMATS: tuple[str, ...] = ("stl", "step", "3mf")


@dataclass(frozen=True)
class PartRecord:
    """What was written for one part: files (relative to the output folder), their sha256, and
    the volumes (mm^3) measured on the part and on each file read back."""

    name: str
    role: str
    files: dict[str, str]
    sha256: dict[str, str]
    volume_mm3: dict[str, float]
    bbox_mm: tuple[tuple[float, float, float], tuple[float, float, float]]
    extra: dict[str, Any] = field(default_factory=dict)  # stage-specific keys (e.g. a mold's pour)

    def as_dict(self) -> dict:
        """The manifest entry of this part (``extra`` keys merged in)."""
        return {
            **self.extra,
            "name": self.name,
            "role": self.role,
            "files": dict(self.files),
            "sha256": dict(self.sha256),
            "volume_mm3": dict(self.volume_mm3),
            "bbox_mm": [list(self.bbox_mm[0]), list(self.bbox_mm[1])],
        }


def write_part(
    part: Part,
    out_dir: Path,
    meta: Metadata,
    formats: Sequence[str] = DEFAULT_FORMATS,
) -> PartRecord:
    """Check ``part``, write it in each of ``formats`` as ``out_dir/<part.name>.<suffix>`` (STEP
    only if the part has a solid), read every file back and check it; return the manifest record.
    Raises :class:`StageError`."""
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise StageError(f"formats {unknown}: unknown; choose from {', '.join(FORMATS)}")
    volumes = {"closed_form": part.expected_volume_mm3}
    expected, tol = part.expected_volume_mm3, part.rel_tol
    volumes["mesh"] = check_mesh(part.mesh, expected, part.name, tol, part.shells).volume_mm3
    if part.solid is not None:
        volumes["solid"] = check_solid(part.solid, expected, part.name, tol).volume_mm3
    files, hashes = {}, {}
    for key in formats:
        fmt = FORMATS[key]
        if fmt.needs_solid and part.solid is None:
            continue
        path = Path(out_dir) / f"{part.name}{fmt.suffix}"
        fmt.write(part, path, meta)
        volumes[key] = fmt.read_volume(path, part)
        files[key] = path.name
        hashes[key] = sha256_file(path)
    if not files:
        raise StageError(f"{part.name}: nothing was written (formats {list(formats)})")
    (x0, y0, z0), (x1, y1, z1) = part.mesh.bounds.tolist()
    return PartRecord(part.name, part.role, files, hashes, volumes, ((x0, y0, z0), (x1, y1, z1)))
