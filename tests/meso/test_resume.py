"""Kill a `softwet meso evolve` run with SIGKILL, check its file, resume it and compare with an
uninterrupted run: bitwise the same, for IDA (restarted at every output time, checkpoints there)
and for the default BDF2 (checkpoints hold its state and step history exactly)."""

import os
import signal
import subprocess
import sys
import time

import netCDF4
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from softwet.cli import main

ARGS = ["meso", "evolve", "--h-a", "5e-3", "--mesh-dx-cl", "0.5", "--mesh-growth", "0.2",
        "--lam-inf", "1.2", "--gamma-sv1", "1", "--t-end", "1000", "--snapshots", "30",
        "--checkpoint-every", "0.2"]


def _cli(*args: str, integrator: str = "ida") -> list[str]:
    return [sys.executable, "-m", "softwet.cli", *ARGS, "--integrator", integrator, *args]


def _snapshots(path) -> int:
    try:
        with netCDF4.Dataset(path) as nc:
            return nc.dimensions["time"].size
    except OSError:  # not created yet
        return 0


def _kill_after_checkpoint(victim: subprocess.Popen, ckpt, run) -> None:
    """SIGKILL the run once it has a checkpoint and at least 3 snapshots."""
    deadline = time.monotonic() + 60
    while not (ckpt.exists() and _snapshots(run) >= 3):
        assert victim.poll() is None, "the run ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    victim.send_signal(signal.SIGKILL)
    assert victim.wait() == -signal.SIGKILL


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    ref, run = tmp_path / "ref.nc", tmp_path / "run.nc"
    ckpt = tmp_path / "run.nc.ckpt.npz"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    full = subprocess.Popen(_cli("--out", str(ref)), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, env=env)
    victim = subprocess.Popen(_cli("--out", str(run)), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=env)
    _kill_after_checkpoint(victim, ckpt, run)
    # the file written so far is readable
    with xr.open_dataset(run) as part:
        part.load()
    n_part = part.sizes["time"]
    assert 3 <= n_part < 31 and part.attrs["status"] == "running"
    assert np.all(np.isfinite(part["h"].values))
    with np.load(ckpt) as ck:  # the checkpoint is mid-run, at an output time
        assert str(ck["integrator"]) == "ida"
        assert 0 < float(ck["t"]) < 1000 and int(ck["next_index"]) <= n_part
        assert float(ck["t"]) == float(part["time"][int(ck["next_index"]) - 1])
    resumed = subprocess.run(_cli("--out", str(run), "--resume"), capture_output=True,
                             text=True, env=env, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert full.wait(timeout=120) == 0, full.stderr.read().decode()
    with xr.open_dataset(ref) as a, xr.open_dataset(run) as b:
        assert a.sizes == b.sizes and b.attrs["status"] == "finished"
        np.testing.assert_array_equal(a["time"].values, b["time"].values)
        assert a.attrs["integrator"] == b.attrs["integrator"] == "ida"
        for k in ("h", "xi", "u", "energy", "D_u", "step_time", "step_energy", "step_dt",
                  "step_dissipation"):
            np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
        stats = [k for k in a.attrs if k.startswith("stats_") and k != "stats_seconds"]
        assert len(stats) >= 6 and all(a.attrs[k] == b.attrs[k] for k in stats)
        assert a.attrs["stats_restarts"] == 30 and a.attrs["energy_increases"] == 0
    # resuming with another parameter is refused, naming it (and nothing is touched)
    mtime = run.stat().st_mtime_ns
    res = CliRunner().invoke(main, [*ARGS, "--integrator", "ida", "--out", str(run), "--resume",
                                    "--lam-inf", "1.1"])
    assert res.exit_code == 2, res.output
    assert "lam_inf" in res.stderr and "checkpoint" in res.stderr and "1.2" in res.stderr
    assert run.stat().st_mtime_ns == mtime


def test_resume_without_checkpoint_is_an_error(tmp_path):
    res = CliRunner().invoke(main, [*ARGS, "--out", str(tmp_path / "none.nc"), "--resume"])
    assert res.exit_code == 2 and "checkpoint" in res.stderr


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_killed_bdf2_run_resumes_bitwise(tmp_path):
    ref, run = tmp_path / "ref.nc", tmp_path / "run.nc"
    ckpt = tmp_path / "run.nc.ckpt.npz"
    full = subprocess.Popen(_cli("--out", str(ref), integrator="bdf2"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    victim = subprocess.Popen(_cli("--out", str(run), integrator="bdf2"),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _kill_after_checkpoint(victim, ckpt, run)
    with xr.open_dataset(run) as part:
        assert part.attrs["status"] == "running" and np.all(np.isfinite(part["h"].values))
    resumed = subprocess.run(_cli("--out", str(run), "--resume", integrator="bdf2"),
                             capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert full.wait(timeout=120) == 0, full.stderr.read().decode()
    with xr.open_dataset(ref) as a, xr.open_dataset(run) as b:
        assert a.attrs["integrator"] == b.attrs["integrator"] == "bdf2"
        for k in ("time", "h", "xi", "u", "energy", "step_time", "step_energy"):
            np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
