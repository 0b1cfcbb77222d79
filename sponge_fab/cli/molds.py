"""``sponge-fab molds DESIGN -o OUT``: print-ready casting molds beside the body, with the pours,
the amounts of elastomer and the casting steps (``OUT/manifest.json``, ``OUT/casting.md``)."""

from __future__ import annotations

from typing import Annotated

import typer

from sponge_fab.choices import STRATEGY_NAMES
from sponge_fab.cli.app import DesignFile, OutputDir, app, choice, console, example, user_errors
from sponge_fab.profiles import profile_names


@app.command(
    "molds", epilog=example("sponge-fab molds templates/gripper4x2.yaml -o build/molds --process resin")
)
@user_errors
def molds_cmd(
    design_file: DesignFile,
    output: OutputDir,
    process: Annotated[
        str | None,
        typer.Option(
            "--process",
            metavar=choice(profile_names()),
            help="Process profile (default: the design's `process`).",
        ),
    ] = None,
    strategy: Annotated[
        str | None,
        typer.Option(
            "--strategy", metavar=choice(STRATEGY_NAMES), help="Casting strategy (default two-pour)."
        ),
    ] = None,
) -> None:
    """Write the body and its two-part casting molds (STL, 3MF, print-oriented), checked."""
    from sponge_fab.design import load_design
    from sponge_fab.export.atomic import check_output_dir

    design = load_design(design_file)
    check_output_dir(output, protect=(design_file,))  # before any work
    from sponge_fab.casting.layout import check_moldable
    from sponge_fab.profiles import load_profile

    check_moldable(design, load_profile(process or design.process))  # before any CAD
    from sponge_fab.casting import DEFAULT_STRATEGY  # the mesh kernel: imported only when needed
    from sponge_fab.casting.export import CASTING_TEXT, export_molds, plan

    strategy = strategy or DEFAULT_STRATEGY
    manifest, molds, checks = export_molds(design, output, process, strategy)
    for part in manifest.parts:
        for name in part.files.values():
            console.print(f"wrote {output / name}", highlight=False, soft_wrap=True)
    for pour in molds.pours:
        m = plan.mix(pour, design, molds.profile)
        console.print(
            f"pour {pour.name}: mix {m['mix_g']:.1f} g ({m['mix_ml']:.1f} mL) of {design.material.name}",
            highlight=False,
            soft_wrap=True,
        )
    counts = {s: sum(c.status == s for c in checks) for s in ("pass", "warn", "fail")}
    console.print(
        f"checks: {counts['pass']} pass, {counts['warn']} warn, {counts['fail']} fail; steps: "
        f"{output / CASTING_TEXT}",
        highlight=False,
        soft_wrap=True,
    )
    for c in checks:
        if c.status == "warn":
            console.print(
                f"warning: {c.name} {c.subject}: {c.value:g} (limit {c.limit:g}) {c.detail}",
                highlight=False,
                soft_wrap=True,
            )
