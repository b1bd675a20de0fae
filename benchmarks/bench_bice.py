"""softwet against bice on the mesoscopic model, side by side in one run; prints markdown tables.

bice (the Thiele group's continuation and time-stepping package, ``pip install bice`` or
``pip install -e '.[bench]'``, 0.4.x) gets the same equations (benchmarks/bice_meso.py: full
curvature, the paper's wetting potential, the Shuttleworth terms, the Winkler foundation in
xi and u) by its own finite differences on softwet's nodes, with the analytical sparse
Jacobian, its VolumeConstraint, its pseudo-arclength continuation and its adaptive BDF.

Compared (h_a = 5e-3 throughout, the resolution of benchmarks/bench_dynamics.py's evolve runs;
at softwet's default h_a = 5e-4 bice's branch alone takes > 15 minutes, below):

(a) the branch ell_ec = 0.1 .. 10 of the default drop (theta_Y^0 = 21.06 deg, gamma^1 = 1/3):
    softwet's ``branch(min_points=21)`` (its Newton tolerance 1e-9 on the scaled residual)
    against bice's PseudoArclengthContinuation in log ell_ec to the same end, Newton tolerance
    1e-8 on the step (bice's criterion; 1e-9 stalls at the round-off of the strong form, whose
    residuals carry ~4e-9 at the finest nodes). bice's step control aims at
    ``ndesired_newton_steps`` iterations; 12 was the fastest of 3 (its default: 166 s, 1153
    points), 5, 8, 12 and 20 here, and its finite-difference parameter derivative is taken with
    epsilon 1e-6 (its default 1e-10 loses 3 digits to round-off). bice computes no eigenvalues
    (``neigs = 0``), as softwet's branch computes none. bice's mesh is softwet's graded mesh
    with the fine window widened over the contact line's travel along softwet's branch
    (r = 0.95 .. 0.70): bice cannot move its mesh with the contact line, as softwet does by
    dilating its mesh and pinning the contact line to a node (meso/problem.py), so it needs
    fine nodes over the whole travel, and the contact line crosses them: even a step of 1e-3
    in log ell_ec costs bice 4 Newton iterations (the precursor nodes next to the front change
    by ~7% per step), softwet ~2-3 at steps of 0.2. bice starts from softwet's equilibrium at
    ell_ec = 0.1 interpolated to its mesh and converged by its own Newton (not timed);
    softwet's time is given in full (cold start and homotopy from ell_ec = 1e-3 included) and
    without its start (``equilibrium(ell_ec=0.1)`` timed separately): the ratio uses the
    latter. Agreement: theta_L (softwet.analysis.contact_angle, the same function on both)
    at both ends, bice converged exactly at ell_ec = 10 for it (untimed), and the largest
    difference along the branch with softwet's theta_L(log ell_ec) interpolated linearly at
    bice's points by a cubic spline (its points are 0.2-0.3 apart in log ell_ec: this
    includes the interpolation error). The start values differ by ~0.01 deg mostly through the
    domain length (softwet's grows with ell_ec, bice's is the longest throughout, and the film
    h - h_a = P / f_hh(h_a) > 0 holds liquid all along it): the table also gives the difference
    to softwet's equilibrium on bice's domain length, and so does the last column at three
    interior bice points (softwet's equilibria there, untimed). Newton its: softwet's corrector
    iterations of accepted points; bice's Jacobian evaluations (failed attempts included).
(b) a spreading drop: ``evolve(initial="cap", t_end=100, snapshots=1)`` (a cap at 1.5
    theta_Y = 31.6 deg, full domain, 1257 nodes, rtol = 1e-4, atol = 1e-7, the error test without the
    pressures) against bice's ``time_steppers.BDF`` (scipy's variable-order BDF, same rtol and
    atol on h, xi, u; bice's own BDF2 has a fixed step) on the same nodes from the same state;
    difference of the final states relative to max h, theta_L of both, bice's volume drift
    (its non-conservative finite differences; softwet conserves sum w h exactly).
(c) the comparable continuation of a drop ("film") on a Winkler foundation without the
    Shuttleworth effect, kappa = 1e3 .. 1e-3 (ell_ec = 10^-1.5 .. 10^1.5, gamma^1 = 0,
    lam_inf = 1): bice with h and xi only (u = 0 is exact there), softwet with its three
    fields; settings as in (a).

Timings are the minimum of REPEAT runs (the machine may be shared; rerun on an idle machine
for the record). About 2-3 minutes on 2 cores.
Run: python benchmarks/bench_bice.py
"""

