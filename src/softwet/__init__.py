"""softwet: liquid drops on soft elastic solids with a stretch-dependent surface energy."""

from softwet.errors import ConvergenceError, ParameterError
from softwet.physics import SurfaceEnergies, WettingPotential

__version__ = "0.1.0"
__all__ = ["SurfaceEnergies", "WettingPotential", "ParameterError", "ConvergenceError"]
