"""The geometry seam: what both models' energies need to know about the shape of the problem.

A geometry is one object. Each model's energy consumes it and nothing else geometric:

* ``measure(s, xp)``: the factor of the integration measure at the in-plane position s (the
  current x in the Eulerian meso model, the reference X in the Lagrangian neo-Hookean bulk): 1
  in the plane, where everything is per unit length of the ridge;
* ``out_of_plane_stretch(X, x, xp)``: the stretch normal to the computed plane of a material
  point with reference and current in-plane positions X and x: 1 in plane strain;
* ``area_stretch(lam, X, x, xp)``: the area stretch of the surface, lam (eq:stretch) times the
  out-of-plane stretch: lam in the plane, where the surface energies gamma(lam) depend on the
  one stretch (eq:rheology);
* ``bulk_invariants(F, X, x, xp)``: I_1 - 3 and det of the 3D deformation gradient of the
  substrate from its in-plane part F (the neo-Hookean energy, eq:Echi): tr F F^T - 2 and det F
  in plane strain;
* ``nodal_weights(x)``: lumped quadrature weights of piecewise-linear fields on nodes x
  (liquid volume, Winkler energy, mass matrix of the dynamics), homogeneous of degree
  ``dimension`` in x (1 in the plane, 2 around an axis: a dilated mesh scales them so);
* the elements of a 1D mesh (the meso energy and its thin-film flux): ``element_measure(xa,
  xb, xp)``, the mean of the measure over the element [xa, xb], and ``element_average(fa, fb,
  xa, xb, xp)``, the quadrature per unit length of a field linear on it with end values fa, fb,
  the element's share of ``nodal_weights`` (so that the wetting energy and the liquid volume
  are summed by the same weights);
* the drop's cap: ``cap_volume``, ``cap_surface``, ``cap_half_width``, ``cap_height`` and the
  Laplace pressure ``laplace_pressure`` of a circular cap (plane) meeting the base at angle theta;
* the substrate: ``prestretch(lam, poisson)``, the area stretch and the thickness stretch of
  the prestretched flat substrate (uniaxial in plane strain, equibiaxial around an axis; the
  thickness stretch of a compressible substrate, Poisson ratio < 1/2, from
  ``thickness_stretch``);
  ``substrate_extent(width)``, the reference extent from the symmetry line or axis; and
  ``mirrored``, whether that half is mirrored to make the whole.

Functions taking ``xp`` work on numpy arrays, sympy symbols and NGSolve coefficient functions
alike (the meso energy is built symbolically, the neo-Hookean one in NGSolve), so each
geometry's formulas are written once. Adding a geometry means adding a subclass here and
registering it in GEOMETRIES.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from softwet.errors import ParameterError


class Geometry:
    """Interface of a geometry (see the module docstring); instances are stateless."""

    name: ClassVar[str] = ""
    mirrored: ClassVar[bool] = True
    #: nodal_weights((1 + e) x) = (1 + e)^dimension nodal_weights(x)
    dimension: ClassVar[int] = 1

    def measure(self, s: Any, xp: Any = np) -> Any:
        raise NotImplementedError

    def element_measure(self, xa: Any, xb: Any, xp: Any = np) -> Any:
        """Mean of the measure over the element [xa, xb]."""
        raise NotImplementedError

    def element_average(self, fa: Any, fb: Any, xa: Any, xb: Any, xp: Any = np) -> Any:
        """Lumped quadrature per unit length of the field linear on [xa, xb] with end values fa,
        fb: dx times this, summed over the elements, is sum(nodal_weights(x) * f)."""
        raise NotImplementedError

    def prestretch(self, lam: float, poisson: float = 0.5) -> tuple[float, float]:
        raise NotImplementedError

    def substrate_extent(self, width: float) -> float:
        raise NotImplementedError

    def out_of_plane_stretch(self, X: Any, x: Any, xp: Any = np) -> Any:
        raise NotImplementedError

    def area_stretch(self, lam: Any, X: Any, x: Any, xp: Any = np) -> Any:
        return lam * self.out_of_plane_stretch(X, x, xp)

    def nodal_weights(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def cap_volume(self, r: float, theta: float) -> float:
        raise NotImplementedError

    def bulk_invariants(self, F: Any, X: Any, x: Any, xp: Any) -> tuple[Any, Any]:
        raise NotImplementedError

    def cap_surface(self, r: float, theta: float) -> float:
        raise NotImplementedError

    def laplace_pressure(self, gamma_LV: Any, r: Any, theta: Any, xp: Any = math) -> Any:
        raise NotImplementedError

    def cap_half_width(self, volume: float, theta: float) -> float:
        """Half-width of the cap of ``volume`` at angle theta (rad)."""
        raise NotImplementedError

    def cap_height(self, x: np.ndarray, r: float, theta: float) -> np.ndarray:
        """Height of the circular cap of half-width r at angle theta (rad) above its base (<= 0
        outside it): sqrt(rho^2 - x^2) - rho cos theta, rho = r / sin theta."""
        rho = r / math.sin(theta)
        return np.sqrt(np.maximum(rho**2 - np.asarray(x) ** 2, 0.0)) - rho * math.cos(theta)

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other)

    def __hash__(self) -> int:
        return hash(type(self))


class Plane(Geometry):
    """The paper's geometry: a 2D drop (a liquid ridge) on a plane-strain substrate."""

    name: ClassVar[str] = "plane"
    mirrored: ClassVar[bool] = True

    def measure(self, s: Any, xp: Any = np) -> Any:
        return 1

    def element_measure(self, xa: Any, xb: Any, xp: Any = np) -> Any:
        return 1

    def element_average(self, fa: Any, fb: Any, xa: Any, xb: Any, xp: Any = np) -> Any:
        """The trapezoidal rule (fa + fb) / 2."""
        return (fa + fb) / 2

    def prestretch(self, lam: float, poisson: float = 0.5) -> tuple[float, float]:
        """Uniaxial in plane strain: area stretch lam, thickness 1 / lam (incompressible), or
        the compressible thickness stretch of ``thickness_stretch`` (Poisson ratio < 1/2)."""
        return lam, (1 / lam if poisson == 0.5 else thickness_stretch(lam, poisson))

    def substrate_extent(self, width: float) -> float:
        """The half width: the substrate is X in [-width/2, width/2]."""
        return width / 2

    def out_of_plane_stretch(self, X: Any, x: Any, xp: Any = np) -> Any:
        return 1

    def area_stretch(self, lam: Any, X: Any, x: Any, xp: Any = np) -> Any:
        return lam

    def cap_half_width(self, volume: float, theta: float) -> float:
        return math.sqrt(volume / self.cap_volume(1.0, theta))

    def nodal_weights(self, x: np.ndarray) -> np.ndarray:
        """Trapezoidal (lumped) weights: sum(w * h) is the integral of the linear interpolant."""
        dx = np.diff(x)
        w = np.zeros_like(x)
        w[:-1] += dx / 2
        w[1:] += dx / 2
        return w

    def cap_volume(self, r: float, theta: float) -> float:
        """Area of a circular cap of half-width r meeting the base at angle theta (rad)."""
        return r**2 * (theta - math.sin(theta) * math.cos(theta)) / math.sin(theta) ** 2

    def cap_surface(self, r: float, theta: float) -> float:
        """Length of the cap's arc, 2 rho theta (the liquid-vapour surface per unit length)."""
        return 2 * r * theta / math.sin(theta)

    def bulk_invariants(self, F: Any, X: Any, x: Any, xp: Any) -> tuple[Any, Any]:
        """Plane strain: I_1 - 3 = tr F F^T - 2, J = det F."""
        return xp.InnerProduct(F, F) - 2, xp.Det(F)

    def laplace_pressure(self, gamma_LV: Any, r: Any, theta: Any, xp: Any = math) -> Any:
        """gamma_LV / rho = gamma_LV sin(theta) / r (one principal curvature)."""
        return gamma_LV * xp.sin(theta) / r


