"""One vocabulary for the results of both models: names, meanings and units.

Every scalar result of an equilibrium, a branch point, a chain point or a run snapshot has one
entry here, and both models report the shared quantities (SHARED) under exactly these names with
exactly these meanings; each model adds its extras (MESO, MACRO, RUN). Files and JSON output are
built from these entries (softwet.io.netcdf: scalars as variables with ``long_name`` and
``units``), and the table in docs/architecture.md is generated from them.

Lengths are in units of the drop: R (the reference contact-line half-width) in the neo-Hookean
model, the half-width of the reference cap at theta_Y^0 in the mesoscopic model; energies in
units of gamma_LV times that length (per unit length of the ridge in the plane geometry).
``units`` follow the CF conventions for dimensionless numbers ('1') and angles ('degree'); the
physical dimension of each quantity is in ``dimension`` (for the conversion to SI units).

Names written by softwet before this vocabulary (``lam_in``, ``mu_out``, ``theta_Y_inf``, ...)
are translated when old files are read (LEGACY, softwet.io.netcdf.read_netcdf).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Quantity:
    """One result: its meaning, CF units and physical dimension."""

    name: str
    long_name: str
    units: str = "1"
    dimension: str = "1"  # length, angle, energy, tension, pressure, volume, count or 1

    def attrs(self) -> dict[str, str]:
        """NetCDF attributes of the variable."""
        return {"long_name": self.long_name, "units": self.units, "dimension": self.dimension}


def _q(name: str, long_name: str, dimension: str = "1") -> Quantity:
    units = "degree" if dimension == "angle" else "1"
    return Quantity(name, long_name, units, dimension)


#: what both models report, with the same meaning
SHARED: tuple[Quantity, ...] = (
    _q("theta_L_deg", "liquid angle theta_L against the horizontal", "angle"),
    _q("theta_Y_inf_deg", "Young's angle at the prestretch, theta_Y(lam_inf) (rigid limit)",
       "angle"),
    _q("theta_neumann_deg", "liquid angle from Neumann's balance of the local tensions at the tip",
       "angle"),
    _q("r", "contact-line half-width in the deformed state (Eulerian)", "length"),
    _q("ell_ec", "elastocapillary length (gamma_LV / G, or sqrt(gamma_LV / kappa))", "length"),
    _q("ell_ec_over_r", "softness ell_ec / r"),
    _q("ridge_height", "height of the wetting ridge tip above the undeformed surface", "length"),
    _q("apex_height", "height of the drop's apex (its highest liquid surface point) above the "
       "undeformed substrate surface (meso: max(xi + h) - h_a, above the adsorption layer)",
       "length"),
    _q("lam_SL", "surface stretch at the contact line, wetted side", "1"),
    _q("lam_SV", "surface stretch at the contact line, dry side", "1"),
    _q("mu_SL", "surface-chemical potential at the contact line, wetted side (eq:mu)", "tension"),
    _q("mu_SV", "surface-chemical potential at the contact line, dry side (eq:mu)", "tension"),
    _q("Upsilon_SL", "surface tension at the contact line, wetted side (eq:surftens)", "tension"),
    _q("Upsilon_SV", "surface tension at the contact line, dry side (eq:surftens)", "tension"),
    _q("phi_SL_deg", "angle of the wetted solid surface at the tip against +x", "angle"),
    _q("phi_SV_deg", "angle of the dry solid surface at the tip against +x", "angle"),
    _q("u_cl", "horizontal displacement at the contact line beyond the prestretch, "
       "u - (lam_inf - 1) X", "length"),
    _q("neumann_residual", "norm of gamma_LV t_LV + Upsilon_SL t_SL + Upsilon_SV t_SV at the tip, "
       "over gamma_LV"),
    _q("energy", "free energy minus that of the flat prestretched substrate without drop",
       "energy"),
    _q("volume", "liquid volume (area in the plane geometry) above the deformed substrate",
       "volume"),
    _q("pressure", "Laplace pressure of the drop", "pressure"),
    _q("lam_min", "smallest surface stretch"),
    _q("lam_max", "largest surface stretch"),
    _q("converged", "the solver converged"),
    _q("admissible", "every stretch is thermodynamically admissible (partial wetting, convex)"),
)

#: mesoscopic (Winkler) model only
MESO: tuple[Quantity, ...] = (
    _q("xi_integral", "int xi dA: dx, or 2 pi r dr around an axis (zero at equilibrium, "
       "sec:mesomodel-summ)", "volume"),
    _q("J_SL", "area stretch at the contact line, wetted side: the argument of gamma and f "
       "(lam_SL in the plane, lam_SL times the hoop stretch around an axis)"),
    _q("J_SV", "area stretch at the contact line, dry side (lam_SV in the plane)"),
    _q("theta_max_slope_deg", "steepest slope of the liquid surface", "angle"),
    _q("nodes", "mesh nodes", "count"),
    _q("energy_LV", "liquid-vapour surface energy", "energy"),
    _q("energy_SL", "solid-liquid surface energy", "energy"),
    _q("energy_wet", "wetting energy", "energy"),
    _q("energy_el", "Winkler elastic energy", "energy"),
    _q("energy_grav", "hydrostatic (gravitational) energy of the liquid above the adsorption "
       "layer", "energy"),
)

#: neo-Hookean model only
MACRO: tuple[Quantity, ...] = (
    _q("theta_L_error", "change of theta_L at the last refinement level (error estimate)",
       "angle"),
    _q("energy_elastic", "elastic energy of the substrate", "energy"),
    _q("energy_surface_SL", "solid-liquid surface energy", "energy"),
    _q("energy_surface_SV", "solid-vapour surface energy", "energy"),
    _q("energy_LV", "liquid-vapour surface energy of the cap", "energy"),
    _q("energy_gravity", "hydrostatic energy rho g int y dV of the liquid, y = 0 the undeformed "
       "surface (bond > 0)", "energy"),
    _q("substrate_area", "substrate area (volume) in the deformed state", "volume"),
    _q("substrate_area_change", "relative change of the substrate area (incompressibility)"),
    _q("elements", "finite elements of the final mesh", "count"),
    _q("dofs", "degrees of freedom of the final mesh", "count"),
    _q("h_min", "smallest element (longest edge)", "length"),
    _q("levels", "refinement levels", "count"),
    _q("seconds", "wall-clock time", "1"),
)

#: time series of a run (softwet.meso.evolution)
RUN: tuple[Quantity, ...] = (
    _q("energy_total", "free energy F", "energy"),
    _q("D_h", "dissipation in the liquid", "power"),
    _q("D_xi", "dissipation of xi", "power"),
    _q("D_u", "dissipation of u (fig:dynamics (d))", "power"),
    _q("n_drops", "number of drops (h > 2 h_a)", "count"),
    _q("mean_drop_size", "mean drop width", "length"),
    _q("mean_drop_volume", "mean drop volume", "volume"),
    _q("dt", "integrator step size", "time"),
    _q("steps", "accepted steps", "count"),
)

QUANTITIES: dict[str, Quantity] = {q.name: q for q in (*SHARED, *MESO, *MACRO, *RUN)}
SHARED_NAMES: tuple[str, ...] = tuple(q.name for q in SHARED)

def _slope_angle(slope: Any) -> Any:
    return np.degrees(np.arctan(slope))


#: names written before this vocabulary -> (their names now, conversion of the value)
LEGACY: dict[str, tuple[str, Callable[[Any], Any] | None]] = {
    "lam_in": ("lam_SL", None), "lam_out": ("lam_SV", None), "mu_in": ("mu_SL", None),
    "mu_out": ("mu_SV", None), "Upsilon_SL_in": ("Upsilon_SL", None),
    "Upsilon_SV_out": ("Upsilon_SV", None), "theta_Y_inf": ("theta_Y_inf_deg", None),
    "slope_in": ("phi_SL_deg", _slope_angle), "slope_out": ("phi_SV_deg", _slope_angle),
}


def attrs(name: str) -> dict[str, str]:
    """NetCDF attributes of a result variable ({} for names outside the vocabulary)."""
    q = QUANTITIES.get(name)
    return q.attrs() if q is not None else {}


def upgrade(values: dict[str, Any]) -> dict[str, Any]:
    """A dict of results with LEGACY names translated (an existing new name wins)."""
    out = dict(values)
    for old, (new, convert) in LEGACY.items():
        if old in out:
            value = out.pop(old)
            out.setdefault(new, value if convert is None else convert(value))
    return out


def markdown_table(quantities: tuple[Quantity, ...] = SHARED) -> str:
    """The quantities as a Markdown table (docs/architecture.md holds the shared ones)."""
    rows = ["| name | meaning | units | dimension |", "|---|---|---|---|"]
    rows += [f"| `{q.name}` | {q.long_name} | {q.units} | {q.dimension} |" for q in quantities]
    return "\n".join(rows)
