"""Time evolution of the mesoscopic model (eq:graddyn1 .. eq:graddyn3, fig:dynamics).

``evolve()`` integrates ``MesoDynamics`` from an initial condition and records snapshots at
output times (``times``, or ``snapshots`` log-spaced times from 1e-6 t_end to t_end, plus t = 0):

* on (time, x): the fields h, xi, u (the mesh is fixed);
* on time: ``energy`` (the excess over the flat state h = h_a, xi = 0, u = u'_inf x on the same
  mesh; ``energy_total`` is F itself), ``volume`` (sum w (h - h_a)), the dissipations ``D_h``,
  ``D_xi``, ``D_u`` (dF/dt = -(D_h + D_xi + D_u)), ``xi_integral`` (int xi dx, which relaxes as
  exp(-kappa t / zeta), sec:mesomodel-summ), ``theta_L_deg`` and ``r`` (softwet.analysis
  .contact_angle; NaN unless there is exactly one drop), the drop statistics ``n_drops``,
  ``mean_drop_size``, ``mean_drop_volume`` and the integrator's ``dt`` and ``steps``.
  A *drop* is a maximal connected set of nodes with h > H_PIN h_a = 2 h_a (the contact-line
  marker of the equilibrium solver), cyclically on periodic domains; a wet set covering the whole
  domain is a film, not a drop. ``mean_drop_size`` is the mean width (sum of nodal weights) and
  ``mean_drop_volume`` the mean of int (h - h_a) dx over the drops;
* on ``step`` (every accepted step, IDA's internal ones included, and the initial state as
  step 0): ``step_time``, ``step_energy`` (excess), ``step_dt`` and ``step_dissipation`` =
  D_h + D_xi + D_u, to check the decay of F and the balance dF/dt = -D.

Integrators (``integrator``): 'bdf2' (the default) is our adaptive BDF2 (softwet.meso.integrate),
the paper's scheme, which also rejects any step that would raise F; 'ida' is SUNDIALS IDA,
variable-order BDF (orders 1-5) through softwet.meso.ida, the cross-check, which can only count
energy increases (``attrs['energy_increases']``: steps raising F by more than
``step.energy_slack`` max(|F|, 1); 0 on the spreading runs of the tests). Both get the same
system, Jacobian and ``step.rtol``, ``step.atol``, and leave the pressures out of the error test;
IDA also takes ``step.dt_max`` (as its max_step), the other step options are bdf2's.
bdf2 is the default: with 50 output times at the default tolerances it is as fast as IDA at
equal error even without IDA's restarts (below), three times faster than IDA restarted, faster
on periodic films (banded LU against SuperLU), and it never accepts an energy increase; IDA
pays for tight tolerances, where its higher orders take fewer steps (docs/benchmarks.md).

IDA runs go from output time to output time: IDA is started afresh at each from the state there,
made consistent (softwet.meso.ida.consistent_state: p = dF/dh / w exactly; the fields are kept)
with y' from initial_derivative, its first step the last full step before. The run is thus a
deterministic function of the states at the output times, and those are what IDA's checkpoints
hold. bdf2 runs are one step sequence, deterministic given the BDF2State (t, y, dt, history,
the last error estimate, and the state and cj of the kept factorisation, which is recomputed).

Output file (``out``) and checkpoints: softwet.meso.runfile. The final attributes hold the
solver statistics ``stats_*`` (IDA: steps, residual_evaluations, jacobian_evaluations, restarts,
seconds; bdf2: steps, rejected, rejected_energy, newton_iterations, jacobians, linear_solves,
newton_failures, seconds and the step controller's last_error, jacobian_cj, jacobian_rate),
``energy_increases``, ``status`` and ``stopped``.

Checkpoints (``checkpoint``, default ``out + '.ckpt.npz'``; none without either): at most every
``checkpoint_every`` wall-clock seconds (bdf2: checked after each accepted step; IDA: at the
first output time after the interval), after a failure or an interrupt (IDA: of the last output
time, dropping the steps since), and at the end, an .npz is written atomically with the
integrator's state (``integrator``; t, y, dt, bdf2's history and the state of its kept
factorisation, the counters by name), the index
of the next snapshot, the scalar rows of the recorded snapshots, the step history and the run's
configuration (parameters, kinetics, initial condition, mesh, output times; without ``out``
also the snapshot fields). ``resume=True`` checks the configuration (an error names what
differs), truncates the output file to the recorded snapshots and goes on: the state and history
are restored exactly and the step sequence is deterministic, so the result is that of an
uninterrupted run (bitwise, tests/meso/test_resume.py). Step options and the integrator are not
part of the configuration: a failed run may be resumed with other tolerances, or with the other
integrator (which then takes over t, y and dt, its counters starting from 0).

``until_steady=TOL`` stops when |dF/dt| / max(|F_excess|, gamma_LV h_a) < TOL (a rate, in units
of 1 / time) between consecutive accepted steps, after at least MIN_STEADY_STEPS steps; the last
snapshot is then taken at the stopping time and ``attrs['stopped']`` says why.
"""

