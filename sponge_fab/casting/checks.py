"""Checks on a mold set: each returns records with status ``pass``, ``warn`` or ``fail``.

* every part is a volume (watertight, consistently wound, positive volume);
* no two parts, and no part and the elastomer, overlap in cast pose by more than
  ``INTERFERENCE_TOL_MM3``; mating parts can shift by 90 % of the clearance without touching, and
  the keys stop the core once it shifts by more than twice the clearance;
* the space the parts enclose in the body's region equals that region of the body within
  ``ENCLOSED_REL_TOL`` (measured against the closed-form volume);
* every part can be withdrawn along its pull direction: rays cast backwards from points just
  inside the elastomer and the parts still in place never hit it (no undercut);
* the design's thinnest wall is one the process casts reliably (a warning otherwise).

The bed-size rule is not a check but a refusal (:func:`place_on_bed` raises DesignError).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import manifold3d as mf
import numpy as np
import trimesh

from sponge_fab.casting import features as ft
from sponge_fab.casting.model import MoldPart, MoldSet
from sponge_fab.design import Design
from sponge_fab.errors import DesignError, StageError
from sponge_fab.export.checks import check_mesh
from sponge_fab.geometry.layout import array_size, body_bounds
from sponge_fab.geometry.mesh import to_trimesh
from sponge_fab.profiles import ProcessProfile

INTERFERENCE_TOL_MM3 = 0.01
ENCLOSED_REL_TOL = 0.01
RAY_INSET_MM = 0.02
PENETRATION_MM = 0.1  # well below any printable feature (min_feature_mm >= 0.4)
SURFACE_SAMPLES = 4000


@dataclass(frozen=True)
class Check:
    """One check's outcome: name, what it was applied to, status, measured value, limit, note."""

    name: str
    subject: str
    status: str
    value: float
    limit: float
    detail: str = ""

    def as_dict(self) -> dict:
        """JSON-ready record."""
        return asdict(self)


def _status(ok: bool) -> str:
    return "pass" if ok else "fail"


def volumes(molds: MoldSet) -> list[Check]:
    """Every part is a closed, consistently wound solid of positive volume, without pinches."""
    out = []
    for part in molds.parts:
        # merged by position, as a slicer or an STL reader sees it: a face pinched to a line
        # shows up as an edge of four triangles
        mesh = to_trimesh(part.solid)
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
        try:
            vc = check_mesh(mesh, part.solid.volume(), part.name)
            out.append(
                Check(
                    "is_volume",
                    part.name,
                    "pass",
                    vc.volume_mm3,
                    0.0,
                    f"{vc.shells} shell(s), {len(mesh.faces)} triangles",
                )
            )
        except StageError as exc:
            out.append(Check("is_volume", part.name, "fail", float(mesh.volume), 0.0, str(exc)))
    return out


def stages(molds: MoldSet) -> list[tuple[str, list[MoldPart], list[tuple[str, mf.Manifold]]]]:
    """For each pour: the mold parts that hold it and the elastomer in the mold at that time."""
    out = []
    for pour in molds.pours:
        casts = [
            (p.name, p.cast)
            for p in molds.pours
            if (p.name == pour.name or p.name in pour.present) and p.cast is not None
        ]
        out.append((pour.name, molds.parts_of(pour.mold_of), casts))
    return out


def interference(molds: MoldSet, tol: float = INTERFERENCE_TOL_MM3) -> list[Check]:
    """Overlap volume (mm^3) of every pair of parts, and of every part with the elastomer, in
    cast pose; each must stay below ``tol``."""
    out = []
    for pour, parts, casts in stages(molds):
        for i, a in enumerate(parts):
            for b in parts[i + 1 :]:
                v = (a.solid ^ b.solid).volume()
                out.append(Check("interference", f"{pour}: {a.name} / {b.name}", _status(v < tol), v, tol))
            for name, cast in casts:
                v = (a.solid ^ cast).volume()
                out.append(Check("interference", f"{pour}: {a.name} / cast {name}", _status(v < tol), v, tol))
    return out


