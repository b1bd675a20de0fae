"""Issue 12: softwet against Nutils 9 (the paper's engine) on the constant-tension ridge, side by
side in one run, per level and at equal accuracy of the ridge height xi(R).

Run: python benchmarks/bench_nutils.py [--nutils-levels 3] [--softwet-levels 5] [--repeat 2]
     [--json out.json] [--quick]
(needs the ``bench`` extra: ``pip install -e .[bench]``; about 7 minutes on a busy 2-core machine,
``--variants`` included. Both codes factorise with MKL PARDISO: on a machine that other jobs load,
run with MKL_NUM_THREADS=1, since two MKL threads on oversubscribed cores make softwet's small
factorisations twice as slow; the header prints the setting.)

The problem (benchmarks/nutils_ridge.py has the Nutils formulation): incompressible neo-Hookean
substrate 8R x 8R, full domain, constant solid tensions gamma_SL = gamma_SV = gamma_LV = 1
(gamma^1 = 0), liquid angle prescribed at 90 deg, ell_ec = gamma_LV / G = 0.1, start mesh 48 x 48.
softwet: ``equilibrium(full_domain=True, gamma_SV1=0, gamma_SL1=0, gamma_SL0=1, theta_Y0=90,
prescribed_angle=90, ell_ec=0.1)`` with RefineOptions(levels=L, ell_resolution=0): Taylor-Hood
P2/P1 triangles, residual-indicator refinement. Nutils: Q2/Q1 quadrilaterals, hierarchical
refinement of the contact-line elements. Both halve the contact-line elements per level.

Columns:
* per level: each code's own time for that level (softwet's LevelStats.seconds; Nutils: refine,
  forms, projection and Newton), the wall time to the result of a run with L levels (softwet: a
  separate ``equilibrium(levels=L)`` call each, so its coarse levels use its intermediate
  tolerance; Nutils: the cumulative time of one run, every level converged to 1e-10, which is
  what a run with L levels costs), dofs, theta_L and xi(R) = U_y(R, 0) (``ridge_height``).
  Times are the minimum over ``--repeat`` runs after an untimed warm-up.
* errors against a converged reference: the Richardson extrapolation of xi(R) from the last three
  levels of softwet's model with P3/P2 elements on a start mesh graded towards the contact lines
  (benchmarks/ridge_options.py; P3 and P4 extrapolate to the same value within 1e-6, see the
  ``reference`` lines), with the order estimated from those levels. The deepest level of default
  softwet (the fold of the constant-tension tip stops Newton beyond it) is shown for comparison,
  with the ratios it would give.
* equal accuracy: for each Nutils level, the wall time softwet needs for the same error, by
  log-log interpolation on softwet's error-vs-time curve, and the speed ratio. The same for
  softwet on its start mesh graded towards the contact lines (``RefineOptions(grade=0.5)``, from
  8 x 8 elements to the default's W / 48 at the contact lines; an option, not the default).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import nutils_ridge  # noqa: E402  (benchmarks/ is not a package)
import ridge_options  # noqa: E402

from softwet.macro import equilibrium  # noqa: E402
from softwet.macro.equilibria import LevelStats  # noqa: E402
from softwet.macro.params import RefineOptions  # noqa: E402

RIDGE = ridge_options.RIDGE
#: the reference: P3/P2 on the start mesh graded 0.5 from 1/6 R (its levels 0-4 converge; the
#: fold stops Newton at level 5)
REFERENCE = ridge_options.Discretisation(order=3, nx=16, grade=0.5)
#: softwet's graded start mesh measured beside the default (RefineOptions.grade; from 8 x 8)
GRADED = dict(grade=0.5, nx_far=8)


@dataclass
class Curve:
    """One code's levels: per-level numbers and the wall time to the result of L levels."""

    name: str
    level: list[int] = field(default_factory=list)
    dofs: list[int] = field(default_factory=list)
    level_seconds: list[float] = field(default_factory=list)
    total_seconds: list[float] = field(default_factory=list)
    theta_L: list[float] = field(default_factory=list)
    xi: list[float] = field(default_factory=list)
    newton: list[int] = field(default_factory=list)
    phases: list[dict[str, float]] = field(default_factory=list)  # Nutils: where a level goes

    def errors(self, ref: float) -> np.ndarray:
        return np.abs(np.asarray(self.xi) - ref)


def _quiet_equilibrium(levels: int, nx: int = 48, **refine: float):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the expected constant-gamma warning
        return equilibrium(**RIDGE, refine_opts=RefineOptions(levels=levels, ell_resolution=0,
                                                              nx=nx, **refine))


def _fresh_pattern() -> None:
    """An untimed solve on another mesh before each timed call: softwet keeps PARDISO's symbolic
    analysis while the sparsity pattern repeats, so a call on the start mesh of the call before
    would skip it, which a single call does not."""
    _quiet_equilibrium(0, nx=8)


