"""Benchmarks of the mesoscopic equilibrium solver; prints a table (docs/benchmarks.md).

Run: python benchmarks/bench_meso.py
"""

from __future__ import annotations

import platform
import statistics
import time

import numpy as np
from scipy.optimize import root

from softwet.meso.continuation import branch
from softwet.meso.energy import _generated
from softwet.meso.equilibria import cold_start, equilibrium, make_problem
from softwet.meso.mesh import MeshOptions
from softwet.meso.params import MesoParams
from softwet.meso.problem import initial_radius
from softwet.physics import Axisymmetric
from softwet.solvers import NewtonOptions


def timed(fun, repeat: int = 5, reduce=statistics.median) -> tuple[float, object]:
    """``reduce`` (median; min on a shared machine) of ``repeat`` wall times, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fun()
        times.append(time.perf_counter() - t)
    return reduce(times), out


def steep_rows() -> list[tuple[str, str, str]]:
    """theta_Y^0 = 48.19 deg on soft substrates: the graded window against the uniform window of
    the slope rule (MeshOptions(graded=False), the mesh before issue 12). At ell_ec = 100 the
    uniform window refines without end (76k nodes and more, over 10 minutes): not run."""
    rows = []
    for ell, old in ((30.0, True), (100.0, False)):
        for graded in (True, False) if old else (True,):
            t, res = timed(lambda ell=ell, graded=graded: equilibrium(
                theta_Y0=48.19, ell_ec=ell, mesh=MeshOptions(graded=graded)), 3, min)
            rows.append((f"equilibrium theta_Y0 = 48.19, ell_ec = {ell:g}, "
                         f"{'graded' if graded else 'uniform'} window (min of 3)", f"{t:.2f} s",
                         f"{res.nodes} nodes, theta_L = {res.theta_L_deg:.5f} deg"))
    return rows


def main() -> None:
    _generated(False)  # symbolic code generation, once per process (~1.5 s), not timed
    rows = []
    t, res = timed(lambda: equilibrium(ell_ec=0.1))
    rows.append(("equilibrium, ell_ec = 0.1 (cold start + homotopy)", f"{t:.3f} s",
                 f"{res.x.size} nodes, {res.stats.iterations} Newton its, "
                 f"theta_L = {res.theta_L_deg:.4f} deg"))
    _generated(False, Axisymmetric())  # the radial energy's code generation (~1.3 s), not timed
    for ell in (0.1, 1.0):  # issue 13: under 0.2 s (the plane's row above for comparison)
        t, res = timed(lambda ell=ell: equilibrium(ell_ec=ell, geometry="axisymmetric"))
        rows.append((f"equilibrium, axisymmetric, ell_ec = {ell:g} (cold start + homotopy)",
                     f"{t:.3f} s", f"{res.x.size} nodes (section), {res.stats.iterations} Newton "
                     f"its, theta_L = {res.theta_L_deg:.4f} deg"))
    t, ds = timed(lambda: branch(param="ell_ec", start=1e-3, stop=1e2, min_points=150), 3)
    rows.append(("branch ell_ec 1e-3 .. 1e2, >= 150 points", f"{t:.2f} s",
                 f"{ds.attrs['points']} points, {ds.attrs['corrector_iterations']} corrector its, "
                 f"{ds.attrs['remeshes']} remeshes"))
    rows += steep_rows()
    # scaling of one Newton solve (stiff cold start) with the number of nodes
    for f in (1, 2, 4, 8):
        mesh = MeshOptions().refined(f)
        t, st = timed(lambda mesh=mesh: cold_start(MesoParams(ell_ec=1e-3), mesh,
                                                   NewtonOptions()), 3)
        n = st.problem.n
        rows.append((f"cold start, mesh refined x{f}", f"{t:.3f} s",
                     f"{n} nodes, {st.stats.iterations} its, "
                     f"{1e6 * t / (n * max(st.stats.iterations, 1)):.2f} us/node/it"))
    # baseline: scipy.optimize.root (MINPACK hybr, finite-difference Jacobian), same equations
    p = MesoParams(ell_ec=1e-2, h_a=5e-3)
    coarse = MeshOptions(dx_cl=1.0, window=10.0, growth=0.2)
    pr = make_problem(p, initial_radius(p), coarse)
    z0 = pr.cap_state()
    t_ours, st = timed(lambda: cold_start(p, coarse, NewtonOptions()), 3)
    t0 = time.perf_counter()
    sol = root(pr.residual, z0, method="hybr", options={"xtol": 1e-12, "maxfev": 200000})
    t_base = time.perf_counter() - t0
    err = float(np.abs(sol.x[: pr.N] - st.z[: pr.N]).max()) if sol.success else float("nan")
    rows.append((f"baseline scipy root/hybr + FD Jacobian ({pr.n} nodes)", f"{t_base:.2f} s",
                 f"success={sol.success}, nfev={sol.nfev}, max |dz| vs ours = {err:.1e}"))
    rows.append(("softwet Newton, same mesh and guess", f"{t_ours:.3f} s",
                 f"speed-up x{t_base / t_ours:.0f}"))
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()}, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    w = max(len(r[0]) for r in rows)
    print(f"| {'case':<{w}} | time | notes |\n|{'-' * (w + 2)}|------|-------|")
    for r in rows:
        print(f"| {r[0]:<{w}} | {r[1]} | {r[2]} |")


if __name__ == "__main__":
    main()
