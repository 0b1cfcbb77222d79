"""Pictures for the report: lattice map of cells, body cut-away and exploded mold views.

Every function writes one PNG and returns its path; meshes come in as ``trimesh.Trimesh``.
3-D views are rendered with a depth buffer (:mod:`sponge_fab.geometry.render`) and labelled with
matplotlib; each figure is drawn at the width it is shown in the report (``FIGURE_WIDTH_IN``), so
its text is read at the point size it was set in.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import trimesh  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from sponge_fab.design import Design  # noqa: E402
from sponge_fab.geometry.render import Shape, crop, render  # noqa: E402

DPI = 150  # PNG pixels per inch; the report shows a figure at its width in inches x 96 CSS px
MIN_LABEL_PT = 7.5  # the smallest label in a figure: 10 CSS px at the size the report shows it
FIGURE_WIDTH_IN = 7.0
PALETTE = ("#4c78a8", "#f58518", "#54a24b", "#b279a2", "#e45756", "#72b7b2", "#9d755d", "#bab0ac")


def _rgb(hex_colour: str) -> tuple[float, float, float]:
    r, g, b = matplotlib.colors.to_rgb(hex_colour)
    return float(r), float(g), float(b)


def lattice_map(
    design: Design,
    values_kpa: dict[tuple[int, int], float],
    lobes: dict[tuple[int, int], int],
    path: Path,
    title: str,
) -> Path:
    """Top view of the lattice, each pore coloured by its pcr (kPa) and labelled with n and h."""
    w, hgt = design.cols * design.d, design.rows * design.d
    span_w, span_h = w + 2 * design.a + 4, hgt + 2 * design.a + 4
    width = FIGURE_WIDTH_IN
    fig, ax = plt.subplots(figsize=(width, min(0.78 * width * span_h / span_w + 1.0, 9.0)), dpi=DPI)
    vals = np.array(list(values_kpa.values()))
    lo, hi = vals.min(), vals.max()
    norm = plt.Normalize(lo * 0.95, hi * 1.05 if hi > lo else lo * 1.05 + 1e-9)
    cmap = plt.get_cmap("viridis")
    ax.add_patch(
        Rectangle((-design.a, -design.a), w + 2 * design.a, hgt + 2 * design.a, fc="#dddddd", ec="k")
    )
    ax.add_patch(Rectangle((0, 0), w, hgt, fc="#f4f4f4", ec="none"))
    # labels fit inside the thinnest-walled pore: its inner diameter in points over the longest line
    pt_per_mm = 0.8 * width * 72 / span_w
    inner_pt = 2 * (design.R - max(max(r) for r in design.h) / 2) * pt_per_mm
    # At least MIN_LABEL_PT (10 CSS px as shown): where the full label (cell, pcr, n and h) does
    # not fit the pore at that size, a short one (pcr and n; the cell and h are in the tables)
    lines = [f"n={lobes[(c.row, c.col)]}  h={c.h:g}" for c in design.cells] + ["0.00 kPa"]
    fit = 0.7 * inner_pt / (0.6 * max(map(len, lines)))
    short = fit < MIN_LABEL_PT
    if short:
        fit = 0.7 * inner_pt / (0.6 * len("0.00 kPa"))
    fontsize = float(np.clip(fit, MIN_LABEL_PT, 10.0))
    for cell in design.cells:
        key = (cell.row, cell.col)
        ax.add_patch(
            Circle((cell.x, cell.y), design.R + cell.h / 2, fc=cmap(norm(values_kpa[key])), ec="k", lw=0.8)
        )
        ax.add_patch(Circle((cell.x, cell.y), design.R - cell.h / 2, fc="white", ec="k", lw=0.5))
        ax.text(
            cell.x,
            cell.y,
            f"{values_kpa[key]:.2f} kPa\nn={lobes[key]}"
            if short
            else f"({cell.row},{cell.col})\n{values_kpa[key]:.2f} kPa\nn={lobes[key]}  h={cell.h:g}",
            ha="center",
            va="center",
            fontsize=fontsize,
        )
    ax.set_xlim(-design.a - 2, w + design.a + 2)
    ax.set_ylim(-design.a - 2, hgt + design.a + 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title, fontsize=10)
    fig.colorbar(
        plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="$p_{cr}$ (kPa)", shrink=0.85, pad=0.02
    )
    fig.savefig(path, bbox_inches="tight", dpi=DPI)
    plt.close(fig)
    return path


@dataclass(frozen=True)
class Label:
    """A label for a 3-D picture: ``text`` pointing at model point ``anchor`` (mm)."""

    text: str
    anchor: np.ndarray
    colour: str = "#222222"


def picture_3d(
    shapes: Sequence[Shape],
    path: Path,
    title: str,
    elev: float,
    azim: float,
    labels: Sequence[Label] = (),
    width_in: float = FIGURE_WIDTH_IN,
    note: str = "",
) -> Path:
    """A depth-buffered picture of ``shapes`` with ``labels`` in a column on the right, each joined
    to its part by a leader line (labels sorted top to bottom so the lines do not cross)."""
    px_w = int(width_in * DPI * (0.7 if labels else 1.0))
    image, project = render(shapes, elev, azim, size=(px_w, int(px_w * 0.8)))
    image, (c0, r0) = crop(image)
    h_px, w_px = image.shape[:2]
    pts = project(np.array([lb.anchor for lb in labels])) - np.array([c0, r0]) if labels else np.zeros((0, 2))
    left = [k for k in range(len(labels)) if pts[k, 0] < 0.3 * w_px] if labels else []
    right = [k for k in range(len(labels)) if k not in left]
    col_w = 0.16 * width_in
    img_w = width_in - col_w * ((1 if left else 0) + (1 if right else 0))
    x0 = col_w / width_in if left else 0.0
    fig_h = img_w * h_px / w_px + 0.45 + (0.25 if note else 0.0)
    fig = plt.figure(figsize=(width_in, fig_h), dpi=DPI)
    top = 1 - 0.40 / fig_h
    bottom = (0.25 / fig_h) if note else 0.0
    ax = fig.add_axes((x0, bottom, img_w / width_in, top - bottom))
    ax.imshow(image, interpolation="lanczos")
    ax.set_axis_off()
    fig.suptitle(title, fontsize=10, y=1 - 0.08 / fig_h, va="top")
    if note:
        fig.text(0.01, 0.08 / fig_h, note, fontsize=8, color="#555555", va="bottom")
    for side, ks in ((1.02, right), (-0.02, left)):
        order = sorted(ks, key=lambda k: pts[k, 1])
        ys = np.linspace(0.0, 1.0, len(order) + 2)[1:-1]
        for slot, k in enumerate(order):
            lb = labels[k]
            xy = (pts[k, 0] / w_px, 1 - pts[k, 1] / h_px)
            ax.annotate(
                lb.text,
                xy=xy,
                xycoords="axes fraction",
                xytext=(side, 1 - ys[slot]),
                textcoords="axes fraction",
                fontsize=9,
                va="center",
                ha="left" if side > 0 else "right",
                color=lb.colour,
                annotation_clip=False,
                arrowprops={"arrowstyle": "-", "color": "#444444", "lw": 0.8, "shrinkA": 2, "shrinkB": 0},
            )
            ax.plot([xy[0]], [xy[1]], "o", ms=3, color="#222222", transform=ax.transAxes)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def body_cutaway(body, path: Path, title: str) -> Path:
    """``body`` (a manifold3d solid) cut by the vertical plane y = mid-depth, showing the cavity;
    the far half is drawn whole, the near half is removed."""
    from sponge_fab.geometry.mesh import to_trimesh

    lo_y, hi_y = body.bounding_box()[1], body.bounding_box()[4]
    cut = to_trimesh(body.trim_by_plane((0.0, 1.0, 0.0), 0.5 * (lo_y + hi_y)))
    return picture_3d([Shape(cut, _rgb("#e08a3c"))], path, title, elev=22, azim=-60)


def exploded_layout(
    parts: Sequence[tuple[str, str, tuple[float, float, float], trimesh.Trimesh]], gap: float = 15.0
) -> list[tuple[str, trimesh.Trimesh]]:
    """Mold parts (name, pour, pull direction, mesh in cast pose) moved apart for an exploded
    view. In each pour the largest part stays; every other part slides along its own pull
    direction until its box clears the largest part's box by ``gap`` mm. Each pour's set is then
    placed beside the previous one along +y. Returns (name, moved mesh) in the input order."""
    moved: dict[int, tuple[str, trimesh.Trimesh]] = {}
    y_next = None
    for pour in dict.fromkeys(p[1] for p in parts):
        idx = [k for k, p in enumerate(parts) if p[1] == pour]
        ref = max(idx, key=lambda k: parts[k][3].volume)
        r_lo, r_hi = parts[ref][3].bounds
        group = {}
        for k in idx:
            name, _, pull, mesh = parts[k]
            m = mesh.copy()
            if k != ref:
                u = np.asarray(pull, dtype=float) / np.linalg.norm(pull)
                lo, hi = m.bounds
                # distance along u that puts the part's box gap mm past the reference's box
                axis = int(np.argmax(np.abs(u)))
                need = (r_hi[axis] - lo[axis]) if u[axis] > 0 else (hi[axis] - r_lo[axis])
                # sideways pulls go further: the parts lifted above would hide them in the view
                extra = gap if axis == 2 else 3 * gap
                m.apply_translation(u * (max(need, 0.0) + extra) / abs(u[axis]))
            group[k] = m
        lo_y = min(m.bounds[0][1] for m in group.values())
        shift = 0.0 if y_next is None else y_next - lo_y
        for k, m in group.items():
            m.apply_translation([0.0, shift, 0.0])
            moved[k] = (parts[k][0], m)
        y_next = max(m.bounds[1][1] for m in group.values()) + 2 * gap
    return [moved[k] for k in range(len(parts))]


def exploded(
    parts: Sequence[tuple[str, str, tuple[float, float, float], trimesh.Trimesh]], path: Path, title: str
) -> Path:
    """The exploded mold view (see :func:`exploded_layout`), every part named beside it."""
    laid = exploded_layout(parts)
    shapes = [Shape(m, _rgb(PALETTE[k % len(PALETTE)]), opacity=1.0) for k, (_, m) in enumerate(laid)]
    labels = [Label(name, label_anchor(m), PALETTE[k % len(PALETTE)]) for k, (name, m) in enumerate(laid)]
    return picture_3d(
        shapes,
        path,
        title,
        elev=24,
        azim=-58,
        labels=labels,
        note="each part moved along its pull direction; pours side by side",
    )


def label_anchor(mesh: trimesh.Trimesh) -> np.ndarray:
    """A point on the part's surface near the top of the side facing the viewer (-y, +z)."""
    v = mesh.vertices
    score = v[:, 2] - 0.5 * v[:, 1] + 0.2 * v[:, 0]
    best = v[np.argsort(score)[-max(len(v) // 50, 1) :]]
    return best.mean(axis=0)