from __future__ import annotations

import contextlib
import io
import math
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from softwet.analysis.contact_angle import liquid_angle
from softwet.meso.continuation import branch
from softwet.meso.energy import _generated
from softwet.meso.equilibria import equilibrium
from softwet.meso.evolution import evolve
from softwet.meso.initial import MESH, initial_condition
from softwet.meso.integrate import StepOptions
from softwet.meso.mesh import MeshOptions, graded_mesh
from softwet.meso.options import InitialCondition
from softwet.meso.params import MesoParams
from softwet.meso.problem import initial_radius

sys.path.insert(0, str(Path(__file__).parent))  # bice_meso beside this file
from bench_meso import timed  # noqa: E402
from bice_meso import MesoBranch, MesoSpreading, strong_form  # noqa: E402

REPEAT = 3
H_A = 5e-3
BICE_TOL = 1e-8
BICE_NEWTON_STEPS = 12
RTOL, ATOL, T_END = 1e-4, 1e-7, 100.0


def best(fun: Callable[[], Any], repeat: int = REPEAT) -> tuple[float, Any]:
    """Minimum wall time over ``repeat`` runs and the last result."""
    return timed(fun, repeat, min)


def theta_half(x: np.ndarray, f: np.ndarray, h_a: float) -> float:
    """theta_L of a half-domain state (h, xi even), by softwet's own measurement."""
    X = np.concatenate([-x[:0:-1], x])
    H = np.concatenate([f[0][:0:-1], f[0]])
    XI = np.concatenate([f[1][:0:-1], f[1]])
    return float(liquid_angle(X, H, XI, h_a)["theta_L_deg"])


def bice_branch(p: MesoParams, ell0: float, ell1: float, r_range: tuple[float, float],
                nfield: int) -> Callable[[], dict]:
    """A bice branch from ell0 to ell1 on softwet's mesh widened over r_range; returns the
    function that runs it (from the converged start, which is not timed)."""
    r_lo, r_hi = r_range
    mo = MeshOptions()
    half = (r_hi - r_lo) / 2 + 40 * p.h_a  # the travel, plus softwet's window on each side
    x, _ = graded_mesh((r_lo + r_hi) / 2, p.h_a, ell1, replace(mo, window=half / p.h_a),
                       L=mo.domain_length(r_hi, ell1))
    # the start on bice's (longest) domain: the film carries h - h_a = P / f_hh(h_a) over the
    # whole domain (a few % of the volume at L = 475), which the drop gives up, and bice's
    # undamped Newton cannot move the contact line that far from a short-domain state
    L = float(x[-1])
    start = equilibrium(p.with_(ell_ec=ell0), mesh=replace(mo, L_min=L / initial_radius(p)))
    par = p.with_(ell_ec=ell0).energy_params()
    # a C2 interpolant: linear interpolation from softwet's coarse interior leaves kinks whose
    # h'' sends bice's undamped Newton astray (beyond softwet's end, if any: its last values)
    f = [np.where(x <= start.x[-1], CubicSpline(start.x, v)(x), v[-1])
         for v in (start.h, start.xi, start.u - par["du_inf"] * start.x)]
    u0 = np.array(f[:nfield])

    def run() -> dict:
        pr = MesoBranch(x, u0.copy(), par, p.volume_value / 2, tol=BICE_TOL)
        pr.volume.u[0] = start.scalars["pressure"]
        pr.newton_solve()
        theta_start = theta_half(x, pr.fields(), p.h_a)
        cs = pr.continuation_stepper
        cs.ds, cs.ds_max = 0.05, 10.0
        cs.ndesired_newton_steps, cs.ds_increase_factor = BICE_NEWTON_STEPS, 1.6
        cs.fd_epsilon = 1e-6
        pr.meso.jacobians = 0
        pts: list[tuple[float, np.ndarray]] = []
        log = io.StringIO()  # bice prints each rejected step (halved ds): counted, not shown
        t = time.perf_counter()
        with contextlib.redirect_stdout(log):
            while pr.meso.log_ell < math.log(ell1):
                pr.continuation_step()
                pts.append((pr.meso.log_ell, pr.fields()))
        sec = time.perf_counter() - t
        its = pr.meso.jacobians
        theta = [theta_half(x, fl, p.h_a) for _, fl in pts]
        pr.meso.log_ell = math.log(ell1)  # the end point exactly, for the comparison
        pr.newton_solve()
        return {"seconds": sec, "points": len(pts), "its": its, "nodes": x.size,
                "rejected": log.getvalue().count("did not converge"), "L": L,
                "t": np.array([t for t, _ in pts]), "theta": np.array(theta),
                "theta_end": theta_half(x, pr.fields(), p.h_a),
                "theta_start": theta_start, "theta_start_softwet": start.theta_L_deg,
                "residual": pr.residual_max()}
    return run