def _curve(name: str, run: Callable[[int], list[LevelStats]], max_level: int,
           repeat: int) -> Curve:
    """Levels 0..max_level as separate calls ``run(L) -> list[LevelStats]`` (each the time to
    that result): per level the minimum wall time, the final level's numbers of that call (at
    the final tolerance), and the per-level seconds of the deepest call."""
    best: dict[int, float] = {}
    final: dict[int, LevelStats] = {}
    per_level: dict[int, np.ndarray] = {}       # per call L: its levels' seconds (min)
    for _ in range(repeat):
        for L in range(max_level + 1):
            _fresh_pattern()
            t0 = time.perf_counter()
            sts = run(L)
            secs = time.perf_counter() - t0
            if sts[-1].level < L:      # the fold stopped it at the level before: no new result
                break
            best[L] = min(best.get(L, math.inf), secs)
            final[L] = sts[-1]
            lv = np.array([st.seconds for st in sts])
            per_level[L] = np.minimum(per_level.get(L, lv), lv)
    c = Curve(name)
    deepest = per_level[max(final)]
    for L in sorted(final):
        st = final[L]
        c.level.append(L)
        c.dofs.append(st.dofs)
        c.level_seconds.append(float(deepest[L]))
        c.total_seconds.append(best[L])
        c.theta_L.append(st.theta_L_deg)
        c.xi.append(st.ridge_height)
        c.newton.append(st.newton_iterations)
    return c


def softwet_curve(max_level: int, repeat: int, name: str = "softwet", **refine: float) -> Curve:
    """softwet (default start mesh, or the RefineOptions ``refine``): a separate
    ``equilibrium(levels=L)`` per L."""
    _quiet_equilibrium(0, **refine)                         # warm-up: NGSolve, MKL, forms
    return _curve(name, lambda L: _quiet_equilibrium(L, **refine).levels, max_level, repeat)


def option_curve(disc: ridge_options.Discretisation, max_level: int, repeat: int,
                 name: str) -> Curve:
    """A prototype discretisation (ridge_options.py), a separate run per L as for softwet."""
    return _curve(name, lambda L: ridge_options.levels(disc, L)[0], max_level, repeat)


def nutils_curve(max_level: int, repeat: int, ring: int, nprocs: int) -> Curve:
    """Nutils: one run through all levels; the cumulative time is that of a run with L levels."""
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        sts = nutils_ridge.run(max_level, ring=ring, nprocs=nprocs)
        runs.append((sts, time.perf_counter() - t0))
    c = Curve("Nutils")
    secs = np.min([[st.seconds for st in sts] for sts, _ in runs], axis=0)
    cum = np.min([np.cumsum([st.seconds for st in sts]) for sts, _ in runs], axis=0)
    best = min(runs, key=lambda run: run[1])[0]
    c.phases = [{"set-up": st.setup_seconds, "projection": st.prolong_seconds,
                 "Newton": st.newton_seconds} for st in best]
    for st, s, t in zip(runs[0][0], secs, cum, strict=True):
        c.level.append(st.level)
        c.dofs.append(st.dofs)
        c.level_seconds.append(float(s))
        c.total_seconds.append(float(t))
        c.theta_L.append(st.theta_L_deg)
        c.xi.append(st.ridge_height)
        c.newton.append(st.newton_iterations)
    return c


def richardson(xi: list[float]) -> tuple[float, float]:
    """Extrapolated value and order from the last three values of a level sequence (h halves)."""
    a, b, c = xi[-3:]
    p = math.log2((b - a) / (c - b))
    return c + (c - b) / (2**p - 1), p


def time_at_error(curve: Curve, ref: float, err: float) -> float | None:
    """Wall time at which ``curve`` reaches ``err``, log-log interpolated between its levels;
    its first level's time if even that is as accurate; None beyond its deepest level."""
    e = np.minimum.accumulate(curve.errors(ref))   # a result is as good as the best before it
    t = np.asarray(curve.total_seconds)
    if err >= e[0]:
        return float(t[0])
    for k in range(1, len(e)):
        if e[k] <= err:
            if e[k] == e[k - 1]:
                return float(t[k])
            w = math.log(err / e[k - 1]) / math.log(e[k] / e[k - 1])
            return float(math.exp(math.log(t[k - 1]) + w * (math.log(t[k]) - math.log(t[k - 1]))))
    return None


