"""``sponge-fab design`` (inverse design of h or L) and ``sponge-fab schedule`` (mixing program)."""

from __future__ import annotations

import json
import re
from functools import partial
from pathlib import Path
from typing import Annotated

import typer
import yaml

from sponge_fab.cli.analytical import ModelOpt, OnsetsOpt, _check_model, read_onsets
from sponge_fab.cli.app import (
    DesignFile,
    ForceFlag,
    JsonFlag,
    app,
    check_new_files,
    choice,
    console,
    example,
    user_errors,
    write_files,
)
from sponge_fab.errors import DesignError, StageError

NAME = re.compile(r"^[A-Za-z0-9_.\-]+$")


@app.command(
    "design",
    epilog=example(
        "sponge-fab design templates/gripper4x2.yaml --target '{rows: [0.94, 3.71]}' -o build/g.yaml"
    ),
)
@user_errors
def design_cmd(
    base_file: DesignFile,
    target: Annotated[
        str,
        typer.Option(
            "--target",
            metavar="TEXT",
            help="Target pcr in kPa, in the forms of h: 1.2 | "
            "'{rows: [0.94, 3.71]}' | "
            "'{cols: [...]}' | '[[...], [...]]' (a unit such as '0.9 kPa' is allowed).",
        ),
    ],
    output: Annotated[
        Path, typer.Option("-o", "--output", metavar="NEW.yaml", help="Design file (YAML) to write.")
    ],
    vary: Annotated[
        str,
        typer.Option("--vary", metavar=choice(("h", "L")), help="Solve for h (per group) or L (all cells)."),
    ] = "h",
    model: ModelOpt = None,
    check_fe: Annotated[
        bool, typer.Option("--check-fe", help="Check and correct h with the FE stage.")
    ] = False,
    fe_tol: Annotated[
        float,
        typer.Option(
            "--fe-tol", metavar="FLOAT", help="FE tolerance (fraction, 0.0001-0.5).", min=1e-4, max=0.5
        ),
    ] = 0.02,
    as_json: JsonFlag = False,
    force: ForceFlag = False,
) -> None:
    """Inverse design: solve the wall thickness of each group (or one L) for target pcr values."""
    from sponge_fab.design import load_design
    from sponge_fab.planning.fe_check import fe_corrected, solve_fe_pcr
    from sponge_fab.planning.inverse import design_mapping, inverse_h, inverse_L, parse_targets

    _check_model(model)
    if vary not in ("h", "L"):
        raise DesignError(f"--vary = {vary!r}: must be h or L")
    base = load_design(base_file)
    targets = parse_targets(target, base)
    solve = partial(inverse_h if vary == "h" else inverse_L, base, model=model)
    fe = solve_fe_pcr() if check_fe else None
    result = solve(targets)  # analytical, milliseconds: unreachable targets are named first
    check_new_files([output], force)  # before the FE check, the long part
    check = None
    if fe is not None:
        check = fe_corrected(solve, targets, fe, tol=fe_tol)
        if not check.converged:
            last = check.steps[-1].fe_kpa
            raise StageError(
                f"--check-fe: FE did not reach the targets within {100 * fe_tol:g} % after "
                f"{len(check.steps)} checks (last FE pcr: "
                + ", ".join(f"{k} {v:.3f} kPa" for k, v in last.items())
                + "); nothing written"
            )
        result = check.result
    mapping = design_mapping(
        yaml.safe_load(base_file.read_text()), result, output.stem if NAME.fullmatch(output.stem) else None
    )
    if model:
        mapping["model"] = model
    header = [
        f"# Written by `sponge-fab design` from {base_file.name} ({model or base.model} model, vary {vary}).",
        "# Targets and analytical pcr reached:",
    ]
    header += [f"#   {g.label}: target {g.pcr_kpa:.4g} kPa" for g in targets.groups]
    if check is not None:
        header.append(f"# Corrected with the FE stage: FE pcr within {100 * fe_tol:g} % of each target.")
    if base.actuation is not None and base.actuation.grasp is not None:
        header.append("# actuation.grasp was dropped: it was measured on the base design's walls.")
    text = "\n".join(header) + "\n" + yaml.safe_dump(mapping, sort_keys=False)
    write_files((output, lambda p: p.write_text(text)), force=force)
    record = {
        "design": mapping["name"],
        "output": str(output),
        "model": model or base.model,
        **result.as_dict(),
        "targets_kpa": {g.label: g.pcr_kpa for g in targets.groups},
        "fe_check": check.as_dict() if check else None,
    }
    if as_json:
        print(json.dumps(record, indent=2))
        return
    for g in result.as_dict()["groups"]:
        console.print(
            f"{g['label']}: h = {g['h_mm']:.4g} mm, analytical pcr {g['pcr_kpa']:.3f} kPa", highlight=False
        )
    if vary == "L":
        console.print(f"L = {result.design.L:.4g} mm for all cells", highlight=False)
    if check is not None:
        console.print(
            f"FE check: {len(check.steps)} FE runs, FE pcr "
            + ", ".join(f"{k} {v:.3f} kPa" for k, v in check.steps[-1].fe_kpa.items()),
            highlight=False,
        )
    console.print(f"wrote {output}")


