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
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
import xarray as xr

from softwet.analysis.contact_angle import liquid_angle
from softwet.errors import ConvergenceError, InadmissibleError
from softwet.meso.energy import NFIELD, area_stretch_of, lam_of
from softwet.meso.initial import domain_length, gravity_cap
from softwet.meso.mesh import MeshOptions, curvature_spacing, graded_mesh, zone_slope
from softwet.meso.options import NEWTON
from softwet.meso.params import MesoParams
from softwet.meso.problem import MesoProblem, initial_radius
from softwet.meso.solver import newton
from softwet.physics.surface import check_admissible
from softwet.solvers import NewtonOptions, NewtonStats

#: the stiffest state, from which soft equilibria are reached by homotopy
ELL_START = 1e-3

#: Newton iterations of an attempt that may fail (a homotopy step or a remesh at a steep front)
ATTEMPT_ITER = 15

#: a homotopy step at a steep front falls back to pseudo-transient continuation only when it
#: changes ell_ec by less than this factor
SHORT_STEP = 1.25

#: one-sided contact-line values are fitted from this distance (in h_a) on: the wetting
#: potential decays only algebraically, f ~ (h_a / h)^2, into the drop
CONTACT_DELTA = 40.0


@dataclass
class State:
    """A converged solution on one mesh."""

    problem: MesoProblem
    z: np.ndarray
    stats: NewtonStats

    @property
    def params(self) -> MesoParams:
        return self.problem.params


def solve(problem: MesoProblem, z0: np.ndarray, solver: NewtonOptions,
          stats: NewtonStats | None = None, fallback: bool = True) -> tuple[np.ndarray, NewtonStats]:
    """Newton from z0; on failure, pseudo-transient continuation from z0. Without
    ``fallback``, an attempt: at most ATTEMPT_ITER Newton iterations, and a failure raises."""
    stats = stats if stats is not None else NewtonStats()
    opts = solver if fallback else replace(solver, max_iter=min(solver.max_iter, ATTEMPT_ITER))
    try:
        z, st = newton(problem.residual_jacobian, z0, problem.scale, problem.admissible, opts,
                       roundoff=problem.roundoff, residual=problem.residual)
    except ConvergenceError as first:
        if not fallback:
            raise
        stats.residuals += first.history
        mass = np.where(problem.free, np.repeat(problem.W, NFIELD), 0.0)
        opts = replace(solver, max_iter=max(200, solver.max_iter))
        z, st = newton(problem.residual_jacobian, z0, problem.scale, problem.admissible, opts,
                       what="pseudo-transient Newton", mass=mass, tau0=1e-3,
                       roundoff=problem.roundoff, residual=problem.residual)
    stats.merge(st)
    return z, stats


def make_problem(params: MesoParams, r: float, mesh: MeshOptions, front_slope: float = 0.0,
                 profile: tuple[np.ndarray, np.ndarray] | None = None,
                 pressure: float | None = None) -> MesoProblem:
    """The problem on a mesh graded around the contact line at r (``profile``: the state it is
    graded for, softwet.meso.mesh.graded_mesh) on the domain for the drop's ``pressure``
    (softwet.meso.initial.domain_length; default: the cap's at Young's angle)."""
    if pressure is None:
        pressure = params.geom.laplace_pressure(params.surface.gamma_LV, r,
                                                math.radians(params.theta_Y_inf_deg))
    x, i_pin = graded_mesh(r, params.h_a, params.ell_ec, mesh, full=params.full_domain,
                           L=domain_length(params, mesh, r, pressure),
                           front_slope=front_slope, profile=profile)
    return MesoProblem(params, x, i_pin)


