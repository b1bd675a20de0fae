"""softwet: liquid drops on soft elastic solids with a stretch-dependent surface energy.

``softwet.meso`` (the mesoscopic gradient-dynamics model), ``softwet.macro`` (the neo-Hookean
model), ``softwet.plots``, ``softwet.compare`` and ``softwet.sweep`` load on first use, and so do
``softwet.units`` with the package's pint registry ``softwet.ureg`` and ``softwet.Q_``
(quantities with units, docs/units.md).
"""

import importlib
from typing import Any

from softwet.errors import ConvergenceError, ParameterError
from softwet.physics import SurfaceEnergies, VanDerWaals, WettingPotential

__version__ = "0.1.0"
__all__ = ["ConvergenceError", "ParameterError", "SurfaceEnergies", "VanDerWaals",
           "WettingPotential"]
_SUBPACKAGES = ("meso", "macro", "plots", "compare", "sweep", "analysis", "io", "reproduce",
                "units", "fit", "explore")


def __getattr__(name: str) -> Any:
    """The subpackages, imported on first use (``softwet.meso.equilibrium(...)``)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f"softwet.{name}")
    if name in ("ureg", "Q_"):  # pint loads here, not with softwet
        return getattr(importlib.import_module("softwet.units"), name)
    raise AttributeError(f"module 'softwet' has no attribute {name!r}")
