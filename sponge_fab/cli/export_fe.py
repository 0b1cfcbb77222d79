"""``sponge-fab export-fe``: a ready-to-run CalculiX / Abaqus buckling deck of the body."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from sponge_fab.choices import FIDELITIES
from sponge_fab.cli.app import DesignFile, OutputDir, app, choice, console, example, user_errors
from sponge_fab.errors import DesignError

DECK_FORMATS = ("calculix", "abaqus")  # sponge_fab.export.fe_deck.FORMATS (checked there too)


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
        typer.Option("--elements", metavar="[solid]", help="Element kind: quadratic tetrahedra of the body."),
    ] = "solid",
    periodic: Annotated[bool, typer.Option("--periodic", help="2x2 periodic cell, no walls.")] = False,
    fidelity: Annotated[
        str, typer.Option("--fidelity", metavar=choice(FIDELITIES), help="Mesh level.")
    ] = "default",
) -> None:
    """Mesh the body in quadratic tetrahedra and write a buckling deck (buckle.inp + README.md)."""
    from sponge_fab.design import load_design
    from sponge_fab.export.atomic import MANIFEST_NAME, atomic_output_dir, check_output_dir, list_files
    from sponge_fab.export.fe_deck import ELEMENTS, FORMATS, build_deck, readme_text, write_deck
    from sponge_fab.export.manifest import SCHEMA

    if fmt not in FORMATS:
        raise DesignError(f"--format = {fmt!r}: must be one of {', '.join(FORMATS)}")
    if elements not in ELEMENTS:
        raise DesignError(
            f"--elements = {elements!r}: must be one of {', '.join(ELEMENTS)} "
            "(shell decks are not written yet)"
        )
    if fidelity not in FIDELITIES:
        raise DesignError(f"--fidelity = {fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    check_output_dir(output, protect=(design_file,))
    design = load_design(design_file)
    deck = build_deck(design, fidelity, periodic)
    with atomic_output_dir(output, protect=(design_file,)) as tmp:
        write_deck(deck, tmp / "buckle.inp", fmt)
        (tmp / "README.md").write_text(readme_text(deck, fmt))
        (tmp / MANIFEST_NAME).write_text(
            json.dumps(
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
                    "files": list_files(tmp),
                },
                indent=2,
            )
        )
    console.print(
        f"{design.name}: {fmt} deck, {len(deck.elements)} quadratic tetrahedra, {len(deck.nodes)} nodes, "
        f"p_ref {1000 * deck.p_ref_mpa:.4g} kPa -> {output}/buckle.inp",
        highlight=False,
    )