@app.command(
    "schedule",
    epilog=example(
        "sponge-fab schedule templates/fluidic2x1.yaml --ratio 20% --volume 100 -o build/program.csv"
    ),
)
@user_errors
def schedule_cmd(
    design_file: DesignFile,
    ratio: Annotated[
        str, typer.Option("--ratio", metavar="TEXT", help="Concentration of fluid 2: 0.2 or 20%.")
    ],
    volume: Annotated[
        float | None, typer.Option("--volume", metavar="ML", help="Total volume to dispense (mL).")
    ] = None,
    total_time: Annotated[
        float | None, typer.Option("--time", metavar="S", help="Total flow time (s).")
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            metavar="CSV",
            help="Program CSV (default build/NAME_schedule.csv); the PNG plot is written beside it.",
        ),
    ] = None,
    model: ModelOpt = None,
    onsets: OnsetsOpt = None,
    as_json: JsonFlag = False,
    force: ForceFlag = False,
) -> None:
    """Two-fluid mixing: time in each pressure state for a concentration, as a pressure program."""
    from sponge_fab.design import load_design
    from sponge_fab.planning.schedule import mixing_schedule, plot_program, write_program_csv

    _check_model(model)
    eta = _ratio(ratio)
    design = load_design(design_file)
    csv_path = output or Path("build") / f"{design.name}_schedule.csv"
    png_path = csv_path.with_suffix(".png")
    check_new_files([csv_path, png_path], force)  # before any work
    sched = mixing_schedule(
        design,
        eta,
        volume_ml=volume,
        total_time_s=total_time,
        model=model,
        onsets=read_onsets(onsets, design),
    )
    title = f"{design.name}: eta = {100 * eta:.3g} %, T = {sched.T:.3f}"
    write_files(
        (csv_path, lambda p: write_program_csv(sched, p)),
        (png_path, lambda p: plot_program(sched, p, title)),
        force=force,
    )
    if as_json:
        print(json.dumps({**sched.as_dict(), "csv": str(csv_path), "png": str(png_path)}, indent=2))
        return
    for w in sched.warnings:
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    d = sched.as_dict()
    sp = d["setpoints_kpa"]
    console.print(
        f"eta = {100 * eta:.4g} % of fluid 2 (cell ({sched.ch2.row},{sched.ch2.col}), "
        f"{sched.ch2.flow_ml_s:g} mL/s; max {100 * d['ratio_max']:.4g} %): T = {sched.T:.4f}",
        highlight=False,
    )
    for line in (
        f"  (ii) fluid 1 only at {sp['fluid_1_only']:.3f} kPa for t1 = {sched.t1_s:.2f} s",
        f"  (iii) both open at {sp['both_open']:.3f} kPa for t2 = {sched.t2_s:.2f} s",
        f"  (i) both closed at {sp['both_closed']:.3f} kPa before and after",
    ):
        console.print(line, highlight=False)
    v1, v2 = sched.volumes_ml
    console.print(
        f"  dispenses {v1:.4g} mL of fluid 1 and {v2:.4g} mL of fluid 2 in {sched.total_time_s:.2f} s",
        highlight=False,
    )
    console.print(
        f"Pinch pressures: {d['pinch_source']}"
        + (
            f" ({(design.actuation.source if design.actuation else '') or 'no source given'})."
            if "user-supplied" in d["pinch_source"]
            else "."
        ),
        highlight=False,
    )
    console.print(f"wrote {csv_path} and {png_path}")


def _ratio(text: str) -> float:
    raw = text.strip()
    try:
        return float(raw[:-1]) / 100.0 if raw.endswith("%") else float(raw)
    except ValueError:
        raise DesignError(
            f"--ratio = {text!r}: must be a fraction such as 0.2 or a percentage such as 20%"
        ) from None
