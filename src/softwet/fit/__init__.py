"""Fitting model parameters (the Shuttleworth coefficients gamma_SV1, gamma_SL1, ...) to measured
liquid angles and surface profiles (docs/fitting.md).

``softwet.fit(data, unknowns, ...)`` (this module is callable: it is ``softwet.fit.fit``) returns
a ``FitResult``; ``softwet.fit.load(path)`` reads one back, ``plot_fit`` draws it,
``synthetic`` (and ``clean``) make data from the forward model, ``NonIdentifiableWarning``
flags parameters the data do not determine. The submodules load on first use (no scipy at import).
"""

import sys
import types
from typing import Any

from softwet.lazy import lazy_exports

_EXPORTS = {"fit": "core", "load": "core", "FitResult": "core", "Unknown": "core",
            "NonIdentifiableWarning": "core", "forward_model": "core", "plot_fit": "plot",
            "synthetic": "simulate", "clean": "simulate", "fit_config": "config",
            "MesoForward": "forward", "MacroForward": "forward", "Observation": "forward"}
__all__ = list(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)


class _CallableModule(types.ModuleType):
    """``softwet.fit(...)`` is ``softwet.fit.fit(...)``; ``softwet.fit.load`` stays an attribute."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from softwet.fit.core import fit

        return fit(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