def profile_of(problem: MesoProblem, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and fields (h, xi, u) of a state: what the curvature-graded mesh follows."""
    return problem.x_of(z), problem.fields(z)


def spacing_ratio(state: State, mesh: MeshOptions, s: float) -> tuple[float, float]:
    """(coarsest, finest) ratio of the mesh's spacing in the contact-line window to the one
    the mesh rule asks for the state: > 1 too coarse there, < 1 finer than asked. (Outside
    the window the spacing follows the geometry alone, which the dilation and the domain
    length check.)"""
    p, pr, z = state.params, state.problem, state.z
    x = pr.x_of(z)
    if mesh.graded and s > 1:
        r = abs(x[pr.i_pin])
        dx_max = max(mesh.dx_max * max(1.0, p.ell_ec / r) * r, mesh.fine_spacing(p.h_a, s))
        keep = x >= 0
        xk = x[keep]
        t = curvature_spacing(xk, pr.fields(z)[keep], r, p.h_a, mesh, s, dx_max)
        ratio = np.diff(xk) / np.minimum(t[1:], t[:-1])
        inside = np.abs((xk[1:] + xk[:-1]) / 2 - r) <= mesh.window * p.h_a
        return float(ratio[inside].max()), float(ratio[inside].min())
    fine = np.min(np.diff(x)) / mesh.fine_spacing(p.h_a, s)
    return fine, fine


def front_slope(problem: MesoProblem, z: np.ndarray, mesh: MeshOptions) -> float:
    """The slope of the front, which sets the fine spacing (softwet.meso.mesh): the steepest
    |h'|, or for a graded mesh the front's chord (``zone_slope``) where that is steep (> 1)."""
    x, h = problem.x_of(z), problem.fields(z)[:, 0]
    steepest = float(np.max(np.abs(np.diff(h) / np.diff(x))))
    if mesh.graded and steepest > 1:
        keep = x >= 0
        chord = zone_slope(x[keep], h[keep], abs(x[problem.i_pin]), problem.params.h_a, mesh)
        return chord if chord > 1 else steepest
    return steepest


def full_fields(problem: MesoProblem, z: np.ndarray) -> tuple[np.ndarray, ...]:
    """x, h, xi, u on the whole domain (the half domain mirrored: h, xi even, u odd)."""
    f = problem.fields(z)
    x = problem.x_of(z)
    if not problem.symmetric:
        return x, f[:, 0], f[:, 1], f[:, 2]
    return (np.concatenate([-x[:0:-1], x]), np.concatenate([f[:0:-1, 0], f[:, 0]]),
            np.concatenate([f[:0:-1, 1], f[:, 1]]), np.concatenate([-f[:0:-1, 2], f[:, 2]]))


def adapt(state: State, mesh: MeshOptions, solver: NewtonOptions, max_remesh: int = 4) -> State:
    """Rebuild the mesh when it has been dilated too much, the domain is too short or long, or
    the contact-line spacing is off the rule for the state (``spacing_ratio``: the slope rule,
    or at a steep front the graded window, softwet.meso.mesh)."""
    tol = mesh.max_dilation
    for _ in range(max_remesh):
        p, pr, z = state.params, state.problem, state.z
        a = z[-1]
        r = a * abs(pr.X[pr.i_pin])
        L = a * pr.X[-1]
        P = float(z[pr.N])  # the drop's pressure: the adsorption layer's share sets a cap
        L_need = domain_length(p, mesh, r, P)
        s = front_slope(pr, z, mesh)
        coarsest, finest = spacing_ratio(state, mesh, s)
        fine_ok = finest >= 0.25 and coarsest <= 1 + 5 * tol  # not too coarse, nor too fine
        if abs(a - 1) <= tol and (1 - tol) * L_need <= L <= 3 * L_need and fine_ok:
            return state
        profile = profile_of(pr, z)
        steep = mesh.graded and s > 1  # there, a failing Newton is not worth the fallback
        try:
            new = make_problem(p, r, mesh, s, profile, P)
            z, st = solve(new, new.interpolate(pr, z), solver, state.stats, not steep)
        except ConvergenceError:  # the front is steeper than the spacing rule expects
            new = make_problem(p, r, mesh.refined_front(), s, profile, P)
            z, st = solve(new, new.interpolate(pr, z), solver, state.stats)
        state = State(new, z, st)
    return state


def cold_start(params: MesoParams, mesh: MeshOptions, solver: NewtonOptions) -> State:
    """Newton from a cap at Young's angle, on a mesh graded for the front's slope there (for a
    graded mesh: for the cap itself).

    Under gravity (full curvature), when the rigid-substrate sessile drop of the same volume
    (softwet.meso.initial.gravity_cap) is wider than the mesh's dilation tolerance allows (by
    39 % at Bo = 10 in the plane: a remesh and more iterations), the contact line is put where
    it has it, with the circular cap of the drop's volume on that base and its pressure as the
    start."""
    slope = math.tan(math.radians(params.theta_Y_inf_deg))
    r, P, theta = initial_radius(params), None, None
    if params.bond > 0 and not params.long_wave:
        r_g, P_g = gravity_cap(params)
        if r_g > (1 + mesh.max_dilation) * r:  # else the cap's mesh holds the drop: kept
            r, P, theta = r_g, P_g, math.degrees(cap_angle(params, r_g))
    problem = make_problem(params, r, mesh, slope if slope > 1 else 0.0, pressure=P)
    z = _start(problem, theta, P)
    s = front_slope(problem, z, mesh)
    if mesh.graded and s > 1:
        problem = make_problem(params, r, mesh, s, profile_of(problem, z), P)
        z = _start(problem, theta, P)
    z, st = solve(problem, z, solver)
    return adapt(State(problem, z, st), mesh, solver)


def cap_angle(params: MesoParams, r: float) -> float:
    """The angle (rad) of the circular cap of the drop's volume on the half-width r."""
    from scipy.optimize import brentq

    geom, V = params.geom, params.volume_value
    return brentq(lambda t: geom.cap_volume(r, t) - V, 1e-6, math.pi / 2, xtol=1e-12)


