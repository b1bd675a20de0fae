"""Our BDF2 against SUNDIALS IDA on a spreading drop, to t = 100; prints two markdown tables.

1. The integrators alone (one call each, outputs at t = 10 and 100) on a 30 deg cap on a uniform
   mesh of 201 or 801 nodes. Errors are max |h, xi, u - reference| / max h(0) at t = 10 (drop
   still spreading) and t = 100, the reference being IDA at rtol = 1e-10, atol = 1e-13; "diff"
   is the same measure between bdf2 and IDA (sparse) at the same rtol. "(+p)" puts the
   pressures into the error test (bdf2's is without them, and so is IDA's by default,
   softwet.meso.ida: with them IDA over-resolves p and is held back at low order after a
   restart).
2. ``evolve()`` as run by ``softwet meso evolve``: the spreading cap of the default parameters
   at h_a = 5e-3 on the default graded mesh (1257 nodes), to t_end = 100 with 1, 10 or 50
   log-spaced output times, at rtol 1e-4 .. 1e-6 (atol 1e-7, the default, and 1e-9): bdf2 (one
   step sequence); IDA as evolve runs it, restarted at each output time (for checkpoints and
   bitwise resumes); and IDA in one call through the same output times with evolve's
   bookkeeping (``ida_one_call``: a step row per internal step, the snapshot scalars), i.e. IDA
   without restarts. Errors: max over h, xi, u
   of |. - reference| / max h(0) at t_end and over all snapshots, the reference being IDA at
   rtol = 1e-10, atol = 1e-13 in one call.

softwet.meso.ida limits the OpenMP team of scikit-sundae's SuperLU_MT to one thread (no
OMP_NUM_THREADS needed). Times: table 1 wall (one run each), table 2 the smallest CPU (process)
time of ``--repeats`` runs, as the machine is shared.
Run: python benchmarks/bench_dynamics.py [--evolve-only] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np

from softwet.meso.dynamics import Kinetics, MesoDynamics
from softwet.meso.evolution import evolve, output_times
from softwet.meso.ida import ida_integrate
from softwet.meso.initial import MESH, initial_condition
from softwet.meso.integrate import BDF2State, StepOptions, bdf2
from softwet.meso.options import InitialCondition
from softwet.meso.params import MesoParams
from softwet.meso.runfile import RunStore

T_OUT = (10.0, 100.0)
T_END = 100.0  # evolve_runs
P = MesoParams(ell_ec=0.05, h_a=5e-3).with_(lam_inf=1.2, gamma_SV1=1.0)


def spreading(n: int) -> tuple[MesoDynamics, np.ndarray]:
    """A 30 deg cap of half-width 0.9 on [-2.5, 2.5], its edge smoothed over ~h_a."""
    x = np.linspace(-2.5, 2.5, n)
    d = MesoDynamics(P, x, Kinetics(1.0, 1.0))
    theta = math.radians(30)
    R = 0.9 / math.sin(theta)
    z = np.sqrt(np.maximum(R**2 - x**2, 0)) - R * math.cos(theta)
    return d, d.state(P.h_a + 0.5 * (z + np.sqrt(z**2 + P.h_a**2)), 0 * x, d.du * x)


def run_bdf2(d: MesoDynamics, y0: np.ndarray, rtol: float, with_p: bool) -> tuple[list, dict]:
    mask = np.ones(d.N, bool)
    if not with_p:
        mask[d.algebraic] = False
    st, ys = BDF2State(0.0, y0.copy(), 1e-6), []
    for t in T_OUT:
        ys.append(bdf2(d, st, t, StepOptions(rtol=rtol), mask, energy=d.free_energy).y.copy())
    return ys, {"steps": st.steps, "rejected": st.rejected, "newton": st.newton_iterations,
                "jac": st.jacobians}


def run_ida(d: MesoDynamics, y0: np.ndarray, rtol: float, how: tuple[str, bool]
            ) -> tuple[list, dict]:
    linsolver, with_p = how
    r = ida_integrate(d, y0, [0.0, *T_OUT], rtol=rtol, linsolver=linsolver,
                      suppress_alg=not with_p)
    s = r.stats
    return list(r.y[1:]), {"steps": s["steps"], "rejected": "-",
                           "newton": s["residual_evaluations"], "jac": s["jacobian_evaluations"]}


def integrators() -> list[str]:
    rows = []
    for n in (201, 801):
        d, y0 = spreading(n)
        scale = d.fields(y0)["h"].max()

        def diff(a: np.ndarray, b: np.ndarray, d: MesoDynamics = d, scale: float = scale) -> str:
            fa, fb = d.fields(a), d.fields(b)
            return f"{max(np.abs(fa[k] - fb[k]).max() for k in ('h', 'xi', 'u')) / scale:.1e}"

        d.residual(y0, 0 * y0)  # symbolic code generation, once per process: not timed
        ref = ida_integrate(d, y0, [0.0, *T_OUT], rtol=1e-10, atol=1e-13).y[1:]
        for rtol in (1e-4, 1e-6):
            runs = (("bdf2", run_bdf2, False), ("bdf2 (+p)", run_bdf2, True),
                    ("IDA sparse", run_ida, ("sparse", False)),
                    ("IDA sparse (+p)", run_ida, ("sparse", True)),
                    ("IDA band", run_ida, ("band", False)))
            out = {}
            for name, fun, arg in runs:
                t = time.perf_counter()
                ys, s = fun(d, y0, rtol, arg)
                out[name] = (time.perf_counter() - t, ys, s)
            for name, (sec, ys, s) in out.items():
                other = out["IDA sparse" if name.startswith("bdf2") else "bdf2"][1][-1]
                rows.append(f"| {n} | {rtol:g} | {name} | {sec:.2f} | {s['steps']} | "
                            f"{s['rejected']} | {s['newton']} | {s['jac']} | "
                            f"{diff(ys[-1], other)} | {diff(ys[0], ref[0])} | "
                            f"{diff(ys[1], ref[1])} |")
    head = ("| nodes | rtol | integrator | wall (s) | steps | rejected | Newton its (IDA: res. "
            "evals) | Jacobians | diff bdf2-IDA, t=100 | error t=10 | error t=100 |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|")
    return [head, *rows]


def _cap_system() -> tuple[MesoDynamics, np.ndarray, float]:
    """The system, initial state and flat energy of evolve(h_a=5e-3) (the default cap)."""
    params = MesoParams().with_(h_a=5e-3)
    ic = InitialCondition("cap", None, None, None, None, None, None, None)
    (x, h, xi, u, period), _ = initial_condition(params, ic, MESH)
    system = MesoDynamics(params, x, Kinetics(), period)
    flat = system.free_energy(system.state(np.full_like(x, params.h_a), 0 * x,
                                           params.surface.du_inf * x))
    return system, system.state(h, xi, u), flat


def ida_one_call(snaps: int, rtol: float, atol: float = 1e-7) -> tuple[np.ndarray, dict]:
    """IDA through all output times in one call with evolve()'s bookkeeping (a step row per
    internal step, the snapshot scalars at each output time): evolve(integrator='ida') without
    its restarts, i.e. what IDA as the default would cost if its resume were exact only to the
    solver tolerance. Returns the (h, xi, u) of the snapshots and the statistics."""
    system, y0, flat = _cap_system()
    run = RunStore(system, flat, None, None, {}, {})
    run.step_row(0.0, y0, 0.0)
    ts = np.concatenate([[0.0], output_times(T_END, snaps)])
    res = ida_integrate(system, y0, ts, rtol=rtol, atol=atol,
                        on_step=lambda t, y: run.step_row(t, y, t - run.steps[-1][0]) and None)
    for t, y in zip(res.t, res.y, strict=True):
        run.snapshot(SimpleNamespace(t=t, y=y, dt=0.0, steps=0))
    f = [system.fields(y) for y in res.y]
    return np.array([[g[k] for k in ("h", "xi", "u")] for g in f]), res.stats


def _best(fun: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Smallest CPU time (process time: the machine is shared) of ``repeats`` calls."""
    best, out = math.inf, None
    for _ in range(repeats):
        t = time.process_time()
        out = fun()
        best = min(best, time.process_time() - t)
    return best, out


