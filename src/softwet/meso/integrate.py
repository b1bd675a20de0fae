"""Adaptive variable-step BDF2 for implicit systems F(y, y') = 0 (the paper's time stepper).

Each step solves F(y, (a0 y + a1 y_n + a2 y_n-1) / dt) = 0 by a simplified Newton iteration from
the predictor (the quadratic extrapolation of the last three solutions, all unknowns, the
algebraic ones included), with a factorisation of the iteration matrix dF/dy + cj dF/dy',
cj = a0 / dt (banded LAPACK, bordered on periodic domains). Variable-step coefficients, with
w = dt / dt_prev: a0 = (1 + 2w) / (1 + w), a1 = -(1 + w), a2 = w^2 / (1 + w); the first step is
backward Euler.

Newton (the rules of SUNDIALS IDA): the iteration stops when the error left in the iterate,
estimated from the contraction rate as rate / (1 - rate) |d| (rate = (|d_m| / |d_0|)^(1/m)), is
below ``newton_tol`` in the units of the error test (IDA's constant, 0.33); a fixed tolerance on
|d| would iterate on far below what the error test can see. The factorisation is kept from
step to step while cj / cj_factorised stays within [(1 - dcj) / (1 + dcj), (1 + dcj) / (1 - dcj)]
(``reuse_dcj``) and its last rate was at most REUSE_RATE, its updates scaled by
2 / (1 + cj / cj_factorised). A factorisation is given up when Newton with it diverges
(rate > 0.9) or cannot meet the test within ``max_newton`` iterations at its rate, for a new one
at the last iterate (a full Newton step: the simplified iteration from the predictor stalls where
the drops change fast), or at the predictor if the iteration diverged (IDA's retry); a kept one
may be followed by two new ones, and the step is rejected when the second new one fails. Any
such matrix keeps the liquid volume: its h rows
sum to cj' w^T on the h columns (the mobility terms are a divergence), the predictor and the BDF2
formula conserve the volume, so the h rows of the residual sum to zero at the predictor and stay
so under every update.

Error test: the local error is estimated from the difference to the predictor (for constant
steps the BDF2 error is 2/11 of it), measured on the differential unknowns in the weighted RMS
norm with atol + rtol |y|; steps are rejected when it exceeds 1, when Newton fails, or (with an
energy) when the energy would increase. Step sizes: the predictive controller of Gustafsson
(the smaller of 0.9 err^(-1/3) and that times (dt / dt_prev) (err_prev / err)^(1/3)), which
sees the error grow from step to step as a drop vanishes and shortens the steps before they fail;
they change by at most ``max_growth`` per step, so that they can span many decades over a run.

Everything the step sequence depends on is in ``BDF2State`` (the last error estimate, and where
and at which cj the kept factorisation was computed, so that a resumed run refactorises the same
matrix): runs resume bitwise.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from softwet.errors import ConvergenceError, ParameterError
from softwet.parameters import check, param

ERROR_CONSTANT = 2.0 / 11.0
#: a kept factorisation whose last Newton contracted slower than this is not tried again: on the
#: dewetting film, 0.8 of the tries succeeded after a rate below 0.05, half after 0.1 - 0.2, 1 in
#: 5 after 0.2 - 0.3 (a failed try costs 2-4 iterations)
REUSE_RATE = 0.1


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
    newton_tol: float = param(0.33, "Newton tolerance on the error left in the iterate, "
                              "rate / (1 - rate) |update| (error-test units)", lo=0, lo_open=True)
    max_newton: int = param(4, "Newton iterations per factorisation and step", lo=1)
    reuse_dcj: float = param(0.25, "a factorisation is reused while (1 - dcj) / (1 + dcj) <= "
                             "cj / cj_factorised <= (1 + dcj) / (1 - dcj) (0: a new one every "
                             "step)", lo=0, hi=1, hi_open=True)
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
    newton_failures: int = 0  # factorisations given up within a step (a new one took over)
    seconds: float = 0.0
    last_error: float = 0.0  # error estimate of the last accepted step (the step controller's)
    # the kept factorisation: the state and cj it was computed at (checkpointed: a resumed run
    # refactorises the same matrix), and the factorisation itself (not checkpointed)
    jacobian_y: np.ndarray | None = None
    jacobian_cj: float = 0.0
    jacobian_rate: float = 0.0  # the last contraction rate measured with it
    lin: Any = field(default=None, repr=False, compare=False)

    def stats(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name not in ("y", "history", "jacobian_y", "lin")}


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


def _reusable(st: BDF2State, cj: float, dcj: float) -> bool:
    """The kept factorisation may serve a step at cj: IDA's rule on cj / cj_factorised, and
    the last rate measured with it at most REUSE_RATE."""
    if st.jacobian_y is None or dcj <= 0 or st.jacobian_rate > REUSE_RATE:
        return False
    r = cj / st.jacobian_cj
    return (1 - dcj) / (1 + dcj) <= r <= (1 + dcj) / (1 - dcj)


def _iterate(system: Any, st: BDF2State, y: np.ndarray, a0: float, base: np.ndarray,
             dt: float, iwt: np.ndarray, n_diff: int, opts: StepOptions, fresh: bool
             ) -> tuple[np.ndarray, bool, str]:
    """Newton iterations from y with the factorisation st.lin (module docstring). Returns the
    last iterate, whether it passed the test, and why not ('' if it contracted but could not
    meet the test in max_newton iterations at its rate)."""
    scale = 2 / (1 + (a0 / dt) / st.jacobian_cj)  # 1 for a new factorisation
    # the rate before one is measured (IDA): a new factorisation contracts fast, a kept one is
    # not trusted
    ss, d0 = (20.0 if fresh else 100.0), 0.0
    for m in range(opts.max_newton):
        try:
            d = st.lin.solve(system.residual(y, (a0 * y + base) / dt))
        except (RuntimeError, np.linalg.LinAlgError) as err:
            return y, False, str(err)
        if scale != 1:
            d *= scale
        st.linear_solves += 1
        st.newton_iterations += 1
        y = y - d
        if not np.all(np.isfinite(y)):
            return y, False, "non-finite Newton iterate"
        dn = _rms(d, iwt, n_diff)
        if m == 0:
            d0 = dn
            if dn <= 1e-4 * opts.newton_tol:
                return y, True, ""
        else:
            rate = (dn / d0) ** (1 / m) if d0 > 0 else 0.0
            if dn < 1e-2 * opts.newton_tol:  # at the round-off floor, whatever the rate
                return y, True, ""
            if rate > 0.9:
                return y, False, f"Newton diverges (rate {rate:.2f})"
            ss = rate / (1 - rate)
            st.jacobian_rate = rate
            if ss * dn <= opts.newton_tol:
                return y, True, ""
            # a factorisation that cannot meet the test in the iterations left is given up
            if ss * dn * rate ** (opts.max_newton - 1 - m) > opts.newton_tol:
                return y, False, ""
            continue
        if ss * dn <= opts.newton_tol:
            return y, True, ""
    return y, False, ""


def _newton(system: Any, st: BDF2State, y0: np.ndarray, a0: float, base: np.ndarray,
            dt: float, iwt: np.ndarray, n_diff: int, opts: StepOptions
            ) -> tuple[np.ndarray | None, str]:
    """Solve F(y, (a0 y + base) / dt) = 0 from the predictor y0 (module docstring): with the
    kept factorisation if it may serve, else (or when it fails) with a new one, and once more
    with one at the last iterate if that one contracted too slowly. Returns the solution and '',
    or None and why Newton failed."""
    cj = a0 / dt
    y, start = y0, y0
    tries = ("kept", "new", "again") if _reusable(st, cj, opts.reuse_dcj) else ("new", "again")
    for k, kind in enumerate(tries):
        if kind == "kept" and st.lin is None:  # resumed: the interrupted run's matrix again
            try:
                st.lin = system.linearize(st.jacobian_y, st.jacobian_cj)  # (not counted again)
            except (RuntimeError, np.linalg.LinAlgError):
                continue
        elif kind != "kept":
            try:
                st.lin = system.linearize(start, cj)
            except (RuntimeError, np.linalg.LinAlgError) as err:  # singular matrix
                st.lin, st.jacobian_y = None, None
                return None, str(err)
            st.jacobians += 1
            st.jacobian_y, st.jacobian_cj, st.jacobian_rate = start, cj, 0.0
        y, ok, reason = _iterate(system, st, start, a0, base, dt, iwt, n_diff, opts,
                                 kind != "kept")
        if ok:
            return y, ""
        if k == len(tries) - 1 or (kind == "new" and reason):  # a new one diverged: too long a step
            break
        st.newton_failures += 1
        # the next factorisation is computed at the last iterate, a full Newton step, unless
        # the iteration diverged from the predictor: then at the predictor (IDA's restart)
        start = y0 if reason else y
    return None, reason or f"Newton did not converge ({opts.max_newton} iterations each with "\
        "a factorisation at the predictor and at the last iterate)"


def bdf2(system: Any, st: BDF2State, t_end: float, opts: StepOptions,
         differential: np.ndarray, energy: Callable[[np.ndarray], float] | None = None,
         on_step: Callable[[BDF2State], bool | None] | None = None) -> BDF2State:
    """Advance ``st`` to ``t_end`` (exactly); ``on_step`` may return True to stop early.

    ``system`` has ``residual(y, yp)`` and ``linearize(y, cj)`` (a factorisation of
    dF/dy + cj dF/dy' with ``solve(rhs)``, kept in ``st`` across steps); ``differential`` masks
    the unknowns that enter the error estimate. Raises IntegrationError (the state keeps the
    last accepted step) when the step size falls below ``dt_min``.
    """
    clock = time.perf_counter()
    n_diff = int(np.count_nonzero(differential))
    e_now = energy(st.y) if energy is not None else None
    while st.t < t_end * (1 - 1e-15) - 1e-300:
        dt = min(st.dt, t_end - st.t)
        dt_prev = st.t - st.history[-1][0] if st.history else None
        a0, a1, a2 = _coefficients(dt, dt_prev)
        base = a1 * st.y + (a2 * st.history[-1][1] if st.history else 0.0)
        pred = _predict(st, st.t + dt) if st.history else st.y.copy()
        wt = opts.atol + opts.rtol * np.abs(st.y)
        # 1 / wt on the differential unknowns, 0 elsewhere: norms without boolean gathers
        iwt = np.where(differential, 1.0 / wt, 0.0)
        y, reason = _newton(system, st, pred, a0, base, dt, iwt, n_diff, opts)
        ok = y is not None
        if ok and st.history:
            err = _rms(ERROR_CONSTANT * (y - pred), iwt, n_diff)
        else:
            err = 0.5 if ok else math.inf
        if ok and err <= 1 and energy is not None:
            e_new = energy(y)
            if e_new > e_now + opts.energy_slack * max(abs(e_now), 1.0):
                ok, reason = False, "energy would increase"
                st.rejected_energy += 1
        if not ok or err > 1:
            st.rejected += 1
            if not ok:  # the kept factorisation is of no use at a quarter of the step
                st.lin, st.jacobian_y = None, None
            st.dt = dt * (0.25 if not ok else max(0.2, 0.9 * err ** (-1 / 3)))
            if st.dt < opts.dt_min:
                st.seconds += time.perf_counter() - clock
                raise IntegrationError(
                    f"step size {st.dt:.3g} below dt_min = {opts.dt_min:g} at t = {st.t:.6g} "
                    f"({reason or f'error estimate {err:.3g}'})", [])
            continue
        assert y is not None
        st.history = [*st.history[-1:], (st.t, st.y)]
        st.t, st.y = st.t + dt, y
        if energy is not None:
            e_now = e_new
        st.steps += 1
        if err == 0:
            grow = opts.max_growth
        else:
            grow = 0.9 * err ** (-1 / 3)
            if st.last_error > 0 and dt_prev is not None:  # Gustafsson's predictive control
                grow = min(grow, grow * (dt / dt_prev) * (st.last_error / err) ** (1 / 3))
            grow = min(opts.max_growth, grow)
        st.last_error = err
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
