"""``sponge-fab body DESIGN -o OUT``: the body as STEP, STL and 3MF, with ``OUT/manifest.json``."""

from __future__ import annotations

from sponge_fab.cli.app import DesignFile, OutputDir, app, console, example, user_errors


@app.command("body", epilog=example("sponge-fab body templates/gripper4x2.yaml -o build/body"))
@user_errors
def body_cmd(
    design_file: DesignFile,
    output: OutputDir,
) -> None:
    """Write the body (STEP, binary STL, 3MF) and manifest.json, all checked as volumes.

    Each cell's analytical pcr and lobe count go into the files' metadata and the manifest."""
    from sponge_fab.analytical import predict
    from sponge_fab.design import load_design
    from sponge_fab.export.atomic import check_output_dir

    design = load_design(design_file)
    check_output_dir(output, protect=(design_file,))  # before any work
    from sponge_fab.export import export_body, predictions_cell_data  # the CAD kernel

    manifest = export_body(design, output, predictions_cell_data(predict(design), "analytical"))
    d = manifest.derived
    for part in manifest.parts:
        for name in part.files.values():
            console.print(f"wrote {output / name}", highlight=False, soft_wrap=True)
    console.print(
        f"body {d['body_volume_mm3'] / 1e3:.2f} cm³ ({d['elastomer_mass_g']:.1f} g of "
        f"{design.material.name}), cavity {d['cavity_volume_mm3'] / 1e3:.2f} cm³; manifest: "
        f"{output / 'manifest.json'}",
        highlight=False,
        soft_wrap=True,
    )