def level_table(curves: list[Curve], ref: float) -> str:
    head = ("| level | code | dofs | Newton | s/level | s to result | theta_L | xi(R) | error |\n"
            "|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    rows = []
    n = max(len(c.level) for c in curves)
    for k in range(n):
        for c in curves:
            if k < len(c.level):
                err = abs(c.xi[k] - ref)
                rows.append(f"| {c.level[k]} | {c.name} | {c.dofs[k]} | {c.newton[k]} | "
                            f"{c.level_seconds[k]:.2f} | {c.total_seconds[k]:.2f} | "
                            f"{c.theta_L[k]:.1f} | {c.xi[k]:.7f} | {err:.2e} |")
    return "\n".join([head, *rows])


def ratio_table(nut: Curve, others: list[Curve], ref: float) -> str:
    cols = "".join(f" {c.name} s | ratio |" for c in others)
    head = ("| Nutils level | error | Nutils s |" + cols + "\n|---:|---:|---:|"
            + "---:|---:|" * len(others))
    rows = []
    for k, (e, t) in enumerate(zip(nut.errors(ref), nut.total_seconds, strict=True)):
        cells = ""
        for c in others:
            ts = time_at_error(c, ref, float(e))
            cells += (f" {ts:.2f} | {t / ts:.1f}x |" if ts else " beyond its levels | |")
        rows.append(f"| {nut.level[k]} | {e:.2e} | {t:.2f} |{cells}")
    return "\n".join([head, *rows])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nutils-levels", type=int, default=3)
    ap.add_argument("--softwet-levels", type=int, default=5,
                    help="softwet levels timed (they must reach Nutils' deepest error)")
    ap.add_argument("--graded-levels", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--nutils-ring", type=int, default=0,
                    help="Nutils refines the elements within RING layers of the contact lines")
    ap.add_argument("--nutils-nprocs", type=int, default=1,
                    help="Nutils assembly processes (softwet assembles on one core)")
    ap.add_argument("--no-graded", action="store_true",
                    help="skip softwet on the graded start mesh (RefineOptions.grade = 0.5)")
    ap.add_argument("--variants", action="store_true",
                    help="add the other prototype options of the analysis: P3/P2 graded and "
                    "P2/P1 with marking fraction 0.5")
    ap.add_argument("--quick", action="store_true",
                    help="a smoke run: 1 repeat, Nutils levels 0-1, softwet 0-3")
    ap.add_argument("--json", type=str, default=None, help="write all numbers to this file")
    a = ap.parse_args()
    if a.quick:
        a.repeat, a.nutils_levels, a.softwet_levels, a.graded_levels = 1, 1, 3, 2
    t_start = time.perf_counter()
    print(f"# softwet vs Nutils 9.2: constant-tension ridge (python {platform.python_version()}, "
          f"{os.cpu_count()} cores, MKL_NUM_THREADS={os.environ.get('MKL_NUM_THREADS', 'unset')}, "
          f"repeat {a.repeat}, min)\n", flush=True)

    sw = softwet_curve(a.softwet_levels, a.repeat)
    print(f"softwet done ({time.perf_counter() - t_start:.0f} s)", file=sys.stderr, flush=True)
    curves = [sw]
    if not a.no_graded:
        curves.append(softwet_curve(a.graded_levels, a.repeat, "softwet graded", **GRADED))
    if a.variants:
        curves.append(option_curve(REFERENCE, 3, a.repeat, "P3 graded (prototype)"))
        curves.append(option_curve(ridge_options.Discretisation(fraction=0.5), a.softwet_levels,
                                   a.repeat, "fraction 0.5 (prototype)"))
    nut = nutils_curve(a.nutils_levels, a.repeat, a.nutils_ring, a.nutils_nprocs)
    print(f"Nutils done ({time.perf_counter() - t_start:.0f} s)", file=sys.stderr, flush=True)

    # the reference: untimed, once
    ref_sts, _ = ridge_options.levels(REFERENCE, 6)
    ref_xi = [st.ridge_height for st in ref_sts]
    ref, order = richardson(ref_xi)
    deep = _quiet_equilibrium(8)                     # the fold stops it at its deepest level
    deepest = deep.ridge_height
    print(f"reference xi(R) = {ref:.8f}: Richardson extrapolation (order {order:.2f}) of "
          f"{REFERENCE.label()}, levels {ref_sts[0].level}-{ref_sts[-1].level} "
          f"(last {ref_xi[-1]:.8f}); deepest default softwet level {deep.levels[-1].level}: "
          f"{deepest:.8f}\n")
    print(level_table([*curves, nut], ref))
    print("\nNutils per level (fastest run): " + "; ".join(
        f"{k}: " + ", ".join(f"{n} {v:.1f} s" for n, v in ph.items())
        for k, ph in enumerate(nut.phases)))
    print("\n## Equal accuracy of xi(R) (error against the Richardson reference)\n")
    print(ratio_table(nut, curves, ref))
    print("\n## The same against the deepest default softwet level as reference\n")
    print(ratio_table(nut, curves, deepest))
    print(f"\ntotal benchmark time {time.perf_counter() - t_start:.0f} s")
    if a.json:
        Path(a.json).write_text(json.dumps({
            "reference": ref, "reference_order": order, "reference_levels": ref_xi,
            "deepest_softwet": deepest, "curves": [asdict(c) for c in [*curves, nut]]},
            indent=1))


if __name__ == "__main__":
    main()