def _across(d1: np.ndarray, d2: np.ndarray) -> list[np.ndarray]:
    """Unit directions across both pull directions (the plane normal to a shared pull, or the
    one direction normal to two different pulls), both senses."""
    n = np.cross(d1, d2)
    if np.linalg.norm(n) > 1e-9:
        n /= np.linalg.norm(n)
        return [n, -n]
    e = np.array((1.0, 0.0, 0.0)) if abs(d1[0]) < 0.9 else np.array((0.0, 1.0, 0.0))
    u = np.cross(d1, e)
    u /= np.linalg.norm(u)
    v = np.cross(d1, u)
    return [u, -u, v, -v]


def clearance(molds: MoldSet, tol: float = INTERFERENCE_TOL_MM3) -> list[Check]:
    """Mating parts keep their clearance: shifting one part of each pair by 90 % of
    ``clearance_mm`` across both pull directions creates no overlap (faces that stop a part along
    its pull, like the inlet pin's head, are contacts, not fits). And the keys register: the tray
    core shifted by twice the clearance + 0.3 mm in x or y collides with the lid."""
    c = molds.profile.clearance_mm
    out = []
    for pour, parts, _ in stages(molds):
        if molds.pour(pour).mold:
            continue  # the same mold parts as another pour
        for i, a in enumerate(parts):
            for b in parts[i + 1 :]:
                worst = max(
                    (a.solid ^ b.solid.translate(tuple(0.9 * c * w))).volume()
                    for w in _across(np.array(a.pull), np.array(b.pull))
                )
                out.append(
                    Check(
                        "clearance",
                        f"{pour}: {a.name} / {b.name}",
                        _status(worst < tol),
                        worst,
                        tol,
                        f"{b.name} shifted {0.9 * c:.3f} mm across both pull directions",
                    )
                )
    for into in molds.pours:  # a cured piece set into another mold (the tray onto mold B's pins)
        for name in into.present:
            earlier = molds.pour(name)
            if earlier.mold_of == into.mold_of or earlier.cast is None:
                continue
            for part in molds.parts_of(into.mold_of):
                worst = max(
                    (earlier.cast ^ part.solid.translate(tuple(0.9 * c * w))).volume()
                    for w in _across(np.array(part.pull), np.array(part.pull))
                )
                out.append(
                    Check(
                        "clearance",
                        f"{into.name}: {part.name} / cast {name}",
                        _status(worst < tol),
                        worst,
                        tol,
                        f"{part.name} shifted {0.9 * c:.3f} mm across its pull",
                    )
                )
    names = {p.name: p for p in molds.parts}
    if "tray_lid" in names and "tray_core" in names:
        lid, core = names["tray_lid"], names["tray_core"]
        shift = 2 * c + 0.3
        least = min(
            (lid.solid ^ core.solid.translate((dx, dy, 0.0))).volume()
            for dx, dy in ((shift, 0), (-shift, 0), (0, shift), (0, -shift))
        )
        out.append(
            Check(
                "registration",
                "tray: tray_lid / tray_core",
                _status(least > tol),
                least,
                tol,
                f"overlap when the core is shifted {shift:.2f} mm (keys and pins engage)",
            )
        )
    return out


def enclosed(design: Design, molds: MoldSet) -> list[Check]:
    """The space the parts of each pour enclose inside that pour's region of the body, against
    the closed-form volume of that region (relative difference)."""
    out = []
    for pour, _parts, _casts in stages(molds):
        p = molds.pour(pour)
        if p.cast is None:
            continue
        space = enclosed_space(design, molds, pour)
        rel = space.volume() / p.nominal_volume_mm3 - 1.0
        ok = abs(rel) <= ENCLOSED_REL_TOL
        out.append(
            Check(
                "enclosed_volume",
                pour,
                _status(ok),
                rel,
                ENCLOSED_REL_TOL,
                f"{space.volume():.1f} mm^3 enclosed, {p.nominal_volume_mm3:.1f} mm^3 in the body",
            )
        )
    return out