def _start(problem: MesoProblem, theta_deg: float | None, pressure: float | None) -> np.ndarray:
    """The cold start's state: the rigid drop at theta_deg (default Young's angle), and the
    given pressure instead of its circle's."""
    z = problem.cap_state(theta_deg)
    if pressure is not None:
        z[problem.N] = pressure
    return z


def initial_state(params: MesoParams, mesh: MeshOptions, solver: NewtonOptions) -> State:
    """Converged state for ``params``: cold start at ell_ec <= ELL_START, then homotopy."""
    params.check_drop()
    if params.ell_ec <= ELL_START:
        return cold_start(params, mesh, solver)
    state = cold_start(params.with_(ell_ec=ELL_START), mesh, solver)
    return homotopy(state, params, mesh, solver)


def resolve(state: State, params: MesoParams, mesh: MeshOptions, solver: NewtonOptions,
            name: str = "ell_ec", dt: float | None = None, fallback: bool = True) -> State:
    """Solve for new parameters from a neighbouring converged state.

    With ``dt`` (the change of the continuation parameter ``name``, log ell_ec for ell_ec) the
    guess is the first-order (tangent) predictor z + dt dz/dt, dz/dt = -J^-1 dG/dt. Without
    ``fallback`` a failing Newton raises at once (no pseudo-transient continuation).
    """
    old = state.problem
    new = MesoProblem(params, old.X, old.i_pin)
    z0 = state.z.copy()
    if dt is not None:
        _, J = old.residual_jacobian(state.z)
        zp = z0 - dt * J.solve(old.dresidual(state.z, name))
        if new.admissible(zp):
            z0 = zp
            if abs(zp[-1] - 1) > mesh.max_dilation / 2:
                # the step leaves the mesh's dilation tolerance: remesh at the prediction, so
                # that this Newton absorbs the interpolation instead of a remesh's own Newton
                moved = new
                new = make_problem(params, zp[-1] * abs(old.X[old.i_pin]), mesh,
                                   front_slope(moved, zp, mesh), profile_of(moved, zp),
                                   float(zp[old.N]))
                z0 = new.interpolate(moved, zp)
    z, st = solve(new, z0, solver, NewtonStats(), fallback)
    st_all = NewtonStats()
    st_all.merge(state.stats)
    st_all.merge(st)
    return adapt(State(new, z, st_all), mesh, solver)


