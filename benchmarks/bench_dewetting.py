"""Dewetting of a film (examples/dewetting.py) with this softwet and the pre-issue-12 one side by
side; prints a markdown table.

Cases: a film of 3 h_a on ``wavelengths`` spinodal wavelengths (periodic, spacing h_a / 2) to
``t_end`` with 60 snapshots, the parameters of examples/dewetting.py: the modest case (20
wavelengths to t = 1e4, ``--repeats`` runs each, the minimum reported) and with ``--full`` the
example's default (100 wavelengths, about 20k nodes, to t = 1e6; once each, ``--no-orig`` skips
the pre-issue run, which takes about 40 minutes).

Each run is a subprocess: this tree, the pre-issue tree (``--orig``, a git worktree of commit
596d565, ``git -C . worktree add /tmp/orig 596d565``) or another one (``--before``, e.g. the code
before the last change) through PYTHONPATH. The worker times the
system's methods in place (they are wrapped, not changed): the residual, the Jacobian's
assembly (``MesoDynamics.banded`` here, ``MesoDynamics.jacobian``, the COO build and the
conversion to CSC, before), its factorisation (the rest of ``linearize``) and the linear solves.
Per Newton iteration: "assembly" = residual + Jacobian assembly, "solve" = factorisation + solves,
each summed over the run and divided by the Newton iterations; "other" is the rest of the wall
time (predictor, error test, energy test, step records, snapshots, file output). CPU is the
process time of the run: the machine is shared, and wall times vary with the load. The columns
"drops" and "max dh vs ref" compare the end states: the drop count, and max |h - h_ref| / max h_ref
with the oldest code of the case as the reference.

``--ida`` adds SUNDIALS IDA on the modest case (``ida_worker``: one call through the output times,
sparse SuperLU_MT, no bookkeeping).

Run: python benchmarks/bench_dewetting.py [--full] [--no-orig] [--repeats 2] [--orig /tmp/orig]
     [--before DIR] [--ida]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]
PARAMS = {"ell_ec": 0.05, "lam_inf": 1.2, "h_a": 0.01, "snapshots": 60}
MODEST, FULL = (20.0, 1e4), (100.0, 1e6)


def worker(wavelengths: float, t_end: float, out: str) -> None:
    """One timed run in this process (whatever softwet PYTHONPATH gives); JSON to stdout."""
    from softwet.meso import dynamics
    from softwet.meso.params import MesoParams

    try:  # the API of this tree
        from softwet.meso import evolve, spinodal_wavelength
    except ImportError:  # before the architecture of issue 10 (commit 596d565)
        from softwet.meso.evolve import evolve, spinodal_wavelength
    cls = dynamics.MesoDynamics
    acc = {"residual": 0.0, "assembly": 0.0, "linearize": 0.0, "solve": 0.0, "shift": 0.0}
    count = {"residual": 0, "assembly": 0, "linearize": 0, "solve": 0}

    def timed(name: str, fun):  # noqa: ANN001, ANN202 - a wrapper of any method
        def call(*args, **kw):  # noqa: ANN002, ANN003, ANN202
            t = time.perf_counter()
            try:
                return fun(*args, **kw)
            finally:
                acc[name] += time.perf_counter() - t
                count[name] = count.get(name, 0) + 1
        return call

    class Timed:
        """A factorisation whose solves (and shifted copies) are timed."""

        def __init__(self, lin) -> None:  # noqa: ANN001
            self.lin = lin

        def solve(self, rhs: np.ndarray) -> np.ndarray:
            return timed("solve", self.lin.solve)(rhs)

        def __getattr__(self, name: str):  # noqa: ANN204
            attr = getattr(self.lin, name)
            if name == "at_cj":  # a shifted factorisation (one extra solve the first time)
                return lambda cj: Timed(timed("shift", attr)(cj))
            return attr

    cls.residual = timed("residual", cls.residual)
    assemble = "banded" if hasattr(cls, "banded") else "jacobian"
    setattr(cls, assemble, timed("assembly", getattr(cls, assemble)))
    lin = timed("linearize", cls.linearize)
    cls.linearize = lambda self, y, cj: Timed(lin(self, y, cj))

    p = MesoParams(ell_ec=PARAMS["ell_ec"], h_a=PARAMS["h_a"]).with_(lam_inf=PARAMS["lam_inf"])
    length = wavelengths * spinodal_wavelength(p, 3 * PARAMS["h_a"])
    evolve(p, initial="film", length=length, t_end=1e-6, snapshots=1)  # code generation
    for k in acc:
        acc[k] = 0.0
    count.update(dict.fromkeys(count, 0))
    t, cpu = time.perf_counter(), time.process_time()
    ds = evolve(p, initial="film", length=length, t_end=t_end, snapshots=PARAMS["snapshots"])
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    a = ds.attrs
    np.save(out, ds["h"].values[-1])
    vol = ds["volume"].values
    print(json.dumps({
        "wall": wall, "cpu": cpu, "nodes": int(ds.sizes["x"]), "steps": int(a["stats_steps"]),
        "rejected": int(a["stats_rejected"]), "newton": int(a["stats_newton_iterations"]),
        "jacobians": int(a["stats_jacobians"]), "drops": int(ds["n_drops"].values[-1]),
        "volume_drift": float(np.max(np.abs(vol / vol[0] - 1))),
        "energy_increases": int(a.get("energy_increases", 0)), **acc,
        "counts": count}))


def ida_worker(wavelengths: float, t_end: float, out: str) -> None:
    """The same film with SUNDIALS IDA (sparse SuperLU_MT, the only choice for periodic meshes)
    in one call through the same output times, without evolve's bookkeeping (IDA's most
    favourable case); JSON to stdout."""
    from softwet.meso import spinodal_wavelength
    from softwet.meso.diagnostics import drops
    from softwet.meso.dynamics import MesoDynamics
    from softwet.meso.evolution import output_times
    from softwet.meso.ida import ida_integrate
    from softwet.meso.initial import MESH, initial_condition
    from softwet.meso.options import InitialCondition
    from softwet.meso.params import MesoParams

    p = MesoParams(ell_ec=PARAMS["ell_ec"], h_a=PARAMS["h_a"]).with_(lam_inf=PARAMS["lam_inf"])
    length = wavelengths * spinodal_wavelength(p, 3 * PARAMS["h_a"])
    ic = InitialCondition("film", None, None, None, None, None, length, None)
    (x, h, xi, u, period), _ = initial_condition(p, ic, MESH)
    system = MesoDynamics(p, x, None, period)
    y0 = system.state(h, xi, u)
    system.residual(y0, 0 * y0)  # code generation
    ts = np.concatenate([[0.0], output_times(t_end, PARAMS["snapshots"])])
    t, cpu = time.perf_counter(), time.process_time()
    res = ida_integrate(system, y0, ts, rtol=1e-4, atol=1e-7)
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    hs = res.y[:, 0::4]
    np.save(out, hs[-1])
    vol = np.array([system.volume(y) for y in res.y])
    print(json.dumps({
        "wall": wall, "cpu": cpu, "nodes": int(x.size), "steps": res.stats["steps"],
        "residuals": res.stats["residual_evaluations"],
        "jacobians": res.stats["jacobian_evaluations"],
        "drops": drops(hs[-1], system.w, p.h_a, True)[0],
        "volume_drift": float(np.max(np.abs(vol / vol[0] - 1)))}))


def run(tree: Path, wavelengths: float, t_end: float, out: str, ida: bool = False) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree / "src")}
    res = subprocess.run([sys.executable, __file__, "--ida-worker" if ida else "--worker",
                          str(wavelengths), str(t_end), out], env=env, capture_output=True,
                         text=True, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"worker on {tree} failed:\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def row(name: str, case: tuple[float, float], r: dict, dh: str) -> str:
    its = r["newton"]
    asm = (r["residual"] + r["assembly"]) / its
    sol = (r["linearize"] - r["assembly"] + r["solve"] + r["shift"]) / its
    other = r["wall"] - r["residual"] - r["linearize"] - r["solve"] - r["shift"]
    return (f"| {case[0]:g} wl, t = {case[1]:g} ({r['nodes']} nodes) | {name} | {r['wall']:.1f} | "
            f"{r['cpu']:.1f} | "
            f"{r['steps']} | {r['rejected']} | {r['steps'] / r['wall']:.2f} | "
            f"{r['wall'] / r['steps'] * 1e3:.0f} | "
            f"{its} | {r['jacobians']} | {asm * 1e3:.1f} | {sol * 1e3:.1f} | "
            f"{r['linearize'] / r['jacobians'] * 1e3:.0f} | {other / r['steps'] * 1e3:.1f} | "
            f"{r['drops']} | {dh} | {r['volume_drift']:.0e} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="also the example's default case")
    ap.add_argument("--no-orig", action="store_true", help="skip the pre-issue full run")
    ap.add_argument("--repeats", type=int, default=2, help="runs of the modest case (min)")
    ap.add_argument("--orig", type=Path, default=Path("/tmp/orig"), help="pre-issue tree")
    ap.add_argument("--before", type=Path, default=None,
                    help="another tree run side by side, e.g. the code before the last change "
                         "(git archive COMMIT src | tar -x -C DIR)")
    ap.add_argument("--ida", action="store_true", help="also IDA on the modest case")
    ap.add_argument("--worker", nargs=3, help=argparse.SUPPRESS)
    ap.add_argument("--ida-worker", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(float(args.worker[0]), float(args.worker[1]), args.worker[2])
        return
    if args.ida_worker:
        ida_worker(float(args.ida_worker[0]), float(args.ida_worker[1]), args.ida_worker[2])
        return
    if not (args.orig / "src" / "softwet").is_dir():
        sys.exit(f"no pre-issue tree at {args.orig}: git -C {HERE} worktree add {args.orig} "
                 "596d565")
    lines = ["| case | code | wall (s) | CPU (s) | steps | rejected | steps/s | ms/step | "
             "Newton its | Jacobians | assembly ms/it | solve ms/it | ms/Jacobian | "
             "other ms/step | drops end | max dh vs ref | volume drift |", "|" + "---|" * 17]
    cases = [(MODEST, args.repeats, True)]
    if args.full:
        cases.append((FULL, 1, not args.no_orig))
    with tempfile.TemporaryDirectory() as tmp:
        for case, repeats, with_orig in cases:
            res = {}
            trees = [("pre-issue", args.orig), ("before", args.before), ("now", HERE)]
            for name, tree in trees:
                if tree is None or (name == "pre-issue" and not with_orig):
                    continue
                out = os.path.join(tmp, f"{name}.npy")
                runs = [run(tree, *case, out) for _ in range(max(1, repeats))]
                res[name] = (min(runs, key=lambda r: r["wall"]), np.load(out))
            # the end state of the oldest code run is the reference
            h0 = next(iter(res.values()))[1] if len(res) > 1 else None
            for name, (r, h) in res.items():
                dh = "-" if h0 is None else f"{np.max(np.abs(h - h0)) / np.max(h0):.1e}"
                lines.append(row(name, case, r, dh))
            if args.ida and case == MODEST:
                out = os.path.join(tmp, "ida.npy")
                r = run(HERE, *case, out, ida=True)
                h = np.load(out)
                dh = "-" if h0 is None else f"{np.max(np.abs(h - h0)) / np.max(h0):.1e}"
                lines.append(
                    f"| {case[0]:g} wl, t = {case[1]:g} ({r['nodes']} nodes) | IDA, one call | "
                    f"{r['wall']:.1f} | {r['cpu']:.1f} | {r['steps']} | - | "
                    f"{r['steps'] / r['wall']:.2f} | {r['wall'] / r['steps'] * 1e3:.0f} | "
                    f"{r['residuals']} (residuals) | {r['jacobians']} | - | - | - | - | "
                    f"{r['drops']} | {dh} | {r['volume_drift']:.0e} |")
                res["ida"] = (r, h)
            print("\n".join(lines[-len(res):]), flush=True, file=sys.stderr)
            for name, (r, _) in res.items():  # where the time goes, in seconds
                if "assembly" in r:
                    print(f"{name}: residuals {r['residual']:.1f} s ({r['counts']['residual']}), "
                          f"Jacobian assembly {r['assembly']:.1f} s, factorisation "
                          f"{r['linearize'] - r['assembly']:.1f} s ({r['jacobians']}), solves "
                          f"{r['solve']:.1f} s ({r['counts']['solve']})", file=sys.stderr)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
