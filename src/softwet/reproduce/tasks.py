"""Sweep tasks of the figure pipeline: each takes JSON kwargs and returns an xarray Dataset.

The sweep workers call these by name ("softwet.reproduce.tasks:macro_at_angle"); heavy modules
(NGSolve, the meso solvers) are imported inside, so that building the case lists stays cheap.
fig:tangential, fig:deformations and fig:deformations_lambda0 compare the models at a common
liquid angle (theta_L ~ 16 deg), so the softness is found by root finding in log ell_ec: theta_L
decreases monotonically with ell_ec from Young's to Neumann's angle (fig:transition).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from softwet.errors import ConvergenceError, ParameterError

#: first guess of d theta_L / d ln(ell_ec) (deg) before a secant exists: about -5 deg per decade
#: mid-transition (docs/macro.md, Transition)
SLOPE_GUESS = -5.0 / math.log(10.0)
#: largest step in ln(ell_ec) of an extrapolation (one decade)
MAX_STEP = math.log(10.0)
#: first output time and output density of the spreading runs (fig:dynamics): int D_u dt changes
#: by 0.03 % between 5 and 10 snapshots per decade and not at all from 1e-7 to 1e-9 (measured)
T_FIRST = 1e-7
SNAPSHOTS_PER_DECADE = 6


def _find_angle(theta_of: Callable[[float], float], theta: float, ell_lo: float, ell_hi: float,
                tol_deg: float, ell_start: float | None = None, max_iter: int = 30
                ) -> list[tuple[float, float]]:
    """Solve theta_of(ell) = theta in ln(ell) on [ell_lo, ell_hi]; returns the (ell, theta_L) history.

    Each evaluation is a full equilibrium, so the ends are only solved when needed: secant
    extrapolation (clamped to the interval) until the target is bracketed, then Illinois
    (regula falsi with halving), which keeps the bracket. theta_L decreases with ell_ec, so a
    clamped end with theta_L still on the same side proves that the target is not bracketed.
    The last history entry is the accepted point.
    """
    if not (0 < ell_lo < ell_hi and math.isfinite(ell_hi)):
        raise ParameterError("ell_lo, ell_hi", (ell_lo, ell_hi), "0 < ell_lo < ell_hi < inf")
    if not tol_deg > 0:
        raise ParameterError("tol_deg", tol_deg, "a value > 0")
    t_lo, t_hi = math.log(ell_lo), math.log(ell_hi)
    t = math.log(ell_start) if ell_start else (t_lo + t_hi) / 2
    t = min(max(t, t_lo), t_hi)
    hist: list[tuple[float, float]] = []
    a: tuple[float, float] | None = None  # (t, g) with g = theta_L - theta > 0: too stiff
    b: tuple[float, float] | None = None  # g < 0: too soft
    prev: tuple[float, float] | None = None
    last = ""
    for _ in range(max_iter):
        t_eval = t
        th = theta_of(math.exp(t))
        g = th - theta
        hist.append((math.exp(t), th))
        if abs(g) < tol_deg:
            return hist
        if a is not None and b is not None:
            # Illinois: halve the function value of an end that is kept twice in a row
            if g > 0:
                a = (t, g)
                if last == "a":
                    b = (b[0], b[1] / 2)
                last = "a"
            else:
                b = (t, g)
                if last == "b":
                    a = (a[0], a[1] / 2)
                last = "b"
        elif g > 0:
            a = (t, g)
        else:
            b = (t, g)
        if a is not None and b is not None:
            if abs(b[0] - a[0]) < 1e-12:
                break
            t = a[0] - a[1] * (b[0] - a[0]) / (b[1] - a[1])
        else:
            end = t_hi if g > 0 else t_lo
            if abs(t - end) < 1e-12:
                known = ", ".join(f"theta_L({e:.4g}) = {v:.4f}" for e, v in hist)
                raise ConvergenceError(
                    f"theta_L = {theta:g} deg is not bracketed by ell_ec in [{ell_lo:g}, {ell_hi:g}]:"
                    f" theta_L decreases with ell_ec and is {th:.4f} deg at ell_ec = {math.exp(t):.4g}"
                    f" (evaluated: {known}); the target needs ell_ec {'>' if g > 0 else '<'}"
                    f" {math.exp(end):g}")
            slope = SLOPE_GUESS
            if prev is not None and abs(t - prev[0]) > 1e-12:
                s = (g - prev[1]) / (t - prev[0])
                slope = s if s < 0 else SLOPE_GUESS
            step = max(-MAX_STEP, min(MAX_STEP, -g / slope))
            t = min(max(t + step, t_lo), t_hi)
        prev = (t_eval, g)
    raise ConvergenceError(f"theta_L = {theta:g} deg not reached within {tol_deg:g} deg in "
                           f"{len(hist)} equilibria; (ell_ec, theta_L): "
                           + ", ".join(f"({e:.6g}, {v:.5f})" for e, v in hist))


def _with_history(ds: xr.Dataset, theta: float, tol_deg: float, hist: list[tuple[float, float]],
                  seconds: float) -> xr.Dataset:
    """The final equilibrium's Dataset with the target and the root finder's iterates."""
    ds = ds.copy()
    ds["iteration_ell_ec"] = ("iteration", np.array([e for e, _ in hist]),
                              {"long_name": "ell_ec of the root finder's iterates"})
    ds["iteration_theta_L_deg"] = ("iteration", np.array([v for _, v in hist]),
                                   {"long_name": "theta_L [deg] of the iterates"})
    ds.attrs.update(theta_target=float(theta), tol_deg=float(tol_deg), iterations=len(hist),
                    search_seconds=float(seconds))
    return ds


def macro_chain(ell_ec_values: list[float], levels: int = 13, ell_resolution: float = 500.0,
                **params_kw: Any) -> xr.Dataset:
    """Neo-Hookean stiffness chain (fig:transition): warm-started equilibria at ell_ec_values."""
    from softwet.macro import RefineOptions, chain

    ro = RefineOptions(levels=levels, ell_resolution=ell_resolution)
    return chain(ell_ec_values=list(ell_ec_values), refine_opts=ro, **params_kw).to_xarray()


def macro_at_angle(theta: float, ell_lo: float, ell_hi: float, levels: int = 13,
                   ell_resolution: float = 500.0, tol_deg: float = 0.05,
                   ell_start: float | None = None, **params_kw: Any) -> xr.Dataset:
    """Neo-Hookean equilibrium with theta_L = theta (deg), ell_ec in [ell_lo, ell_hi].

    The cases of fig:tangential / fig:deformations are "selected by theta_L": one MacroSolver
    builds its mesh adaptively at the first point (``levels``), every later point is a warm
    start on that mesh from the previous state (MacroSolver.step_to, as ``chain`` does), which
    refines on where a point is stiffer than the mesh resolves. The level statistics (and
    theta_L_error) are those of the first point's refinement.
    """
    from softwet.macro import MacroParams, MacroSolver, RefineOptions

    t0 = time.perf_counter()
    params = MacroParams().with_(**params_kw)
    ro = RefineOptions(levels=levels, ell_resolution=ell_resolution).for_mesh(  # kept, as in chain
        True, params.prescribed_angle is not None)
    state: dict[str, Any] = {"solver": None}

    def theta_of(ell: float) -> float:
        solver = state["solver"]
        if solver is None:
            solver = state["solver"] = MacroSolver(params.with_(ell_ec=ell), ro)
            solver.run_levels(ell)
        else:
            solver.step_to(ell)
        return float(solver.contact_quantities()["theta_L_deg"])

    hist = _find_angle(theta_of, theta, ell_lo, ell_hi, tol_deg, ell_start)
    solver = state["solver"]
    solver.params = solver.params.with_(ell_ec=hist[-1][0])
    res = solver.result(time.perf_counter() - t0)
    ds = _with_history(res.to_xarray(), theta, tol_deg, hist, time.perf_counter() - t0)
    ds.attrs["extra_levels"] = int(solver.refinements - len(res.levels) + 1)
    return ds


def meso_at_angle(theta: float, ell_lo: float, ell_hi: float, tol_deg: float = 0.01,
                  ell_start: float | None = None, **params_kw: Any) -> xr.Dataset:
    """Mesoscopic equilibrium with theta_L = theta (deg), ell_ec in [ell_lo, ell_hi].

    The meso counterpart of macro_at_angle (fig:tangential bottom row, fig:deformations red);
    each point is a fresh (cheap) equilibrium, so no state is carried between them.
    """
    from softwet.meso.equilibria import equilibrium

    t0 = time.perf_counter()
    found: dict[float, Any] = {}

    def theta_of(ell: float) -> float:
        found[ell] = equilibrium(ell_ec=ell, **params_kw)
        return float(found[ell].theta_L_deg)

    hist = _find_angle(theta_of, theta, ell_lo, ell_hi, tol_deg, ell_start)
    res = found[hist[-1][0]]
    return _with_history(res.to_xarray(), theta, tol_deg, hist, time.perf_counter() - t0)


def meso_spreading(ratio: float, quick: bool = False, ell_ec: float = 0.05, lam_inf: float = 1.2,
                   h_a: float = 2e-3) -> xr.Dataset:
    """A spreading drop of fig:dynamics (examples/spreading.py) and its equilibrium angle.

    Full: t_end = 1e4 as in the example; quick: t_end = 100, long enough for the D_u ordering of
    claims.md item 12 but not for the end state. The snapshots are log-spaced from T_FIRST on
    (SNAPSHOTS_PER_DECADE): D_u relaxes from its initial value on t ~ 1e-4, so snapshots that
    start later (evolve's default, 1e-6 t_end) leave int D_u dt to one trapezoid from t = 0.
    """
    from softwet.meso.equilibria import equilibrium
    from softwet.meso.evolution import evolve
    from softwet.meso.params import MesoParams
    from softwet.reproduce.base import surface_kwargs

    p = MesoParams(ell_ec=ell_ec, h_a=h_a).with_(**surface_kwargs(ratio, lam_inf))
    t_end = 100.0 if quick else 1e4
    n = round(math.log10(t_end / T_FIRST) * SNAPSHOTS_PER_DECADE) + 1
    ds = evolve(p, initial="cap", t_end=t_end, times=np.geomspace(T_FIRST, t_end, n))
    eq = equilibrium(p)
    ds.attrs.update(ratio=float(ratio), quick=int(quick), theta_L_eq=float(eq.theta_L_deg),
                    r_eq=float(eq.r))
    return ds
