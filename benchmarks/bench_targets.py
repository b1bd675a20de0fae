"""Issue 12: every performance target, this softwet against the pre-issue one, in one run.

Run: python benchmarks/bench_targets.py [--baseline /tmp/orig/src] [--only NAME ...]
     (the baseline: ``git worktree add /tmp/orig 596d565``; the whole run takes about 75
     minutes, 60 of them the baseline's dewetting, reproduce and steep drop)

Each target runs in a fresh subprocess per tree (PYTHONPATH), one after the other, so that the
two columns share the machine's state; the load average is printed with each row. A baseline
run that exceeds ``--timeout`` is stopped and reported as "> timeout" (the steep meso drop
refined without end before issue 12). The table: target, threshold, this tree, baseline, ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = str(HERE.parent / "src")

SNIPPETS = {
    "nh13": ("one neo-Hookean equilibrium, 13 levels, ell_ec = 0.1 (warm)", 4.0, """
from softwet.macro import RefineOptions, equilibrium
equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2, refine_opts=RefineOptions(levels=2))
t = time.perf_counter()
equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)
out = {"s": time.perf_counter() - t}
"""),
    "chain": ("11-point chain 1e-3 .. 1e2 (warm-started points: slowest)", 20.0, """
import numpy as np
from softwet.macro import RefineOptions, equilibrium, chain
equilibrium(ell_ec=0.1, refine_opts=RefineOptions(levels=2))
t = time.perf_counter()
r = chain(ell_ec_values=np.geomspace(1e-3, 1e2, 11))
out = {"s": time.perf_counter() - t, "point": max(p.seconds for p in r.points[1:])}
"""),
    "steep": ("meso equilibrium theta_Y^0 = 48.19 deg, ell_ec = 100", 10.0, """
from softwet.meso import equilibrium
# before issue 12 softwet.meso.equilibrium was the module of the function
equilibrium = getattr(equilibrium, "equilibrium", equilibrium)
t = time.perf_counter()
r = equilibrium(theta_Y0=48.19, ell_ec=100.0)
out = {"s": time.perf_counter() - t, "theta": r.theta_L_deg}
"""),
}
RUNNER = "import json, time\n{code}\nprint(json.dumps(out))\n"


def _subprocess(args: list[str], src: str, timeout: float) -> tuple[dict | None, float]:
    env = dict(os.environ, PYTHONPATH=src)
    t = time.perf_counter()
    try:
        res = subprocess.run(args, env=env, capture_output=True, text=True, timeout=timeout,
                             check=True)
    except subprocess.TimeoutExpired:
        return None, time.perf_counter() - t
    except subprocess.CalledProcessError as err:
        raise RuntimeError(f"{args[:3]} with {src} failed:\n{err.stderr[-3000:]}") from None
    lines = res.stdout.strip().splitlines()
    try:  # the snippets end with one JSON line; a command (reproduce) prints its own output
        out = json.loads(lines[-1]) if lines else {}
    except json.JSONDecodeError:
        out = {}
    return out, time.perf_counter() - t


def snippet(name: str, src: str, timeout: float) -> str:
    out, wall = _subprocess([sys.executable, "-c", RUNNER.format(code=SNIPPETS[name][2])], src,
                            timeout)
    if out is None:
        return f"> {wall:.0f} s (stopped)"
    extra = f", slowest point {out['point']:.2f} s" if "point" in out else ""
    return f"{out['s']:.2f} s{extra}"


def reproduce(src: str, timeout: float) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        out, wall = _subprocess([sys.executable, "-m", "softwet.cli", "reproduce", "all",
                                 "--out", tmp, "--workers", "2"], src, timeout)
        if out is None:
            return f"> {wall:.0f} s (stopped)"
        checks = json.loads((Path(tmp) / "checks.json").read_text())
        ok = all(f.get("status") == "ok" for f in checks.get("figures", {}).values())
    return f"{wall:.0f} s ({'all figures ok' if ok else 'FIGURES FAILED'})"


def dewetting(src: str, timeout: float) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        out, wall = _subprocess([sys.executable, str(HERE / "bench_dewetting.py"), "--worker",
                                 "100", "1e6", str(Path(tmp) / "h.npy")], src, timeout)
    if out is None:
        return f"> {wall:.0f} s (stopped)"
    return (f"{out['wall']:.0f} s, {out['steps']} steps, {out['steps'] / out['wall']:.2f} "
            "steps/s")


TARGETS = {
    **{k: (v[0], v[1], lambda src, to, k=k: snippet(k, src, to)) for k, v in SNIPPETS.items()},
    "reproduce": ("softwet reproduce all, full, 2 workers", 180.0, reproduce),
    "dewetting": ("dewetting, 100 wavelengths to t = 1e6", 300.0, dewetting),
}


# The issue states the baseline's steep drop as "over 10 minutes": stopping it there shows that
# without spending the rest of --timeout on a refinement that does not end.
CAPS = {"steep": 600.0}


def seconds(cell: str) -> float:
    return float(cell.lstrip("> ").split()[0])


def main(baseline: str | None = None, only: list[str] | None = None, timeout: float = 3000.0
         ) -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, {time.strftime('%Y-%m-%d %H:%M')}\n")
    print("| target | threshold | softwet | baseline | ratio | load |\n|---|---|---|---|---|---|")
    for name, (label, limit, fun) in TARGETS.items():
        if only and name not in only:
            continue
        cap = min(timeout, CAPS.get(name, timeout))
        mine = fun(SRC, cap)
        base = fun(baseline, cap) if baseline else "-"
        ratio = f"{seconds(base) / seconds(mine):.1f}x" if baseline else "-"
        met = "met" if seconds(mine) < limit else "NOT met"
        print(f"| {label} | < {limit:g} s ({met}) | {mine} | {base} | {ratio} | "
              f"{os.getloadavg()[0]:.2f} |", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="src directory of the softwet to compare with")
    ap.add_argument("--only", nargs="+", choices=list(TARGETS), help="run these targets only")
    ap.add_argument("--timeout", type=float, default=3000.0, help="seconds per run (default 3000)")
    main(**vars(ap.parse_args()))
