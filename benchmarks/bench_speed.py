"""Issue 12: the neo-Hookean targets, side by side with another softwet (e.g. the code before).

Run: python benchmarks/bench_speed.py [--baseline SRC] [--repeat N] [--profile]

Each case runs in a fresh subprocess (the package given by PYTHONPATH): the first call (NGSolve
and MKL loading, symbolic set-up) is reported apart from the best of ``--repeat`` warm calls.
``--baseline SRC`` adds a column for the package in SRC, e.g. a worktree of an older commit:
``git worktree add /tmp/orig 596d565`` then ``--baseline /tmp/orig/src``. ``umfpack`` runs the
current code with NGSolve's UMFPACK instead of PARDISO (the linear-solver lever alone).
``--profile`` prints where the time of the 13-level case goes (cProfile, grouped).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[1] / "src")

CASES = {
    "13 levels, ell_ec = 0.1, gamma_SV1 = 3 gamma_SL1, lam_inf = 1.2":
        "r = equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)",
    "17 levels, ell_ec = 1e-3, symmetric":
        "r = equilibrium(ell_ec=1e-3)",
    "chain 1e-3 .. 1e2, 11 points":
        "r = chain(ell_ec_values=np.geomspace(1e-3, 1e2, 11))",
}

RUNNER = """
import json, sys, time
import numpy as np
from softwet.macro import chain, equilibrium
if {umfpack}:
    import softwet.macro.solver as S
    S.pypardiso = None
out = []
for k in range({repeat} + 1):
    t = time.perf_counter()
    {code}
    out.append(time.perf_counter() - t)
pts = getattr(r, "points", None)
last = pts[-1] if pts else r
print(json.dumps({{"first": out[0], "warm": min(out[1:]) if len(out) > 1 else None,
                  "theta_L_deg": last.theta_L_deg, "dofs": last.dofs,
                  "per_point": [p.seconds for p in pts[1:]] if pts else None}}))
"""


def run(src: str, code: str, repeat: int, umfpack: bool = False) -> dict:
    env = dict(os.environ, PYTHONPATH=src)
    script = RUNNER.format(code=code, repeat=repeat, umfpack=umfpack)
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def fmt(r: dict) -> str:
    warm = f"{r['warm']:.2f}" if r["warm"] is not None else "-"
    txt = f"{warm} ({r['first']:.2f}) s, theta_L {r['theta_L_deg']:.9f}, {r['dofs']} dofs"
    if r["per_point"]:
        txt += f", warm-started points {min(r['per_point']):.2f}-{max(r['per_point']):.2f} s"
    return txt


def profile() -> None:
    """cProfile of the 13-level case (warm), grouped by what the time is spent on."""
    import cProfile
    import pstats

    from softwet.macro import RefineOptions, equilibrium

    equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2, refine_opts=RefineOptions(levels=2))
    pr = cProfile.Profile()
    pr.enable()
    equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)
    pr.disable()
    st = pstats.Stats(pr).stats
    total = max(v[3] for v in st.values())
    groups = {"PARDISO (analysis, factorisation, solves)": ("solver.py", "_call"),
              "assembly of the linearisation": ("~", "AssembleLinearization"),
              "residual evaluations": ("~", "Apply"),
              "mesh refinement": ("~", "Refine"),
              "refinement indicators": ("refine.py", "indicators"),
              "block extraction (scipy indexing)": ("~", "csr_column_index2")}
    print(f"\nprofile of the 13-level case: {total:.2f} s in all\n\n| part | s | share |\n|---|---|---|")
    for label, (file, name) in groups.items():
        t = sum(v[3] if file == "refine.py" else v[2] for (f, _, n), v in st.items()
                if (n == name or n.endswith(f".{name}>")) and (file == "~" or f.endswith(file)))
        print(f"| {label} | {t:.2f} | {t / total:.0%} |")


def main(baseline: str | None = None, repeat: int = 2, with_profile: bool = False) -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}; warm best of {repeat} (first call)\n")
    cols = ["softwet", "softwet with UMFPACK"] + (["baseline"] if baseline else [])
    print("| case | " + " | ".join(cols) + " |\n|---|" + "---|" * len(cols))
    for label, code in CASES.items():
        rows = [run(SRC, code, repeat), run(SRC, code, 0 if "chain" in label else 1, True)]
        if baseline:
            rows.append(run(baseline, code, 0 if "chain" in label else 1))
        print(f"| {label} | " + " | ".join(fmt(r) for r in rows) + " |", flush=True)
    if with_profile:
        profile()


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="src directory of the softwet to compare with")
    ap.add_argument("--repeat", type=int, default=2, help="warm repeats (default 2)")
    ap.add_argument("--profile", dest="with_profile", action="store_true",
                    help="also profile the 13-level case")
    main(**vars(ap.parse_args()))
