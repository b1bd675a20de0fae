"""Pseudo-arclength continuation of mesoscopic equilibria in one parameter.

The branch G(z, t) = 0 is followed in (z, t), t being log(ell_ec) for ``ell_ec`` and the
parameter itself for ``lam_inf``, ``gamma_SV1`` and ``volume``. Tangent: [G_z, G_t; tau_prev]
tau = [0; 1]; predictor z + ds tau; corrector: Newton on G = 0 and the arclength condition, with
the doubly bordered Jacobian solved by block elimination (one banded LU per iteration; G_t is
the exact parameter derivative of the discrete equations). The step adapts to the number of
corrector iterations; folds are detected as sign changes of dt/ds, and a branch that turns back
at a fold ends when it leaves the parameter interval. The mesh follows the contact line (it
dilates, problem.py) and is rebuilt when it is stretched too much or the domain no longer fits
ell_ec.

``follow`` is the generic engine: it works on any family t -> problem whose problems offer
``residual_jacobian(z)`` (residual and a ``Bordered`` Jacobian), ``dresidual(z, name)``,
``scale(z)`` and ``admissible(z)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from softwet.errors import ConvergenceError, InadmissibleError, ParameterError
from softwet.io.netcdf import sequence_dataset
from softwet.meso.equilibria import (
    NEWTON,
    State,
    adapt,
    full_fields,
    initial_state,
    result_from_state,
)
from softwet.meso.mesh import MeshOptions
from softwet.meso.params import CONTINUATION, MesoParams
from softwet.meso.problem import MesoProblem
from softwet.meso.solver import _norms, newton
from softwet.solvers import NewtonOptions, NewtonStats


@dataclass(frozen=True)
class ContinuationOptions:
    """Step control of the pseudo-arclength continuation (t = log ell_ec or the parameter)."""

    ds0: float = 0.05
    ds_min: float = 1e-6
    ds_max: float = 0.5
    max_step: float | None = None  # largest change of t per point
    max_points: int = 5000
    max_corrector: int = 8

    def __post_init__(self) -> None:
        if not (0 < self.ds_min <= self.ds0 <= self.ds_max):
            raise ParameterError("ds0", self.ds0, "0 < ds_min <= ds0 <= ds_max")
        if self.max_step is not None and not self.max_step > 0:
            raise ParameterError("max_step", self.max_step, "a value > 0")
        if self.max_points < 2:
            raise ParameterError("max_points", self.max_points, "max_points >= 2")


@dataclass
class BranchStats:
    """What a continuation run did (folds as values of t)."""

    points: int = 0
    steps_rejected: int = 0
    corrector_iterations: int = 0
    remeshes: int = 0
    folds: list[float] = field(default_factory=list)
    seconds: float = 0.0
    stopped: str = ""


def _tangent(pr: Any, z: np.ndarray, name: str, prev: tuple | None) -> tuple:
    """Unit tangent (tau_z, tau_t) oriented along ``prev`` (or with tau_t > 0)."""
    _, J = pr.residual_jacobian(z)
    Gt = pr.dresidual(z, name)
    wz = 1.0 / z.size  # the state part of the arclength norm is an average over the unknowns
    if prev is None:
        tz, tt = -J.solve(Gt), 1.0
    else:
        K = J.extend(Gt, prev[0] * wz, prev[1])
        rhs = np.zeros(z.size + 1)
        rhs[-1] = 1.0
        sol = K.solve(rhs)
        tz, tt = sol[:-1], sol[-1]
    nrm = math.sqrt(wz * float(tz @ tz) + tt**2)
    tz, tt = tz / nrm, tt / nrm
    if prev is not None and wz * float(tz @ prev[0]) + tt * prev[1] < 0:
        tz, tt = -tz, -tt
    return tz, tt


def _correct(family: Callable[[float], Any], name: str, zp: np.ndarray, tp: float, tau: tuple,
             solver: NewtonOptions, max_iter: int) -> tuple[np.ndarray, float, int]:
    """Newton on G(z, t) = 0 with the arclength condition tau . ((z, t) - (zp, tp)) = 0."""
    z, t = zp.copy(), tp
    wz = 1.0 / z.size
    history: list[float] = []
    for it in range(max_iter + 1):
        pr = family(t)
        if not pr.admissible(z):
            raise ConvergenceError("corrector left the admissible states", history)
        G, J = pr.residual_jacobian(z)
        r, _ = _norms(G, pr.scale(z))
        history.append(r)
        # the arclength condition is linear: Newton satisfies it exactly after one step
        roundoff = getattr(pr, "roundoff", None)
        floor = max(solver.floor * solver.tol, roundoff(z) if roundoff else 0.0)
        if r <= solver.tol or (it and r <= floor and r > 0.5 * history[-2]):
            return z, t, it
        if it == max_iter or not np.isfinite(r):
            break
        arc = wz * float(tau[0] @ (z - zp)) + tau[1] * (t - tp)
        K = J.extend(pr.dresidual(z, name), tau[0] * wz, tau[1])
        d = K.solve(np.concatenate([G, [arc]]))
        z, t = z - d[:-1], t - d[-1]
    raise ConvergenceError(f"corrector: no convergence in {max_iter} iterations", history)


Adapt = Callable[[Callable[[float], Any], np.ndarray, float], tuple]


class StopBranch(Exception):  # noqa: N818 - a signal, not an error
    """Raised by ``on_point`` to end a branch at that point; the message says why."""


def follow(family: Callable[[float], Any], z: np.ndarray, t0: float, t1: float, name: str,
           solver: NewtonOptions, opts: ContinuationOptions, *, adapt: Adapt | None = None,
           on_point: Callable[[Any, np.ndarray, float], None] | None = None) -> BranchStats:
    """Follow the solutions of family(t).residual(z) = 0 from the solution z at t0 towards t1.

    ``adapt(family, z, t) -> (family, z, changed)`` may rebuild the discretisation after a
    point; ``on_point(problem, z, t)`` sees every point, the first included, and may end the
    branch there by raising StopBranch (its message becomes ``stats.stopped``).
    """
    stats = BranchStats()
    clock = time.perf_counter()
    direction = math.copysign(1.0, t1 - t0)
    lo, hi = min(t0, t1), max(t0, t1)
    span = hi - lo

    def accept(z: np.ndarray, t: float) -> bool:
        """Record a point; False if on_point ended the branch."""
        try:
            if on_point is not None:
                on_point(family(t), z, t)
        except StopBranch as stop:
            stats.stopped = str(stop)
            return False
        stats.points += 1
        return True

    t = t0
    if not accept(z, t):
        stats.seconds = time.perf_counter() - clock
        return stats
    tz, tt = _tangent(family(t), z, name, None)
    tau = (tz * direction, tt * direction)
    ds = opts.ds0
    while True:
        if stats.points >= opts.max_points:
            stats.stopped = f"max_points = {opts.max_points} reached"
            break
        if opts.max_step is not None and abs(tau[1]) > 0:
            ds = min(ds, opts.max_step / abs(tau[1]))
        zp, tp = z + ds * tau[0], t + ds * tau[1]
        last = (tp - t1) * direction >= 0
        try:
            if last:  # land exactly on the end value from the interpolated predictor
                pr = family(t1)
                frac = (t1 - t) / (tp - t)
                zn, st = newton(pr.residual_jacobian, z + frac * ds * tau[0], pr.scale,
                                pr.admissible, solver, what="landing Newton",
                                roundoff=getattr(pr, "roundoff", None),
                                residual=getattr(pr, "residual", None))
                it, tn = st.iterations, t1
            else:
                zn, tn, it = _correct(family, name, zp, tp, tau, solver, opts.max_corrector)
        except (ConvergenceError, ParameterError, ValueError, np.linalg.LinAlgError) as err:
            stats.steps_rejected += 1
            ds /= 2
            if ds < opts.ds_min:
                stats.stopped = f"step size below ds_min at t = {t:.6g}: {err}"
                break
            continue
        stats.corrector_iterations += it
        changed = False
        if adapt is not None:
            family, zn, changed = adapt(family, zn, tn)
            stats.remeshes += bool(changed)
        prev = tau
        tau = _tangent(family(tn), zn, name, None if changed else prev)
        if changed and tau[1] * prev[1] < 0:  # no state tangent to orient by: keep dt/ds
            tau = (-tau[0], -tau[1])
        if prev[1] * tau[1] < 0:
            stats.folds.append(tn)
        z, t = zn, tn
        if not accept(z, t) or last:
            break
        if not lo - 1e-12 * max(span, 1.0) <= t <= hi + 1e-12 * max(span, 1.0):
            stats.stopped = f"the branch left [{lo:.6g}, {hi:.6g}] at t = {t:.6g}"
            if stats.folds:
                stats.stopped += f" after a fold at t = {stats.folds[-1]:.6g}"
            break
        ds = min(opts.ds_max, ds * (1.6 if it <= 3 else 1.0 if it <= 5 else 0.6))
    stats.seconds = time.perf_counter() - clock
    return stats


def branch(params: MesoParams | None = None, param: str = "ell_ec", start: float | None = None,
           stop: float | None = None, *, max_step: float | None = None, min_points: int = 0,
           mesh: MeshOptions | None = None, solver: NewtonOptions | None = None,
           options: ContinuationOptions | None = None, n_profiles: int = 8,
           progress: Callable[[float, dict], Any] | None = None,
           **changes: Any) -> xr.Dataset:
    """Follow equilibria from ``param = start`` to ``stop``; returns an xarray Dataset.

    ``min_points`` bounds the step so that at least that many points lie between start and stop
    (ell_ec steps are measured in log ell_ec). The dataset has the scalar results on dimension
    ``point`` and ``n_profiles`` profiles h, xi, u (on the whole domain, interpolated to a common
    grid ``x_profile``); attributes hold the parameters, the solver statistics, fold points and
    why the branch stopped (if it did not reach ``stop``).
    """
    if param not in CONTINUATION:
        raise ParameterError("param", param, "one of " + ", ".join(CONTINUATION))
    cp = CONTINUATION[param]
    params = (params or MesoParams()).with_(**changes)
    mesh, solver = mesh or MeshOptions(), solver or NEWTON
    start = params.flat()[param] if start is None else start
    if stop is None:
        raise ParameterError("stop", stop, "a parameter value")
    for name, value in (("start", start), ("stop", stop)):
        try:
            params.with_(**{param: value})
        except ParameterError as err:
            raise ParameterError(name, value, f"a value of {param} the model accepts",
                                 str(err)) from None
    params = params.with_(**{param: start})
    t0, t1 = cp.to_t(start), cp.to_t(stop)
    if t0 == t1:
        raise ParameterError("stop", stop, f"a value different from start = {start}")
    if min_points and max_step is None:
        max_step = abs(t1 - t0) / max(min_points - 1, 1)
    opts = options or ContinuationOptions(ds_max=min(0.5, max_step or 0.5),
                                          ds0=min(0.05, max_step or 0.05), max_step=max_step)

    def family_on(pr: MesoProblem) -> Callable[[float], MesoProblem]:
        return lambda t: MesoProblem(params.with_(**{param: cp.from_t(t)}), pr.X, pr.i_pin)

    def remesh(family: Callable, z: np.ndarray, t: float) -> tuple:
        pr = family(t)
        new = adapt(State(pr, z, NewtonStats()), mesh, solver)
        changed = new.problem.X is not pr.X
        return (family_on(new.problem) if changed else family), new.z, changed

    records, fields = [], []

    def on_point(pr: MesoProblem, z: np.ndarray, t: float) -> None:
        try:
            row = dict(result_from_state(State(pr, z, NewtonStats()), mesh).scalars)
        except InadmissibleError as err:
            raise StopBranch(f"the branch reached the edge of the admissible states at {param} = "
                             f"{cp.from_t(t):.6g}: {str(err).split('; residual history')[0]}"
                             ) from None
        row[param] = cp.from_t(t)
        records.append(row)
        fields.append(full_fields(pr, z))
        if progress is not None:
            progress(min(abs(t - t0) / abs(t1 - t0), 1.0), row)

    state = initial_state(params, mesh, solver)
    stats = follow(family_on(state.problem), state.z, t0, t1, param, solver, opts,
                   adapt=remesh, on_point=on_point)
    stats.folds = [cp.from_t(t) for t in stats.folds]
    return _dataset(params, param, records, fields, n_profiles, stats)


def _dataset(params: MesoParams, param: str, records: list[dict], fields: list[tuple],
             n_profiles: int, stats: BranchStats) -> xr.Dataset:
    """The branch by the one rule (softwet.io.netcdf.sequence_dataset): scalars on ``point``,
    ``n_profiles`` profiles h, xi, u on a common grid ``x_profile``."""
    data, coords = {}, {}
    n_profiles = min(n_profiles, len(records))
    if n_profiles:
        idx = np.unique(np.linspace(0, len(records) - 1, n_profiles).round().astype(int))
        rmax = max(r["r"] for r in records)
        grid = np.linspace(-2 * rmax, 2 * rmax, 2001)
        coords = {"profile": np.arange(idx.size), "x_profile": grid}
        data["profile_point"] = ("profile", idx)
        for j, k in ((1, "h"), (2, "xi"), (3, "u")):
            data[k] = (("profile", "x_profile"),
                       np.array([np.interp(grid, fields[i][0], fields[i][j]) for i in idx]))
    attrs = {"points": stats.points, "steps_rejected": stats.steps_rejected,
             "corrector_iterations": stats.corrector_iterations, "remeshes": stats.remeshes,
             "folds": np.array(stats.folds, dtype=float), "seconds": stats.seconds,
             "stopped": stats.stopped}
    return sequence_dataset("meso_branch", "meso", records, params.flat(), param=param,
                            data=data, coords=coords, attrs=attrs)