TOLS = ((1e-4, 1e-7), (1e-5, 1e-7), (1e-6, 1e-7), (1e-6, 1e-9))  # (rtol, atol) of evolve_runs


def evolve_runs(snapshot_counts: tuple[int, ...] = (1, 10, 50),
                tols: tuple[tuple[float, float], ...] = TOLS, repeats: int = 3) -> list[str]:
    """evolve() with bdf2 and with IDA (restarted at each output time, as evolve runs it), and
    IDA in one call with evolve's bookkeeping; errors against IDA at rtol 1e-10 through the
    same output times (max over h, xi, u, relative to max h)."""
    rows = []
    for snaps in snapshot_counts:
        ref, _ = ida_one_call(snaps, 1e-10, 1e-13)
        scale = float(ref[0, 0].max())
        for rtol, atol in tols:
            for name in ("bdf2", "ida (evolve)", "ida (one call)"):
                if name == "ida (one call)":
                    sec, (sol, s) = _best(lambda r=rtol, a=atol, n=snaps: ida_one_call(n, r, a),
                                          repeats)
                    stats = (s["steps"], s["jacobian_evaluations"], s["residual_evaluations"])
                else:
                    integrator = name.split()[0]
                    sec, ds = _best(lambda r=rtol, a=atol, i=integrator, n=snaps: evolve(
                        h_a=5e-3, t_end=T_END, snapshots=n, integrator=i,
                        step=StepOptions(rtol=r, atol=a)), repeats)
                    sol = np.array([ds[k].values for k in ("h", "xi", "u")]).swapaxes(0, 1)
                    a = ds.attrs
                    stats = (a["stats_steps"], a.get("stats_jacobian_evaluations",
                                                     a.get("stats_jacobians")),
                             a.get("stats_residual_evaluations",
                                   a.get("stats_newton_iterations")))
                err = np.abs(sol - ref).max(axis=(1, 2)) / scale
                rows.append(f"| {snaps} | {rtol:g}, {atol:g} | {name} | {sec:.2f} | {stats[0]} | "
                            f"{stats[1]} | {stats[2]} | {err[-1]:.1e} | {err.max():.1e} |")
    head = ("| output times | rtol, atol | integrator | CPU (s) | steps | Jacobians | Newton its "
            "(IDA: residual evaluations) | error t_end | max error |\n"
            "|---|---|---|---|---|---|---|---|---|")
    return [head, *rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--evolve-only", action="store_true", help="only table 2")
    ap.add_argument("--repeats", type=int, default=3, help="runs per row of table 2 (min)")
    args = ap.parse_args()
    if not args.evolve_only:
        print("\n".join(integrators()))
        print()
    print("\n".join(evolve_runs(repeats=args.repeats)))


if __name__ == "__main__":
    main()
