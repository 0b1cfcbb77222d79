"""``sponge-fab build``: design to print-ready files, predictions and the report, in one command."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from sponge_fab.cli.app import DesignFile, app, console, user_errors

FIDELITY_HELP = "FE mesh: coarse | default | fine."


@app.command("build")
@user_errors
def build_cmd(
    design_file: DesignFile,
    output: Annotated[Path | None, typer.Option(
        "-o", "--output", help="Output folder (default build/<design name>); replaced only when "
        "the whole build succeeded.")] = None,
    no_fe: Annotated[bool, typer.Option("--no-fe", help="Skip the FE stage (quick look).")] = False,
    fidelity: Annotated[str, typer.Option("--fidelity", "--mesh", help=FIDELITY_HELP)] = "default",
) -> None:
    """Body (STEP/STL/3MF), casting molds, analytical and FE predictions, report.html."""
    from sponge_fab import progress
    from sponge_fab.build import BuildOptions, build
    from sponge_fab.design import load_design

    design = load_design(design_file)  # bad input fails here, before any work
    out = output or Path("build") / design.name
    with progress.reporting():
        result = build(design_file, out, BuildOptions(fe=not no_fe, fidelity=fidelity))
    if _summary(result, out):
        raise typer.Exit(1)


def _val(record: dict, key: str, fmt: str) -> str:
    return "-" if record.get(key) is None else fmt.format(record[key])


def _summary(result: dict, out: Path) -> bool:
    """Print the cell table, checks and warnings; True if a check failed."""
    table = Table(title=f"{result['design']['name']}: predictions per cell (FE columns: the lowest "
                        "FE mode that moves the cell)")
    for col in ("row", "col", "h (mm)", "analytical pcr (kPa)", "analytical n", "FE mode", "FE pcr (kPa)",
                "FE n", "FE share", "FE mode 1: n"):
        table.add_column(col, justify="right")
    for c in result["cells"]:
        a, fe = c["analytical"], c.get("fe") or {}
        table.add_row(str(c["row"]), str(c["col"]), f"{c['h_mm']:g}", f"{a['pcr_kpa']:.3f}", str(a["n"]),
                      *(_val(fe, k, f) for k, f in (("mode", "{}"), ("pcr_kpa", "{:.3f}"), ("n", "{}"),
                                                    ("share", "{:.2f}"), ("n_mode1", "{}"))))
    # piped output has no width limit: keep every number whole (a terminal wraps as usual)
    console.print(table, width=None if console.is_terminal else 170)
    b = result["build"]
    if "fe" in result:
        console.print(f"FE mode 1: {result['fe']['pcr_kpa']:.3f} kPa, pattern "
                      f"{result['fe']['pattern']}", highlight=False)
    fails = [c for c in b["checks"] if c["status"] == "fail"]
    console.print(f"checks: {len(b['checks']) - len(fails)} of {len(b['checks'])} pass", highlight=False)
    for c in fails:
        console.print(f"[bold red]FAILED:[/] {c['name']}: {c['detail']}", highlight=False)
    for w in b["warnings"]:
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    console.print(f"wrote {len(result['parts'])} parts, {out / 'manifest.json'} and "
                  f"{out / b['report']}", highlight=False)
    return bool(fails)
