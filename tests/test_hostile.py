"""Bad, extreme and hostile input to every command: a clean refusal, never a traceback, a hang,
a wrong result reported as converged, or a file left behind.

Every case runs the real ``softwet`` command in a subprocess with a timeout and asserts: exit
status 2 (bad input) or 3 (no admissible solution), exactly one ``Error:`` line, naming the
option (or the file) at fault, no traceback, and no new file in the working directory.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

TIMEOUT = 120
EVOLVE = ["meso", "evolve", "--h-a", "5e-3", "--mesh-dx-cl", "1", "--mesh-growth", "0.2"]
MACRO = ["macro", "equilibrium", "--levels", "0"]

#: (arguments, text the Error: line must contain); files are made in the test's directory
CASES = [
    # parameters out of their range, NaN and inf (click's own ranges let NaN through)
    (["meso", "equilibrium", "--ell-ec", "nan"], "--ell-ec"),
    (["meso", "equilibrium", "--ell-ec", "1e300"], "--ell-ec"),
    (["meso", "equilibrium", "--ell-ec", "-1"], "--ell-ec"),
    (["meso", "equilibrium", "--lam-inf", "inf"], "--lam-inf"),
    (["meso", "equilibrium", "--gamma-lv", "0"], "--gamma-lv"),
    (["meso", "equilibrium", "--theta-y0", "180"], "--theta-y0"),
    (["meso", "equilibrium", "--theta-y0", "0.01"], "theta_Y0"),
    (["meso", "equilibrium", "--theta-y0", "88", "--gamma-sl0", "1"], "theta_Y0"),
    (["meso", "equilibrium", "--theta-y0", "60"], "gamma_SL0"),  # ill-posed: the message says
    (["meso", "equilibrium", "--h-a", "0.04"], "h_a"),
    (["meso", "equilibrium", "--volume", "1e300"], "--volume"),
    (["meso", "equilibrium", "--mesh-dx-cl", "1e300"], "--mesh-dx-cl"),
    (["meso", "equilibrium", "--mesh-dx-cl", "1e-12"], "--mesh-dx-cl"),
    (["meso", "equilibrium", "--mesh-l-ell", "1e300"], "--mesh-l-ell"),
    (["meso", "equilibrium", "--mesh-growth", "2"], "--mesh-growth"),
    (["meso", "equilibrium", "--tol", "1"], "--tol"),
    (["meso", "equilibrium", "--max-iter", "2.5"], "--max-iter"),
    (["meso", "equilibrium", "--geometry", "sphere"], "--geometry"),
    (["meso", "branch", "--param", "ell-ec", "--start", "0.1", "--stop", "0"], "--stop"),
    (["meso", "branch", "--param", "ell-ec", "--start", "0.1", "--stop", "-1"], "--stop"),
    (["meso", "branch", "--param", "ell-ec", "--start", "0.1", "--stop", "nan"], "--stop"),
    (["meso", "branch", "--param", "ell-ec", "--start", "0.1", "--stop", "inf"], "--stop"),
    (["meso", "branch", "--param", "gamma-sv1", "--start", "0.3", "--stop", "-1"], "--stop"),
    (["meso", "branch", "--param", "lam-inf", "--start", "0.2", "--stop", "1"], "--start"),
    ([*MACRO, "--ell-ec", "1e300"], "--ell-ec"),
    ([*MACRO, "--width", "2.01"], "--width"),
    ([*MACRO, "--width", "1e300"], "--width"),
    ([*MACRO, "--depth", "1e300"], "--depth"),
    ([*MACRO, "--depth", "0"], "--depth"),
    ([*MACRO, "--min-element", "inf"], "--min-element"),
    ([*MACRO, "--levels", "-1"], "--levels"),
    ([*MACRO, "--theta-y0", "110"], "gamma_SL0"),  # the message says which gamma_SL0 works
    (["macro", "chain", "--ell-ec-stop", "nan", "--levels", "0"], "--ell-ec-stop"),
    (["macro", "chain", "--ell-ec-start", "0", "--levels", "0"], "--ell-ec-start"),
    # the dynamics: unphysical or unbounded settings, settings of another initial condition
    ([*EVOLVE, "--t-end", "1e300", "--out", "r.nc"], "--t-end"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--film-height", "3"], "film_height"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--initial-angle", "30"],
     "initial_angle"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--film-height", "-3"],
     "--film-height"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--film-height", "0"],
     "--film-height"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--film-height", "1e300"],
     "--film-height"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--film-height", "1.1"],
     "film_height"),  # not spinodal
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--length", "1e300"],
     "length"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--film-dx", "1e300"],
     "film_dx"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--initial", "film", "--film-dx", "1e-9"],
     "film_dx"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--times", "1,nan"], "--times"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--checkpoint", "r.nc"], "--checkpoint"),
    ([*EVOLVE, "--t-end", "1", "--out", "r.nc", "--resume"], "checkpoint"),
    # outputs that cannot be written are refused before anything is computed
    (["meso", "equilibrium", "--plot", "p.txt"], "--plot"),
    (["meso", "equilibrium", "--out", "r.png"], "--out"),
    (["meso", "equilibrium", "--out", "/proc/softwet.nc"], "--out"),
    (["meso", "equilibrium", "--out", "."], "--out"),
    ([*MACRO, "--vtk", "/proc/m.vtu"], "--vtk"),
    ([*MACRO, "--vtk", "m.txt"], "--vtk"),
    # files that are not what the command needs
    (["plot", "kymograph", "config.toml"], "config.toml"),
    (["plot", "dissipation", "empty.nc"], "empty.nc"),
]


def run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run([sys.executable, "-m", "softwet.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT)


def assert_refused(res: subprocess.CompletedProcess, text: str, before: set[str],
                   cwd: Path) -> None:
    out = res.stdout + res.stderr
    assert res.returncode in (2, 3), out
    assert "Traceback" not in out, out
    errors = [line for line in res.stderr.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and text in errors[0], res.stderr
    assert {p.name for p in cwd.iterdir()} == before, "a file was left behind"


@pytest.mark.parametrize("args, text", CASES, ids=[" ".join(c[0]) for c in CASES])
def test_refused_cleanly(args: list[str], text: str, tmp_path: Path) -> None:
    (tmp_path / "config.toml").write_text("ell-ec = 0.1\n")
    (tmp_path / "empty.nc").write_bytes(b"")
    before = {p.name for p in tmp_path.iterdir()}
    assert_refused(run(args, tmp_path), text, before, tmp_path)


@pytest.mark.parametrize("toml, text", [
    ("ell-ec = true", "ell_ec"),
    ("ell-ec = [1, 2]", "ell_ec"),
    ('ell-ec = "0.1"', "ell_ec"),
    ("max-iter = 2.5", "max_iter"),
    ("[solver]\nmax-iter = 2.5", "max_iter"),
    ("stiffness = 3", "stiffness"),
    ("ell-ec = ", "TOML"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", "TOML"),
])
def test_bad_config_files(toml: str | bytes, text: str, tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    if isinstance(toml, bytes):
        cfg.write_bytes(toml)
    else:
        cfg.write_text(toml + "\n")
    before = {p.name for p in tmp_path.iterdir()}
    assert_refused(run(["meso", "equilibrium", "c.toml"], tmp_path), text, before, tmp_path)


def test_output_may_not_overwrite_the_config(tmp_path: Path) -> None:
    (tmp_path / "c.nc").write_text("ell-ec = 0.1\n")  # a TOML file with an odd name
    before = {p.name for p in tmp_path.iterdir()}
    assert_refused(run(["meso", "equilibrium", "c.nc", "--out", "c.nc"], tmp_path),
                   "configuration", before, tmp_path)


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("run")
    res = run([*EVOLVE, "--t-end", "1", "--snapshots", "4", "--out", "run.nc"], d)
    assert res.returncode == 0, res.stderr
    return d


def _copy_run(src: Path, dst: Path) -> None:
    for name in ("run.nc", "run.nc.ckpt.npz"):
        (dst / name).write_bytes((src / name).read_bytes())


def test_a_run_is_never_silently_overwritten(finished_run: Path, tmp_path: Path) -> None:
    _copy_run(finished_run, tmp_path)
    before = {p.name for p in tmp_path.iterdir()}
    data = (tmp_path / "run.nc").read_bytes()
    res = run([*EVOLVE, "--t-end", "1", "--snapshots", "4", "--out", "run.nc"], tmp_path)
    assert_refused(res, "--resume", before, tmp_path)
    assert (tmp_path / "run.nc").read_bytes() == data


@pytest.mark.parametrize("damage", ["truncated nc", "empty nc", "foreign nc", "empty ckpt",
                                    "garbage ckpt", "foreign ckpt"])
def test_resume_from_damaged_files_is_refused(damage: str, finished_run: Path,
                                              tmp_path: Path) -> None:
    """claims: a resume never writes zeros; a damaged file or checkpoint is named."""
    _copy_run(finished_run, tmp_path)
    nc, ckpt = tmp_path / "run.nc", tmp_path / "run.nc.ckpt.npz"
    if damage == "truncated nc":
        nc.write_bytes(nc.read_bytes()[: nc.stat().st_size // 2])
    elif damage == "empty nc":
        nc.write_bytes(b"")
    elif damage == "foreign nc":
        import xarray as xr

        nc.unlink()
        xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(nc)
    elif damage == "empty ckpt":
        ckpt.write_bytes(b"")
    elif damage == "garbage ckpt":
        ckpt.write_bytes(os.urandom(1000))
    else:
        import numpy as np

        np.savez(ckpt, a=np.zeros(3))
    before = {p.name for p in tmp_path.iterdir()}
    kept = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    res = run([*EVOLVE, "--t-end", "1", "--snapshots", "4", "--out", "run.nc", "--resume"],
              tmp_path)
    assert_refused(res, "run.nc", before, tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == kept  # nothing rewritten


def test_plots_of_the_wrong_kind_of_file_say_what_it_is(tmp_path: Path) -> None:
    eq = run(["meso", "equilibrium", "--out", "eq.nc"], tmp_path)
    assert eq.returncode == 0, eq.stderr
    before = {p.name for p in tmp_path.iterdir()}
    for cmd in ("kymograph", "coarsening", "dissipation"):
        res = run(["plot", cmd, "eq.nc"], tmp_path)
        assert_refused(res, "meso_equilibrium", before, tmp_path)


def test_a_bad_scheduler_address_fails_fast(tmp_path: Path) -> None:
    import time

    t0 = time.perf_counter()
    res = run(["reproduce", "fig7", "--quick", "--scheduler", "tcp://127.0.0.1:9",
               "--out", "rep"], tmp_path)
    assert res.returncode == 2 and "--scheduler" in res.stderr and "Traceback" not in res.stderr
    assert time.perf_counter() - t0 < 60  # no hang in the client's destructor
