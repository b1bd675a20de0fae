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
   log-spaced output times. IDA is restarted at each output time (for checkpoints and
   bitwise resumes), bdf2 goes on; the error is that of the final state against IDA at
   rtol = 1e-10 (and, for "max error", of all snapshots against IDA at rtol = 1e-9 with the same
   output times).

softwet.meso.ida limits the OpenMP team of scikit-sundae's SuperLU_MT to one thread (no
OMP_NUM_THREADS needed). Wall times vary by ~20% between runs.
Run: python benchmarks/bench_dynamics.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from softwet.meso.dynamics import Kinetics, MesoDynamics
from softwet.meso.evolution import evolve
from softwet.meso.ida import ida_integrate
from softwet.meso.integrate import BDF2State, StepOptions, bdf2
from softwet.meso.params import MesoParams

T_OUT = (10.0, 100.0)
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
                "jac": st.linear_solves}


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


def evolve_runs() -> list[str]:
    kw = {"h_a": 5e-3, "t_end": 100.0}
    final = evolve(**kw, snapshots=1, step=StepOptions(rtol=1e-10, atol=1e-13))
    scale = float(final["h"].max())
    rows = []
    for snaps in (1, 10, 50):
        every = evolve(**kw, snapshots=snaps, step=StepOptions(rtol=1e-9, atol=1e-12))
        for rtol in (1e-4, 1e-6):
            for integrator in ("bdf2", "ida"):
                t = time.perf_counter()
                ds = evolve(**kw, snapshots=snaps, integrator=integrator,
                            step=StepOptions(rtol=rtol))
                sec = time.perf_counter() - t
                err = max(float(abs(ds[k][-1] - final[k][-1]).max()) for k in ("h", "xi", "u"))
                errs = max(float(abs(ds[k] - every[k]).max()) for k in ("h", "xi", "u"))
                a = ds.attrs
                jac = a.get("stats_jacobian_evaluations", a.get("stats_jacobians"))
                rows.append(f"| {snaps} | {rtol:g} | {integrator} | {sec:.2f} | "
                            f"{a['stats_steps']} | {jac} | {err / scale:.1e} | "
                            f"{errs / scale:.1e} |")
    head = (f"| output times | rtol | integrator | wall (s) | steps | Jacobians | "
            f"error t_end | max error |  ({final.sizes['x']} nodes)\n"
            "|---|---|---|---|---|---|---|---|")
    return [head, *rows]


def main() -> None:
    print("\n".join(integrators()))
    print()
    print("\n".join(evolve_runs()))


if __name__ == "__main__":
    main()