def continuation_case(name: str, p: MesoParams, ell0: float, ell1: float, nfield: int
                      ) -> list[str]:
    t_sw, ds = best(lambda: branch(p, param="ell_ec", start=ell0, stop=ell1, min_points=21), 3)
    t_start, _ = best(lambda: equilibrium(p.with_(ell_ec=ell0)), 3)
    r = ds["r"].values
    run = bice_branch(p, ell0, ell1, (float(r.min()), float(r.max())), nfield)
    runs = [run() for _ in range(REPEAT)]
    b = min(runs, key=lambda o: o["seconds"])
    th_sw = ds["theta_L_deg"].values
    lt = np.log(ds["ell_ec"].values)
    inside = b["t"] <= lt[-1]
    # softwet's theta_L(log ell_ec) by a cubic spline through its points (0.2-0.3 apart)
    along = float(np.abs(CubicSpline(lt, th_sw)(b["t"][inside]) - b["theta"][inside]).max())
    # exact comparison at three interior bice points: softwet's equilibria there on bice's
    # domain length (untimed), free of interpolation and of the domain-length effect
    L_min = float(b["L"]) / initial_radius(p)
    picks = np.unique(np.linspace(0, b["points"] - 2, 5).round().astype(int)[1:-1])
    exact = max(abs(equilibrium(p.with_(ell_ec=math.exp(b["t"][i])),
                                mesh=replace(MeshOptions(), L_min=L_min)).theta_L_deg
                    - b["theta"][i]) for i in picks)
    t_cont = t_sw - t_start
    nodes = ds["nodes"].values // 2 + 1  # softwet reports the mirrored full domain
    return [
        f"| {name} | softwet | {t_sw:.2f} ({t_cont:.2f} without its start) | "
        f"{ds.attrs['points']} ({ds.attrs['steps_rejected']} rejected) | "
        f"{ds.attrs['corrector_iterations']} | "
        f"{nodes.min()}-{nodes.max()} | {th_sw[0]:.4f} | {th_sw[-1]:.4f} | - |",
        f"| {name} | bice {version('bice')} | "
        f"{b['seconds']:.2f} | {b['points']} ({b['rejected']} rejected) | {b['its']} | "
        f"{b['nodes']} | "
        f"{b['theta_start']:.4f} | {b['theta_end']:.4f} | {along:.3f} (spline); {exact:.1e} "
        f"at {picks.size} points vs softwet on bice's domain length |",
        f"| {name} | ratio bice / softwet | x{b['seconds'] / t_cont:.1f} "
        f"(x{b['seconds'] / t_sw:.1f} with softwet's start) | | | | "
        f"d = {b['theta_start'] - th_sw[0]:+.1e} (softwet on bice's domain length: "
        f"{b['theta_start'] - b['theta_start_softwet']:+.1e}) | "
        f"d = {b['theta_end'] - th_sw[-1]:+.1e} | |",
    ]


