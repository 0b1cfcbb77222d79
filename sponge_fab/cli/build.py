"""``sponge-fab build``: design to print-ready files, predictions and the report, in one command."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from sponge_fab.choices import FIDELITIES
from sponge_fab.cli.app import DesignFile, app, choice, console, example, user_errors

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
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    from sponge_fab.build import BuildOptions, build
    from sponge_fab.design import load_design

    design = load_design(design_file)  # bad input fails here, before any work
    out = output or Path("build") / design.name
    labels = {"body": "body geometry", "molds": "casting molds and their checks",
              "analytical": "analytical model", "fe": "meshing and FE buckling analysis",
              "export": "writing STEP / STL / 3MF", "report": "report"}
    with Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                  console=console, transient=False) as progress:
        current: list[int] = []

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


def _summary(result: dict, out: Path) -> None:
    table = Table(title=f"{result['design']['name']}: predictions per cell")
    for col in ("row", "col", "h (mm)", "analytical pcr (kPa)", "n", "FE pcr (kPa)", "FE n"):
        table.add_column(col, justify="right")
    for c in result["cells"]:
        a, fe = c["analytical"], c.get("fe")
        fe_p = "-" if not fe or fe.get("pcr_kpa") is None else f"{fe['pcr_kpa']:.3f}"
        table.add_row(str(c["row"]), str(c["col"]), f"{c['h_mm']:g}", f"{a['pcr_kpa']:.3f}",
                      str(a["n"]), fe_p, "-" if not fe else str(fe["n"]))
    console.print(table)
    b = result["build"]
    if "fe" in result:
        console.print(f"FE mode 1: {result['fe']['pcr_kpa']:.3f} kPa, pattern "
                      f"{result['fe']['pattern']}", highlight=False)
    fails = [c for c in b["checks"] if c["status"] == "fail"]
    console.print(f"checks: {len(b['checks']) - len(fails)} of {len(b['checks'])} pass", highlight=False)
    for w in b["warnings"]:
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    console.print(f"wrote {len(result['parts'])} parts, {out / 'manifest.json'} and "
                  f"{out / b['report']}", highlight=False)
