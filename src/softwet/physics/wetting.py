"""Mesoscopic wetting potential with stretch dependence (sec:meso).

f(h, lam) = [5/3 (h_a/h)^2 - 2/3 (h_a/h)^5] [gamma_LV (cos theta_Y^0 - 1) + (gamma_SV^1 -
gamma_SL^1) g(lam)]   (eq:fhlambda), built so that gamma_SV(lam) = gamma_LV + gamma_SL(lam) +
f(h_a, lam) for every lam (eq:consistency) and df/dh = 0 at h = h_a.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from softwet.errors import ParameterError
from softwet.physics.surface import SurfaceEnergies, dg, g


def shape(h: Any, h_a: Any) -> Any:
    """Thickness dependence 5/3 (h_a/h)^2 - 2/3 (h_a/h)^5 of eq:fhlambda (equals 1 at h = h_a)."""
    s = h_a / h
    return 5 * s**2 / 3 - 2 * s**5 / 3


def dshape(h: Any, h_a: Any) -> Any:
    s = h_a / h
    return (-10 * s**2 / 3 + 10 * s**5 / 3) / h


def amplitude(lam: Any, gamma_LV: Any, cos_theta_Y0: Any, dgamma1: Any, xp: Any = np) -> Any:
    """Stretch dependence gamma_LV (cos theta_Y^0 - 1) + (gamma_SV^1 - gamma_SL^1) g(lam)."""
    return gamma_LV * (cos_theta_Y0 - 1) + dgamma1 * g(lam, xp)


def f(h: Any, lam: Any, h_a: Any, gamma_LV: Any, cos_theta_Y0: Any, dgamma1: Any,
      xp: Any = np) -> Any:
    """Wetting potential f(h, lam) (eq:fhlambda)."""
    return shape(h, h_a) * amplitude(lam, gamma_LV, cos_theta_Y0, dgamma1, xp)


@dataclass(frozen=True)
class WettingPotential:
    """f(h, lam) of eq:fhlambda for given surface energies and adsorption-layer thickness h_a."""

    surface: SurfaceEnergies
    h_a: float = 1e-3

    def __post_init__(self) -> None:
        if not (math.isfinite(self.h_a) and self.h_a > 0):
            raise ParameterError("h_a", self.h_a, "a finite value > 0")

    def _args(self) -> tuple:
        s = self.surface
        return self.h_a, s.gamma_LV, s.cos_theta_Y0, s.dgamma1

    def __call__(self, h: Any, lam: Any) -> Any:
        return f(h, lam, *self._args())

    def df_dh(self, h: Any, lam: Any) -> Any:
        s = self.surface
        return dshape(h, self.h_a) * amplitude(lam, s.gamma_LV, s.cos_theta_Y0, s.dgamma1)

    def df_dlam(self, h: Any, lam: Any) -> Any:
        return shape(h, self.h_a) * self.surface.dgamma1 * dg(lam)

    def mu(self, h: Any, lam: Any) -> Any:
        """Mesoscopic surface-chemical potential lam^2 d/dlam [gamma_SL + f] (eq:meso-mu)."""
        s = self.surface
        return lam**2 * (s.gamma_SL1 * dg(lam) + self.df_dlam(h, lam))

    def Upsilon(self, h: Any, lam: Any) -> Any:
        """Mesoscopic surface tension gamma_SL + f + lam d/dlam [gamma_SL + f] (eq:meso-upsilon)."""
        return self.surface.gamma_SL(lam) + self(h, lam) + self.mu(h, lam) / lam
