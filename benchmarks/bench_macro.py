"""Benchmarks of the neo-Hookean model (issue 4); prints tables for docs/macro.md.

Run: python benchmarks/bench_macro.py [--quick] [--goal auto|energy|theta_L]
(``--goal energy``: the paper's mesh, that of docs/macro.md's level and validation tables; the
default, auto, is the library's)
  1. the refinement (48 x 48 start, 13 levels) at ell_ec = 0.1: per-level statistics;
  2. a rigid case (ell_ec = 1e-3): the levels added to resolve ell_ec at the contact line;
  3. a warm-started stiffness chain, 1e-3 .. 1e2, 11 points (fig:transition (b));
  4. the validation numbers: rigid limit for the 3 asymmetries x 2 prestretches, soft limit,
     depth 8R -> 16R;
  5. a compressible substrate (issue 14, poisson = 0.3) side by side with the incompressible
     default: 13 levels at ell_ec = 0.1, gamma_SV1 = 1, lam_inf = 1.2, alternating runs; the
     ratio of the times is the number to compare (target <= 1.5), for nu = 0.45, 0.3 and 0.
     Only this: --compressible.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np

from softwet.macro import RefineOptions, chain, equilibrium


def level_table(res) -> str:
    rows = ["| level | elements | dofs | h_min [R] | theta mode | Newton its | s | theta_L [deg] | "
            "ridge height [R] | lam_SL | lam_SV |", "|" + "---|" * 11]
    for s in res.levels:
        rows.append(f"| {s.level} | {s.elements} | {s.dofs} | {s.h_min:.2e} | {s.angle} | "
                    f"{s.newton_iterations} | {s.seconds:.2f} | {s.theta_L_deg:.6f} | "
                    f"{s.ridge_height:.8f} | {s.lam_SL:.6f} | {s.lam_SV:.6f} |")
    return "\n".join(rows)


def compressible_side_by_side(levels: int = 13, repeats: int = 3,
                              poissons: tuple[float, ...] = (0.5, 0.45, 0.3, 0.0)) -> None:
    """Issue 14: compressible substrates against the incompressible default (the first of
    ``poissons``), each run ``repeats`` times, alternating (a shared machine's load then falls
    on all); the best times and their ratio."""
    kw = dict(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2, refine_opts=RefineOptions(levels=levels))
    best: dict[float, float] = {}
    last = {}
    for _ in range(repeats):
        for nu in poissons:
            t = time.perf_counter()
            last[nu] = equilibrium(poisson=nu, **kw)
            best[nu] = min(best.get(nu, math.inf), time.perf_counter() - t)
    ref = best[poissons[0]]
    print(f"\n## compressible vs incompressible, {levels} levels, ell_ec = 0.1, "
          f"gamma_SV1 = 1, lam_inf = 1.2 (best of {repeats}, alternating)\n")
    print("| poisson | s | / nu = 1/2 | dofs | Newton its | theta_L [deg] | ridge height [R] | "
          "lam_SL | lam_SV |\n|---|---|---|---|---|---|---|---|---|")
    for nu, r in last.items():
        its = sum(s.newton_iterations for s in r.levels)
        print(f"| {nu} | {best[nu]:.2f} | {best[nu] / ref:.2f} | {r.dofs} | {its} | "
              f"{r.theta_L_deg:.6f} | {r.ridge_height:.8f} | {r.lam_SL:.4f} | {r.lam_SV:.4f} |")


def main(quick: bool = False, compressible: bool = False, goal: str = "auto") -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    levels = 6 if quick else 13
    if compressible:
        compressible_side_by_side(levels)
        return
    t = time.perf_counter()
    res = equilibrium(ell_ec=0.1, refine_opts=RefineOptions(levels=levels, goal=goal))
    print(f"\n## ell_ec = 0.1, symmetric, lam_inf = 1: {time.perf_counter() - t:.1f} s in all\n")
    print(level_table(res))
    print(f"\nNeumann residual {res.neumann_residual:.2e}, area change "
          f"{res.substrate_area_change:.1e}, theta_L error estimate {res.theta_L_error:.1e} deg")

    t = time.perf_counter()
    res = equilibrium(ell_ec=1e-3, gamma_SV1=1.0, lam_inf=1.2,
                      refine_opts=RefineOptions(levels=levels, max_levels=max(levels, 18),
                                                goal=goal))
    print(f"\n## ell_ec = 1e-3, gamma_SV1 = 3 gamma_SL1, lam_inf = 1.2: "
          f"{time.perf_counter() - t:.1f} s; Young {res.params.theta_Y_inf_deg:.4f} deg\n")
    print(level_table(res))

    ell = np.geomspace(1e-3, 1e2, 4 if quick else 11)
    t = time.perf_counter()
    ch = chain(ell_ec_values=ell, refine_opts=RefineOptions(levels=levels))
    print(f"\n## chain ell_ec 1e-3 .. 1e2, {len(ell)} points: {time.perf_counter() - t:.1f} s\n")
    print("| ell_ec | ell_ec / r | theta_L [deg] | Newton its | s | dofs |\n|---|---|---|---|---|---|")
    for p in ch.points:
        print(f"| {p.ell_ec:.3g} | {p.ell_ec_over_r:.4g} | {p.theta_L_deg:.4f} | "
              f"{p.levels[-1].newton_iterations} | {p.seconds:.1f} | {p.dofs} |")


    compressible_side_by_side(levels, repeats=1 if quick else 2)
    if quick:
        return
    print("\n## rigid limit, ell_ec = 1e-3\n")
    print("| gamma_SV1/gamma_SL1 | lam_inf | theta_L | theta_Y(lam_inf) | difference | lam_SL | lam_SV "
          "| Neumann residual | levels | s |\n|---|---|---|---|---|---|---|---|---|---|")
    for ratio in (1 / 3, 1.0, 3.0):
        for lam in (1.0, 1.2):
            t = time.perf_counter()
            r = equilibrium(ell_ec=1e-3, gamma_SV1=ratio / 3, lam_inf=lam,
                            refine_opts=RefineOptions(goal=goal))
            print(f"| {ratio:.3g} | {lam} | {r.theta_L_deg:.4f} | {r.params.theta_Y_inf_deg:.4f} | "
                  f"{r.theta_L_deg - r.params.theta_Y_inf_deg:+.4f} | {r.lam_SL:.4f} | {r.lam_SV:.4f} | "
                  f"{r.neumann_residual:.1e} | {len(r.levels) - 1} | {time.perf_counter() - t:.1f} |")
    print("\n## soft limit (ell_ec = 100) and depth doubling (ell_ec = 0.1)\n")
    print("| case | theta_L [deg] | ridge height [R] | dofs | s |\n|---|---|---|---|---|")
    for label, kw in (("soft, lam_inf = 1", dict(ell_ec=100.0)),
                      ("soft, lam_inf = 1.2", dict(ell_ec=100.0, lam_inf=1.2)),
                      ("ell_ec = 0.1, depth 8R", dict(ell_ec=0.1)),
                      ("ell_ec = 0.1, depth 16R", dict(ell_ec=0.1, depth=16.0))):
        t = time.perf_counter()
        r = equilibrium(**kw, refine_opts=RefineOptions(goal=goal))
        print(f"| {label} | {r.theta_L_deg:.6f} | {r.ridge_height:.8f} | {r.dofs} | "
              f"{time.perf_counter() - t:.1f} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 levels and 4 chain points")
    ap.add_argument("--compressible", action="store_true",
                    help="only the compressible side by side (section 5)")
    ap.add_argument("--goal", choices=("auto", "energy", "theta_L"), default="auto",
                    help="the refinement goal of sections 1, 2 and 4 (RefineOptions.goal)")
    main(**vars(ap.parse_args()))
