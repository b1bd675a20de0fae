"""Mesoscopic wetting potentials f(h, lam) (sec:meso), each written once.

A potential is a subclass of WettingPotential that writes its density f(h, lam) once
(``density``, in terms of named coefficients and an array namespace: numpy or sympy). Everything
else is derived from that one expression: the values, df/dh, df/dlam, d2f/dh2 (by sympy, cached
per class), the mesoscopic surface-chemical potential mu (eq:meso-mu) and surface tension Upsilon
(eq:meso-upsilon), and the discrete energy of the mesoscopic model (softwet.meso.energy), which
builds its equations from the same ``density``.

The paper's potential (VanDerWaals, eq:fhlambda):
f(h, lam) = [5/3 (h_a/h)^2 - 2/3 (h_a/h)^5] [gamma_LV (cos theta_Y^0 - 1) + (gamma_SV^1 -
gamma_SL^1) g(lam)], built so that gamma_SV(lam) = gamma_LV + gamma_SL(lam) + f(h_a, lam) for
every lam (eq:consistency) and df/dh = 0 at h = h_a.

Adding a potential: a subclass with ``name``, ``coefficients`` and ``density``, registered in
POTENTIALS; it must satisfy eq:consistency (tests/physics/test_wetting.py checks every
registered potential).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any, ClassVar

import numpy as np

from softwet.errors import ParameterError
from softwet.physics.codegen import lambdify
from softwet.physics.surface import SurfaceEnergies, g


def shape(h: Any, h_a: Any) -> Any:
    """Thickness dependence 5/3 (h_a/h)^2 - 2/3 (h_a/h)^5 of eq:fhlambda (equals 1 at h = h_a)."""
    s = h_a / h
    return 5 * s**2 / 3 - 2 * s**5 / 3


@cache
def _derivatives(cls: type[WettingPotential]) -> dict[str, Any]:
    """f and its derivatives as numpy functions of (h, lam, *coefficients), built once per class."""
    import sympy as sp

    h, lam = sp.symbols("h lam", positive=True)
    c = {k: sp.Symbol(k, real=True) for k in cls.coefficients}
    f = cls.density(h, lam, c, sp)
    exprs = {"f": f, "df_dh": sp.diff(f, h), "df_dlam": sp.diff(f, lam),
             "d2f_dh2": sp.diff(f, h, 2)}
    args = (h, lam, *c.values())
    return {k: lambdify(args, e) for k, e in exprs.items()}


@dataclass(frozen=True)
class WettingPotential:
    """Base class: a wetting potential f(h, lam) for given surface energies and h_a.

    Subclasses define ``density(h, lam, c, xp)`` (c: the coefficient values or symbols by name,
    xp: numpy or sympy) and list the coefficient names in ``coefficients``; every coefficient is
    a property of this object (``coefficient_values``).
    """

    surface: SurfaceEnergies
    h_a: float = 1e-3

    name: ClassVar[str] = ""
    coefficients: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.h_a) and self.h_a > 0):
            raise ParameterError("h_a", self.h_a, "a finite value > 0")

    @staticmethod
    def density(h: Any, lam: Any, c: Mapping[str, Any], xp: Any = np) -> Any:
        raise NotImplementedError

    def coefficient_values(self) -> dict[str, float]:
        """The coefficients of ``density`` for this surface and h_a."""
        s = self.surface
        known = {"h_a": self.h_a, "gamma_LV": s.gamma_LV, "cos_theta_Y0": s.cos_theta_Y0,
                 "dgamma1": s.dgamma1, "gamma_SL0": s.gamma_SL0, "gamma_SL1": s.gamma_SL1,
                 "gamma_SV1": s.gamma_SV1}
        return {k: known[k] for k in self.coefficients}

    def _eval(self, what: str, h: Any, lam: Any) -> Any:
        fun = _derivatives(type(self))[what]
        out = fun(h, lam, *self.coefficient_values().values())
        shape_ = np.broadcast(h, lam).shape
        return np.broadcast_to(out, shape_) if shape_ else float(out)

    def __call__(self, h: Any, lam: Any) -> Any:
        return self.density(h, lam, self.coefficient_values(), np)

    def df_dh(self, h: Any, lam: Any) -> Any:
        return self._eval("df_dh", h, lam)

    def df_dlam(self, h: Any, lam: Any) -> Any:
        return self._eval("df_dlam", h, lam)

    def d2f_dh2(self, h: Any, lam: Any) -> Any:
        """Curvature in h (negative: a flat film of that thickness is spinodally unstable)."""
        return self._eval("d2f_dh2", h, lam)

    def mu(self, h: Any, lam: Any) -> Any:
        """Mesoscopic surface-chemical potential lam^2 d/dlam [gamma_SL + f] (eq:meso-mu)."""
        return self.surface.mu_SL(lam) + lam**2 * self.df_dlam(h, lam)

    def Upsilon(self, h: Any, lam: Any) -> Any:
        """Mesoscopic surface tension gamma_SL + f + lam d/dlam [gamma_SL + f] (eq:meso-upsilon)."""
        return self.surface.gamma_SL(lam) + self(h, lam) + self.mu(h, lam) / lam


@dataclass(frozen=True)
class VanDerWaals(WettingPotential):
    """The paper's regularised van der Waals potential with stretch dependence (eq:fhlambda)."""

    name: ClassVar[str] = "vdw"
    coefficients: ClassVar[tuple[str, ...]] = ("h_a", "gamma_LV", "cos_theta_Y0", "dgamma1")

    @staticmethod
    def density(h: Any, lam: Any, c: Mapping[str, Any], xp: Any = np) -> Any:
        """eq:fhlambda: shape(h) [gamma_LV (cos theta_Y^0 - 1) + (gamma_SV^1 - gamma_SL^1) g(lam)]."""
        amplitude = c["gamma_LV"] * (c["cos_theta_Y0"] - 1) + c["dgamma1"] * g(lam, xp)
        return shape(h, c["h_a"]) * amplitude


#: the potentials by name (MesoParams.potential)
POTENTIALS: dict[str, type[WettingPotential]] = {VanDerWaals.name: VanDerWaals}


def wetting_potential(surface: SurfaceEnergies, h_a: float, name: str = "vdw"
                      ) -> WettingPotential:
    """The potential ``name`` (a key of POTENTIALS) for these surface energies and h_a."""
    if name not in POTENTIALS:
        raise ParameterError("potential", name, "one of " + ", ".join(POTENTIALS))
    return POTENTIALS[name](surface, h_a)
