"""Files of the FE validation: mode shapes (VTU), a picture of mode 1 (PNG), the mesh-convergence
figure (PNG) and the result (JSON). Files are written to a temporary name and renamed, so a failed
run never leaves a half-written file nor destroys an earlier good one.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import ngsolve as ngs  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from sponge_fab.errors import StageError  # noqa: E402
from sponge_fab.solve.model import ModelRun  # noqa: E402
from sponge_fab.solve.result import FEResult  # noqa: E402


def to_meshio(run: ModelRun, n_modes: int | None = None) -> meshio.Mesh:
    """The surface mesh (linear triangles at the vertices) with region ids, thickness and the
    first ``n_modes`` mode shapes (max |u| = 1) as point data."""
    tris, region, thick = _triangles(run)
    point_data = {}
    for k in range(min(n_modes or len(run.solution.modes), len(run.solution.modes))):
        pcr = run.solution.pcr_mpa[k] * 1000.0
        point_data[f"mode_{k + 1}_{pcr:.4f}kPa"] = run.vertex_modes(k)
    return meshio.Mesh(run.points, [("triangle", tris)], point_data=point_data,
                       cell_data={"region": [region], "thickness_mm": [thick]})


def _triangles(run: ModelRun):
    mesh = run.shell.mesh
    names = mesh.GetBoundaries()
    thickness = run.shell.thickness_mm
    tris, region, thick = [], [], []
    for el in mesh.Elements(ngs.BND):
        tris.append([v.nr for v in el.vertices])
        region.append(el.index)
        thick.append(thickness[names[el.index]])
    return np.array(tris), np.array(region), np.array(thick)


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file normal permissions
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def plot_mode(run: ModelRun, result: FEResult, path: Path, k: int = 0) -> None:
    """Mode ``k``: deformed cylinders in 3D and mid-height sections seen from above, coloured by
    displacement magnitude."""
    tris, region, _ = _triangles(run)
    names = run.shell.mesh.GetBoundaries()
    disp = run.vertex_modes(k)
    span = run.shell.surface.z_top - run.shell.surface.z_bottom
    scale = 0.25 * _radius(run)  # largest displacement drawn as a quarter of the radius
    pts = run.points + scale * disp
    mag = np.linalg.norm(disp, axis=1)
    cyl = np.array([names[r].startswith("cyl_") for r in region])
    fig = plt.figure(figsize=(12, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    t = tris[cyl]
    poly = Poly3DCollection(pts[t], cmap="viridis", linewidths=0)
    poly.set_array(mag[t].mean(axis=1))
    poly.set_clim(0, 1)
    ax.add_collection3d(poly)
    lo, hi = pts[t].reshape(-1, 3).min(axis=0), pts[t].reshape(-1, 3).max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.view_init(elev=35, azim=-60)
    ax.set_title("cylinders, deformed (plates hidden)")
    ax2 = fig.add_subplot(1, 2, 2)
    z_mid = 0.5 * (run.shell.surface.z_bottom + run.shell.surface.z_top)
    band = 0.04 * span
    for _, _, cx, cy, mask in run.cells:
        sel = mask & (np.abs(run.points[:, 2] - z_mid) < band)
        p0, p1 = run.points[sel], pts[sel]
        order = np.argsort(np.arctan2(p0[:, 1] - cy, p0[:, 0] - cx))
        ax2.plot(*np.vstack([p0[order], p0[order][:1]])[:, :2].T, color="0.75", lw=0.8)
        ax2.scatter(p1[order, 0], p1[order, 1], c=mag[sel][order], s=6, cmap="viridis", vmin=0, vmax=1)
    ax2.set_aspect("equal")
    ax2.set_xlabel("x (mm)")
    ax2.set_ylabel("y (mm)")
    ax2.set_title("mid-height sections (grey: undeformed)")
    m = result.modes[k]
    fig.suptitle(f"{result.design}: mode {k + 1}, p = {m.pcr_kpa:.3f} kPa, {m.pattern}, n = {m.n} "
                 f"({result.model}, {result.supports}, {result.dofs} dofs); colour = |u| (max 1)")
    fig.colorbar(poly, ax=[ax, ax2], shrink=0.6, label="|u| (normalised)")
    _atomic(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def _radius(run: ModelRun) -> float:
    _, _, cx, cy, mask = run.cells[0]
    p = run.points[mask]
    return float(np.median(np.hypot(p[:, 0] - cx, p[:, 1] - cy)))


def plot_convergence(result: FEResult, path: Path) -> None:
    """pcr of mode 1 at the chosen mesh and at one refinement, against DOFs, with the difference."""
    c = result.convergence
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot([c.dofs, c.refined_dofs], [c.pcr_kpa, c.refined_pcr_kpa], "o-")
    ax.annotate(f"{c.fidelity}\n{c.pcr_kpa:.4f} kPa", (c.dofs, c.pcr_kpa), textcoords="offset points",
                xytext=(8, -24))
    ax.annotate(f"{c.refined_fidelity}\n{c.refined_pcr_kpa:.4f} kPa", (c.refined_dofs, c.refined_pcr_kpa),
                textcoords="offset points", xytext=(-60, 8))
    ax.set_xscale("log")
    ax.set_xlabel("degrees of freedom")
    ax.set_ylabel("pcr of mode 1 (kPa)")
    ax.set_title(f"{result.design}: mesh convergence, difference {100 * c.rel_diff:+.2f} %")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    _atomic(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def write_outputs(result: FEResult, run: ModelRun, out_dir: Path) -> list[Path]:
    """Write ``fe_result.json``, ``fe_modes.vtu``, ``fe_mode1.png`` and (if computed)
    ``fe_convergence.png`` into ``out_dir``; returns the paths written."""
    out_dir = Path(out_dir)
    try:
        return _write_all(result, run, out_dir)
    except OSError as exc:
        raise StageError(f"FE outputs: cannot write into {out_dir}: {exc.strerror or exc}") from None


def _write_all(result: FEResult, run: ModelRun, out_dir: Path) -> list[Path]:
    paths = [out_dir / "fe_result.json", out_dir / "fe_modes.vtu", out_dir / "fe_mode1.png"]
    _atomic(paths[0], lambda p: p.write_text(json.dumps(result.as_dict(), indent=2)))
    volume = getattr(run, "to_meshio", None)  # a solid run writes its tetrahedra
    _atomic(paths[1], lambda p: meshio.write(p, volume() if volume else to_meshio(run), file_format="vtu"))
    plot_mode(run, result, paths[2])
    if result.convergence is not None:
        paths.append(out_dir / "fe_convergence.png")
        plot_convergence(result, paths[-1])
    return paths
