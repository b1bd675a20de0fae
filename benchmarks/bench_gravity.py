"""Gravity in the neo-Hookean model (issue 14): its cost, side by side with Bo = 0.

Run: python benchmarks/bench_gravity.py [--levels 13] [--repeats 2] [--geometry plane] [--ell-ec 0.1]
[--goal auto|energy|theta_L|both]
13-level equilibria at ell_ec = 0.1 (default) for Bo = 0, 1 and 10, the runs alternating (a shared
machine's load then falls on all of them); the best wall time of each, its ratio to Bo = 0 (the
number to compare: target < 1.3), the Newton iterations and factorisations, and the time spent
in the drop-shape solver (macro/drop.py, called at every residual and Jacobian). Prints a
markdown table for docs/macro.md (Gravity).

``--model meso``: the mesoscopic model's equilibria instead (docs/meso.md,
Gravity, "Cost"): CPU time (process_time), the minimum of ``--repeats`` interleaved runs after
one warm-up per geometry (which generates the symbolic energy), the Newton iterations and the
time of the liquid angle's Young-Laplace fit.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

from softwet.macro import RefineOptions, equilibrium
from softwet.macro import model as macro_model


class DropTimer:
    """Counts the calls of GravityLoad.update and their time."""

    def __init__(self) -> None:
        self.calls, self.seconds = 0, 0.0
        self._orig = macro_model.GravityLoad.update
        timer = self

        def update(load, theta, r, surface=False):
            t = time.perf_counter()
            try:
                return timer._orig(load, theta, r, surface)
            finally:
                timer.calls += 1
                timer.seconds += time.perf_counter() - t

        macro_model.GravityLoad.update = update

    def reset(self) -> tuple[int, float]:
        out = (self.calls, self.seconds)
        self.calls, self.seconds = 0, 0.0
        return out


def side_by_side(geometry: str, levels: int, repeats: int, bonds=(0.0, 1.0, 10.0),
                 ell_ec: float = 0.1, goal: str = "auto") -> None:
    timer = DropTimer()
    ro = RefineOptions(levels=levels, goal=goal)
    best: dict[float, float] = {}
    cpu: dict[float, float] = {}
    last, drop = {}, {}
    for _ in range(repeats):
        for bo in bonds:
            timer.reset()
            t, c = time.perf_counter(), time.process_time()
            last[bo] = equilibrium(ell_ec=ell_ec, bond=bo, geometry=geometry, refine_opts=ro)
            best[bo] = min(best.get(bo, math.inf), time.perf_counter() - t)
            # CPU time of this process (all its threads): less sensitive to other jobs
            cpu[bo] = min(cpu.get(bo, math.inf), time.process_time() - c)
            drop[bo] = timer.reset()
    goal = last[bonds[0]].refine_opts.goal      # "auto" made concrete by the solver
    print(f"\n## gravity, {geometry}, {levels} levels, ell_ec = {ell_ec:g}, refinement for "
          f"{goal} (best of {repeats}, alternating)\n")
    print("| Bo | s | ratio | CPU s | CPU ratio | dofs | Newton its | Jacobians | drop solves | "
          "drop s | theta_L [deg] | apex height [R] | volume | ridge height [R] |\n|" + "---|" * 14)
    for bo, r in last.items():
        stats = r._solver.newton_stats
        its = sum(s.iterations for s in stats)
        jac = sum(s.jacobians for s in stats)
        calls, secs = drop[bo]
        print(f"| {bo:g} | {best[bo]:.1f} | {best[bo] / best[bonds[0]]:.2f} | {cpu[bo]:.1f} | "
              f"{cpu[bo] / cpu[bonds[0]]:.2f} | {r.dofs} | {its} | "
              f"{jac} | {calls} | {secs:.2f} | {r.theta_L_deg:.6f} | {r.apex_height:.6f} | "
              f"{r.volume:.6f} | {r.ridge_height:.8f} |")
    for bo, r in last.items():   # where the extra dofs of a heavy drop come from
        print(f"\nBo = {bo:g}: dofs by level " + " ".join(str(s.dofs) for s in r.levels))


def meso_side_by_side(geometry: str, repeats: int, bonds=(0.0, 1.0, 10.0),
                      ell_ec: float = 0.1) -> None:
    from softwet.analysis import sessile
    from softwet.meso import equilibrium as meso_equilibrium

    fit = sessile.fit_sessile
    fit_s = [0.0]

    def timed_fit(*args, **kwargs):
        c = time.process_time()
        try:
            return fit(*args, **kwargs)
        finally:
            fit_s[0] += time.process_time() - c

    sessile.fit_sessile = timed_fit
    try:
        meso_equilibrium(ell_ec=ell_ec, bond=bonds[0], geometry=geometry)  # the symbolic energy
        cpu: dict[float, float] = {}
        fits: dict[float, float] = {}
        last = {}
        for _ in range(repeats):
            for bo in bonds:
                fit_s[0] = 0.0
                c = time.process_time()
                last[bo] = meso_equilibrium(ell_ec=ell_ec, bond=bo, geometry=geometry)
                dt = time.process_time() - c
                if dt < cpu.get(bo, math.inf):
                    cpu[bo], fits[bo] = dt, fit_s[0]
    finally:
        sessile.fit_sessile = fit
    print(f"\n## meso gravity, {geometry}, ell_ec = {ell_ec:g} (CPU, min of {repeats}, "
          "alternating)\n")
    print("| Bo | CPU s | ratio | Newton its | fit s | nodes | theta_L [deg] |\n|" + "---|" * 7)
    for bo, r in last.items():
        print(f"| {bo:g} | {cpu[bo]:.3f} | {cpu[bo] / cpu[bonds[0]]:.2f} | "
              f"{r.stats.iterations} | {fits[bo]:.3f} | {r.nodes} | {r.theta_L_deg:.9f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, default=13)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--geometry", choices=("plane", "axisymmetric", "both"), default="both")
    ap.add_argument("--bonds", type=float, nargs="+", default=[0.0, 1.0, 10.0],
                    help="Bond numbers (the first is the reference of the ratios)")
    ap.add_argument("--model", choices=("macro", "meso"), default="macro")
    ap.add_argument("--ell-ec", type=float, nargs="+", default=[0.1],
                    help="softnesses gamma_LV / (G R), one table each")
    ap.add_argument("--goal", choices=("auto", "energy", "theta_L", "both"), default="auto",
                    help="what the refinement indicator estimates (RefineOptions.goal; auto, "
                    "the default, is theta_L for these single equilibria)")
    a = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f} (shared: compare the ratios, not the seconds)")
    for g in (("plane", "axisymmetric") if a.geometry == "both" else (a.geometry,)):
        for ell_ec in a.ell_ec:
            if a.model == "meso":
                meso_side_by_side(g, a.repeats, tuple(a.bonds), ell_ec)
            else:
                for goal in (("energy", "theta_L") if a.goal == "both" else (a.goal,)):
                    side_by_side(g, a.levels, a.repeats, tuple(a.bonds), ell_ec, goal)


if __name__ == "__main__":
    main()
