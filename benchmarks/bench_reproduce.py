"""Wall time of `softwet reproduce` and the speed-up from 1 to 2 workers (issue 5).

Run: python benchmarks/bench_reproduce.py [--quick] [--workers 2 1] [--out DIR]
Runs every figure once per worker count, each into its own directory, and prints the sweep wall
time, the summed case time, the speed-up against the first (or the 1-worker) run, and the time
per figure and per model from checks.json (numbers for docs/results.md).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from softwet.reproduce.runner import FIGURE_NAMES, SWEEP, reproduce
from softwet.sweep import read_index


def run(out: Path, workers: int, quick: bool) -> dict:
    t0 = time.perf_counter()
    reproduce(FIGURE_NAMES, out, quick=quick, workers=workers, progress=False)
    checks = json.loads((out / "checks.json").read_text())
    checks["wall"] = time.perf_counter() - t0
    # each case once (fig5 and fig6 share theirs)
    checks["case_time"] = sum(float(e["seconds"]) for e in read_index(out / SWEEP).values()
                              if isinstance(e, dict) and e.get("seconds") is not None)
    return checks


def main(quick: bool = False, workers: tuple[int, ...] = (2, 1), out: str = "out/bench_reproduce"
         ) -> list[dict]:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, {'quick' if quick else 'full resolution'}")
    runs = [run(Path(out) / f"workers{w}", w, quick) for w in workers]
    base = next((r for r in runs if r["sweep"]["workers"] == 1), runs[0])
    print("\n| workers | sweep wall [s] | total wall [s] | case time [s] | speed-up |")
    print("|---|---|---|---|---|")
    for r in runs:
        print(f"| {r['sweep']['workers']} | {r['sweep']['seconds']:.0f} | {r['wall']:.0f} | "
              f"{r['case_time']:.0f} | {base['sweep']['seconds'] / r['sweep']['seconds']:.2f} |")
    print("\n(case time: every case once; per figure below, a shared case counts in each figure)")
    print("\n| figure | cases | case time [s] | NH [s] | meso [s] | other [s] | make [s] |")
    print("|---|---|---|---|---|---|---|")
    for name, f in runs[0]["figures"].items():
        t = f["timing"]
        print(f"| {name} | {f['cases']} | {t['seconds']:.1f} | {t['nh_seconds']:.1f} | "
              f"{t['meso_seconds']:.1f} | {t['other_seconds']:.1f} | {t['make_seconds']:.1f} |")
    return runs


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the reduced figures of the tests")
    ap.add_argument("--workers", type=int, nargs="+", default=[2, 1], help="worker counts")
    ap.add_argument("--out", default="out/bench_reproduce", help="output directory")
    a = ap.parse_args()
    main(a.quick, tuple(a.workers), a.out)
