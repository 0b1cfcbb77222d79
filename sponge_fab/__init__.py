"""sponge-fab: design, fabricate and validate inflatable soft porous metamaterials (SPoNGe).

The pipeline is one-way: design -> geometry -> molds -> mesh -> solve -> report.
Internal units everywhere: mm, N, MPa (= N/mm^2); pressures are shown to users in kPa.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"
__all__ = ["Design", "load_design", "__version__"]


def __getattr__(name: str) -> Any:
    # Imported on first use, so that the command line can take over Ctrl-C before anything heavy
    # is imported (see sponge_fab.cli.signals).
    if name in ("Design", "load_design"):
        from sponge_fab import design

        return getattr(design, name)
    raise AttributeError(f"module 'sponge_fab' has no attribute {name!r}")
