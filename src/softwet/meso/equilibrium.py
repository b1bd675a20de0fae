"""Equilibrium drops of the mesoscopic model at fixed liquid volume.

``equilibrium()`` minimises the discrete energy (softwet.meso.energy) subject to the volume
constraint with Newton's method on the bordered banded Jacobian. A cold start is a circular cap
at Young's angle on the flat prestretched substrate; soft substrates (whose equilibrium is far
from that guess) are reached by a homotopy in log ell_ec from a stiff state. The mesh dilates with
the contact line (problem.py) and is rebuilt when it is stretched too much or the domain no
longer fits ell_ec.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from softwet.analysis.contact_angle import liquid_angle
from softwet.errors import ConvergenceError
from softwet.meso.energy import NFIELD, lam_of
from softwet.meso.mesh import MeshOptions, graded_mesh
from softwet.meso.params import MesoParams
from softwet.meso.problem import MesoProblem, initial_radius
from softwet.meso.solver import SolverOptions, SolverStats, newton
from softwet.physics import WettingPotential
from softwet.physics.surface import LAM_CONVEX_MIN

#: the stiffest state, from which soft equilibria are reached by homotopy
ELL_START = 1e-3
#: one-sided contact-line values are fitted from this distance (in h_a) on: the wetting
#: potential decays only algebraically, f ~ (h_a / h)^2, into the drop
CONTACT_DELTA = 40.0


@dataclass
class State:
    """A converged solution on one mesh."""

    problem: MesoProblem
    z: np.ndarray
    stats: SolverStats

    @property
    def params(self) -> MesoParams:
        return self.problem.params


def solve(problem: MesoProblem, z0: np.ndarray, solver: SolverOptions,
          stats: SolverStats | None = None) -> tuple[np.ndarray, SolverStats]:
    """Newton from z0; on failure, pseudo-transient continuation from z0."""
    stats = stats if stats is not None else SolverStats()
    try:
        z, st = newton(problem.residual_jacobian, z0, problem.scale, problem.admissible, solver,
                       roundoff=problem.roundoff)
    except ConvergenceError as first:
        stats.residuals += first.history
        mass = np.where(problem.free, np.repeat(problem.W, NFIELD), 0.0)
        opts = SolverOptions(tol=solver.tol, max_iter=max(200, solver.max_iter),
                             min_damping=solver.min_damping)
        z, st = newton(problem.residual_jacobian, z0, problem.scale, problem.admissible, opts,
                       what="pseudo-transient Newton", mass=mass, tau0=1e-3,
                       roundoff=problem.roundoff)
    stats.merge(st)
    return z, stats


def make_problem(params: MesoParams, r: float, mesh: MeshOptions, symmetric: bool,
                 front_slope: float = 0.0) -> MesoProblem:
    x, i_pin = graded_mesh(r, params.h_a, params.ell_ec, mesh, full=not symmetric,
                           front_slope=front_slope)
    return MesoProblem(params, x, i_pin, symmetric)


def front_slope(problem: MesoProblem, z: np.ndarray) -> float:
    """Steepest film slope |h'| (it sets the fine spacing, softwet.meso.mesh)."""
    return float(np.max(np.abs(np.diff(problem.fields(z)[:, 0]) / np.diff(problem.x_of(z)))))


def full_fields(problem: MesoProblem, z: np.ndarray) -> tuple[np.ndarray, ...]:
    """x, h, xi, u on the whole domain (the half domain mirrored: h, xi even, u odd)."""
    f = problem.fields(z)
    x = problem.x_of(z)
    if not problem.symmetric:
        return x, f[:, 0], f[:, 1], f[:, 2]
    return (np.concatenate([-x[:0:-1], x]), np.concatenate([f[:0:-1, 0], f[:, 0]]),
            np.concatenate([f[:0:-1, 1], f[:, 1]]), np.concatenate([-f[:0:-1, 2], f[:, 2]]))


