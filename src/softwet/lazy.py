"""Package attributes that import their module on first use (PEP 562), so that importing a
package stays cheap: ``__getattr__ = lazy_exports(__name__, {"name": "module", ...})``."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, exports: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` serving ``name`` from ``package.<exports[name]>`` (a full module
    path if it contains a dot)."""
    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = exports[name]
        return getattr(importlib.import_module(module if "." in module else f"{package}.{module}"),
                       name)

    return __getattr__