from __future__ import annotations

import importlib
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

import softwet
from softwet.errors import ConvergenceError, ParameterError
from softwet.io.netcdf import netcdf_attrs
from softwet.meso.dynamics import Kinetics, MesoDynamics
from softwet.meso.initial import MESH, initial_condition
from softwet.meso.integrate import BDF2State, IDAState, IntegrationError, State, StepOptions, bdf2
from softwet.meso.mesh import MeshOptions
from softwet.meso.options import T_MAX, InitialCondition, RunOptions
from softwet.meso.params import MesoParams
from softwet.meso.runfile import (
    FIELDS,
    EvolveError,
    RunStore,
    create_nc,
    load_checkpoint,
    read_records,
    rows_to_records,
)
from softwet.solvers import serial_openblas

__all__ = ["EvolveError", "evolve", "output_times"]

MIN_STEADY_STEPS = 5
KINETICS, STEP = Kinetics(), StepOptions()  # defaults (frozen)


def output_times(t_end: float | None, snapshots: int = 50,
                 times: Any = None) -> np.ndarray:
    """The positive output times (t = 0 is recorded as well)."""
    if times is not None:
        out = np.unique(np.asarray(times, dtype=float).ravel())
        if out.size == 0 or not np.all(np.isfinite(out)) or out[0] <= 0 or out[-1] > T_MAX:
            raise ParameterError("times", list(out), f"output times in (0, {T_MAX:g}]")
        if t_end is not None:
            if out[-1] > t_end:
                raise ParameterError("times", float(out[-1]), f"times <= t_end = {t_end:g}")
            out = np.unique(np.append(out, t_end))
        return out
    if t_end is None or not (math.isfinite(t_end) and 0 < t_end <= T_MAX):
        raise ParameterError("t_end", t_end, f"an end time in (0, {T_MAX:g}] (or output times)")
    if int(snapshots) < 1:
        raise ParameterError("snapshots", snapshots, "at least 1")
    return np.geomspace(t_end * 1e-6, t_end, int(snapshots)) if snapshots > 1 else np.array([t_end])


def _steady(until_steady: float | None, steps: int, row: tuple[float, ...],
            prev: tuple[float, ...], scale: float) -> bool:
    """|dF/dt| / max(|F|, scale) < until_steady between two step rows (after enough steps)."""
    if until_steady is None or steps < MIN_STEADY_STEPS:
        return False
    return abs(row[1] - prev[1]) / (row[0] - prev[0]) / max(abs(row[1]), scale) < until_steady

def _ida_module() -> Any:
    try:
        return importlib.import_module("softwet.meso.ida")
    except ImportError as err:
        raise ParameterError("integrator", "ida", "'bdf2'", f"softwet.meso.ida: {err}") from err