def adapt(state: State, mesh: MeshOptions, solver: SolverOptions, max_remesh: int = 4) -> State:
    """Rebuild the mesh when it has been dilated too much, the domain is too short or long, or
    the contact-line spacing is too coarse for the front's slope."""
    tol = mesh.max_dilation
    for _ in range(max_remesh):
        p, pr, z = state.params, state.problem, state.z
        a = z[-1]
        r = a * abs(pr.X[pr.i_pin])
        L = a * pr.X[-1]
        L_need = mesh.domain_length(r, p.ell_ec)
        s = front_slope(pr, z)
        fine = a * np.min(np.diff(pr.X)) / mesh.fine_spacing(p.h_a, s)
        fine_ok = 0.25 <= fine <= 1 + 5 * tol  # not too coarse, nor needlessly fine
        if abs(a - 1) <= tol and (1 - tol) * L_need <= L <= 3 * L_need and fine_ok:
            return state
        try:
            new = make_problem(p, r, mesh, pr.symmetric, s)
            z, st = solve(new, new.interpolate(pr, z), solver, state.stats)
        except ConvergenceError:  # the front is steeper than the spacing rule expects
            new = make_problem(p, r, replace(mesh, dx_cl=mesh.dx_cl / 2), pr.symmetric, s)
            z, st = solve(new, new.interpolate(pr, z), solver, state.stats)
        state = State(new, z, st)
    return state


def cold_start(params: MesoParams, mesh: MeshOptions, solver: SolverOptions,
               symmetric: bool) -> State:
    problem = make_problem(params, initial_radius(params), mesh, symmetric)
    z, st = solve(problem, problem.cap_state(), solver)
    return adapt(State(problem, z, st), mesh, solver)


def initial_state(params: MesoParams, mesh: MeshOptions, solver: SolverOptions,
                  symmetric: bool) -> State:
    """Converged state for ``params``: cold start at ell_ec <= ELL_START, then homotopy."""
    if params.ell_ec <= ELL_START:
        return cold_start(params, mesh, solver, symmetric)
    state = cold_start(params.with_(ell_ec=ELL_START), mesh, solver, symmetric)
    return homotopy(state, params, mesh, solver)


def resolve(state: State, params: MesoParams, mesh: MeshOptions, solver: SolverOptions,
            name: str = "ell_ec", dt: float | None = None) -> State:
    """Solve for new parameters from a neighbouring converged state.

    With ``dt`` (the change of the continuation parameter ``name``, log ell_ec for ell_ec) the
    guess is the first-order (tangent) predictor z + dt dz/dt, dz/dt = -J^-1 dG/dt.
    """
    old = state.problem
    new = MesoProblem(params, old.X, old.i_pin, old.symmetric)
    z0 = state.z.copy()
    if dt is not None:
        _, J = old.residual_jacobian(state.z)
        zp = z0 - dt * J.solve(old.dresidual(state.z, name))
        z0 = zp if new.admissible(zp) else z0
    z, st = solve(new, z0, solver, SolverStats())
    st_all = SolverStats()
    st_all.merge(state.stats)
    st_all.merge(st)
    return adapt(State(new, z, st_all), mesh, solver)


def homotopy(state: State, target: MesoParams, mesh: MeshOptions, solver: SolverOptions,
             max_steps: int = 200) -> State:
    """Natural continuation in log ell_ec from ``state`` to ``target`` with adaptive steps."""
    t, t_end = math.log(state.params.ell_ec), math.log(target.ell_ec)
    step = math.copysign(math.log(4.0), t_end - t)
    for _ in range(max_steps):
        if t == t_end:
            return state
        t_try = t_end if abs(t_end - t) <= abs(step) else t + step
        try:
            state = resolve(state, target.with_(ell_ec=math.exp(t_try)) if t_try != t_end
                            else target, mesh, solver, "ell_ec", t_try - t)
            t = t_try
            step *= 1.5
        except (ConvergenceError, ValueError) as err:
            step /= 3
            if abs(step) < 1e-3:
                raise ConvergenceError(f"homotopy in ell_ec stalled at ell_ec = {math.exp(t):.4g}",
                                       getattr(err, "history", [])) from err
    raise ConvergenceError("homotopy in ell_ec: too many steps")


