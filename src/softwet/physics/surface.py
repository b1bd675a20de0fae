"""Stretch-dependent solid surface energies (sec:Seffect).

gamma(lam) = gamma^0 + gamma^1 g(lam) with g(lam) = lam - 1 - log(lam)   (eq:rheology,
eq:gammaslmacro, eq:gammasvmacro); surface tension Upsilon = gamma + lam dgamma/dlam (eq:surftens);
surface-chemical potential mu = lam^2 dgamma/dlam = gamma^1 lam (lam - 1) (eq:mu, eq:gammamu).

The scalar functions take an optional array namespace ``xp`` (numpy or sympy) so that the discrete
energies of the models are built symbolically from exactly these expressions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from softwet.errors import ParameterError
from softwet.parameters import check, param

#: Below this stretch lam * gamma(lam) is no longer convex: d2/dlam2 [lam gamma] = gamma^1 (2 - 1/lam).
LAM_CONVEX_MIN = 0.5
_CONVEX = "a negative Shuttleworth coefficient makes lam*gamma(lam) non-convex"


def g(lam: Any, xp: Any = np) -> Any:
    """Shuttleworth function g(lam) = lam - 1 - log(lam), minimal (zero) at lam = 1 (eq:rheology)."""
    return lam - 1 - xp.log(lam)


def dg(lam: Any) -> Any:
    """dg/dlam = 1 - 1/lam."""
    return 1 - 1 / lam


def d2g(lam: Any) -> Any:
    """d2g/dlam2 = 1/lam^2."""
    return 1 / lam**2


def gamma(lam: Any, gamma0: Any, gamma1: Any, xp: Any = np) -> Any:
    """Surface energy per current length, gamma0 + gamma1 g(lam) (eq:gammaslmacro, eq:gammasvmacro)."""
    return gamma0 + gamma1 * g(lam, xp)


def upsilon(lam: Any, gamma0: Any, gamma1: Any) -> Any:
    """Surface tension gamma + lam dgamma/dlam = gamma0 + gamma1 [2 (lam-1) - log lam] (eq:surftens)."""
    return gamma(lam, gamma0, gamma1) + lam * gamma1 * dg(lam)


def mu(lam: Any, gamma1: Any) -> Any:
    """Surface-chemical potential lam^2 dgamma/dlam = gamma1 lam (lam - 1) (eq:mu, eq:gammamu)."""
    return lam**2 * gamma1 * dg(lam)


@dataclass(frozen=True)
class SurfaceEnergies:
    """Surface energies of the liquid-vapour, solid-liquid and solid-vapour interfaces.

    gamma_SV^0 follows from Young's law at lam = 1 (eq:Youngzero) when ``theta_Y0`` (degrees) is
    given; pass ``gamma_SV0`` instead to set it directly. ``lam_inf`` is the imposed prestretch.
    Defaults are those of fig:transition (b): theta_Y^0 = 21.06 deg, gamma_SL^1 = gamma_SV^1 =
    gamma_SL^0 = gamma_LV / 3 (gamma_SL^0 is not stated in the paper; 1/3 reproduces its soft-limit
    angles, see docs).
    """

    gamma_LV: float = param(1.0, "liquid-vapour tension gamma_LV", lo=0, lo_open=True)
    gamma_SL0: float = param(1.0 / 3.0, "solid-liquid energy gamma_SL^0", lo=0, lo_open=True)
    gamma_SL1: float = param(1.0 / 3.0, "Shuttleworth coefficient gamma_SL^1", lo=0,
                             why=_CONVEX)
    gamma_SV1: float = param(1.0 / 3.0, "Shuttleworth coefficient gamma_SV^1", lo=0,
                             why=_CONVEX)
    theta_Y0: float | None = param(21.06, "Young's angle theta_Y^0 at lam = 1 [deg]", lo=0,
                                   hi=180, lo_open=True, hi_open=True, optional=True,
                                   why="partial wetting")
    gamma_SV0: float | None = param(None, "solid-vapour energy gamma_SV^0 (instead of theta_Y0)",
                                    lo=0, lo_open=True, cli=False)
    lam_inf: float = param(1.0, "prestretch of the substrate lam_inf", lo=LAM_CONVEX_MIN,
                           lo_open=True, why="lam*gamma(lam) is convex only for lam > 1/2")

    def __post_init__(self) -> None:
        check(self)
        if (self.theta_Y0 is None) == (self.gamma_SV0 is None):
            raise ParameterError("theta_Y0/gamma_SV0", (self.theta_Y0, self.gamma_SV0),
                                 "exactly one of theta_Y0 and gamma_SV0")
        if self.gamma_SV0_value <= 0:
            need = -self.gamma_LV * math.cos(math.radians(self.theta_Y0_deg))
            raise ParameterError("theta_Y0", self.theta_Y0, "a Young angle with gamma_SV^0 > 0",
                                 f"gamma_SV^0 = gamma_SL^0 + gamma_LV cos theta_Y^0 = "
                                 f"{self.gamma_SV0_value:.4g}; this angle needs gamma_SL0 > "
                                 f"{need:.4g} (e.g. --gamma-sl0 {max(2 * need, need + 0.1):.3g})")
        self.check_stretch(self.lam_inf, "lam_inf")

    # -- derived quantities -------------------------------------------------------------------
    @property
    def gamma_SV0_value(self) -> float:
        """gamma_SV^0 = gamma_SL^0 + gamma_LV cos theta_Y^0 (eq:Youngzero)."""
        if self.gamma_SV0 is not None:
            return float(self.gamma_SV0)
        return self.gamma_SL0 + self.gamma_LV * math.cos(math.radians(self.theta_Y0))

    @property
    def cos_theta_Y0(self) -> float:
        return (self.gamma_SV0_value - self.gamma_SL0) / self.gamma_LV

    @property
    def theta_Y0_deg(self) -> float:
        return math.degrees(math.acos(self.cos_theta_Y0))

    @property
    def dgamma1(self) -> float:
        """Shuttleworth asymmetry gamma_SV^1 - gamma_SL^1."""
        return self.gamma_SV1 - self.gamma_SL1

    @property
    def du_inf(self) -> float:
        """u'_inf with lam_inf = 1 / (1 - u'_inf) (eq:winklerstretch)."""
        return 1.0 - 1.0 / self.lam_inf

    def with_(self, **changes: Any) -> SurfaceEnergies:
        """A copy with some fields changed (validated anew)."""
        return replace(self, **changes)

    # -- constitutive relations ----------------------------------------------------------------
    def gamma_SL(self, lam: Any) -> Any:
        return gamma(lam, self.gamma_SL0, self.gamma_SL1)

    def gamma_SV(self, lam: Any) -> Any:
        return gamma(lam, self.gamma_SV0_value, self.gamma_SV1)

    def Upsilon_SL(self, lam: Any) -> Any:
        return upsilon(lam, self.gamma_SL0, self.gamma_SL1)

    def Upsilon_SV(self, lam: Any) -> Any:
        return upsilon(lam, self.gamma_SV0_value, self.gamma_SV1)

    def mu_SL(self, lam: Any) -> Any:
        return mu(lam, self.gamma_SL1)

    def mu_SV(self, lam: Any) -> Any:
        return mu(lam, self.gamma_SV1)

    def cos_theta_Y(self, lam: Any) -> Any:
        """Young's law at stretch lam: cos theta_Y^0 + (gamma_SV^1 - gamma_SL^1) g(lam) / gamma_LV."""
        return (self.gamma_SV(lam) - self.gamma_SL(lam)) / self.gamma_LV

    def theta_Y(self, lam: Any) -> Any:
        """Young's angle in degrees at stretch lam (claims.md item 1)."""
        return np.degrees(np.arccos(self.cos_theta_Y(lam)))

    def theta_neumann(self, lam_SL: float, lam_SV: float, slope_SV: float = 0.0,
                      slope_SL: float | None = None) -> float:
        """Liquid angle (deg) from Neumann's vector balance at the ridge tip.

        gamma_LV t_LV + Upsilon_SV t_SV + Upsilon_SL t_SL = 0 with the local surface tensions at
        the one-sided stretches. With both solid slopes given the LV direction follows from the
        balance; with only the SV slope the triangle (three magnitudes) fixes the angles.
        """
        U_SV, U_SL = float(self.Upsilon_SV(lam_SV)), float(self.Upsilon_SL(lam_SL))
        a_sv = math.atan(slope_SV)
        if slope_SL is not None:
            a_sl = math.atan(slope_SL)
            # right contact line: SV pulls outward (+x), SL inward (-x), LV pulls up and inward
            fx = U_SV * math.cos(a_sv) - U_SL * math.cos(a_sl)
            fy = U_SV * math.sin(a_sv) - U_SL * math.sin(a_sl)
            return math.degrees(math.atan2(-fy, fx))
        c = (U_SV**2 + self.gamma_LV**2 - U_SL**2) / (2 * U_SV * self.gamma_LV)
        if abs(c) > 1:
            raise ParameterError("Upsilon_SV, Upsilon_SL, gamma_LV", (U_SV, U_SL, self.gamma_LV),
                                 "three tensions that satisfy the triangle inequality")
        return math.degrees(math.acos(c) - a_sv)

    def neumann_residual(self, theta: float, lam_SL: float, lam_SV: float,
                         d_SL: np.ndarray, d_SV: np.ndarray) -> float:
        """Imbalance ``|gamma_LV t_LV + Upsilon_SL t_SL + Upsilon_SV t_SV|`` / gamma_LV at the right
        ridge tip, theta the liquid angle (rad) and d_SL, d_SV the unit directions of the wet and
        dry solid surfaces there, both oriented along +x: SL pulls along -d_SL, SV along d_SV, the
        liquid up and inward (Neumann's balance with the local tensions, eq:surftens)."""
        t_LV = np.array([-math.cos(theta), math.sin(theta)])
        imbalance = (self.gamma_LV * t_LV + float(self.Upsilon_SL(lam_SL)) * -np.asarray(d_SL)
                     + float(self.Upsilon_SV(lam_SV)) * np.asarray(d_SV))
        return float(np.linalg.norm(imbalance)) / self.gamma_LV

    @property
    def theta_Y_inf_deg(self) -> float:
        """Young's angle (deg) at the prestretch lam_inf: the rigid-limit liquid angle."""
        return float(self.theta_Y(self.lam_inf))

    # -- admissibility -------------------------------------------------------------------------
    def check_stretch(self, lam: Any, name: str = "lam", partial_wetting: bool = True) -> None:
        """Raise unless lam is thermodynamically admissible and (``partial_wetting``) gives
        partial wetting.

        Admissible: lam > 1/2 (lam gamma(lam) convex, d2/dlam2 = gamma^1 (2 - 1/lam); gamma > 0
        then holds since g >= 0; with constant energies, gamma^1 = 0, any lam > 0) and
        ``|cos theta_Y(lam)| < 1`` (partial wetting).
        """
        lam_arr = np.atleast_1d(np.asarray(lam, dtype=float))
        lo = LAM_CONVEX_MIN if max(self.gamma_SL1, self.gamma_SV1) > 0 else 0.0
        bad = ~np.isfinite(lam_arr) | (lam_arr <= lo)
        if bad.any():
            raise ParameterError(name, float(lam_arr[bad][0]), f"stretches > {lo:g}",
                                 "lam*gamma(lam) must be convex" if lo else "a positive stretch")
        c = self.cos_theta_Y(lam_arr)
        if partial_wetting and np.any(np.abs(c) >= 1):
            i = int(np.argmax(np.abs(c)))
            raise ParameterError(name, float(lam_arr[i]), "stretches with |cos theta_Y(lam)| < 1",
                                 f"cos theta_Y = {c[i]:.4g}: not partial wetting "
                                 f"(gamma_SV1 - gamma_SL1 = {self.dgamma1:.4g})")

    def admissible_stretch_range(self, lo: float = LAM_CONVEX_MIN, hi: float = 10.0) -> tuple:
        """Largest interval around lam_inf within (lo, hi) on which check_stretch passes."""
        grid = np.linspace(lo + 1e-9, hi, 20001)
        ok = np.abs(self.cos_theta_Y(grid)) < 1
        i0 = int(np.searchsorted(grid, self.lam_inf))
        a = i0
        while a > 0 and ok[a - 1]:
            a -= 1
        b = i0
        while b < len(grid) - 1 and ok[b + 1]:
            b += 1
        return float(grid[a]), float(grid[b])


def check_admissible(surface: SurfaceEnergies, theta_L_deg: float, lam: np.ndarray, where: str,
                     history: list[float] | None = None, lam_wet: np.ndarray | None = None
                     ) -> None:
    """Refuse a computed state (InadmissibleError, naming what is wrong) unless its liquid angle
    is in (0, 180) degrees and every stretch is admissible (check_stretch). ``lam_wet``: stretches
    of a wetted surface, which need only convexity (partial wetting concerns a dry surface: a
    wetted one is not in contact with the vapour)."""
    from softwet.errors import InadmissibleError

    problems = []
    if not (math.isfinite(theta_L_deg) and 0 < theta_L_deg < 180):
        problems.append(f"theta_L = {theta_L_deg:.6g} deg is outside (0, 180)")
    try:
        surface.check_stretch(lam, "stretch")
        if lam_wet is not None:
            surface.check_stretch(lam_wet, "wetted stretch", partial_wetting=False)
    except ParameterError as err:
        problems.append(str(err))
    if problems:
        raise InadmissibleError(f"the solution at {where} is not admissible: "
                                + "; ".join(problems), history)
