"""``sponge-fab validate``: FE buckling analysis of a design (thin wrapper over sponge_fab.solve)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from sponge_fab.cli.app import DesignFile, app, console, user_errors
from sponge_fab.design import load_design
from sponge_fab.mesh import FIDELITIES
from sponge_fab.solve import RATIO_FLAG, analyse, write_outputs


@app.command("validate")
@user_errors
def validate_cmd(
    design_file: DesignFile,
    output: Annotated[Path, typer.Option("-o", "--output", help="Directory for the FE files.")] = Path(
        "fe_out"),
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
    fidelity: Annotated[str, typer.Option(help=f"Mesh level: {' | '.join(FIDELITIES)}.")] = "default",
    periodic: Annotated[bool, typer.Option("--periodic", help="2x2 periodic supercell, no walls.")] = False,
    model: Annotated[str, typer.Option(help="FE model: shell (mid-surface) | solid (tetrahedra).")] = "shell",
    load: Annotated[str, typer.Option(help="Cavity pressure: follower | dead.")] = "follower",
) -> None:
    """Mesh the design, run a shell or solid buckling analysis under cavity pressure, report per cell."""
    design = load_design(design_file)
    result, run = analyse(design, fidelity=fidelity, periodic=periodic, model=model, load=load)
    paths = write_outputs(result, run, output)
    if as_json:
        print(json.dumps(result.as_dict(), indent=2))
        return
    console.print(f"{design.name}: FE {result.model} model, {result.load} load, {result.supports}, "
                  f"{result.dofs} dofs, "
                  f"{result.timings_s['total']:.1f} s", highlight=False)
    console.print(f"array: pcr {result.pcr_kpa:.3f} kPa; first buckling group: {result.group_modes} modes "
                  f"within 2 %, pattern {result.array_pattern}", highlight=False)
    for k, m in enumerate(result.modes[:6]):
        console.print(f"  mode {k + 1}: {m.pcr_kpa:.3f} kPa, {m.pattern}, n = {m.n}, "
                      f"{len(m.cells)} cells", highlight=False)
    table = Table(title="mode 1 per cell (FE / analytical flagged beyond "
                        f"{100 * RATIO_FLAG:.0f} %)")
    for col in ("row", "col", "n", "share", "orient (deg)", "pcr FE (kPa)", "analytical", "ratio", ""):
        table.add_column(col, justify="right")
    for c in result.cells:
        table.add_row(str(c.row), str(c.col), str(c.n), f"{c.share:.2f}", f"{c.orientation_deg:.0f}",
                      "-" if c.pcr_kpa is None else f"{c.pcr_kpa:.3f}", f"{c.analytical_kpa:.3f}",
                      "-" if c.ratio is None else f"{c.ratio:.2f}", "FLAG" if c.flag else "")
    console.print(table)
    if result.convergence is not None:
        cv = result.convergence
        console.print(f"mesh convergence: {cv.pcr_kpa:.4f} kPa ({cv.dofs} dofs) vs {cv.refined_pcr_kpa:.4f}"
                      f" kPa ({cv.refined_dofs} dofs): {100 * cv.rel_diff:+.2f} %", highlight=False)
    for note in result.notes:
        console.print(f"note: {note}", highlight=False)
    console.print("wrote " + ", ".join(str(p) for p in paths), highlight=False)
