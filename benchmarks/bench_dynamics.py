"""Our BDF2 against SUNDIALS IDA on a spreading drop, to t = 100; prints a markdown table.

Errors are max |h, xi, u - reference| / max h(0) at t = 10 (drop still spreading) and t = 100,
the reference being IDA at rtol = 1e-10, atol = 1e-13; "diff" is the same measure between bdf2
and IDA (sparse) at the same rtol. "bdf2 (+p)" puts the pressures into bdf2's error test, as
IDA does. Single-threaded (OMP_NUM_THREADS=1); wall times vary by ~20% between runs.
Run: python benchmarks/bench_dynamics.py
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # see softwet.meso.ida: OpenMP busy-waiting

import time  # noqa: E402

import numpy as np  # noqa: E402

from softwet.meso.dynamics import Kinetics, MesoDynamics  # noqa: E402
from softwet.meso.ida import ida_integrate  # noqa: E402
from softwet.meso.integrate import BDF2State, StepOptions, bdf2  # noqa: E402
from softwet.meso.params import MesoParams  # noqa: E402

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


def run_ida(d: MesoDynamics, y0: np.ndarray, rtol: float, linsolver: str) -> tuple[list, dict]:
    r = ida_integrate(d, y0, [0.0, *T_OUT], rtol=rtol, linsolver=linsolver)
    s = r.stats
    return list(r.y[1:]), {"steps": s["steps"], "rejected": "-",
                           "newton": s["residual_evaluations"], "jac": s["jacobian_evaluations"]}


def main() -> None:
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
                    ("IDA sparse", run_ida, "sparse"), ("IDA band", run_ida, "band"))
            out = {}
            for name, fun, arg in runs:
                t = time.perf_counter()
                ys, s = fun(d, y0, rtol, arg)
                out[name] = (time.perf_counter() - t, ys, s)
            for name, (sec, ys, s) in out.items():
                other = out["IDA sparse" if name.startswith("bdf2") else "bdf2"][1][-1]
                rows.append(f"| {n} | {rtol:g} | {name} | {sec:.2f} | {s['steps']} | {s['rejected']} | "
                            f"{s['newton']} | {s['jac']} | {diff(ys[-1], other)} | "
                            f"{diff(ys[0], ref[0])} | {diff(ys[1], ref[1])} |")
    print("| nodes | rtol | integrator | wall (s) | steps | rejected | Newton its (IDA: res. evals) "
          "| Jacobians | diff bdf2-IDA, t=100 | error t=10 | error t=100 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