def spreading() -> list[str]:
    p = MesoParams(h_a=H_A)
    evolve(p, t_end=1e-3, snapshots=1)  # code generation and first calls, not timed
    t_sw, ds = best(lambda: evolve(p, t_end=T_END, snapshots=1,
                                   step=StepOptions(rtol=RTOL, atol=ATOL)), 3)
    (x, h, xi, u, _), _ = initial_condition(p, InitialCondition("cap"), MESH)
    par = p.energy_params()
    y0 = np.array([h, xi, u - par["du_inf"] * x])

    def run() -> tuple[np.ndarray, int, Any]:
        pr = MesoSpreading(x, y0.copy(), par, rtol=RTOL, atol=ATOL)
        y, steps = pr.run(T_END)
        return y, steps, pr.time_stepper.bdf

    t_b, (y, steps, bdf) = best(run, 3)
    scale = float(ds["h"].values[-1].max())
    diff = {k: float(np.abs(ds[k].values[-1] - (y[i] + (par["du_inf"] * x if k == "u" else 0)))
                     .max()) / scale for i, k in enumerate(("h", "xi", "u"))}
    v0 = float(np.trapezoid(h - p.h_a, x))
    drift = {"softwet": float(np.trapezoid(ds["h"].values[-1] - p.h_a, x)) / v0 - 1,
             "bice": float(np.trapezoid(y[0] - p.h_a, x)) / v0 - 1}
    th_b = liquid_angle(x, y[0], y[1], p.h_a)["theta_L_deg"]
    th_sw = float(ds["theta_L_deg"].values[-1])
    a = ds.attrs
    return [
        f"| softwet evolve (bdf2) | {t_sw:.2f} | {a['stats_steps']} | "
        f"{a['stats_newton_iterations']} Newton its, {a['stats_jacobians']} Jacobians | "
        f"{th_sw:.4f} | {drift['softwet']:+.1e} |",
        f"| bice BDF (scipy, orders 1-5) | {t_b:.2f} | {steps} | {bdf.nfev} rhs, {bdf.njev} "
        f"Jacobians, {bdf.nlu} LU | {th_b:.4f} | {drift['bice']:+.1e} |",
        f"| ratio bice / softwet | x{t_b / t_sw:.2f} | | | d = {th_b - th_sw:+.1e} | "
        f"max diff h {diff['h']:.1e}, xi {diff['xi']:.1e}, u {diff['u']:.1e} (/ max h) |",
    ]


def main() -> None:
    _generated(False)  # symbolic code generation of both, once per process, not timed
    strong_form(False)
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()}, "
          f"python {platform.python_version()}, numpy {np.__version__}; h_a = {H_A:g}")
    print("\n| case | code | wall (s) | points | Newton its | nodes (half domain) | "
          "theta_L start | theta_L end | max |d theta_L| along |\n|---|---|---|---|---|---|---|---|---|")
    p = MesoParams(h_a=H_A)
    for row in continuation_case("(a) ell_ec 0.1 .. 10", p, 0.1, 10.0, 3):
        print(row)
    film = p.with_(gamma_SL1=0.0, gamma_SV1=0.0)
    for row in continuation_case("(c) kappa 1e3 .. 1e-3, no Shuttleworth", film, 10**-1.5,
                                 10**1.5, 2):
        print(row)
    print(f"\n(b) spreading cap to t = {T_END:g}, rtol = {RTOL:g}, atol = {ATOL:g}\n\n"
          "| code | wall (s) | steps | work | theta_L end | volume drift |\n"
          "|---|---|---|---|---|---|")
    for row in spreading():
        print(row)


if __name__ == "__main__":
    main()