@serial_openblas
def evolve(params: MesoParams | None = None, *, kinetics: Kinetics = KINETICS,
           initial: str = "cap", initial_angle: float | None = None,
           film_height: float | None = None, amplitude: float | None = None,
           seed: int | None = None, periodic: bool | None = None, length: float | None = None,
           film_dx: float | None = None,
           t_end: float | None = None, snapshots: int = 50, times: Any = None,
           out: str | os.PathLike[str] | None = None,
           checkpoint: str | os.PathLike[str] | None = None, checkpoint_every: float = 60.0,
           resume: bool = False, overwrite: bool = False, until_steady: float | None = None,
           integrator: str = "bdf2",
           step: StepOptions = STEP, mesh: MeshOptions = MESH,
           callback: Callable[[float, dict, dict], Any] | None = None,
           progress: Callable[[float, float, float], Any] | None = None,
           **changes: Any) -> xr.Dataset:
    """Integrate the gradient dynamics from an initial condition (see the module docstring).

    ``initial``: 'cap' (``initial_angle`` in deg, default 1.5 theta_Y(lam_inf); below Young's
    angle the drop recedes), 'film' (``film_height`` in units of h_a, default 3, relative
    perturbation ``amplitude``, ``seed``, ``length``, spacing ``film_dx`` h_a; periodic by
    default) or 'substrate'. Parameters as a MesoParams and/or keyword changes
    (``ell_ec=0.05, gamma_SV1=1.0``). ``integrator``: 'bdf2' (our BDF2, the default) or
    'ida' (SUNDIALS IDA). ``callback(t, fields, scalars)`` is called at each snapshot,
    ``progress(t, dt, energy)`` after each accepted (internal) step. An existing ``out`` or
    checkpoint is continued with ``resume=True`` (the file is validated against the checkpoint)
    or replaced with ``overwrite=True``, never silently overwritten. Raises EvolveError (an
    IntegrationError) after writing the data so far and a checkpoint when the integration
    fails (IDA gives up, or the BDF2 step size falls below ``step.dt_min``).
    """
    params = (params or MesoParams()).with_(**changes)
    RunOptions(t_end, snapshots, None if times is None else list(np.ravel(times)),
               checkpoint_every, until_steady, integrator)  # validates
    ida = _ida_module() if integrator == "ida" else None
    ts = output_times(t_end, snapshots, times)
    ic = InitialCondition(initial, initial_angle, film_height, amplitude, seed, periodic, length,
                          film_dx)
    (x, h, xi, u, period), settings = initial_condition(params, ic, mesh)
    system = MesoDynamics(params, x, kinetics, period)
    y0 = system.state(h, xi, u)
    flat = system.free_energy(system.state(np.full_like(x, params.h_a), 0 * x,
                                           params.surface.du_inf * x))
    config = {**params.flat(), "eta": kinetics.eta, "zeta": kinetics.zeta, **settings,
              "times": [float(t) for t in ts]}
    out = Path(out) if out is not None else None
    if checkpoint is None and out is not None:
        checkpoint = out.with_name(out.name + ".ckpt.npz")
    ckpt = Path(checkpoint) if checkpoint is not None else None
    attrs = netcdf_attrs({**config, "times": None, "t_end": float(ts[-1]),
                          "period": period, "until_steady": until_steady})
    attrs |= netcdf_attrs(asdict(step), "step_")
    attrs |= {"kind": "meso_evolve", "integrator": integrator,
              "theta_Y_inf_deg": params.theta_Y_inf_deg, "energy_flat": flat, "n_nodes": x.size,
              "softwet_version": softwet.__version__}
    run = RunStore(system, flat, out, ckpt, config, attrs, callback=callback,
               energy_slack=step.energy_slack)
    if out is not None and ckpt is not None and out.resolve() == ckpt.resolve():
        raise ParameterError("checkpoint", os.fspath(ckpt), "a file other than the output file")
    if not resume and not overwrite:
        for name, p in (("out", out), ("checkpoint", ckpt)):
            if p is not None and p.exists():
                raise ParameterError(name, os.fspath(p), "a new file", "a run is there: resume "
                                     "it (resume=True, --resume) or replace it (overwrite=True, "
                                     "--overwrite)")
    for p in (out, ckpt):
        if p is not None:
            p.parent.mkdir(parents=True, exist_ok=True)

    st: State
    if resume:
        if ckpt is None:
            raise ParameterError("resume", None, "a checkpoint (or out) path")
        ck = load_checkpoint(ckpt, config)
        st, k0 = ck["state"], int(ck["next_index"])
        if st.y.size != y0.size:
            raise ParameterError("resume", os.fspath(ckpt), f"a state of {y0.size} unknowns")
        if ida is not None and not isinstance(st, IDAState):  # a bdf2 run goes on with IDA
            st = IDAState(st.t, ida.consistent_state(system, st.y), st.dt)
        elif ida is None and not isinstance(st, BDF2State):  # an IDA run goes on with bdf2
            st = BDF2State(st.t, st.y, st.dt if st.dt > 0 else step.dt0)
        if isinstance(st, BDF2State):
            st.dt = max(st.dt, step.dt_min)
        if out is not None:
            if not out.exists():
                raise ParameterError("resume", os.fspath(out), "the run's existing output file")
            recs = read_records(out, k0, x, ck["rows"])
            run.records = [(t, {}, sc) for t, _, sc in rows_to_records(ck, [{}] * k0)]
            create_nc(out, x, {**attrs, "status": "running"}, recs)
        else:
            fl = [{f: ck["field_" + f][i] for f in FIELDS} for i in range(k0)]
            run.records = rows_to_records(ck, fl)
        run.steps = [tuple(r) for r in ck["steps"].tolist()]
        if str(ck["status"]) in ("finished", "steady"):  # nothing left to do
            return run.finish(st.stats(), str(ck["status"]), str(ck["stopped"]))
    else:
        st = IDAState(0.0, y0) if ida is not None else BDF2State(0.0, y0, step.dt0)
        k0 = 1
        if out is not None:
            create_nc(out, x, {**attrs, "status": "running"}, [])
        run.snapshot(st)
        run.step_row(0.0, y0, 0.0)

    all_t = np.concatenate([[0.0], ts])
    if ida is not None:
        assert isinstance(st, IDAState)
        st, k, steady = _run_ida(ida, run, st, k0, all_t, step, progress, until_steady,
                                 checkpoint_every)
    else:
        assert isinstance(st, BDF2State)
        st, k, steady = _run_bdf2(run, st, k0, all_t, step, progress, until_steady,
                                  checkpoint_every)
    status = "steady" if steady else "finished"
    stopped = (f"steady state: |dF/dt| / max(|F|, gamma_LV h_a) < {until_steady:g} at "
               f"t = {st.t:.6g}") if steady else ""
    run.save(st, st.seconds, k, status, stopped)
    return run.finish(st.stats(), status, stopped)


