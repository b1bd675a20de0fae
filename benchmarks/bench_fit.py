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

``--model macro``: the neo-Hookean fit of gamma_SV1 (``--levels`` levels, ell_ec = 0.1,
theta_Y0 = 45 deg, gamma_SL1 = 0.3) to the model's own angles at lam_inf = 1.25 and 1.5, sigma
0.1 deg, from 0.5, on the sweep engine: in this process, on 2 local workers, on a Dask
LocalCluster of 2 single-threaded workers (its start-up not counted), and run again on the
first run's sweep_dir (the resume: everything read back). Wall time, equilibria solved and
read back, and the estimate.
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


def macro(levels: int, sweep_dir: str) -> None:
    """The neo-Hookean fit on the sweep engine's executors (module docstring)."""
    import distributed

    from softwet.io.data import AngleData
    from softwet.macro import RefineOptions, equilibrium

    lam = np.array([1.25, 1.5])
    known = {"theta_Y0": 45.0, "ell_ec": 0.1, "gamma_SL1": 0.3}
    opts = RefineOptions(levels=levels, ell_resolution=0)
    theta = [equilibrium(lam_inf=v, gamma_SV1=0.6, refine_opts=opts, **known).theta_L_deg
             for v in lam]
    data = AngleData(lam, np.array(theta), np.full(2, 0.1))
    unk = {"gamma_SV1": (0.2, 1.0, 0.5)}
    kw = dict(model="macro", known=known, levels=levels, profile_ci=False)
    print(f"\n## neo-Hookean fit, {levels} levels, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f}\n")
    print("| executor | wall [s] | equilibria solved | read back | gamma_SV1 | load |")
    print("|---|---|---|---|---|---|")

    def row(name: str, **extra: object) -> None:
        t = time.perf_counter()
        res = fit(data, unk, **kw, **extra)
        ev = res.evaluations
        print(f"| {name} | {time.perf_counter() - t:.1f} | {ev['equilibria']} | "
              f"{ev['stored_equilibria']} | {res.value('gamma_SV1'):.8f} | "
              f"{os.getloadavg()[0]:.1f} |", flush=True)

    row("this process", sweep_dir=sweep_dir)
    row("2 local workers")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        row("Dask LocalCluster, 2 workers", scheduler=client)
    row("this process, again on the first sweep_dir", sweep_dir=sweep_dir)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometry", choices=["plane", "axisymmetric", "both"], default="both")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--no-ci", action="store_true")
    ap.add_argument("--model", choices=["meso", "macro"], default="meso")
    ap.add_argument("--levels", type=int, default=6)
    a = ap.parse_args()
    if a.model == "macro":
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            macro(a.levels, tmp)
        return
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
