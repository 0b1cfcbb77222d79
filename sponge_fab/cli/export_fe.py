"""``sponge-fab export-fe``: a ready-to-run CalculiX / Abaqus buckling deck of the body."""

from __future__ import annotations

from typing import Annotated

import typer

from sponge_fab.choices import FIDELITIES
from sponge_fab.cli.app import DesignFile, OutputDir, app, choice, console, example, user_errors
from sponge_fab.errors import DesignError

DECK_FORMATS = ("calculix", "abaqus")  # sponge_fab.export.fe_deck.FORMATS (checked there too)
DECK_ELEMENTS = ("solid", "shell")  # sponge_fab.export.fe_deck.ELEMENTS


@app.command(
    "export-fe",
    epilog=example(
        "sponge-fab export-fe templates/paper_L36.yaml -o build/deck --periodic --fidelity coarse"
    ),
)
@user_errors
def export_fe_cmd(
    design_file: DesignFile,
    output: OutputDir,
    fmt: Annotated[
        str, typer.Option("--format", metavar=choice(DECK_FORMATS), help="Which program's input deck.")
    ] = "calculix",
    elements: Annotated[
        str,
        typer.Option(
            "--elements",
            metavar=choice(DECK_ELEMENTS),
            help="solid: quadratic tetrahedra of the body; shell: 6-node shells on the shell model's "
            "mid-surface mesh (side walls clamped).",
        ),
    ] = "solid",
    periodic: Annotated[
        bool, typer.Option("--periodic", help="2x2 periodic cell, no walls (solid decks only).")
    ] = False,
    fidelity: Annotated[
        str, typer.Option("--fidelity", metavar=choice(FIDELITIES), help="Mesh level.")
    ] = "default",
) -> None:
    """Mesh the body (quadratic tetrahedra) or its mid-surface (6-node shells) and write a buckling
    deck (buckle.inp + README.md)."""
    from sponge_fab.design import load_design
    from sponge_fab.export.atomic import (
        SCHEMA,  # not export.manifest: that imports the CAD kernel
        atomic_output_dir,
        check_output_dir,
        write_manifest,
    )
    from sponge_fab.export.fe_deck import ELEMENTS, FORMATS, Deck, build_deck, readme_text, write_deck
    from sponge_fab.export.fe_shell_deck import (
        PERIODIC_REFUSAL,
        ShellDeck,
        build_shell_deck,
        shell_readme_text,
        write_shell_deck,
    )

    if fmt not in FORMATS:
        raise DesignError(f"--format = {fmt!r}: must be one of {', '.join(FORMATS)}")
    if elements not in ELEMENTS:
        raise DesignError(f"--elements = {elements!r}: must be one of {', '.join(ELEMENTS)}")
    if elements == "shell" and periodic:
        raise DesignError(PERIODIC_REFUSAL)
    if fidelity not in FIDELITIES:
        raise DesignError(f"--fidelity = {fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    check_output_dir(output, protect=(design_file,))
    design = load_design(design_file)
    deck: Deck | ShellDeck
    if elements == "shell":
        deck, kind = build_shell_deck(design, fidelity), "6-node shells"
    else:
        deck, kind = build_deck(design, fidelity, periodic), "quadratic tetrahedra"
    with atomic_output_dir(output, protect=(design_file,)) as tmp:
        if isinstance(deck, ShellDeck):
            write_shell_deck(deck, tmp / "buckle.inp", fmt)
            (tmp / "README.md").write_text(shell_readme_text(deck, fmt))
        else:
            write_deck(deck, tmp / "buckle.inp", fmt)
            (tmp / "README.md").write_text(readme_text(deck, fmt))
        write_manifest(
            tmp,
            {
                "schema": SCHEMA,  # an earlier deck folder may be replaced (export/atomic.py)
                "command": "export-fe",
                "design": design.name,
                "format": fmt,
                "elements": elements,
                "periodic": periodic,
                "fidelity": fidelity,
                "nodes": len(deck.nodes),
                "elements_count": len(deck.elements),
                "p_ref_mpa": deck.p_ref_mpa,
            },
        )
    console.print(
        f"{design.name}: {fmt} deck, {len(deck.elements)} {kind}, {len(deck.nodes)} nodes, "
        f"p_ref {1000 * deck.p_ref_mpa:.4g} kPa -> {output}/buckle.inp",
        highlight=False,
    )
