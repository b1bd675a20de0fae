"""Issue 13: the axisymmetric neo-Hookean drop beside the plane one; prints tables for
docs/macro.md ("Axisymmetric drops").

Run: python benchmarks/bench_axisymmetric.py [--quick] [--repeat 2]
  1. one 13-level equilibrium (ell_ec = 0.1, gamma_SV1 = 3 gamma_SL1, lam_inf = 1.2) in both
     geometries, side by side in one run (warm, best of --repeat): the target is axisymmetric
     within 1.5 times the plane;
  2. the axisymmetric convergence: theta_L and ridge height per level, then half the depth and
     double the width (the plane model's study of docs/macro.md);
  3. the soft limit (ell_ec = 100) and the tip: Neumann's balance with the local tensions.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

from bench_macro import level_table

from softwet.macro import RefineOptions, equilibrium

CASE = dict(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)


def timed(repeat: int, **kw):
    best, res = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        res = equilibrium(**kw)
        best = min(best, time.perf_counter() - t)
    return best, res


def main(quick: bool = False, repeat: int = 2) -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, load {os.getloadavg()[0]:.2f}")
    levels = 6 if quick else 13
    ro = RefineOptions(levels=levels)
    equilibrium(**CASE, refine_opts=RefineOptions(levels=1))          # warm-up: NGSolve, MKL
    print(f"\n## {levels} levels, ell_ec = 0.1, gamma_SV1 = 3 gamma_SL1, lam_inf = 1.2 "
          f"(best of {repeat})\n")
    print("| geometry | s | dofs | theta_L [deg] | theta_Y(J_inf) [deg] | ridge height [R] | "
          "Neumann residual | volume change |\n|---|---|---|---|---|---|---|---|")
    secs = {}
    for geometry in ("plane", "axisymmetric"):
        secs[geometry], res = timed(repeat, **CASE, geometry=geometry, refine_opts=ro)
        print(f"| {geometry} | {secs[geometry]:.2f} | {res.dofs} | {res.theta_L_deg:.6f} | "
              f"{res.params.theta_Y_inf_deg:.4f} | {res.ridge_height:.7f} | "
              f"{res.neumann_residual:.1e} | {res.substrate_area_change:.1e} |")
    print(f"\naxisymmetric / plane: {secs['axisymmetric'] / secs['plane']:.2f}")

    print("\n## axisymmetric convergence by level\n")
    print(level_table(res))
    print("\n| change | theta_L [deg] | d theta_L | ridge height [R] | d ridge |\n|---|---|---|---|---|")
    print(f"| W = H = 8R | {res.theta_L_deg:.6f} | | {res.ridge_height:.8f} | |")
    for label, kw in (("H = 4R", dict(depth=4.0)), ("W = 16R", dict(width=16.0))):
        other = equilibrium(**CASE, **kw, geometry="axisymmetric", refine_opts=ro)
        print(f"| {label} | {other.theta_L_deg:.6f} | {other.theta_L_deg - res.theta_L_deg:.1e} | "
              f"{other.ridge_height:.8f} | {other.ridge_height - res.ridge_height:.1e} |")

    print("\n## the soft limit, ell_ec = 100: Neumann at the tip\n")
    print("| geometry | lam_inf | theta_L [deg] | theta_Neumann [deg] | Neumann residual | "
          "mu_SL - mu_SV |\n|---|---|---|---|---|---|")
    for geometry in ("plane", "axisymmetric"):
        for lam_inf in (1.0, 1.2):
            r = equilibrium(ell_ec=100.0, lam_inf=lam_inf, geometry=geometry, refine_opts=ro)
            print(f"| {geometry} | {lam_inf} | {r.theta_L_deg:.4f} | {r.theta_neumann_deg:.4f} | "
                  f"{r.neumann_residual:.1e} | {r.mu_SL - r.mu_SV:.1e} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 levels instead of 13")
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    main(a.quick, a.repeat)
