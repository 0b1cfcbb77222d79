"""sponge-fab: design, fabricate and validate inflatable soft porous metamaterials (SPoNGe).

The pipeline is one-way: design -> geometry -> molds -> mesh -> solve -> report.
Internal units everywhere: mm, N, MPa (= N/mm^2); pressures are shown to users in kPa.

The Python API (README "Python API"): :func:`load_design`, :func:`predict`, :func:`validate` and
:func:`build` (see :mod:`sponge_fab.api`); ``BuildOptions``, ``BuildResult`` and ``FEResult`` are
loaded on first use.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"  # the one version source (pyproject reads it)

from sponge_fab.api import build, load_design, predict, validate  # noqa: E402

if TYPE_CHECKING:
    from sponge_fab.build import BuildOptions, BuildResult
    from sponge_fab.design import Design
    from sponge_fab.solve import FEResult

_LAZY = {
    "BuildOptions": "sponge_fab.build",
    "BuildResult": "sponge_fab.build",
    "Design": "sponge_fab.design",
    "FEResult": "sponge_fab.solve",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sponge_fab' has no attribute {name!r}")


class _Package(types.ModuleType):
    """Keeps ``sponge_fab.build`` the function: importing the submodule ``sponge_fab.build`` (the
    pipeline's module) would otherwise set the package's attribute to that module. Code that wants
    the module uses ``importlib.import_module("sponge_fab.build")`` or ``from sponge_fab.build import``."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "build" and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

__all__ = [
    "BuildOptions",
    "BuildResult",
    "Design",
    "FEResult",
    "__version__",
    "build",
    "load_design",
    "predict",
    "validate",
]
