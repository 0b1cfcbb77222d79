"""Pictures for the report: lattice map of cells, body cut-away and exploded mold views.

Every function writes one PNG and returns its path; meshes come in as ``trimesh.Trimesh``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from sponge_fab.design import Design  # noqa: E402


def lattice_map(design: Design, values_kpa: dict[tuple[int, int], float],
                lobes: dict[tuple[int, int], int], path: Path, title: str) -> Path:
    """Top view of the lattice, each pore coloured by its pcr (kPa) and labelled with n and h."""
    fig, ax = plt.subplots(figsize=(1.4 + 1.3 * design.cols, 1.0 + 1.3 * design.rows), dpi=110)
    vals = np.array(list(values_kpa.values()))
    norm = plt.Normalize(vals.min() * 0.95, vals.max() * 1.05 if vals.max() > vals.min() else
                         vals.min() * 1.05 + 1e-9)
    cmap = plt.get_cmap("viridis")
    w, hgt = design.cols * design.d, design.rows * design.d
    ax.add_patch(Rectangle((-design.a, -design.a), w + 2 * design.a, hgt + 2 * design.a,
                           fc="#dddddd", ec="k"))
    ax.add_patch(Rectangle((0, 0), w, hgt, fc="#f4f4f4", ec="none"))
    for cell in design.cells:
        key = (cell.row, cell.col)
        ax.add_patch(Circle((cell.x, cell.y), design.R + cell.h / 2,
                            fc=cmap(norm(values_kpa[key])), ec="k", lw=0.8))
        ax.add_patch(Circle((cell.x, cell.y), design.R - cell.h / 2, fc="white", ec="k", lw=0.5))
        ax.text(cell.x, cell.y, f"({cell.row},{cell.col})\n{values_kpa[key]:.2f} kPa\n"
                f"n={lobes[key]}  h={cell.h:g}", ha="center", va="center", fontsize=6.5)
    ax.set_xlim(-design.a - 2, w + design.a + 2)
    ax.set_ylim(-design.a - 2, hgt + design.a + 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title, fontsize=9)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="p_cr (kPa)",
                 shrink=0.8)
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


LIGHT = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])


def _draw_mesh(ax, mesh, color, alpha=1.0) -> None:
    tris = mesh.vertices[mesh.faces]
    normals = mesh.face_normals
    shade = 0.45 + 0.55 * np.clip(normals @ LIGHT, 0, 1)
    base = np.array(matplotlib.colors.to_rgb(color))
    colors = np.clip(shade[:, None] * base[None, :], 0, 1)
    coll = Poly3DCollection(tris, facecolors=colors, edgecolors="none", alpha=alpha)
    ax.add_collection3d(coll)


def _frame(ax, meshes, zoom: float = 0.95) -> None:
    """Equal scale on all axes, the meshes' bounding box filling the view."""
    lo = np.min([m.bounds[0] for m in meshes], axis=0)
    hi = np.max([m.bounds[1] for m in meshes], axis=0)
    c, half = (lo + hi) / 2, (hi - lo) / 2
    ax.set_xlim(c[0] - half[0], c[0] + half[0])
    ax.set_ylim(c[1] - half[1], c[1] + half[1])
    ax.set_zlim(c[2] - half[2], c[2] + half[2])
    ax.set_box_aspect(tuple(np.maximum(hi - lo, 1e-6)), zoom=zoom)
    ax.set_axis_off()


def _save_3d(ax, fig, meshes, path: Path, title: str, elev: float, azim: float) -> Path:
    _frame(ax, meshes)
    ax.view_init(elev=elev, azim=azim)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def body_cutaway(body, path: Path, title: str) -> Path:
    """``body`` (a manifold3d solid) cut by the vertical plane y = mid-depth, showing the cavity."""
    from sponge_fab.geometry.mesh import to_trimesh

    lo_y, hi_y = body.bounding_box()[1], body.bounding_box()[4]
    cut = to_trimesh(body.trim_by_plane((0.0, 1.0, 0.0), 0.5 * (lo_y + hi_y)))
    fig = plt.figure(figsize=(6.5, 4.5), dpi=110)
    ax = fig.add_subplot(projection="3d")
    _draw_mesh(ax, cut, "#e08a3c")
    return _save_3d(ax, fig, [to_trimesh(body)], path, title, elev=22, azim=-60)


def exploded(parts: Sequence[tuple[str, Any]], path: Path, title: str, gap: float = 15.0) -> Path:
    """Mold parts (name, mesh in cast pose) pulled apart along z in their stacking order."""
    palette = ["#4c78a8", "#f58518", "#54a24b", "#b279a2", "#e45756", "#72b7b2"]
    fig = plt.figure(figsize=(6.5, 5.5), dpi=110)
    ax = fig.add_subplot(projection="3d")
    shown = []
    offset = 0.0
    for k, (name, mesh) in enumerate(sorted(parts, key=lambda p: p[1].bounds[0][2])):
        moved = mesh.copy()
        moved.apply_translation([0, 0, offset])
        offset += gap
        _draw_mesh(ax, moved, palette[k % len(palette)], alpha=0.95)
        ax.text(*(moved.bounds[1] + [2, 0, 0]), name, fontsize=7)
        shown.append(moved)
    return _save_3d(ax, fig, shown, path, title, elev=18, azim=-55)
