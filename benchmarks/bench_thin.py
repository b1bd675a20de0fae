"""Issue 14: thin elastic layers in the neo-Hookean model; prints the tables of docs/macro.md
("Thin layers").

Run: python benchmarks/bench_thin.py [--quick] [--repeat 2] [--skip-winkler] [--goal energy]
(``--goal energy``: the paper's mesh, that of docs/macro.md's tables before 2026-12-25; the
default, auto, is the library's)
  1. the 13-level equilibrium (ell_ec = 0.1, gamma_SV1 = 3 gamma_SL1, lam_inf = 1.2, the case of
     bench_macro's side-by-side runs) at the default depth 8R and at 0.1R and 0.02R (and 0.02R
     on a 64R substrate), alternating, best of --repeat: the target is within 1.5 times the
     default depth;
  2. theta_L and the ridge height by level at 0.1R and 0.02R (plane; the axisymmetric final
     levels);
  3. the thin layer against the mesoscopic model with the Winkler stiffnesses of the same layer
     (MesoParams.layer_depth, softwet.meso.params.winkler_stiffness): depths 0.05, 0.1, 0.2 R,
     incompressible and nu = 0.3, at ell_ec = gamma_LV / (G R) = 0.1 and 1.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

from bench_macro import level_table

from softwet import meso
from softwet.macro import RefineOptions, equilibrium
from softwet.meso.params import winkler_stiffness

CASE = dict(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)
#: (label, changes) of the timed runs; the first is the reference
RUNS = (("H = 8R (default)", dict()), ("H = 0.1R", dict(depth=0.1)),
        ("H = 0.02R", dict(depth=0.02)), ("H = 0.02R, W = 64R", dict(depth=0.02, width=64.0)))


def side_by_side(levels: int, repeat: int, goal: str = "auto") -> dict[str, object]:
    """Each run ``repeat`` times, alternating (the shared machine's load falls on all)."""
    ro = RefineOptions(levels=levels, goal=goal)
    best: dict[str, float] = {}
    last = {}
    for _ in range(repeat):
        for label, kw in RUNS:
            t = time.perf_counter()
            last[label] = equilibrium(**CASE, **kw, refine_opts=ro)
            best[label] = min(best.get(label, math.inf), time.perf_counter() - t)
    ref = best[RUNS[0][0]]
    print(f"\n## {levels} levels, ell_ec = 0.1, gamma_SV1 = 3 gamma_SL1, lam_inf = 1.2 "
          f"(best of {repeat}, alternating)\n")
    print("| substrate | s | / default | start elements | elements | dofs | h_min [R] | "
          "theta_L [deg] | ridge height [R] | Neumann residual |\n|" + "---|" * 10)
    for label, _ in RUNS:
        r = last[label]
        print(f"| {label} | {best[label]:.2f} | {best[label] / ref:.2f} | "
              f"{r.levels[0].elements} | {r.elements} | {r.dofs} | {r.h_min:.1e} | "
              f"{r.theta_L_deg:.6f} | {r.ridge_height:.8f} | {r.neumann_residual:.1e} |")
    return last


def convergence(last: dict[str, object], levels: int, goal: str = "auto") -> None:
    for label in ("H = 0.1R", "H = 0.02R"):
        print(f"\n## plane, {label}, by level\n")
        print(level_table(last[label]))
    print("\n## axisymmetric, the last levels\n")
    print("| depth [R] | level | dofs | theta_L [deg] | d theta_L | ridge height [R] | d ridge |"
          "\n|---|---|---|---|---|---|---|")
    for depth in (0.1, 0.02):
        r = equilibrium(**CASE, depth=depth, geometry="axisymmetric",
                        refine_opts=RefineOptions(levels=levels, goal=goal))
        for a, b in zip(r.levels[-4:-1], r.levels[-3:], strict=True):
            print(f"| {depth} | {b.level} | {b.dofs} | {b.theta_L_deg:.6f} | "
                  f"{b.theta_L_deg - a.theta_L_deg:.1e} | {b.ridge_height:.8f} | "
                  f"{b.ridge_height - a.ridge_height:.1e} |")


def winkler(levels: int, goal: str = "auto") -> None:
    """theta_L and ridge height / r of the neo-Hookean layer and of its Winkler model."""
    print(f"\n## neo-Hookean thin layer ({levels} levels) against the Winkler model of the same "
          "layer (fig:transition energies, symmetric, lam_inf = 1)\n")
    print("| ell_ec | H [R] | nu | kappa | kappa_t | Winkler length [R] | theta_L NH | "
          "theta_L meso | diff [deg] | ridge/r NH | ridge/r meso | ratio meso/NH |\n|"
          + "---|" * 12)
    ro = RefineOptions(levels=levels, goal=goal)
    for ell in (0.1, 1.0):
        for nu in (0.5, 0.3):
            for depth in (0.05, 0.1, 0.2):
                nh = equilibrium(ell_ec=ell, depth=depth, poisson=nu, refine_opts=ro)
                ms = meso.equilibrium(ell_ec=ell, layer_depth=depth, poisson=nu)
                kappa, kappa_t = winkler_stiffness(1.0, ell, depth, nu)
                rn, rm = nh.ridge_height / nh.r, ms.ridge_height / ms.r
                print(f"| {ell:g} | {depth:g} | {nu:g} | {kappa:.4g} | {kappa_t:.4g} | "
                      f"{kappa ** -0.5:.4f} | {nh.theta_L_deg:.4f} | {ms.theta_L_deg:.4f} | "
                      f"{ms.theta_L_deg - nh.theta_L_deg:+.4f} | {rn:.3e} | {rm:.3e} | "
                      f"{rm / rn:.2f} |")
    young = equilibrium(ell_ec=1e-3, refine_opts=RefineOptions(levels=0, ell_resolution=0))
    print(f"\n(Young's angle theta_Y(lam_inf) = {young.params.theta_Y_inf_deg:.4f} deg)")


def main(quick: bool = False, repeat: int = 2, skip_winkler: bool = False,
         goal: str = "auto") -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, load {os.getloadavg()[0]:.2f} (a shared machine: "
          "times are inflated by the other jobs)")
    levels = 6 if quick else 13
    equilibrium(**CASE, refine_opts=RefineOptions(levels=1))          # warm-up: NGSolve, MKL
    last = side_by_side(levels, repeat, goal)
    convergence(last, levels, goal)
    if not skip_winkler:
        winkler(6 if quick else 10, goal)
    print(f"\nload at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 levels instead of 13 (10 for the "
                    "Winkler table), for a check of the script")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-winkler", action="store_true", help="no meso comparison")
    ap.add_argument("--goal", choices=("auto", "energy", "theta_L"), default="auto",
                    help="the refinement goal (RefineOptions.goal)")
    a = ap.parse_args()
    main(a.quick, a.repeat, a.skip_winkler, a.goal)
