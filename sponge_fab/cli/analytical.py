"""``sponge-fab predict`` and ``sponge-fab map``: the analytical model from the command line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from sponge_fab.choices import MODELS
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
from sponge_fab.errors import DesignError

if TYPE_CHECKING:
    from sponge_fab.design import Design
    from sponge_fab.planning import WindowPlan

ModelOpt = Annotated[
    str | None,
    typer.Option("--model", metavar=choice(MODELS), help="Shell theory (default: the design's)."),
]


OnsetsOpt = Annotated[
    Path | None,
    typer.Option(
        "--onsets",
        metavar="INFLATE.json",
        help="Predicted grasp/pinch pressures: the contact onsets of 'sponge-fab inflate' on this "
        "design (its inflate.json); measured actuation.grasp values still win.",
    ),
]


def read_onsets(path: Path | None, design) -> dict[tuple[int, int], float] | None:
    """The contact onsets of ``--onsets`` (None without the option); refusals are one line."""
    if path is None:
        return None
    from sponge_fab.planning.onsets import load_onsets

    return load_onsets(path, design)


def _mold_warnings(design) -> list[str]:
    """``build`` and ``molds`` refuse a design the mold rules refuse; ``predict`` says so."""
    from sponge_fab.casting.layout import check_moldable
    from sponge_fab.errors import DesignError
    from sponge_fab.profiles import load_profile

    try:
        check_moldable(design, load_profile(design.process))
    except DesignError as exc:
        return [f"the molds cannot be made, so build and molds refuse this design: {exc}"]
    return []


def _check_model(model: str | None) -> None:
    if model is not None and model not in MODELS:
        raise DesignError(f"--model = {model!r}: must be one of {', '.join(MODELS)}")


@app.command("predict", epilog=example("sponge-fab predict templates/gripper4x2.yaml --model sanders"))
@user_errors
def predict_cmd(
    design_file: DesignFile,
    model: ModelOpt = None,
    onsets: OnsetsOpt = None,
    as_json: JsonFlag = False,
) -> None:
    """Per-cell critical pressure (kPa) and lobe count, the actuation order and pressure windows."""
    from rich.table import Table

    from sponge_fab.analytical import predict
    from sponge_fab.design import load_design
    from sponge_fab.planning import pressure_windows

    _check_model(model)
    design = load_design(design_file)
    cells = predict(design, model)
    plan = pressure_windows(design, model, cells, onsets=read_onsets(onsets, design))
    groups = plan.groups
    warnings = design.warnings() + list(plan.warnings) + _mold_warnings(design)
    if as_json:
        print(
            json.dumps(
                {
                    "design": design.name,
                    "model": model or design.model,
                    "cells": [c.as_dict() for c in cells],
                    "groups": [
                        {
                            "cells": [list(rc) for rc in g.cells],
                            "pcr_min_kpa": round(g.pcr_min_kpa, 6),
                            "pcr_max_kpa": round(g.pcr_max_kpa, 6),
                            "n": list(g.n),
                        }
                        for g in groups
                    ],
                    **{k: v for k, v in plan.as_dict().items() if k != "warnings"},
                    "warnings": warnings,
                },
                indent=2,
            )
        )
        return
    for w in warnings:
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    table = Table(title=f"{design.name}: analytical buckling ({model or design.model})")
    for col in ("row", "col", "h (mm)", "pcr (kPa)", "n", "m"):
        table.add_column(col, justify="right")
    for c in cells:
        table.add_row(
            str(c.row), str(c.col), f"{c.h_mm:g}", f"{c.pcr_kpa:.3f}", str(c.buckling.n), str(c.buckling.m)
        )
    console.print(table)
    _print_windows(plan, design)


def _print_windows(plan: WindowPlan, design: Design) -> None:
    from sponge_fab.planning.onsets import PREDICTED, onset_margin

    m = 100 * plan.margin.rel
    console.print("Actuation order (row 0 / col 0 is the corner at the origin):")
    for k, g in enumerate(plan.groups):
        cells_txt = " ".join(f"({r},{c})" for r, c in g.cells)
        console.print(
            f"  {k + 1}. predicted pcr {g.pcr_min_kpa:.3f}-{g.pcr_max_kpa:.3f} kPa, n = "
            f"{'/'.join(map(str, g.n))}: {cells_txt}",
            highlight=False,
        )
        if k < len(plan.windows):
            w = plan.windows[k]
            b = w.buckling
            flag = "" if b.selective else "  [red]TOO NARROW[/]"
            console.print(
                f"     window {k + 1}-{k + 2}: group {k + 1} buckled, group {k + 2} not: predicted "
                f"{w.predicted.lo_kpa:.3f}-{w.predicted.hi_kpa:.3f} kPa, with the +-{m:.1f} % "
                f"margin {b.lo_kpa:.3f}-{b.hi_kpa:.3f} kPa{flag}",
                highlight=False,
            )
            if w.grasp is not None:
                flag = "" if w.grasp.selective else "  [red]TOO NARROW[/]"
                console.print(
                    f"     grasp window {k + 1}-{k + 2}: group {k + 1} grasps, group {k + 2} does "
                    f"not: {w.grasp.lo_kpa:.3f}-{w.grasp.hi_kpa:.3f} kPa "
                    f"({plan.grasp_source}){flag}",
                    highlight=False,
                )
    console.print(
        f"Every cell buckled above {plan.all_buckled_above_kpa:.3f} kPa, none below "
        f"{plan.none_buckled_below_kpa:.3f} kPa (margin included).",
        highlight=False,
    )
    console.print(f"Model margin +-{m:.1f} %: {plan.margin.source}.", highlight=False)
    if plan.grasp_source is not None:
        src = (design.actuation.source if design.actuation else None) or "no source given in actuation.source"
        text = f"Grasp pressures: {plan.grasp_source}"
        if "user-supplied" in plan.grasp_source:
            text += f" ({src})"
        if PREDICTED in plan.grasp_source:
            margin = onset_margin()
            text += f"; onsets read with +-{100 * margin.rel:.1f} %, the {margin.source}"
        console.print(text + ".", highlight=False)


@app.command(
    "map",
    epilog=example(
        "sponge-fab map -o build/map.png --design templates/gripper4x2.yaml --h-over-r 0.1 --h-over-r 0.2",
        design=False,
    ),
)
@user_errors
def map_cmd(
    output: Annotated[Path, typer.Option("-o", "--output", metavar="PNG", help="PNG file to write.")] = Path(
        "build/design_space.png"
    ),
    design_file: Annotated[
        Path | None, typer.Option("--design", metavar="DESIGN.yaml", help="Mark this design's cells.")
    ] = None,
    points: Annotated[
        int, typer.Option(metavar="INTEGER", help="Points per curve (10-5000).", min=10, max=5000)
    ] = 200,
    h_over_r: Annotated[
        list[float] | None, typer.Option("--h-over-r", metavar="FLOAT", help="Curves (repeat).")
    ] = None,
    model: ModelOpt = None,
    force: ForceFlag = False,
) -> None:
    """Draw pcr/E against R/L with lobe regions (PNG) and write the data beside it (CSV)."""
    from sponge_fab.analytical.designspace import (
        DEFAULT_H_OVER_R,
        DEFAULT_MODEL,
        design_space,
        plot_map,
        write_csv,
    )
    from sponge_fab.design import load_design

    _check_model(model)
    design = load_design(design_file) if design_file else None
    hr = tuple(h_over_r) if h_over_r else DEFAULT_H_OVER_R
    if any(not 0 < v < 1 for v in hr):
        raise DesignError(f"--h-over-r = {list(hr)}: each value must lie in (0, 1)")
    chosen = model or (design.model if design else None)
    kwargs: dict[str, Any] = {"model": chosen} if chosen else {}
    if design is not None:
        kwargs.update(d_over_r=design.d / design.R, nu=design.material.nu)
    csv_path = output.with_suffix(".csv")
    check_new_files([output, csv_path], force)  # before any work
    curves = design_space(hr, points=points, **kwargs)
    write_files(
        (output, lambda p: plot_map(curves, p, design, model=chosen or DEFAULT_MODEL)),
        (csv_path, lambda p: write_csv(curves, p)),
        force=force,
    )
    console.print(f"wrote {output} and {csv_path}")
