"""``sponge-fab build``: design to print-ready files, predictions and the report, in one command."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from sponge_fab.choices import FIDELITIES
from sponge_fab.cli.app import DesignFile, app, choice, console, example, user_errors

if TYPE_CHECKING:
    from sponge_fab.build import BuildResult

FidelityOpt = Annotated[str, typer.Option(
    "--fidelity", "--mesh", metavar=choice(FIDELITIES),
    help="FE mesh (the next finer level is run once more for the convergence figure).")]


@app.command("build", epilog=example("sponge-fab build templates/gripper4x2.yaml -o build/gripper4x2",
                                     "sponge-fab build my.yaml --no-fe   # about 10 s, no FE"))
@user_errors
def build_cmd(
    design_file: DesignFile,
    output: Annotated[Path | None, typer.Option(
        "-o", "--output", metavar="DIR", help="Output folder (default build/<design name>); replaced "
        "only when the whole build succeeded.")] = None,
    no_fe: Annotated[bool, typer.Option("--no-fe", help="Skip the FE stage (quick look).")] = False,
    fidelity: FidelityOpt = "default",
) -> None:
    """Body (STEP/STL/3MF), casting molds, analytical and FE predictions, report.html."""
    from rich.progress import Progress, SpinnerColumn, TaskID, TextColumn, TimeElapsedColumn

    from sponge_fab.build import BuildOptions, build
    from sponge_fab.design import load_design

    design = load_design(design_file)  # bad input fails here, before any work
    out = output or Path("build") / design.name
    labels = {"body": "body geometry", "molds": "casting molds and their checks",
              "analytical": "analytical model", "fe": "meshing and FE buckling analysis",
              "export": "writing STEP / STL / 3MF", "report": "report"}
    with Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                  console=console, transient=False) as progress:
        current: list[TaskID] = []

        def on_stage(name: str) -> None:
            if current:
                progress.update(current[-1], completed=1, total=1)
            if name == "fe" and no_fe:
                label = "FE stage skipped (--no-fe)"
            else:
                label = labels.get(name, name)
            current.append(progress.add_task(label, total=None))

        result = build(design_file, out, BuildOptions(fe=not no_fe, fidelity=fidelity), on_stage)
        if current:
            progress.update(current[-1], completed=1, total=1)
    _summary(result, out)


def _summary(result: BuildResult, out: Path) -> None:
    from rich.table import Table

    table = Table(title=f"{result.design.name}: predictions per cell")
    for col in ("row", "col", "h (mm)", "analytical pcr (kPa)", "n", "FE pcr (kPa)", "FE n"):
        table.add_column(col, justify="right")
    fe_cells = {(c.row, c.col): c for c in result.fe.cells} if result.fe is not None else {}
    for a in result.analytical:
        fe = fe_cells.get((a.row, a.col))
        fe_p = "-" if fe is None or fe.pcr_kpa is None else f"{fe.pcr_kpa:.3f}"
        fe_n = "-" if fe is None else str(fe.n_at_pcr if fe.n_at_pcr is not None else fe.n)
        table.add_row(str(a.row), str(a.col), f"{a.h_mm:g}", f"{a.pcr_kpa:.3f}", str(a.buckling.n), fe_p,
                      fe_n)
    console.print(table)
    if result.fe is not None:
        console.print(f"FE mode 1: {result.fe.pcr_kpa:.3f} kPa, pattern {result.fe.pattern}", highlight=False)
    fails = [c for c in result.checks if c.status == "fail"]
    console.print(f"checks: {len(result.checks) - len(fails)} of {len(result.checks)} pass", highlight=False)
    for w in result.warnings:
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    parts = len(result.manifest["parts"])
    console.print(f"wrote {parts} parts and {len(result.files)} files, {out / 'manifest.json'} and "
                  f"{out / result.report_path.name}", highlight=False)