@dataclass
class MesoEquilibrium:
    """An equilibrium drop of the mesoscopic model (whole domain) and its diagnostics."""

    params: MesoParams
    x: np.ndarray
    h: np.ndarray
    xi: np.ndarray
    u: np.ndarray
    pressure: float
    energy: float
    energy_parts: dict[str, float]
    geometry: dict[str, float]
    contact: dict[str, float]
    stats: SolverStats
    symmetric: bool
    mesh: MeshOptions = field(default_factory=MeshOptions)
    warnings: list[str] = field(default_factory=list)

    # -- scalars --------------------------------------------------------------------------------
    @property
    def theta_L_deg(self) -> float:
        return self.geometry["theta_L_deg"]

    @property
    def r(self) -> float:
        return self.geometry["r"]

    @property
    def ell_ec_over_r(self) -> float:
        return self.params.ell_ec / self.r

    @property
    def ridge_height(self) -> float:
        return self.geometry["ridge_height"]

    @property
    def volume(self) -> float:
        return float(np.trapezoid(self.h - self.params.h_a, self.x))

    @property
    def xi_integral(self) -> float:
        return float(np.trapezoid(self.xi, self.x))

    @property
    def admissible(self) -> bool:
        return not self.warnings

    # -- profiles on element midpoints ----------------------------------------------------------
    @property
    def x_mid(self) -> np.ndarray:
        return (self.x[1:] + self.x[:-1]) / 2

    @property
    def lam(self) -> np.ndarray:
        dx = np.diff(self.x)
        return lam_of(np.diff(self.xi) / dx, np.diff(self.u) / dx, self.params.long_wave)

    def _h_mid(self) -> np.ndarray:
        return (self.h[1:] + self.h[:-1]) / 2

    @property
    def mu(self) -> np.ndarray:
        """Mesoscopic surface-chemical potential (eq:meso-mu) per element."""
        return WettingPotential(self.params.surface, self.params.h_a).mu(self._h_mid(), self.lam)

    @property
    def Upsilon(self) -> np.ndarray:
        """Mesoscopic surface tension (eq:meso-upsilon) per element."""
        wp = WettingPotential(self.params.surface, self.params.h_a)
        return wp.Upsilon(self._h_mid(), self.lam)

    def summary(self) -> dict[str, Any]:
        """The scalar results (JSON-ready)."""
        out = {"theta_L_deg": self.theta_L_deg, "r": self.r, "ell_ec_over_r": self.ell_ec_over_r,
               "ridge_height": self.ridge_height, "xi_integral": self.xi_integral,
               "volume": self.volume, "energy": self.energy, "pressure": self.pressure,
               "theta_max_slope_deg": self.geometry["theta_max_slope_deg"],
               "theta_Y_inf_deg": self.params.theta_Y_inf,
               "converged": self.stats.converged, "admissible": self.admissible,
               "nodes": int(self.x.size)}
        out.update({f"energy_{k}": v for k, v in self.energy_parts.items()})
        out.update(self.contact)
        out["stats"] = self.stats.as_dict()
        out["params"] = self.params.flat()
        return out

    def to_xarray(self):
        from softwet.io.netcdf import equilibrium_dataset

        return equilibrium_dataset(self)


def _one_sided(xm: np.ndarray, v: np.ndarray, x0: float, lo: float, hi: float,
               deriv: bool = False) -> float:
    """Value (or slope) at x0 of a quadratic fitted to v on x0 + [lo, hi] (lo < hi, signed)."""
    sel = (xm >= x0 + lo) & (xm <= x0 + hi)
    c = np.polyfit(xm[sel] - x0, v[sel], 2)
    return float(c[1] if deriv else c[2])


