"""Surface physics shared by both models: Shuttleworth surface energies and the wetting potential."""

from softwet.physics.surface import SurfaceEnergies, dg, g
from softwet.physics.wetting import WettingPotential

__all__ = ["SurfaceEnergies", "WettingPotential", "g", "dg"]