def homotopy(state: State, target: MesoParams, mesh: MeshOptions, solver: NewtonOptions,
             max_steps: int = 200) -> State:
    """Natural continuation in log ell_ec from ``state`` to ``target`` with adaptive steps.

    At a steep front (a graded mesh, softwet.meso.mesh) a step that Newton cannot take is
    retried shorter at once: pseudo-transient continuation from a far predictor costs up to
    240 iterations there and mostly fails too; it is kept for steps below a factor SHORT_STEP.
    """
    t, t_end = math.log(state.params.ell_ec), math.log(target.ell_ec)
    step = math.copysign(math.log(4.0), t_end - t)
    for _ in range(max_steps):
        if t == t_end:
            return state
        t_try = t_end if abs(t_end - t) <= abs(step) else t + step
        steep = mesh.graded and front_slope(state.problem, state.z, mesh) > 1
        try:
            state = resolve(state, target.with_(ell_ec=math.exp(t_try)) if t_try != t_end
                            else target, mesh, solver, "ell_ec", t_try - t,
                            fallback=not steep or abs(t_try - t) <= math.log(SHORT_STEP))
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
    """An equilibrium drop of the mesoscopic model (whole domain) and its diagnostics.

    The scalar results (``scalars``, also as attributes: ``res.theta_L_deg``) carry the names
    of softwet.vocabulary, shared with the neo-Hookean model.
    """

    params: MesoParams
    x: np.ndarray
    h: np.ndarray
    xi: np.ndarray
    u: np.ndarray
    scalars: dict[str, Any]
    angle: dict[str, float]
    stats: NewtonStats
    mesh: MeshOptions = field(default_factory=MeshOptions)

    def __getattr__(self, name: str) -> Any:
        scalars = self.__dict__.get("scalars", {})
        if name in scalars:
            return scalars[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # -- profiles on element midpoints ----------------------------------------------------------
    @property
    def x_mid(self) -> np.ndarray:
        return (self.x[1:] + self.x[:-1]) / 2

    @property
    def lam(self) -> np.ndarray:
        """Surface stretch (eq:stretch; around an axis the meridional one, lam_s) per element."""
        dx = np.diff(self.x)
        return lam_of(np.diff(self.xi) / dx, np.diff(self.u) / dx, self.params.long_wave)

    @property
    def J(self) -> np.ndarray:
        """Area stretch per element, the argument of gamma and f: lam in the plane, lam_s x / X
        around an axis (the energy's, softwet.meso.energy.area_stretch_of)."""
        return area_stretch_of(self.x, self.xi, self.u, self.params.long_wave, self.params.geom)

    def _h_mid(self) -> np.ndarray:
        return (self.h[1:] + self.h[:-1]) / 2

    @property
    def mu(self) -> np.ndarray:
        """Mesoscopic surface-chemical potential (eq:meso-mu, at J) per element."""
        return self.params.wetting.mu(self._h_mid(), self.J)

    @property
    def Upsilon(self) -> np.ndarray:
        """Mesoscopic surface tension (eq:meso-upsilon, at J) per element."""
        return self.params.wetting.Upsilon(self._h_mid(), self.J)

    @property
    def u_rel(self) -> np.ndarray:
        """u - (lam_inf - 1) X with the Lagrangian X = x - u (u is Eulerian, docs/meso.md)."""
        return self.u - (self.params.surface.lam_inf - 1.0) * (self.x - self.u)

    def summary(self) -> dict[str, Any]:
        """The scalar results (JSON-ready), the solver statistics and the parameters."""
        return {**self.scalars, "stats": self.stats.as_dict(), "params": self.params.flat()}

    def to_xarray(self) -> xr.Dataset:
        """Node fields on ``x``, element fields on ``x_mid``, scalars (softwet.io.netcdf)."""
        from softwet.io.netcdf import result_dataset

        node = {"h": "film height", "xi": "vertical substrate displacement",
                "u": "horizontal substrate displacement",
                "u_rel": "u - (lam_inf - 1) X, X = x - u"}
        element = {"lam": "surface stretch (meridional around an axis)",
                   "J": "area stretch (the argument of gamma and f)",
                   "mu": "surface-chemical potential (eq:meso-mu)",
                   "Upsilon": "mesoscopic surface tension (eq:meso-upsilon)"}
        data = {k: ("x", getattr(self, k), {"long_name": v, **_length()})  # all lengths
                for k, v in node.items()}
        data |= {k: ("x_mid", getattr(self, k), {"long_name": v}) for k, v in element.items()}
        coords = {"x": ("x", self.x, {"long_name": "position (nodes)", **_length()}),
                  "x_mid": ("x_mid", self.x_mid,
                            {"long_name": "position (element midpoints)", **_length()})}
        extra = {f"mesh_{k}": v for k, v in asdict(self.mesh).items()}
        extra |= {f"angle_{k}": v for k, v in self.angle.items()}
        return result_dataset("meso_equilibrium", "meso", self.scalars, self.params.flat(),
                              data=data, coords=coords, stats=self.stats.as_dict(), attrs=extra)


def _length() -> dict[str, str]:
    return {"units": "1", "dimension": "length"}


def _one_sided(xm: np.ndarray, v: np.ndarray, x0: float, lo: float, hi: float,
               deriv: bool = False) -> float:
    """Value (or slope) at x0 of a quadratic fitted to v on x0 + [lo, hi] (lo < hi, signed)."""
    sel = (xm >= x0 + lo) & (xm <= x0 + hi)
    c = np.polyfit(xm[sel] - x0, v[sel], 2)
    return float(c[1] if deriv else c[2])


def contact_values(params: MesoParams, x: np.ndarray, xi: np.ndarray, u: np.ndarray,
                   angle: dict[str, float], delta: float) -> dict[str, float]:
    """One-sided stretch, mu, Upsilon and solid directions at the right ridge tip; Neumann.

    The contact-line region has a width of a few h_a; the one-sided values are quadratic fits on
    [delta, 4 delta] from the tip on each side, extrapolated to the tip (as theta_L is the
    extrapolation of the cap's arc), so that they are the macroscopic one-sided limits. lam_SL,
    lam_SV are the stretches of eq:stretch (meridional around an axis); mu, Upsilon and
    Neumann's balance are taken at the area stretch J (lam in the plane; around an axis lam_s
    times the hoop stretch, which is continuous: docs/meso.md, "Axisymmetric drops").
    """
    s = params.surface
    dx = np.diff(x)
    xm = (x[1:] + x[:-1]) / 2
    lam = lam_of(np.diff(xi) / dx, np.diff(u) / dx, params.long_wave)
    J = area_stretch_of(x, xi, u, params.long_wave, params.geom)
    xt = angle["x_tip_right"]
    slope = np.diff(xi) / dx
    lam_SL = _one_sided(xm, lam, xt, -4 * delta, -delta)
    lam_SV = _one_sided(xm, lam, xt, delta, 4 * delta)
    J_SL = _one_sided(xm, J, xt, -4 * delta, -delta)
    J_SV = _one_sided(xm, J, xt, delta, 4 * delta)
    slope_SL = _one_sided(xm, slope, xt, -4 * delta, -delta)
    slope_SV = _one_sided(xm, slope, xt, delta, 4 * delta)
    d_SL, d_SV = np.array([1.0, slope_SL]), np.array([1.0, slope_SV])
    theta = math.radians(angle["theta_L_deg"])
    return {"lam_SL": lam_SL, "lam_SV": lam_SV, "J_SL": J_SL, "J_SV": J_SV,
            "mu_SL": float(s.mu_SL(J_SL)), "mu_SV": float(s.mu_SV(J_SV)),  # eq:mueq
            "Upsilon_SL": float(s.Upsilon_SL(J_SL)), "Upsilon_SV": float(s.Upsilon_SV(J_SV)),
            "phi_SL_deg": math.degrees(math.atan(slope_SL)),
            "phi_SV_deg": math.degrees(math.atan(slope_SV)),
            "theta_neumann_deg": s.theta_neumann(J_SL, J_SV, slope_SV, slope_SL),
            "neumann_residual": s.neumann_residual(theta, J_SL, J_SV,
                                                   d_SL / np.linalg.norm(d_SL),
                                                   d_SV / np.linalg.norm(d_SV)),
            "lam_min": float(lam.min()), "lam_max": float(lam.max())}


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
    try:
        angle = liquid_angle(x, h, xi, p.h_a, p.long_wave, bond=p.bond, geometry=p.geometry,
                             pressure=float(z[pr.N]) / p.surface.gamma_LV)
    except (ValueError, np.linalg.LinAlgError) as err:
        raise InadmissibleError(f"no drop in the equilibrium at ell_ec = {p.ell_ec:.4g}: {err} "
                                "(h_a too large for the drop, or the liquid spread into a film)",
                                state.stats.residuals) from None
    r = angle["r"]
    x_cl = angle["x_cl_right"]
    lam_inf = p.surface.lam_inf
    u_cl = float(np.interp(x_cl, x, u - (lam_inf - 1.0) * (x - u)))
    contact = contact_values(p, x, xi, u, angle, CONTACT_DELTA * p.h_a)
    J = area_stretch_of(x, xi, u, p.long_wave, p.geom)  # lam in the plane
    check_admissible(p.surface, angle["theta_L_deg"], J, f"ell_ec = {p.ell_ec:.4g}",
                     state.stats.residuals)
    # the disc weights on 2 pi r dr around an axis (the trapezoid on the whole plane domain)
    w = m * E.weights if not p.geom.mirrored else None
    hx = y[0::NFIELD] - p.h_a
    scalars = {"theta_L_deg": angle["theta_L_deg"], "theta_Y_inf_deg": p.theta_Y_inf_deg,
               "theta_neumann_deg": contact.pop("theta_neumann_deg"), "r": r,
               "ell_ec": p.ell_ec, "ell_ec_over_r": p.ell_ec / r,
               "ridge_height": angle["ridge_height"], **contact, "u_cl": u_cl,
               # the liquid surface xi + h above the undeformed surface, less the adsorption layer
               "apex_height": float(np.max(xi + h)) - p.h_a,
               "energy": sum(parts.values()) - e_flat,
               "volume": float(np.trapezoid(h - p.h_a, x) if w is None else np.sum(w * hx)),
               "pressure": float(z[pr.N]),
               "converged": state.stats.converged, "admissible": True,
               "xi_integral": float(np.trapezoid(xi, x) if w is None
                                    else np.sum(w * y[1::NFIELD])),
               "theta_max_slope_deg": angle["theta_max_slope_deg"], "nodes": int(x.size),
               **{f"energy_{k}": v for k, v in parts.items()}}
    return MesoEquilibrium(params=p, x=x, h=h, xi=xi, u=u, scalars=scalars, angle=angle,
                           stats=state.stats, mesh=mesh)


def equilibrium(params: MesoParams | None = None, *, mesh: MeshOptions | None = None,
                solver: NewtonOptions | None = None, **changes: Any) -> MesoEquilibrium:
    """Equilibrium drop at fixed volume.

    Parameters may be given as a MesoParams and/or as keyword changes, e.g.
    ``equilibrium(ell_ec=0.1, lam_inf=1.2, gamma_SV1=1.0)``. By default the half domain x >= 0
    is solved (mirror symmetry); ``full_domain=True`` solves the whole domain with the drop's
    centre pinned. Raises ConvergenceError (with the residual history) if no solution is found.
    """
    params = (params or MesoParams()).with_(**changes)
    mesh = mesh or MeshOptions()
    solver = solver or NEWTON
    return result_from_state(initial_state(params, mesh, solver), mesh)
