"""Adaptive variable-step BDF2 for implicit systems F(y, y') = 0 (the paper's time stepper).

Each step solves F(y, (a0 y + a1 y_n + a2 y_n-1) / dt) = 0 by Newton's method with the
Jacobian dF/dy + (a0/dt) dF/dy' (factorised by the system: banded LAPACK, bordered on periodic
domains), refreshed within a step only when Newton contracts slowly. It is not carried over to
the next step: Newton then contracts only linearly from the predictor, and the extra iterations
cost more than the factorisations saved (measured on the dewetting film, docs/dynamics.md).
Variable-step coefficients, with w = dt / dt_prev:
a0 = (1 + 2w) / (1 + w), a1 = -(1 + w), a2 = w^2 / (1 + w); the first step is backward Euler.
The local error is estimated from the difference to the quadratic extrapolation of the last three
solutions (for constant steps the BDF2 error is 2/11 of it), measured on the differential unknowns
in the weighted RMS norm with atol + rtol |y|; steps are rejected when it exceeds 1, when Newton
fails, or (with an energy) when the energy would increase. Step sizes change by at most
``max_growth`` per step, so that they can span many decades over a run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from softwet.errors import ConvergenceError, ParameterError
from softwet.parameters import check, param

ERROR_CONSTANT = 2.0 / 11.0


class IntegrationError(ConvergenceError):
    """Time stepping cannot proceed (step size below its minimum)."""


@dataclass(frozen=True)
class StepOptions:
    """Tolerances and limits of the BDF2 integrator."""

    rtol: float = param(1e-4, "relative tolerance of the time stepper", lo=0, hi=1, lo_open=True,
                        hi_open=True)
    atol: float = param(1e-7, "absolute tolerance of the time stepper", lo=0, lo_open=True)
    dt0: float = param(1e-6, "first step size", lo=0, lo_open=True)
    dt_min: float = param(1e-14, "smallest step size before the run fails", lo=0, lo_open=True)
    dt_max: float = param(math.inf, "largest step size", lo=0, lo_open=True, finite=False)
    max_growth: float = param(2.0, "largest growth of the step size per step", lo=1,
                              lo_open=True)
    newton_tol: float = param(1e-3, "Newton tolerance on the weighted RMS norm of the update "
                              "(error-test units)", lo=0, lo_open=True)
    max_newton: int = param(8, "Newton iterations per step", lo=1)
    energy_slack: float = param(1e-12, "relative energy increase tolerated as round-off", lo=0)

    def __post_init__(self) -> None:
        check(self)
        if not (0 < self.dt_min <= self.dt0 <= self.dt_max):
            raise ParameterError("dt0", self.dt0, "dt_min <= dt0 <= dt_max, all > 0")
        if not self.max_growth > 1:
            raise ParameterError("max_growth", self.max_growth, "max_growth > 1")


@dataclass
class BDF2State:
    """Everything needed to continue a run (checkpointed as it is)."""

    t: float
    y: np.ndarray
    dt: float
    history: list[tuple[float, np.ndarray]] = field(default_factory=list)  # earlier (t, y)
    steps: int = 0
    rejected: int = 0
    rejected_energy: int = 0
    newton_iterations: int = 0
    jacobians: int = 0
    linear_solves: int = 0
    seconds: float = 0.0

    def stats(self) -> dict[str, Any]:
        d = asdict(self)
        for k in ("y", "history"):
            d.pop(k)
        return d


def _coefficients(dt: float, dt_prev: float | None) -> tuple[float, float, float]:
    if dt_prev is None:
        return 1.0, -1.0, 0.0
    w = dt / dt_prev
    return (1 + 2 * w) / (1 + w), -(1 + w), w**2 / (1 + w)


def _predict(st: BDF2State, t: float) -> np.ndarray:
    """Extrapolation of the last (up to) three solutions to time t."""
    pts = [*st.history[-2:], (st.t, st.y)]
    ts = [p[0] for p in pts]
    out = np.zeros_like(st.y)
    for i, (ti, yi) in enumerate(pts):
        L = 1.0
        for j, tj in enumerate(ts):
            if j != i:
                L *= (t - tj) / (ti - tj)
        out += L * yi
    return out


def _rms(v: np.ndarray, iwt: np.ndarray, n: int) -> float:
    """Weighted RMS norm of v over the n unknowns where iwt (1 / weight) is nonzero."""
    s = v * iwt
    return math.sqrt(float(np.sum(s * s)) / n)


def bdf2(system: Any, st: BDF2State, t_end: float, opts: StepOptions,
         differential: np.ndarray, energy: Callable[[np.ndarray], float] | None = None,
         on_step: Callable[[BDF2State], bool | None] | None = None) -> BDF2State:
    """Advance ``st`` to ``t_end`` (exactly); ``on_step`` may return True to stop early.

    ``system`` has ``residual(y, yp)`` and ``linearize(y, cj)`` (a factorisation of
    dF/dy + cj dF/dy' with ``solve(rhs)``; kept within a step while Newton contracts fast, so
    every iterate solves the linearised equations with the step's own cj and the liquid volume
    stays exact); ``differential`` masks the
    unknowns that enter the error estimate. Raises IntegrationError (the state keeps the last
    accepted step) when the step size falls below ``dt_min``.
    """
    clock = time.perf_counter()
    n_diff = int(np.count_nonzero(differential))
    e_now = energy(st.y) if energy is not None else None
    while st.t < t_end * (1 - 1e-15) - 1e-300:
        dt = min(st.dt, t_end - st.t)
        dt_prev = st.t - st.history[-1][0] if st.history else None
        a0, a1, a2 = _coefficients(dt, dt_prev)
        base = a1 * st.y + (a2 * st.history[-1][1] if st.history else 0.0)
        y = _predict(st, st.t + dt) if st.history else st.y.copy()
        wt = opts.atol + opts.rtol * np.abs(st.y)
        # 1 / wt on the differential unknowns, 0 elsewhere: norms without boolean gathers
        iwt = np.where(differential, 1.0 / wt, 0.0)
        ok, reason, prev, lin = False, "", math.inf, None
        for _ in range(opts.max_newton):
            try:
                if lin is None:  # first: a system may keep what the residual needs from it
                    lin = system.linearize(y, a0 / dt)
                    st.jacobians += 1
                R = system.residual(y, (a0 * y + base) / dt)
                d = lin.solve(R)
            except (RuntimeError, np.linalg.LinAlgError) as err:  # singular matrix
                reason = str(err)
                break
            st.linear_solves += 1
            st.newton_iterations += 1
            y = y - d
            if not np.all(np.isfinite(y)):
                reason = "non-finite Newton iterate"
                break
            dn = _rms(d, iwt, n_diff)
            # converged, or stagnating at the round-off level well inside the error test
            if dn < opts.newton_tol or (dn < 1e-2 and dn > 0.5 * prev):
                ok = True
                break
            if dn > 0.2 * prev:  # slow contraction: refresh the Jacobian
                lin = None
            prev = dn
        else:
            reason = f"Newton did not converge in {opts.max_newton} iterations"
        if ok and st.history:
            est = ERROR_CONSTANT * (y - _predict(st, st.t + dt))
            err = _rms(est, iwt, n_diff)
        else:
            err = 0.5 if ok else math.inf
        if ok and err <= 1 and energy is not None:
            e_new = energy(y)
            if e_new > e_now + opts.energy_slack * max(abs(e_now), 1.0):
                ok, reason = False, "energy would increase"
                st.rejected_energy += 1
        if not ok or err > 1:
            st.rejected += 1
            st.dt = dt * (0.25 if not ok else max(0.2, 0.9 * err ** (-1 / 3)))
            if st.dt < opts.dt_min:
                st.seconds += time.perf_counter() - clock
                raise IntegrationError(
                    f"step size {st.dt:.3g} below dt_min = {opts.dt_min:g} at t = {st.t:.6g} "
                    f"({reason or f'error estimate {err:.3g}'})", [])
            continue
        st.history = [*st.history[-1:], (st.t, st.y)]
        st.t, st.y = st.t + dt, y
        if energy is not None:
            e_now = e_new
        st.steps += 1
        grow = opts.max_growth if err == 0 else min(opts.max_growth, 0.9 * err ** (-1 / 3))
        if dt == st.dt:  # a step shortened to land on t_end leaves the controller's dt as it is
            st.dt = min(opts.dt_max, dt * max(grow, 0.2))
        if on_step is not None and on_step(st):
            break
    st.seconds += time.perf_counter() - clock
    return st


@dataclass
class IDAState:
    """An IDA run at an output time (or where it stopped): IDA is restarted from (t, y) there,
    so this is all it needs to go on (checkpointed as it is)."""

    t: float
    y: np.ndarray
    dt: float = 0.0  # the last full internal step: the restart's first step (0: IDA's choice)
    history: list[tuple[float, np.ndarray]] = field(default_factory=list)  # none: a restart
    steps: int = 0
    residual_evaluations: int = 0
    jacobian_evaluations: int = 0
    restarts: int = 0
    seconds: float = 0.0

    def stats(self) -> dict[str, Any]:
        return {k: v for k, v in asdict(self).items() if k not in ("y", "history")}


State = BDF2State | IDAState


def integrator_name(st: State) -> str:
    return "ida" if isinstance(st, IDAState) else "bdf2"
