"""``sponge-fab inflate``: nonlinear, volume-controlled inflation (thin wrapper over
sponge_fab.solve.inflate)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer

from sponge_fab import interrupts
from sponge_fab.choices import FIDELITIES, IMPERFECTION_H, SEED_WINDOW
from sponge_fab.cli import signals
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
from sponge_fab.errors import DesignError, StageError


@app.command(
    "inflate",
    epilog=example("sponge-fab inflate templates/paper_L36.yaml -o build/inflate --periodic"),
)
@user_errors
def inflate_cmd(
    design_file: DesignFile,
    output: OutputDir = Path("build/inflate"),
    to_volume: Annotated[
        float | None,
        typer.Option(
            "--to-volume",
            metavar="ML",
            help="Inflate to this cavity volume change (ml); default: twice the linear volume "
            "change at the analytical pcr.",
        ),
    ] = None,
    to_pressure: Annotated[
        float | None,
        typer.Option("--to-pressure", metavar="KPA", help="Inflate until the pressure reaches this (kPa)."),
    ] = None,
    periodic: Annotated[bool, typer.Option("--periodic", help="2x2 periodic supercell, no walls.")] = False,
    cell: Annotated[
        str | None,
        typer.Option(
            "--cell",
            metavar="ROW,COL",
            help="With --periodic: the cell whose wall thickness the supercell has (needed when "
            "the design's cells differ; every number of the run is then that cell's).",
        ),
    ] = None,
    fidelity: Annotated[
        str, typer.Option("--fidelity", "--mesh", metavar=choice(FIDELITIES), help="Solid FE mesh level.")
    ] = "coarse",
    imperfection: Annotated[
        float,
        typer.Option(
            "--imperfection",
            metavar="FRACTION",
            help="Amplitude of the imperfection as a fraction of the wall h (0: none).",
        ),
    ] = IMPERFECTION_H,
    seed_window: Annotated[
        float,
        typer.Option(
            "--seed-window",
            metavar="FRACTION",
            help="The imperfection's shape: mode 1 plus the lowest linear buckling mode of each other "
            "lobe count within this fraction of mode 1's pcr (0: mode 1 alone).",
        ),
    ] = SEED_WINDOW,
    stop_at_pcr: Annotated[
        bool,
        typer.Option(
            "--stop-at-pcr",
            help="End the path once pcr is read (a pressure maximum or the volume turning back).",
        ),
    ] = False,
    jump: Annotated[
        bool,
        typer.Option(
            "--jump/--no-jump",
            help="At a snap-back (the volume turns back), compute the jump at fixed volume and go on "
            "from where it lands; --no-jump follows the unstable branches instead.",
        ),
    ] = True,
    as_json: JsonFlag = False,
) -> None:
    """Inflate the cavity step by step (prescribed volume, pressure as the multiplier) with a
    neo-Hookean solid model; write pv.csv, pv.png, a ParaView series and inflate.json.

    A step that does not converge stops the run (exit 1) and keeps the files written so far;
    Ctrl-C ends the path where it is, reads pcr, the pattern and the onsets from the states so
    far, writes pv.png and inflate.json and exits 130."""
    _check(to_volume, to_pressure, fidelity, imperfection, seed_window, output)
    from sponge_fab import progress
    from sponge_fab.analytical import predict
    from sponge_fab.design import load_design
    from sponge_fab.export.atomic import atomic_output_dir, check_output_dir, write_manifest

    design = periodic_cell(load_design(design_file), periodic, cell)  # bad input fails here
    check_output_dir(output, protect=(design_file,))  # the output rule, before the work
    from sponge_fab.mesh.budget import check_size

    check_size(design, "solid", fidelity, periodic)  # the size bound, before NGSolve is imported
    from sponge_fab.solve.inflate import inflate  # NGSolve: only when needed
    from sponge_fab.solve.inflate_output import PathWriter, result_dict, write_summary

    # The states are written into a new folder beside OUT (.sfab-*.partial, where ParaView can
    # follow them) and OUT is replaced once the path has ended: completed, stopped by a step that
    # did not converge, or by Ctrl-C. A failure before the path, or a second Ctrl-C while the
    # summary is written, leaves OUT as it was.
    with progress.reporting(), atomic_output_dir(output, protect=(design_file,)) as tmp:
        writer = PathWriter(tmp)

        def on_step(k, point, problem) -> None:  # a state's CSV row, VTU and PVD entry go in together
            with interrupts.held():
                writer(k, point, problem)

        result = inflate(
            design,
            fidelity=fidelity,
            periodic=periodic,
            to_volume_mm3=None if to_volume is None else 1000.0 * to_volume,
            to_pressure_mpa=None if to_pressure is None else to_pressure / 1000.0,
            imperfection_h=imperfection,
            on_step=on_step,
            stop_at_pcr=stop_at_pcr,
            seed_window=seed_window,
            jump=jump,
            interruptible=True,
        )
        analytical_kpa = min(c.pcr_kpa for c in predict(design))
        with progress.step("writing pv.png and inflate.json"):
            written = writer.paths + write_summary(result, analytical_kpa, tmp)
            written.append(write_manifest(tmp, _manifest(result, analytical_kpa)))
    paths = [output / p.relative_to(tmp) for p in written]
    if as_json:
        print(json.dumps(result_dict(result, analytical_kpa), indent=2))
    else:
        _print(result, analytical_kpa, paths)
    if result.interrupted:  # Ctrl-C / SIGTERM ended the path: what it computed is read and kept
        signals.mark_reported()
        err_console.print(
            f"inflate: {result.stopped}; kept pv.csv, pv.png, inflate.json and the series up to there "
            f"in {output}",
            highlight=False,
            soft_wrap=True,
            markup=False,
        )
        raise typer.Exit(128 + result.interrupted)
    if result.stopped:
        raise StageError(f"inflate: {result.stopped}; kept pv.csv and the series up to there in {output}")


def periodic_cell(design, periodic: bool, cell: str | None):
    """The design the run models. The periodic supercell repeats one cell: with ``--cell ROW,COL``
    that cell (a copy of the design whose every cell has its h, so the analytical pcr, the default
    target volume and the plot's reference are that cell's too); without it, a design whose cells
    differ is refused (the supercell would model cell (0,0) and the numbers the thinnest cell)."""
    if cell is not None and not periodic:
        raise DesignError(f"--cell {cell}: only with --periodic (the walled body models every cell)")
    if not periodic:
        return design
    walls = sorted({h for row in design.h for h in row})
    if cell is None:
        if len(walls) > 1:
            raise DesignError(
                f"--periodic: the design's cells have {len(walls)} wall thicknesses "
                f"({', '.join(f'{h:g}' for h in walls)} mm) and the supercell repeats one cell; "
                "add --cell ROW,COL to choose it"
            )
        return design
    try:
        row, col = (int(v) for v in cell.split(","))
    except ValueError:
        raise DesignError(f"--cell {cell!r}: must be ROW,COL, two whole numbers") from None
    if not (0 <= row < design.rows and 0 <= col < design.cols):
        raise DesignError(f"--cell {cell}: no such cell; rows 0-{design.rows - 1}, cols 0-{design.cols - 1}")
    return design.replace(h=design.h[row][col], name=f"{design.name}_cell_{row}_{col}")


def _manifest(result, analytical_kpa: float) -> dict:
    return command_manifest(
        "inflate",
        result.design,
        supports=result.supports,
        dofs=result.dofs,
        steps=len(result.points) - 1,
        pcr_kpa=result.pcr_kpa,
        analytical_pcr_kpa=analytical_kpa,
        stopped=result.stopped or None,
        interrupted=result.interrupted,
    )


def _check(
    to_volume, to_pressure, fidelity: str, imperfection: float, seed_window: float, output: Path
) -> None:
    if to_volume is not None and to_pressure is not None:
        raise DesignError("--to-volume and --to-pressure: give one of them, not both")
    for name, value in (("--to-volume", to_volume), ("--to-pressure", to_pressure)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise DesignError(f"{name} {value}: must be a positive number (finite)")
    if fidelity not in FIDELITIES:
        raise DesignError(f"--fidelity {fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    if not 0 <= imperfection < 1:
        raise DesignError(f"--imperfection {imperfection}: must be a fraction of h in [0, 1)")
    if not 0 <= seed_window < 1:
        raise DesignError(f"--seed-window {seed_window}: must be a fraction of mode 1's pcr in [0, 1)")


def _print(result, analytical_kpa: float, paths) -> None:
    console.print(
        f"{result.design}: nonlinear solid, {result.supports}, {result.dofs} dofs, "
        f"{len(result.points) - 1} steps, {result.timings_s['total']:.1f} s",
        highlight=False,
    )
    last = result.points[-1]
    console.print(
        f"path: to dV = {last.dv_mm3 / 1000:.4f} ml (dV/V0 = {last.dv_mm3 / result.v0_mm3:.3f}), "
        f"p = {last.p_kpa:.4f} kPa; linear slope {1e6 / result.compliance_mm3_per_mpa:.4f} kPa/ml",
        highlight=False,
    )
    if result.pcr_kpa is not None:
        console.print(
            f"pcr {result.pcr_kpa:.4f} kPa ({result.pcr.rule}) at dV = {result.pcr.dv_mm3 / 1000:.4f} ml; "
            f"analytical {analytical_kpa:.4f} kPa",
            highlight=False,
        )
    if result.pattern is not None and result.pattern_at is not None:
        at = result.pattern_at
        console.print(
            f"pattern {result.pattern} (cells' n {[c.n for c in result.cells]}) at dV = "
            f"{at.dv_mm3 / 1000:.4f} ml, p = {at.p_kpa:.4f} kPa",
            highlight=False,
        )
    for (i, j), (size, onset) in sorted(result.objects.items()):
        reach = f"at {onset:.3f} kPa" if onset is not None else "not on this path"
        console.print(f"contact onset, pore ({i}, {j}), {size:g} mm object: {reach}", highlight=False)
    imp = result.imperfection
    seed = f", {imp['pattern']} (cells' n {imp['cells_n']})" if "pattern" in imp else ""
    console.print(
        f"imperfection: {imp['shape']}{seed}, {imp['amplitude_h']:g} h = {imp['amplitude_mm']:.4g} mm",
        highlight=False,
    )
    for note in result.notes:
        console.print(f"note: {note}", highlight=False)
    console.print("wrote " + ", ".join(str(p) for p in paths if "pv_states/" not in str(p)), highlight=False)
