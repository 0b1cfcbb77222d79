"""``sponge-fab validate``: FE buckling analysis of a design (thin wrapper over sponge_fab.solve)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from sponge_fab.choices import FE_MODELS as MODELS
from sponge_fab.choices import LOADS
from sponge_fab.cli.app import (
    DesignFile,
    JsonFlag,
    OutputDir,
    app,
    choice,
    command_manifest,
    console,
    err_console,
    example,
    user_errors,
)
from sponge_fab.cli.build import FidelityOpt, MeshCheckOpt, WallsOpt


@app.command(
    "validate", epilog=example("sponge-fab validate templates/paper_L36.yaml -o build/fe --fidelity coarse")
)
@user_errors
def validate_cmd(
    design_file: DesignFile,
    output: OutputDir = Path("build/fe"),
    as_json: JsonFlag = False,
    fidelity: FidelityOpt = "default",
    periodic: Annotated[bool, typer.Option("--periodic", help="2x2 periodic supercell, no walls.")] = False,
    model: Annotated[
        str,
        typer.Option(
            "--model",
            metavar=choice(MODELS),
            help="FE model: shell (mid-surfaces) or solid (tetrahedra of the body, mixed u-p).",
        ),
    ] = "shell",
    load: Annotated[
        str,
        typer.Option(
            "--load",
            metavar=choice(LOADS),
            help="Cavity pressure (follower: the pressure follows the "
            "wall; dead: it keeps its direction, as CalculiX *BUCKLE).",
        ),
    ] = "follower",
    walls: WallsOpt = "clamped",
    mesh_check: MeshCheckOpt = "auto",
    max_pcr_kpa: Annotated[
        float | None,
        typer.Option(
            "--max-pcr-kpa",
            metavar="KPA",
            help="Search limit: groups of cells whose analytical pcr lies "
            "above it get no spectral window (their cells fail the coverage check).",
        ),
    ] = None,
) -> None:
    """Mesh the design, run a shell or solid buckling analysis under cavity pressure, report per cell.

    Exits 1 when a cell gets no FE buckling pressure (the coverage check failed)."""
    from sponge_fab import progress
    from sponge_fab.design import load_design
    from sponge_fab.export.atomic import atomic_output_dir, check_output_dir, write_manifest

    design = load_design(design_file)
    check_output_dir(output, protect=(design_file,))  # the output rule, before the work
    from sponge_fab.choices import FIDELITIES
    from sponge_fab.mesh.budget import check_size

    if fidelity in FIDELITIES and model in MODELS:  # (a bad choice is refused by analyse)
        check_size(design, model, fidelity, periodic)  # the size bound, before NGSolve is imported
    from sponge_fab.solve import analyse, write_outputs  # NGSolve: only when needed

    with progress.reporting():
        result, run = analyse(
            design,
            fidelity=fidelity,
            periodic=periodic,
            load=load,
            max_pcr_kpa=max_pcr_kpa,
            model=model,
            mesh_check=mesh_check,
            walls=walls,
        )
        with progress.step("writing the FE files"), atomic_output_dir(output, (design_file,)) as tmp:
            paths = [output / p.relative_to(tmp) for p in write_outputs(result, run, tmp)]
            paths.append(output / write_manifest(tmp, _manifest(result)).name)
    if as_json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        _print(design.name, result, paths)
    if result.unreached:
        for c in result.unreached:
            err_console.print(
                f"[bold red]FAILED:[/] cell ({c.row},{c.col}) has no FE buckling pressure: {c.unreached}",
                highlight=False,
                soft_wrap=True,
            )
        raise typer.Exit(1)


def _manifest(result) -> dict:
    return command_manifest(
        "validate",
        result.design,
        model=result.model,
        supports=result.supports,
        load=result.load,
        dofs=result.dofs,
        pcr_kpa=result.pcr_kpa,
        cells_without_fe_pcr=[[c.row, c.col] for c in result.unreached],
    )


def _print(name: str, result, paths) -> None:
    from rich.table import Table

    from sponge_fab.solve import RATIO_FLAG
    from sponge_fab.solve.advice import fe_warnings

    console.print(
        f"{name}: FE {result.model} model, {result.supports}, {result.load} load, "
        f"{result.dofs} dofs, {result.timings_s['total']:.1f} s",
        highlight=False,
    )
    console.print(
        f"array: pcr {result.pcr_kpa:.3f} kPa; first buckling group: {result.group_modes} modes "
        f"within 2 %, pattern {result.array_pattern}",
        highlight=False,
    )
    for k, m in enumerate(result.modes[:6]):
        console.print(
            f"  mode {k + 1}: {m.pcr_kpa:.3f} kPa, {m.pattern}, n = {m.n}, {len(m.cells)} cells",
            highlight=False,
        )
    for w in result.windows:
        console.print(
            f"  spectral window at {w.shift_kpa:.3f} kPa: modes {w.modes[0]}-{w.modes[-1]}, "
            f"{w.lo_kpa:.3f}-{w.hi_kpa:.3f} kPa, for {len(w.group)} cells",
            highlight=False,
        )
    table = Table(
        title="per cell: the lowest FE mode that moves it (pcr, n, share, orientation all "
        f"from that mode; ratio flagged beyond ±{100 * RATIO_FLAG:.0f} %)"
    )
    for col in (
        "row",
        "col",
        "FE mode",
        "FE pcr (kPa)",
        "FE n",
        "share",
        "orient (deg)",
        "analytical pcr (kPa)",
        "analytical n",
        "ratio FE/analytical",
        "flag",
        "mode 1: n",
        "mode 1: share",
    ):
        table.add_column(col, justify="right")
    for c in result.cells:

        def fmt(v, f):
            return "-" if v is None else format(v, f)

        flag = "NO FE" if c.pcr_kpa is None else ("FLAG" if c.flag else "")
        if c.n is not None and c.n != c.analytical_n:
            flag = (flag + " n≠").strip()
        table.add_row(
            str(c.row),
            str(c.col),
            fmt(c.mode, "d"),
            fmt(c.pcr_kpa, ".3f"),
            fmt(c.n, "d"),
            fmt(c.share, ".2f"),
            fmt(c.orientation_deg, ".0f"),
            f"{c.analytical_kpa:.3f}",
            str(c.analytical_n),
            fmt(c.ratio, ".2f"),
            flag,
            str(c.n_mode1),
            f"{c.share_mode1:.2f}",
        )
    # piped output has no width limit: keep every number whole (a terminal wraps as usual)
    console.print(table, width=None if console.is_terminal else 170)
    if result.convergence is not None:
        console.print(f"mesh convergence: {result.convergence.summary()}", highlight=False, soft_wrap=True)
    for w in fe_warnings(result):
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    for note in result.notes:
        console.print(f"note: {note}", highlight=False)
    console.print("wrote " + ", ".join(str(p) for p in paths), highlight=False)