class Axisymmetric(Geometry):
    """A round drop on a substrate symmetric about the axis s = 0 (issue 13): s is the radius.
    Both models support it (docs/macro.md and docs/meso.md, "Axisymmetric drops").
    """

    name: ClassVar[str] = "axisymmetric"
    mirrored: ClassVar[bool] = False
    dimension: ClassVar[int] = 2

    def measure(self, s: Any, xp: Any = np) -> Any:
        """2 pi s: the circumference of the circle of radius s."""
        return 2 * math.pi * s

    def element_measure(self, xa: Any, xb: Any, xp: Any = np) -> Any:
        """pi (xa + xb): the integral of 2 pi s over [xa, xb] divided by its length."""
        return math.pi * (xa + xb)

    def element_average(self, fa: Any, fb: Any, xa: Any, xb: Any, xp: Any = np) -> Any:
        """The element's share of nodal_weights per unit length: each end takes the annulus
        between it and the midpoint m, pi (m^2 - xa^2) and pi (xb^2 - m^2), i.e.
        pi [(3 xa + xb) fa + (xa + 3 xb) fb] / 4."""
        return math.pi * ((3 * xa + xb) * fa + (xa + 3 * xb) * fb) / 4

    def prestretch(self, lam: float, poisson: float = 0.5) -> tuple[float, float]:
        """Equibiaxial (lam in every direction of the surface; a uniaxial stretch would break
        the symmetry): area stretch lam^2, thickness 1 / lam^2 (incompressible), or the
        compressible thickness stretch of ``thickness_stretch`` (Poisson ratio < 1/2)."""
        return lam**2, (lam**-2 if poisson == 0.5 else thickness_stretch(lam**2, poisson))

    def substrate_extent(self, width: float) -> float:
        """The cylinder's radius: r in [0, width] (W = H = 8R by default, as in the plane)."""
        return width

    def out_of_plane_stretch(self, X: Any, x: Any, xp: Any = np) -> Any:
        """The hoop stretch x / X of the circle through the material point."""
        return x / X

    def nodal_weights(self, x: np.ndarray) -> np.ndarray:
        """Lumped weights on 2 pi r dr: the exact area of each node's annulus between the
        element midpoints, ``pi (m_+^2 - m_-^2)`` (``pi m_1^2`` on the axis), the dual cells of the
        plane's trapezoidal rule. sum(w * h) is exact for constants and second order for the
        linear interpolant (the hat-function weights would be exact there); with these, the
        discrete Laplace law of a thin-film drop telescopes to the sphere's at the element
        midpoints, as the trapezoid's does to the circle's: theta_L of the mesoscopic model moved
        by 0.012 deg from the default mesh to 4x finer with hat weights, by 1.5e-4 deg with
        these (docs/meso.md, "Axisymmetric drops")."""
        a, b = x[:-1], x[1:]
        m2 = ((a + b) / 2) ** 2
        w = np.zeros_like(x)
        w[:-1] += m2 - a**2
        w[1:] += b**2 - m2
        return math.pi * w

    def cap_volume(self, r: float, theta: float) -> float:
        """Volume of a spherical cap of contact radius r at angle theta (rad):
        pi h (3 r^2 + h^2) / 6 with the apex height h = r (1 - cos theta) / sin theta."""
        h = r * (1 - math.cos(theta)) / math.sin(theta)
        return math.pi * h * (3 * r**2 + h**2) / 6

    def cap_half_width(self, volume: float, theta: float) -> float:
        return (volume / self.cap_volume(1.0, theta)) ** (1 / 3)

    def cap_surface(self, r: float, theta: float) -> float:
        """Area of the spherical cap, 2 pi rho^2 (1 - cos theta), rho = r / sin theta."""
        return 2 * math.pi * (r / math.sin(theta)) ** 2 * (1 - math.cos(theta))

    def bulk_invariants(self, F: Any, X: Any, x: Any, xp: Any) -> tuple[Any, Any]:
        """The 3D deformation gradient is diag(F, x / X) (meridional plane, hoop):
        I_1 - 3 = tr F F^T + (x / X)^2 - 3, J = det F x / X."""
        hoop = self.out_of_plane_stretch(X, x, xp)
        return xp.InnerProduct(F, F) + hoop**2 - 3, xp.Det(F) * hoop

    def laplace_pressure(self, gamma_LV: Any, r: Any, theta: Any, xp: Any = math) -> Any:
        """2 gamma_LV / rho = 2 gamma_LV sin(theta) / r (two equal principal curvatures)."""
        return 2 * gamma_LV * xp.sin(theta) / r


