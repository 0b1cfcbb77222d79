"""``sponge-fab build``: design to print-ready files, predictions and the report, in one command."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from sponge_fab.choices import FIDELITIES, MESH_CHECKS, WALLS
from sponge_fab.cli.app import DesignFile, app, choice, console, example, user_errors

if TYPE_CHECKING:
    from sponge_fab.build import BuildResult

FidelityOpt = Annotated[
    str,
    typer.Option(
        "--fidelity",
        "--mesh",
        metavar=choice(FIDELITIES),
        help="FE mesh level.",
    ),
]

MeshCheckOpt = Annotated[
    str,
    typer.Option(
        "--mesh-check",
        metavar=choice(MESH_CHECKS),
        help="Mesh-convergence evidence on mode 1: auto solves the next coarser mesh (and the "
        "next finer one too when pcr changes by more than 2 %), finer the next finer, both "
        "both, off none.",
    ),
]

WallsOpt = Annotated[
    str,
    typer.Option(
        "--walls",
        metavar=choice(WALLS),
        help="How the body is held in the FE model (shell, whole array): clamped side walls, or "
        "free (a force-free 3-2-1 support; the sample hangs on its inlet or lies loose).",
    ),
]


@app.command(
    "build",
    epilog=example(
        "sponge-fab build templates/gripper4x2.yaml -o build/gripper4x2",
        "sponge-fab build my.yaml --no-fe   # about 10 s, no FE",
    ),
)
@user_errors
def build_cmd(
    design_file: DesignFile,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            metavar="DIR",
            help="Output folder (default build/<design name>); replaced only when the whole build succeeded.",
        ),
    ] = None,
    no_fe: Annotated[bool, typer.Option("--no-fe", help="Skip the FE stage (quick look).")] = False,
    fidelity: FidelityOpt = "default",
    mesh_check: MeshCheckOpt = "auto",
    walls: WallsOpt = "clamped",
    nonlinear: Annotated[
        bool,
        typer.Option(
            "--nonlinear",
            help="Add the nonlinear inflation (PV curve, pore widths, contact onsets) to the build "
            "and the report; minutes.",
        ),
    ] = False,
) -> None:
    """Body (STEP/STL/3MF), casting molds, analytical and FE predictions, report.html."""
    from sponge_fab import progress
    from sponge_fab.choices import check_build_options
    from sponge_fab.design import load_design

    check_build_options(fidelity, mesh_check, walls)
    from sponge_fab.export.atomic import check_output_dir

    design = load_design(design_file)  # bad input fails here, before the CAD kernel is imported
    from sponge_fab.casting.layout import check_moldable
    from sponge_fab.profiles import load_profile

    check_moldable(design, load_profile(design.process))  # and designs that cannot be molded
    out = output or Path("build") / design.name
    check_output_dir(out, protect=(design_file,))  # checked again by build(), at the start and the swap

    from sponge_fab.build import BuildOptions, build  # the CAD kernel, the mesher, the report

    with progress.reporting():
        result = build(
            design_file,
            out,
            BuildOptions(
                fe=not no_fe, fidelity=fidelity, nonlinear=nonlinear, mesh_check=mesh_check, walls=walls
            ),
        )
    if _summary(result, out):
        raise typer.Exit(1)


def _val(value: float | int | None, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def _summary(result: BuildResult, out: Path) -> bool:
    """Print the cell table, checks and warnings; True if a check failed."""
    from rich.table import Table

    table = Table(
        title=f"{result.design.name}: predictions per cell (FE columns: the lowest FE mode "
        "that moves the cell)"
    )
    for col in (
        "row",
        "col",
        "h (mm)",
        "analytical pcr (kPa)",
        "analytical n",
        "FE mode",
        "FE pcr (kPa)",
        "FE n",
        "FE share",
        "FE mode 1: n",
    ):
        # no word of a header is cut ("analytic… n" at 100 columns): the column keeps its longest word
        table.add_column(col, justify="right", min_width=max(len(w) for w in col.split()))
    fe_cells = {(c.row, c.col): c for c in result.fe.cells} if result.fe is not None else {}
    for a in result.analytical:
        fe = fe_cells.get((a.row, a.col))
        values = (
            ("-",) * 5
            if fe is None
            else (
                _val(fe.mode, "d"),
                _val(fe.pcr_kpa, ".3f"),
                _val(fe.n, "d"),
                _val(fe.share, ".2f"),
                _val(fe.n_mode1, "d"),
            )
        )
        table.add_row(str(a.row), str(a.col), f"{a.h_mm:g}", f"{a.pcr_kpa:.3f}", str(a.buckling.n), *values)
    # piped output has no width limit: keep every number whole (a terminal wraps as usual)
    console.print(table, width=None if console.is_terminal else 170)
    if result.fe is not None:
        console.print(f"FE mode 1: {result.fe.pcr_kpa:.3f} kPa, pattern {result.fe.pattern}", highlight=False)
    fails = [c for c in result.checks if c.status == "fail"]
    warns = [c for c in result.checks if c.status == "warn"]
    passed = len(result.checks) - len(fails) - len(warns)
    console.print(
        f"checks: {passed} of {len(result.checks)} pass"
        + (f", {len(warns)} {'warns' if len(warns) == 1 else 'warn'}" if warns else ""),
        highlight=False,
    )
    for c in fails:
        console.print(f"[bold red]FAILED:[/] {c.name}: {c.detail}", highlight=False)
    for c in warns:  # a warning check whose detail no warning line below repeats
        if not any(c.detail in w for w in result.warnings):
            console.print(f"[yellow]check warns:[/] {c.name}: {c.detail}", highlight=False)
    for w in result.warnings:
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    parts = len(result.manifest["parts"])
    console.print(
        f"wrote {parts} parts and {len(result.files)} files, {out / 'manifest.json'} and "
        f"{out / result.report_path.name}",
        highlight=False,
    )
    return bool(fails)
