"""softwet: liquid drops on soft elastic solids with a stretch-dependent surface energy.

``softwet.meso`` (the mesoscopic gradient-dynamics model), ``softwet.macro`` (the neo-Hookean
model), ``softwet.plots``, ``softwet.compare`` and ``softwet.sweep`` load on first use.
"""

import importlib
from typing import Any

from softwet.errors import ConvergenceError, ParameterError
from softwet.physics import SurfaceEnergies, VanDerWaals, WettingPotential

__version__ = "0.1.0"
__all__ = ["ConvergenceError", "ParameterError", "SurfaceEnergies", "VanDerWaals",
           "WettingPotential"]
_SUBPACKAGES = ("meso", "macro", "plots", "compare", "sweep", "analysis", "io", "reproduce")


def __getattr__(name: str) -> Any:
    """The subpackages, imported on first use (``softwet.meso.equilibrium(...)``)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f"softwet.{name}")
    raise AttributeError(f"module 'softwet' has no attribute {name!r}")