def _run_bdf2(run: RunStore, st: BDF2State, k: int, all_t: np.ndarray, step: StepOptions,
              progress: Callable | None, until_steady: float | None,
              checkpoint_every: float) -> tuple[BDF2State, int, bool]:
    """BDF2 over the output times all_t[k:]: one step sequence, checkpoints at any step."""
    system = run.system
    mask = np.ones(system.N, bool)
    mask[system.algebraic] = False
    scale = system.params.surface.gamma_LV * system.params.h_a
    last_save, clock, steady = time.monotonic(), time.perf_counter(), False
    base_seconds = st.seconds

    def seconds() -> float:
        return base_seconds + time.perf_counter() - clock

    def on_step(s: BDF2State) -> bool:
        nonlocal last_save, steady
        prev = run.steps[-1]
        row = run.step_row(s.t, s.y, s.t - s.history[-1][0])
        if progress is not None:
            progress(s.t, row[2], row[1])
        if time.monotonic() - last_save >= checkpoint_every:
            run.save(s, seconds(), k, "running")
            last_save = time.monotonic()
        steady = _steady(until_steady, s.steps, row, prev, scale)
        return steady

    try:
        while k < all_t.size:
            st = bdf2(system, st, float(all_t[k]), step, mask, energy=system.free_energy,
                      on_step=on_step)
            base_seconds, clock = st.seconds, time.perf_counter()
            run.snapshot(st)
            k += 1
            if steady:
                break
            if time.monotonic() - last_save >= checkpoint_every:
                run.save(st, st.seconds, k, "running")
                last_save = time.monotonic()
    except IntegrationError as err:
        raise run.failed(st, k, err) from err
    except KeyboardInterrupt:
        run.save(st, seconds(), k, "interrupted")
        raise
    return st, k, steady


def _run_ida(ida: Any, run: RunStore, st: IDAState, k: int, all_t: np.ndarray, step: StepOptions,
             progress: Callable | None, until_steady: float | None,
             checkpoint_every: float) -> tuple[IDAState, int, bool]:
    """IDA from output time to output time, restarted at each from the state there (made
    consistent), so that the run is deterministic at that granularity: checkpoints (of that
    state) only at output times, and a resumed run is the uninterrupted one."""
    system = run.system
    scale = system.params.surface.gamma_LV * system.params.h_a
    max_step = step.dt_max if math.isfinite(step.dt_max) else 0.0
    last_save, steady = time.monotonic(), False
    n_steps = len(run.steps)  # step rows up to st.t
    done = 0  # internal steps of the current segment

    def on_step(t: float, y: np.ndarray) -> bool:
        nonlocal steady, done
        done += 1
        prev = run.steps[-1]
        row = run.step_row(t, y, t - prev[0])
        if progress is not None:
            progress(t, row[2], row[1])
        steady = _steady(until_steady, st.steps + done, row, prev, scale)
        return steady

    try:
        while k < all_t.size:
            t_next, done = float(all_t[k]), 0
            clock = time.perf_counter()
            res = ida.ida_integrate(system, st.y, [st.t, t_next], rtol=step.rtol,
                                    atol=step.atol, max_step=max_step,
                                    first_step=min(st.dt, t_next - st.t) if st.dt > 0 else 0.0,
                                    on_step=on_step)
            y = ida.consistent_state(system, res.y_final)
            run.steps[-1] = run.step_values(res.t_final, y, run.steps[-1][2])
            s = res.stats
            st = IDAState(res.t_final, y, res.dt_last, [], st.steps + s["steps"],
                          st.residual_evaluations + s["residual_evaluations"],
                          st.jacobian_evaluations + s["jacobian_evaluations"], st.restarts + 1,
                          st.seconds + time.perf_counter() - clock)
            run.snapshot(st)
            k, n_steps = k + 1, len(run.steps)
            if steady:
                break
            if time.monotonic() - last_save >= checkpoint_every:
                run.save(st, st.seconds, k, "running")
                last_save = time.monotonic()
    except ConvergenceError as err:  # from the last output time: the steps since are dropped
        raise run.failed(st, k, err, n_steps) from err
    except KeyboardInterrupt:
        run.save(st, st.seconds, k, "interrupted", n_steps=n_steps)
        raise
    return st, k, steady
