"""Parameters of the macroscopic neo-Hookean model (sec:twomodels, eq:Echi, eq:work)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from softwet.errors import ParameterError
from softwet.physics import SurfaceEnergies


@dataclass(frozen=True)
class MacroParams:
    """Physical and geometric parameters of the neo-Hookean drop problem.

    Lengths are in units of R, the Lagrangian (reference) contact-line position; the contact lines
    sit at X = +-R = +-1 of the reference substrate X in [-width/2, width/2], Y in [-depth, 0].
    ``ell_ec = gamma_LV / G`` (eq:elasto_capillary_length), so G = gamma_LV / ell_ec.
    ``prescribed_angle`` (deg) replaces the no-pinning condition mu_SV = mu_SL (eq:mueq) by a
    fixed liquid angle: for verification and for constant surface energies, where mu = 0.
    """

    surface: SurfaceEnergies = field(default_factory=SurfaceEnergies)
    ell_ec: float = 0.1
    width: float = 8.0
    depth: float = 8.0
    full_domain: bool = False
    prescribed_angle: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ell_ec) and self.ell_ec > 0):
            raise ParameterError("ell_ec", self.ell_ec, "a finite value > 0",
                                 "ell_ec = gamma_LV / G needs a positive shear modulus G")
        if not (math.isfinite(self.width) and self.width > 2.0):
            raise ParameterError("width", self.width, "width > 2 (units of R)",
                                 "the contact lines X = +-R must lie inside the substrate")
        if not (math.isfinite(self.depth) and self.depth > 0):
            raise ParameterError("depth", self.depth, "a finite value > 0 (units of R)")
        a = self.prescribed_angle
        if a is not None and not (math.isfinite(a) and 0 < a < 180):
            raise ParameterError("prescribed_angle", a, "0 < angle < 180 degrees")
        if a is None and self.surface.gamma_SL1 == 0 and self.surface.gamma_SV1 == 0:
            raise ParameterError("prescribed_angle", a, "an angle in degrees",
                                 "with constant surface energies mu vanishes and eq:mueq "
                                 "cannot fix theta_L")

    @property
    def G(self) -> float:
        """Shear modulus gamma_LV / ell_ec."""
        return self.surface.gamma_LV / self.ell_ec

    @property
    def theta_Y_inf(self) -> float:
        """Young's angle (deg) at the prestretch: the rigid limit (claims.md item 1)."""
        return float(self.surface.theta_Y(self.surface.lam_inf))

    def with_(self, **changes: Any) -> MacroParams:
        """A copy with fields changed; SurfaceEnergies fields may be given directly."""
        sfields = {k: changes.pop(k) for k in list(changes)
                   if k in SurfaceEnergies.__dataclass_fields__}
        surface = changes.pop("surface", self.surface)
        if sfields:
            surface = surface.with_(**sfields)
        return replace(self, surface=surface, **changes)

    def flat(self) -> dict[str, Any]:
        """Flat dict of all parameters (for NetCDF attributes and JSON)."""
        s = self.surface
        return {"gamma_LV": s.gamma_LV, "gamma_SL0": s.gamma_SL0, "gamma_SL1": s.gamma_SL1,
                "gamma_SV0": s.gamma_SV0_value, "gamma_SV1": s.gamma_SV1,
                "theta_Y0": s.theta_Y0_deg, "lam_inf": s.lam_inf, "ell_ec": self.ell_ec,
                "G": self.G, "width": self.width, "depth": self.depth,
                "full_domain": int(self.full_domain),
                "prescribed_angle": -1.0 if self.prescribed_angle is None
                else float(self.prescribed_angle)}


@dataclass(frozen=True)
class RefineOptions:
    """Adaptive refinement (sec:twomodels): start mesh, number of levels and marking.

    ``nx`` elements across the width (48 on 8R in the paper); each level halves the smallest
    elements, so 13 levels reach about 2R x 1e-5 at the contact lines. Elements whose residual
    indicator exceeds ``fraction`` times the largest are refined. ``min_element``, if given, is
    the element size (units of R) the user needs; too few levels for it is an error.

    theta_L converges to first order in the contact-line element size d, with an error of about
    6 d / ell_ec degrees (measured, docs/macro.md), so stiff substrates get extra levels until
    d <= ell_ec / ``ell_resolution``, up to ``max_levels``.
    """

    levels: int = 13
    fraction: float = 0.15
    nx: int = 48
    min_element: float | None = None
    ell_resolution: float = 500.0
    max_levels: int = 18

    def __post_init__(self) -> None:
        if not (isinstance(self.levels, int) and 0 <= self.levels <= 30):
            raise ParameterError("levels", self.levels, "an integer 0 <= levels <= 30")
        if not (math.isfinite(self.fraction) and 0 < self.fraction < 1):
            raise ParameterError("fraction", self.fraction, "0 < fraction < 1")
        if not (isinstance(self.nx, int) and 4 <= self.nx <= 2000):
            raise ParameterError("nx", self.nx, "an integer 4 <= nx <= 2000")
        if not (math.isfinite(self.ell_resolution) and self.ell_resolution >= 0):
            raise ParameterError("ell_resolution", self.ell_resolution, "a value >= 0 (0: off)")
        if not (isinstance(self.max_levels, int) and self.max_levels >= self.levels):
            raise ParameterError("max_levels", self.max_levels, f"an integer >= levels = {self.levels}")
        if self.min_element is not None and not (self.min_element > 0):
            raise ParameterError("min_element", self.min_element, "a value > 0")

    def check_resolution(self, width: float) -> None:
        """Refuse a level count that cannot reach ``min_element``."""
        if self.min_element is None:
            return
        h0 = width / self.nx
        need = max(0, math.ceil(math.log2(h0 / self.min_element) - 1e-9))
        if self.levels < need:
            raise ParameterError("levels", self.levels, f"levels >= {need}",
                                 f"elements of {self.min_element:g} R from {h0:.3g} R start "
                                 "elements need that many halvings")


@dataclass(frozen=True)
class NewtonOptions:
    """Newton's method with a backtracking line search on the residual norm (SUNDIALS-style)."""

    tol: float = 1e-10
    max_iter: int = 25
    min_step: float = 1.0 / 64
    max_substeps: int = 12

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tol) and 0 < self.tol < 1e-2):
            raise ParameterError("tol", self.tol, "0 < tol < 1e-2")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise ParameterError("max_iter", self.max_iter, "an integer >= 1")
        if not (0 < self.min_step <= 1):
            raise ParameterError("min_step", self.min_step, "0 < min_step <= 1")
        if not (isinstance(self.max_substeps, int) and self.max_substeps >= 0):
            raise ParameterError("max_substeps", self.max_substeps, "an integer >= 0")
