"""A package's names loaded on first use (PEP 562), so that importing the package stays light."""

from __future__ import annotations

TYPE_CHECKING = False  # typing is not imported at run time: the package's import stays tiny
if TYPE_CHECKING:
    from collections.abc import Callable
    from typing import Any


def lazy_getattr(package: str, table: dict[str, str]) -> Callable[[str], Any]:
    """The module ``__getattr__`` of ``package``: each name in ``table`` is read from the module
    the table gives for it when first asked for."""

    def __getattr__(name: str) -> Any:
        if name in table:
            import importlib

            return getattr(importlib.import_module(table[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
