"""sponge-fab: design, fabricate and validate inflatable soft porous metamaterials (SPoNGe).

The pipeline is one-way: design -> geometry -> molds -> mesh -> solve -> report.
Internal units everywhere: mm, N, MPa (= N/mm^2); pressures are shown to users in kPa.

The Python API (README "Python API"): :func:`load_design`, :func:`predict`, :func:`validate` and
:func:`build` (see :mod:`sponge_fab.api`); ``BuildOptions``, ``BuildResult`` and ``FEResult`` are
loaded on first use.
"""

from __future__ import annotations

import sys

from sponge_fab._lazy import lazy_getattr

__version__ = "0.1.0"  # the one version source (pyproject reads it)

# Nothing is imported here beyond sys and the import-free _lazy: the command line installs its
# Ctrl-C / SIGTERM handlers right after this package loads (sponge_fab.cli.signals), so the window
# before them stays tiny.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

    from sponge_fab.api import build, load_design, predict, validate
    from sponge_fab.build import BuildOptions, BuildResult
    from sponge_fab.design import Design
    from sponge_fab.solve import FEResult

_LAZY = {
    "build": "sponge_fab.api",
    "load_design": "sponge_fab.api",
    "predict": "sponge_fab.api",
    "validate": "sponge_fab.api",
    "BuildOptions": "sponge_fab.build",
    "BuildResult": "sponge_fab.build",
    "Design": "sponge_fab.design",
    "FEResult": "sponge_fab.solve",
}


__getattr__ = lazy_getattr(__name__, _LAZY)


class _Package(type(sys)):  # type: ignore[misc]  # the module type
    """Keeps ``sponge_fab.build`` the function: importing the submodule ``sponge_fab.build`` (the
    pipeline's module) would otherwise set the package's attribute to that module. Code that wants
    the module uses ``importlib.import_module("sponge_fab.build")`` or ``from sponge_fab.build import``."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "build" and isinstance(value, type(sys)):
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