def thickness_stretch(a: float, poisson: float) -> float:
    """Thickness stretch t of a compressible substrate whose surface is stretched by the area
    stretch a (lam in plane strain, lam^2 equibiaxially), free of traction on its faces.

    The compressible neo-Hookean energy of the neo-Hookean model (softwet.macro.model,
    ``energy_densities``) with the pressure eliminated is W = G/2 (I_1 - 3) - G (J - 1) +
    Lambda'/2 (J - 1)^2, Lambda' = G / (1 - 2 nu), J = a t; with F = diag(in-plane stretches,
    t), sigma_zz = 0 reads G t = p a with p = G - Lambda' (J - 1), i.e.
    t = a (G + Lambda') / (G + Lambda' a^2) = 2 (1 - nu) a / (1 - 2 nu + a^2), which tends to
    the incompressible 1 / a as nu -> 1/2 (docs/macro.md, Compressible substrates).
    """
    if not 0 <= poisson <= 0.5:
        raise ParameterError("poisson", poisson, "0 <= poisson <= 0.5")
    return 2 * (1 - poisson) * a / (1 - 2 * poisson + a**2)


#: the geometries by name (``geometry=`` in both models)
GEOMETRIES: dict[str, Geometry] = {g.name: g for g in (Plane(), Axisymmetric())}


def geometry(name: str | Geometry) -> Geometry:
    """The geometry called ``name`` (or ``name`` itself if it is one)."""
    if isinstance(name, Geometry):
        return name
    if name not in GEOMETRIES:
        raise ParameterError("geometry", name, "one of " + ", ".join(GEOMETRIES))
    return GEOMETRIES[name]
