"""The cost of a mesoscopic fit of two coefficients (issue 15: target < 30 s on 2 cores).

Run: python benchmarks/bench_fit.py [--geometry plane] [--repeats 1] [--no-ci]
Synthetic data of the truth of docs/fitting.md (theta_Y0 = 45 deg, ell_ec = 0.1, gamma_SV1 =
0.6, gamma_SL1 = 0.3): theta_L at 5 prestretches in [1, 1.5] and a 41-point ridge profile at
lam_inf = 1.5, noise 0.1 deg and 1 % of the ridge height; the fit of gamma_SV1, gamma_SL1
from (0.45, 0.45) within [0, 1.5], from a fresh forward model (its cold starts included), then
the profile-likelihood intervals. Per geometry: wall and CPU time of the fit and of the
intervals, residual and Jacobian evaluations, equilibria (Newton solves) and linearised states,
and the machine's load (a shared machine: the seconds are upper bounds). Prints a markdown
table for docs/fitting.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from softwet.fit import clean, fit, forward_model, synthetic

TRUTH = {"theta_Y0": 45.0, "ell_ec": 0.1, "gamma_SV1": 0.6, "gamma_SL1": 0.3}
UNK = {"gamma_SV1": (0.0, 1.5, 0.45), "gamma_SL1": (0.0, 1.5, 0.45)}
LAM = (1.0, 1.125, 1.25, 1.375, 1.5)


def run(geometry: str, ci: bool) -> dict:
    truth = {**TRUTH, "geometry": geometry}
    known = {k: v for k, v in truth.items() if k not in UNK}
    data = list(synthetic(truth, base=clean(truth, LAM, 1.5), seed=1))
    t, c = time.perf_counter(), time.process_time()
    fwd = forward_model(data, UNK, known=known)
    res = fit(data, UNK, known=known, forward=fwd, profile_ci=False)
    t_fit, c_fit = time.perf_counter() - t, time.process_time() - c
    row = {"geometry": geometry, "fit_s": t_fit, "fit_cpu_s": c_fit,
           "residuals": res.evaluations["residuals"], "jacobians": res.evaluations["jacobians"],
           "equilibria": res.evaluations["equilibria"],
           "linearised": res.evaluations["perturbed_equilibria"],
           "estimate": res.estimate, "stderr": res.stderr}
    if ci:
        t, c = time.perf_counter(), time.process_time()
        res2 = fit(data, UNK, known=known, forward=fwd, profile_ci=True)
        row |= {"fit_ci_s": time.perf_counter() - t, "fit_ci_cpu_s": time.process_time() - c,
                "ci": res2.ci, "ci_residuals": res2.evaluations["residuals"]}
    row["load"] = os.getloadavg()[0]
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometry", choices=["plane", "axisymmetric", "both"], default="both")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--no-ci", action="store_true")
    a = ap.parse_args()
    geoms = ["plane", "axisymmetric"] if a.geometry == "both" else [a.geometry]
    print(f"# bench_fit: {os.cpu_count()} cores, Python {platform.python_version()}, load "
          f"{os.getloadavg()[0]:.1f} at the start (shared machine: the seconds are upper "
          "bounds)")
    print("| geometry | fit [s] (CPU) | residuals | Jacobians | equilibria | linearised | "
          "fit + 95 % profile intervals [s] (CPU) | load |")
    print("|---|---|---|---|---|---|---|---|")
    for _ in range(a.repeats):
        for g in geoms:
            r = run(g, not a.no_ci)
            ci = (f"{r['fit_ci_s']:.1f} ({r['fit_ci_cpu_s']:.1f})" if "fit_ci_s" in r else "-")
            print(f"| {g} | {r['fit_s']:.1f} ({r['fit_cpu_s']:.1f}) | {r['residuals']} | "
                  f"{r['jacobians']} | {r['equilibria']} | {r['linearised']} | {ci} | "
                  f"{r['load']:.1f} |", flush=True)
            est = ", ".join(f"{e:.4f} +- {s:.4f}" for e, s in
                            zip(r["estimate"], r["stderr"], strict=True))
            print(f"<!-- {g}: gamma_SV1, gamma_SL1 = {est}; ci {np.round(r.get('ci', []), 4)}"
                  " -->", flush=True)


if __name__ == "__main__":
    main()
