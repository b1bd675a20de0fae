"""Parameters of the mesoscopic model."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from softwet.errors import ParameterError
from softwet.physics import SurfaceEnergies


def cap_area(r: float, theta: float) -> float:
    """Area of a circular cap of half-width r meeting the base at angle theta (radians)."""
    return r**2 * (theta - math.sin(theta) * math.cos(theta)) / math.sin(theta) ** 2


def cap_half_width(area: float, theta: float) -> float:
    return math.sqrt(area / cap_area(1.0, theta))


@dataclass(frozen=True)
class MesoParams:
    """Physical parameters of the mesoscopic (Winkler) model.

    Lengths are in units of the reference drop: the circular cap of half-width 1 at angle
    theta_Y^0, whose area is the default ``volume``. ``ell_ec = sqrt(gamma_LV / kappa)``
    (eq:elasto_capillary_length). ``volume`` is the liquid area above the adsorption layer,
    int (h - h_a) dx, so that it does not depend on the domain size. The default h_a = 5e-4 is
    small enough that theta_L changes by < 0.01 deg when it is halved (docs/meso.md).
    """

    surface: SurfaceEnergies = field(default_factory=SurfaceEnergies)
    ell_ec: float = 0.1
    h_a: float = 5e-4
    volume: float | None = None
    long_wave: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ell_ec) and 1e-6 <= self.ell_ec <= 1e6):
            raise ParameterError("ell_ec", self.ell_ec, "1e-6 <= ell_ec <= 1e6 (drop units)")
        if not (math.isfinite(self.h_a) and 0 < self.h_a <= 0.05):
            raise ParameterError("h_a", self.h_a, "0 < h_a <= 0.05 (h_a must be small against "
                                 "the drop)")
        if self.volume is not None and not (math.isfinite(self.volume) and self.volume > 0):
            raise ParameterError("volume", self.volume, "a finite value > 0")
        if self.h_a > 0.1 * self.volume_value**0.5:
            raise ParameterError("h_a", self.h_a, f"h_a <= {0.1 * self.volume_value**0.5:.3g} "
                                 "(10% of sqrt(volume))")

    @property
    def kappa(self) -> float:
        """Winkler stiffness gamma_LV / ell_ec^2."""
        return self.surface.gamma_LV / self.ell_ec**2

    @property
    def volume_value(self) -> float:
        if self.volume is not None:
            return float(self.volume)
        return cap_area(1.0, math.radians(self.surface.theta_Y0_deg))

    @property
    def theta_Y_inf(self) -> float:
        """Young's angle (deg) at the prestretch: the rigid-limit liquid angle."""
        return float(self.surface.theta_Y(self.surface.lam_inf))

    def energy_params(self) -> dict[str, float]:
        s = self.surface
        return {"gamma_LV": s.gamma_LV, "gamma_SL0": s.gamma_SL0, "gamma_SL1": s.gamma_SL1,
                "dgamma1": s.dgamma1, "cos_theta_Y0": s.cos_theta_Y0, "h_a": self.h_a,
                "kappa": self.kappa, "du_inf": s.du_inf}

    def with_(self, **changes: Any) -> MesoParams:
        """Copy with changes; surface fields (theta_Y0, gamma_SV1, lam_inf, ...) are accepted too."""
        names = set(SurfaceEnergies.__dataclass_fields__)
        surf = {k: changes.pop(k) for k in list(changes) if k in names}
        base = replace(self, surface=self.surface.with_(**surf)) if surf else self
        return replace(base, **changes) if changes else base

    def flat(self) -> dict[str, Any]:
        """All parameters as one flat dict (for attributes and JSON)."""
        s = self.surface
        return {"gamma_LV": s.gamma_LV, "gamma_SL0": s.gamma_SL0, "gamma_SL1": s.gamma_SL1,
                "gamma_SV0": s.gamma_SV0_value, "gamma_SV1": s.gamma_SV1,
                "theta_Y0": s.theta_Y0_deg, "lam_inf": s.lam_inf, "ell_ec": self.ell_ec,
                "h_a": self.h_a, "volume": self.volume_value, "long_wave": self.long_wave}
