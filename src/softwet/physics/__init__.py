"""Physics shared by both models: Shuttleworth surface energies, wetting potentials, geometries."""

from softwet.physics.geometry import GEOMETRIES, Axisymmetric, Geometry, Plane, geometry
from softwet.physics.surface import SurfaceEnergies, dg, g
from softwet.physics.wetting import POTENTIALS, VanDerWaals, WettingPotential, wetting_potential

__all__ = ["GEOMETRIES", "POTENTIALS", "Axisymmetric", "Geometry", "Plane", "SurfaceEnergies",
           "VanDerWaals", "WettingPotential", "dg", "g", "geometry", "wetting_potential"]
