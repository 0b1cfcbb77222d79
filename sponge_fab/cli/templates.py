"""``sponge-fab templates`` (the bundled designs) and ``sponge-fab new`` (copy one to start from)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Annotated

import typer
import yaml

from sponge_fab.cli.app import ForceFlag, app, console, example, user_errors, write_files
from sponge_fab.errors import DesignError


def template_files() -> dict[str, str]:
    """The bundled design templates: name -> YAML text (``sponge_fab/templates/*.yaml``)."""
    folder = resources.files("sponge_fab") / "templates"
    return {
        p.name[:-5]: p.read_text()
        for p in sorted(folder.iterdir(), key=lambda p: p.name)
        if p.name.endswith(".yaml")
    }


@app.command("templates", epilog=example("sponge-fab templates", design=False))
@user_errors
def templates_cmd() -> None:
    """List the bundled design templates (name and description)."""
    for name, text in template_files().items():
        desc = " ".join(str(yaml.safe_load(text).get("description", "")).split())
        console.print(f"{name:12s} {desc}", highlight=False, soft_wrap=True)


@app.command("new", epilog=example("sponge-fab new gripper4x2 -o my.yaml", design=False))
@user_errors
def new_cmd(
    template: Annotated[
        str,
        typer.Argument(
            metavar="TEMPLATE", help="Template name (see `templates`).", show_default=False, hidden=True
        ),
    ],
    output: Annotated[
        Path,
        typer.Option(
            "-o",
            "--output",
            metavar="NEW.yaml",
            help="Design file to write (an existing file is kept unless --force).",
        ),
    ],
    force: ForceFlag = False,
) -> None:
    """Copy the bundled TEMPLATE to a new design file to start from."""
    files = template_files()
    name = template.removesuffix(".yaml")
    if name not in files:
        raise DesignError(f"template {template!r}: unknown; known: {', '.join(files)}")
    write_files((output, lambda p: p.write_text(files[name])), force=force)
    console.print(
        f"wrote {output} (from template {name}); build it with: sponge-fab build {output}",
        highlight=False,
        soft_wrap=True,
    )
