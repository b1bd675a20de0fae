"""Parameters of the mesoscopic model, and how they enter its energy.

``energy_parameters`` is the one statement of how the physical parameters enter the discrete
energy (softwet.meso.energy): the Winkler stiffness kappa = gamma_LV / ell_ec^2
(eq:elasto_capillary_length), the prestretch slope u'_inf = 1 - 1 / lam_inf
(eq:winklerstretch), cos theta_Y^0 (eq:Youngzero), the Shuttleworth asymmetry of the wetting
potential (eq:fhlambda), the horizontal Winkler stiffness kappa_t (kappa, or G / H of a thin
layer, docs/meso.md "Thin layers") and the liquid's weight per volume rho g = Bo gamma_LV
(docs/meso.md "Gravity"). ``CONTINUATION`` is the registry of the parameters a branch can follow;
the derivatives of the energy parameters with respect to them are taken symbolically from
``energy_parameters`` (``parameter_derivatives``), so a new continuation parameter is one entry.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any

from softwet.errors import ParameterError
from softwet.parameters import check, param
from softwet.physics import GEOMETRIES, POTENTIALS, Geometry, SurfaceEnergies, geometry
from softwet.physics.wetting import WettingPotential, wetting_potential

#: film height that marks the contact line (and a drop), in units of h_a
H_PIN = 2.0
#: a drop is at least this many h_a high (its liquid angle is measured above 10 h_a)
H_RATIO = 15.0
#: the Young angles of the mesoscopic model (deg): h(x) cannot overhang, and a flat drop must
#: stay thick against h_a
THETA_MIN, THETA_MAX = 2.0, 85.0
#: the substrate tension under the adsorption layer may fall this far below zero (units of
#: gamma_LV): the wrinkles it would allow are then shorter than 0.1 h_a, below any mesh here
#: (fig:sinking's theta_Y^0 = 48.19 deg with gamma_SL^0 = 1/3 sits at -2e-5)
WRINKLE_TOL = 1e-3
#: the physical parameters the energy depends on (MesoParams.physical)
PHYSICAL = ("gamma_LV", "gamma_SL0", "gamma_SL1", "gamma_SV0", "gamma_SV1", "lam_inf", "ell_ec",
            "h_a", "volume", "bond", "layer_depth", "poisson")
#: the Poisson ratio of an incompressible layer (its own Winkler stiffness, winkler_stiffness)
INCOMPRESSIBLE = 0.5


def winkler_stiffness(gamma_LV: Any, ell_ec: Any, layer_depth: Any, poisson: Any
                      ) -> tuple[Any, Any]:
    """The vertical and horizontal Winkler stiffnesses (kappa, kappa_t) (numbers or sympy).

    Without a layer (``layer_depth`` None) kappa = kappa_t = gamma_LV / ell_ec^2
    (eq:elasto_capillary_length). A thin bonded layer of depth H and shear modulus G =
    gamma_LV / ell_ec (ell_ec then is gamma_LV / (G R), the neo-Hookean model's) is mapped to
    the long-wave limit of its plane-strain compliance (docs/meso.md "Thin layers (Winkler
    mapping)"): kappa = (Lambda + 2 G) / H = 2 G (1 - nu) / ((1 - 2 nu) H), kappa_t = G / H.
    The incompressible layer (nu = 1/2) has no local limit (compliance H^3 k^2 / (3 G)); it gets
    the kappa whose Winkler ridge under a point force, with the tension gamma_LV, is as high as
    that compliance's, kappa = 2 sqrt(3 G gamma_LV / H^3) (an approximation, documented there).
    """
    if layer_depth is None:
        kappa = gamma_LV / ell_ec**2  # eq:elasto_capillary_length
        return kappa, kappa
    G, H, nu = gamma_LV / ell_ec, layer_depth, poisson
    if nu == INCOMPRESSIBLE:
        return 2 * (3 * G * gamma_LV / H**3) ** 0.5, G / H
    return 2 * G * (1 - nu) / ((1 - 2 * nu) * H), G / H


def energy_parameters(p: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters of the discrete energy from the physical ones (numbers or sympy symbols;
    ``layer_depth`` None or a number, ``poisson`` a number where the branch depends on it)."""
    kappa, kappa_t = winkler_stiffness(p["gamma_LV"], p["ell_ec"], p["layer_depth"],
                                       p["poisson"])
    return {"gamma_LV": p["gamma_LV"], "gamma_SL0": p["gamma_SL0"], "gamma_SL1": p["gamma_SL1"],
            "dgamma1": p["gamma_SV1"] - p["gamma_SL1"],
            "cos_theta_Y0": (p["gamma_SV0"] - p["gamma_SL0"]) / p["gamma_LV"],  # eq:Youngzero
            "h_a": p["h_a"],
            "kappa": kappa,  # eq:winklerstretch (vertical: xi)
            "du_inf": 1 - 1 / p["lam_inf"],  # eq:winklerstretch, lam_inf = 1 / (1 - u'_inf)
            "kappa_t": kappa_t,  # eq:winklerstretch (horizontal: u - u'_inf x)
            # rho g in drop units: Bo = rho g R^2 / gamma_LV with R = 1 (docs/meso.md, Gravity)
            "rho_g": p["bond"] * p["gamma_LV"]}


#: the geometries the mesoscopic energy supports (all of GEOMETRIES; issue 13)
MESO_GEOMETRIES = ("plane", "axisymmetric")

@dataclass(frozen=True)
class ContinuationParameter:
    """A parameter that branches follow: continued in log(value) if ``log``."""

    name: str
    log: bool
    label: str

    def to_t(self, value: float) -> float:
        return math.log(value) if self.log else value

    def from_t(self, t: float) -> float:
        return math.exp(t) if self.log else t


#: the continuation parameters (softwet.meso.continuation.branch)
CONTINUATION: dict[str, ContinuationParameter] = {c.name: c for c in (
    ContinuationParameter("ell_ec", True, r"$\ell_{\rm ec}/r$"),
    ContinuationParameter("lam_inf", False, r"$\lambda_\infty$"),
    ContinuationParameter("gamma_SV1", False, r"$\gamma^1_{SV}/\gamma_{LV}$"),
    ContinuationParameter("volume", False, "liquid volume"),
    ContinuationParameter("bond", False, "Bo"),
)}

#: the physical parameters that select a branch of energy_parameters instead of entering it
#: smoothly: no layer (None), an incompressible layer (nu = 1/2); not continued
BRANCHING = ("layer_depth", "poisson")


@cache
def _derivative_functions(name: str, layered: bool, incompressible: bool
                          ) -> tuple[tuple[str, ...], dict[str, Any]]:
    """d e / dt as functions of the smooth PHYSICAL values (the names returned), for the energy
    parameters that depend on ``name`` (and the volume, which enters the constraint), on the
    branch of energy_parameters given by the flags."""
    import sympy as sp

    sym: dict[str, Any] = {k: sp.Symbol(k, positive=True) for k in PHYSICAL}
    if not layered:
        sym["layer_depth"] = None
    if incompressible:
        sym["poisson"] = INCOMPRESSIBLE
    args = tuple(k for k, v in sym.items() if isinstance(v, sp.Symbol))
    dv_dt = sym[name] if CONTINUATION[name].log else 1  # t = log(value) or t = value
    exprs = {**energy_parameters(sym), "volume": sym["volume"]}
    out = {}
    for k, e in exprs.items():
        d = sp.diff(e, sym[name]) * dv_dt
        if d != 0:
            out[k] = sp.lambdify(tuple(sym[a] for a in args), d, modules="math")
    return args, out


def parameter_derivatives(name: str, physical: Mapping[str, Any]) -> dict[str, float]:
    """d e / dt of every energy parameter e (and of the volume) for the continuation parameter
    ``name`` at the values ``physical``, t = log(value) or the value (CONTINUATION)."""
    if name not in CONTINUATION:
        raise ParameterError("param", name, "one of " + ", ".join(CONTINUATION))
    layered = physical["layer_depth"] is not None
    args, funs = _derivative_functions(name, layered,
                                       layered and physical["poisson"] == INCOMPRESSIBLE)
    return {k: float(f(*(physical[p] for p in args))) for k, f in funs.items()}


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
    ell_ec: float = param(0.1, "elastocapillary length sqrt(gamma_LV/kappa) [drop units]",
                          lo=1e-4, hi=1e4, why="the range where the model is tested")
    h_a: float = param(5e-4, "adsorption-layer (precursor) height h_a [drop units]", lo=0,
                       hi=0.05, lo_open=True, why="h_a must be small against the drop")
    volume: float | None = param(None, "liquid area int (h - h_a) dx [default: the cap of "
                                 "half-width 1 at theta_Y^0]", lo=0, hi=1e4, lo_open=True)
    long_wave: bool = param(False, "long-wave (small-slope) energy instead of full curvature",
                            negative="full-curvature")
    full_domain: bool = param(False, "solve on the whole domain (default: half domain, mirror "
                              "symmetry)")
    geometry: str = param("plane", "geometry of the drop", choices=tuple(GEOMETRIES))
    # (MESO_GEOMETRIES below: the ones this model supports so far)
    potential: str = param("vdw", "wetting potential (softwet.physics.wetting)",
                           choices=tuple(POTENTIALS))
    bond: float = param(0.0, "Bond number rho g R^2 / gamma_LV of the drop, R = 1 the reference "
                        "half-width (0: no gravity; docs/meso.md, Gravity)", lo=0, hi=100,
                        why="the range tested against the Young-Laplace oracle (docs/meso.md, "
                        "Gravity), as in the neo-Hookean model")
    layer_depth: float | None = param(
        None, "depth H of a thin bonded layer [drop units], mapped to Winkler stiffnesses; "
        "ell_ec is then gamma_LV / (G R) (docs/meso.md, Thin layers) [default: no layer, "
        "kappa = gamma_LV / ell_ec^2]", lo=0, hi=1e3, lo_open=True)
    poisson: float = param(0.5, "Poisson ratio nu of the thin layer (with layer_depth only)",
                           lo=0, hi=0.5, why="nu < 0 (auxetic) is not modelled; nu > 1/2 is "
                           "unstable")

    def __post_init__(self) -> None:
        check(self)
        if self.layer_depth is None and self.poisson != INCOMPRESSIBLE:
            raise ParameterError("poisson", self.poisson, "0.5 without layer_depth",
                                 "the Winkler foundation kappa = gamma_LV / ell_ec^2 has no "
                                 "Poisson ratio; give layer_depth for a thin compressible layer")
        if self.geometry not in MESO_GEOMETRIES:
            raise ParameterError("geometry", self.geometry, " or ".join(MESO_GEOMETRIES) +
                                 " in the mesoscopic model")
        if self.full_domain and not self.geom.mirrored:
            raise ParameterError("full_domain", True, f"False for the geometry {self.geometry!r}",
                                 "its domain r in [0, L] is bounded by the axis, where u = 0")
        if not self.geom.mirrored:  # the argument of gamma and f far away: lam_inf^2 (eq:rheology)
            self.surface.check_stretch(self.J_inf, "lam_inf^2 (the area prestretch)")
        theta = self.theta_Y_inf_deg
        if not THETA_MIN - 1e-9 <= theta <= THETA_MAX + 1e-9:
            given = self.surface.theta_Y0
            raise ParameterError("theta_Y0", given if given is not None else
                                 self.surface.theta_Y0_deg, "a Young angle theta_Y "
                                 f"at lam_inf in [{THETA_MIN:g}, {THETA_MAX:g}] deg in the "
                                 "mesoscopic model", f"theta_Y(lam_inf) = {theta:.4g} deg: "
                                 + ("the film h(x) cannot overhang; use the neo-Hookean model "
                                    "(softwet macro) for large angles" if theta > THETA_MAX else
                                    "a flatter drop is thinner than its adsorption layer can "
                                    "resolve"))
        s = self.surface
        tension = float(s.Upsilon_SV(self.J_inf)) - s.gamma_LV  # eq:meso-upsilon at h = h_a
        if tension < -WRINKLE_TOL * s.gamma_LV:
            raise ParameterError(
                "theta_Y0", s.theta_Y0_deg, "a Young angle with Upsilon_SV - gamma_LV >= 0 "
                "in the mesoscopic model", f"under the adsorption layer the substrate carries "
                f"the tension Upsilon_SV - gamma_LV = {tension:.4g} (eq:meso-upsilon at h = "
                "h_a): with a negative tension the dry substrate wrinkles on scales below h_a "
                "and eq:thinfilm has no equilibrium (docs/meso.md, well-posedness); raise "
                f"gamma_SL0 to >= {s.gamma_SL0 - tension:.4g} (--gamma-sl0), lower theta_Y0, "
                "or use the neo-Hookean model")

    def check_drop(self) -> None:
        """Refuse a drop that is too flat for its adsorption layer: the solvers of a drop call
        this (its liquid angle is measured above 10 h_a)."""
        theta = math.radians(self.theta_Y_inf_deg)
        geom = self.geom
        r = geom.cap_half_width(self.volume_value, theta)
        height = float(geom.cap_height(0.0, r, theta))
        if self.h_a > height / H_RATIO:
            raise ParameterError("h_a", self.h_a, f"h_a <= {height / H_RATIO:.3g}",
                                 f"the drop's height at Young's angle is {height:.3g}: h_a must "
                                 f"stay below 1/{H_RATIO:g} of it (lower h_a, raise theta_Y0 or "
                                 "the volume)")

    @property
    def geom(self) -> Geometry:
        """The Geometry object (softwet.physics.geometry)."""
        return geometry(self.geometry)

    @property
    def wetting(self) -> WettingPotential:
        """The wetting potential f(h, lam) of these surface energies and h_a."""
        return wetting_potential(self.surface, self.h_a, self.potential)

    @property
    def kappa(self) -> float:
        """Vertical Winkler stiffness: gamma_LV / ell_ec^2, or a thin layer's (winkler_stiffness)."""
        return self.energy_params()["kappa"]

    @property
    def kappa_t(self) -> float:
        """Horizontal Winkler stiffness: kappa, or a thin layer's G / H (winkler_stiffness)."""
        return self.energy_params()["kappa_t"]

    @property
    def winkler_length(self) -> float:
        """sqrt(gamma_LV / kappa): the width of the Winkler ridge (ell_ec without a layer)."""
        return math.sqrt(self.surface.gamma_LV / self.kappa)

    @property
    def volume_value(self) -> float:
        if self.volume is not None:
            return float(self.volume)
        return self.geom.cap_volume(1.0, math.radians(self.surface.theta_Y0_deg))

    @property
    def J_inf(self) -> float:
        """Area stretch of the prestretched substrate, the argument of gamma and f far from the
        drop: lam_inf in the plane, lam_inf^2 around an axis (equibiaxial prestretch)."""
        return self.geom.prestretch(self.surface.lam_inf)[0]

    @property
    def theta_Y_inf_deg(self) -> float:
        """Young's angle (deg) at the prestretch, theta_Y(J_inf) (eq:Young): the rigid-limit
        liquid angle."""
        return float(self.surface.theta_Y(self.J_inf))

    def physical(self) -> dict[str, float]:
        """The values of PHYSICAL."""
        s = self.surface
        return {"gamma_LV": s.gamma_LV, "gamma_SL0": s.gamma_SL0, "gamma_SL1": s.gamma_SL1,
                "gamma_SV0": s.gamma_SV0_value, "gamma_SV1": s.gamma_SV1, "lam_inf": s.lam_inf,
                "ell_ec": self.ell_ec, "h_a": self.h_a, "volume": self.volume_value,
                "bond": self.bond, "layer_depth": self.layer_depth, "poisson": self.poisson}

    def energy_params(self) -> dict[str, float]:
        """The parameters of the discrete energy, by name (energy_parameters)."""
        return energy_parameters(self.physical())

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
                "h_a": self.h_a, "volume": self.volume_value, "long_wave": self.long_wave,
                "full_domain": self.full_domain, "geometry": self.geometry,
                "potential": self.potential, "bond": self.bond,
                "layer_depth": self.layer_depth, "poisson": self.poisson}