def region_box(design: Design, pour: str) -> mf.Manifold:
    """The box of the body's region a pour forms (tray: up to t + L with the boss; top plate)."""
    (x0, y0, _), (x1, y1, _) = body_bounds(design)
    z_open = design.t + design.L
    if pour == "tray":
        return ft.box((x0, y0, 0.0), (x1, y1, z_open))
    wx, wy = array_size(design)
    a = design.a
    return ft.box((-a, -a, z_open), (wx + a, wy + a, z_open + design.t))


def enclosed_space(design: Design, molds: MoldSet, pour: str) -> mf.Manifold:
    """What the assembled mold of ``pour`` leaves empty inside the pour's region of the body,
    less the pour's spout and vent channels (they are the pour's sprue, counted apart)."""
    p = molds.pour(pour)
    assembly = ft.union([part.solid for part in molds.parts_of(p.mold_of)])
    lo, hi = np.array(assembly.bounding_box()[:3]), np.array(assembly.bounding_box()[3:])
    mold_box = ft.box(tuple(lo - 1.0), tuple(hi + 1.0))
    space = (mold_box - assembly) ^ region_box(design, pour)
    return space if p.sprues is None else space - p.sprues


def _sample_inside(solid: mf.Manifold, n: int, seed: int = 0) -> np.ndarray:
    """Points just inside a solid's surface: every vertex and ``n`` random surface points, moved
    ``RAY_INSET_MM`` inwards."""
    mesh = to_trimesh(solid)
    pts, faces = trimesh.sample.sample_surface(mesh, n, seed=seed)
    normals = np.vstack([mesh.vertex_normals, mesh.face_normals[faces]])
    return np.vstack([mesh.vertices, pts]) - RAY_INSET_MM * normals


def _inside_length(hits: list, start: np.ndarray, direction: np.ndarray) -> float:
    """Length (mm) of a ray from ``start`` that runs inside the solid, from its hits sorted along
    the ray (entry: the face normal opposes the ray; exit: it follows it); a ray that starts
    inside counts from its start. Lengths come from the hit positions (manifold3d's ``distance``
    is a fraction of the segment)."""
    total, entered = 0.0, None
    for k, h in enumerate(hits):
        at = float(np.dot(np.asarray(h.position) - start, direction))
        if float(np.dot(h.normal, direction)) < 0:
            entered = at if entered is None else entered
        else:
            total += at - (entered if entered is not None else (0.0 if k == 0 else at))
            entered = None
    return total