def _contact_diagnostics(res: MesoEquilibrium, delta: float) -> dict[str, float]:
    """One-sided stretch, mu, Upsilon and solid slopes at the right ridge tip.

    The contact-line region has a width of a few h_a; the one-sided values are quadratic fits on
    [delta, 4 delta] from the tip on each side, extrapolated to the tip (as theta_L is the
    extrapolation of the cap's arc), so that they are the macroscopic one-sided limits.
    """
    s = res.params.surface
    xm, lam = res.x_mid, res.lam
    xt = res.geometry["x_tip_right"]
    slope = np.diff(res.xi) / np.diff(res.x)
    lam_in = _one_sided(xm, lam, xt, -4 * delta, -delta)
    lam_out = _one_sided(xm, lam, xt, delta, 4 * delta)
    d = {"lam_in": lam_in, "lam_out": lam_out,
         "mu_in": float(s.mu_SL(lam_in)), "mu_out": float(s.mu_SV(lam_out)),
         "Upsilon_SL_in": float(s.Upsilon_SL(lam_in)),
         "Upsilon_SV_out": float(s.Upsilon_SV(lam_out)),
         "slope_in": _one_sided(xm, slope, xt, -4 * delta, -delta),
         "slope_out": _one_sided(xm, slope, xt, delta, 4 * delta)}
    d["theta_neumann_deg"] = s.theta_neumann(lam_in, lam_out, d["slope_out"], d["slope_in"])
    d.update(lam_min=float(lam.min()), lam_max=float(lam.max()))
    return d


def result_from_state(state: State, mesh: MeshOptions) -> MesoEquilibrium:
    pr, z, p = state.problem, state.z, state.params
    x, h, xi, u = full_fields(pr, z)
    y = z[: pr.N]
    E = pr.energy_of(z)
    flat = np.zeros((pr.n, NFIELD))
    flat[:, 0], flat[:, 2] = p.h_a, p.surface.du_inf * E.x
    m = pr.multiplicity
    parts = {k: m * v for k, v in E.parts(y, pr.par).items()}
    e_flat = m * E.value(flat.ravel(), pr.par)
    geom = liquid_angle(x, h, xi, p.h_a, p.long_wave)
    res = MesoEquilibrium(params=p, x=x, h=h, xi=xi, u=u, pressure=float(z[pr.N]),
                          energy=sum(parts.values()) - e_flat, energy_parts=parts, geometry=geom,
                          contact={}, stats=state.stats, symmetric=pr.symmetric, mesh=mesh)
    res.contact = _contact_diagnostics(res, CONTACT_DELTA * p.h_a)
    lam = res.lam
    if lam.min() <= LAM_CONVEX_MIN:
        res.warnings.append(f"stretch lam = {lam.min():.4g} <= {LAM_CONVEX_MIN}: lam*gamma(lam) is "
                            "not convex there (thermodynamically inadmissible)")
    c = p.surface.cos_theta_Y(lam)
    if np.any(np.abs(c) >= 1):
        res.warnings.append("the local Young angle leaves partial wetting: |cos theta_Y(lam)| >= 1 "
                            f"for lam in [{lam.min():.4g}, {lam.max():.4g}]")
    for w in res.warnings:
        warnings.warn(w, RuntimeWarning, stacklevel=3)
    return res


def equilibrium(params: MesoParams | None = None, *, mesh: MeshOptions | None = None,
                solver: SolverOptions | None = None, symmetric: bool = True,
                **changes: Any) -> MesoEquilibrium:
    """Equilibrium drop at fixed volume.

    Parameters may be given as a MesoParams and/or as keyword changes, e.g.
    ``equilibrium(ell_ec=0.1, lam_inf=1.2, gamma_SV1=1.0)``. ``symmetric`` solves on the half
    domain x >= 0 (mirror symmetry; the default), otherwise on the whole domain with the drop's
    centre pinned. Raises ConvergenceError (with the residual history) if no solution is found.
    """
    params = (params or MesoParams()).with_(**changes)
    mesh = mesh or MeshOptions()
    solver = solver or SolverOptions()
    return result_from_state(initial_state(params, mesh, solver, symmetric), mesh)