def undercut_points(
    part: mf.Manifold, pull: np.ndarray, obstacles: mf.Manifold, reach: float, n: int = SURFACE_SAMPLES
) -> int:
    """How many sample points of ``obstacles`` the part would sweep through when moved along
    ``pull`` by up to ``reach`` mm: each point is cast back along -pull against the part, and
    counts if the ray runs inside the part for more than ``PENETRATION_MM`` (a ray that only
    grazes a shared edge, where a sample point sits on the contact, runs inside for microns)."""
    if obstacles.is_empty():
        return 0
    direction = -np.asarray(pull, dtype=float)
    # four rays around each one that counts must count too: a sample point that lies (to microns)
    # on a face the part shares with the cast casts a ray along that face, "inside" the part for
    # its whole length (1 of 1,000 random designs failed so: a point at a pore's rim, the ray up
    # the pin's face), while around a real undercut every ray runs through the part
    u = np.cross(direction, [1.0, 0.0, 0.0] if abs(direction[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(direction, u)
    around = [2 * RAY_INSET_MM * w for w in (u, -u, v, -v)]

    def runs_inside(p: np.ndarray) -> bool:
        found = sorted(part.ray_cast(tuple(p), tuple(p + reach * direction)), key=lambda h: h.distance)
        return bool(found) and _inside_length(found, p, direction) > PENETRATION_MM

    hits = 0
    for p in _sample_inside(obstacles, n):
        if runs_inside(p) and all(runs_inside(p + w) for w in around):
            hits += 1
    return hits


def withdrawal(molds: MoldSet) -> list[Check]:
    """Each part leaves along its pull direction without meeting the elastomer or a part that
    comes off after it (demolding order)."""
    out = []
    for pour, parts, casts in stages(molds):
        if molds.pour(pour).mold:
            continue  # the same mold parts as another pour, checked there
        for k, part in enumerate(parts):
            later = [p.solid for p in parts[k + 1 :]] + [c for _, c in casts]
            obstacles = ft.union(later)
            box = np.array(part.solid.bounding_box())
            reach = float(np.linalg.norm(box[3:] - box[:3])) * 2
            pull = np.array(part.pull, dtype=float)
            hits = undercut_points(part.solid, pull, obstacles, reach)
            out.append(
                Check(
                    "withdrawal",
                    f"{pour}: {part.name} along {_fmt_dir(pull)}",
                    _status(hits == 0),
                    float(hits),
                    0.0,
                    "sample points the part would hit on its way out",
                )
            )
    return out


def _fmt_dir(d: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:+.0f}" if abs(v - round(v)) < 1e-9 else f"{v:+.2f}" for v in d) + ")"


def cast_wall(design: Design, molds: MoldSet) -> list[Check]:
    """The cylinder walls, the side wall (at its top, where the core's draft thins it) and the
    plates against the process's ``min_cast_wall_mm`` (:meth:`ProcessProfile.thin_walls`, the one
    thin-wall rule); a thin wall is a warning naming it."""
    prof = molds.profile
    side_top = design.a - design.L / 2 * math.tan(math.radians(prof.draft_deg))
    walls = {f"h of cell ({c.row},{c.col})": c.h for c in design.cells}
    walls.update({"side wall a at its top (less the core's draft)": side_top, "plate t": design.t})
    thin = prof.thin_walls(walls)
    detail = "thinnest elastomer wall (h; a less the core's draft; t) against what the process casts reliably"
    if thin:
        names = list(thin)
        more = " ..." if len(names) > 6 else ""
        detail = (
            f"{len(thin)} walls thinner than the {prof.name} process's minimum of "
            f"{prof.min_cast_wall_mm:g} mm: " + ", ".join(names[:6]) + more
        )
    return [
        Check(
            "min_cast_wall",
            design.name,
            "warn" if thin else "pass",
            min(walls.values()),
            prof.min_cast_wall_mm,
            detail,
        )
    ]


def place_on_bed(part: MoldPart, profile: ProcessProfile) -> MoldPart:
    """The part with a print pose that fits the profile's bed (turned 90 degrees about z if that
    is what makes it fit). Raises :class:`DesignError` naming the part and the bed."""
    bx, by, bz = (float(v) for v in profile.bed_mm)
    x, y, z = part.print_size_mm()
    if x <= bx and y <= by and z <= bz:
        return part
    if y <= bx and x <= by and z <= bz:
        turn = np.array([[0.0, -1.0, 0.0, y], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])
        return replace(part, print_transform=turn @ part.print_transform)
    raise DesignError(
        f"mold part {part.name}: {x:.1f} x {y:.1f} x {z:.1f} mm does not fit the bed of process "
        f"{profile.name!r} ({bx:g} x {by:g} x {bz:g} mm); choose a smaller design or another process"
    )


def run_all(design: Design, molds: MoldSet) -> list[Check]:
    """Every check above, in a fixed order."""
    return [
        *volumes(molds),
        *interference(molds),
        *clearance(molds),
        *enclosed(design, molds),
        *withdrawal(molds),
        *cast_wall(design, molds),
    ]


def require_passed(design: Design, checks: list[Check]) -> None:
    """Raise :class:`StageError` naming the first failed check (nothing may be written then)."""
    failed = [c for c in checks if c.status == "fail"]
    if failed:
        c = failed[0]
        raise StageError(
            f"{design.name}: mold check {c.name} failed for {c.subject}: "
            f"{c.value:.4g} (limit {c.limit:g}) {c.detail}".strip()
        )


def summary(checks: list[Check]) -> str:
    """``'41 pass, 0 warn, 0 fail'``."""
    counts = {s: sum(c.status == s for c in checks) for s in ("pass", "warn", "fail")}
    return ", ".join(f"{n} {s}" for s, n in counts.items())
