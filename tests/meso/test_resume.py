"""Kill a `softwet meso evolve` run with SIGKILL, check its file, resume it and compare with an
uninterrupted run."""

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


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "softwet.cli", *ARGS, *args]


def _snapshots(path) -> int:
    try:
        with netCDF4.Dataset(path) as nc:
            return nc.dimensions["time"].size
    except OSError:  # not created yet
        return 0


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    ref, run = tmp_path / "ref.nc", tmp_path / "run.nc"
    ckpt = tmp_path / "run.nc.ckpt.npz"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    full = subprocess.Popen(_cli("--out", str(ref)), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, env=env)
    victim = subprocess.Popen(_cli("--out", str(run)), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=env)
    deadline = time.monotonic() + 60
    while not (ckpt.exists() and _snapshots(run) >= 3):
        assert victim.poll() is None, "the run ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    victim.send_signal(signal.SIGKILL)
    assert victim.wait() == -signal.SIGKILL
    # the file written so far is readable
    with xr.open_dataset(run) as part:
        part.load()
    n_part = part.sizes["time"]
    assert 3 <= n_part < 31 and part.attrs["status"] == "running"
    assert np.all(np.isfinite(part["h"].values))
    with np.load(ckpt) as ck:  # the checkpoint is mid-run
        assert 0 < float(ck["t"]) < 1000 and int(ck["next_index"]) <= n_part
    resumed = subprocess.run(_cli("--out", str(run), "--resume"), capture_output=True,
                             text=True, env=env, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert full.wait(timeout=120) == 0, full.stderr.read().decode()
    with xr.open_dataset(ref) as a, xr.open_dataset(run) as b:
        assert a.sizes == b.sizes and b.attrs["status"] == "finished"
        np.testing.assert_array_equal(a["time"].values, b["time"].values)
        for k in ("h", "xi", "u"):
            assert float(abs(a[k] - b[k]).max()) < 1e-8, k
        np.testing.assert_array_equal(a["step_energy"].values, b["step_energy"].values)
        stats = [k for k in a.attrs if k.startswith("stats_") and k != "stats_seconds"]
        assert len(stats) >= 6 and all(a.attrs[k] == b.attrs[k] for k in stats)
    # resuming with another parameter is refused, naming it (and nothing is touched)
    mtime = run.stat().st_mtime_ns
    res = CliRunner().invoke(main, [*ARGS, "--out", str(run), "--resume", "--lam-inf", "1.1"])
    assert res.exit_code == 2, res.output
    assert "lam_inf" in res.stderr and "checkpoint" in res.stderr and "1.2" in res.stderr
    assert run.stat().st_mtime_ns == mtime


def test_resume_without_checkpoint_is_an_error(tmp_path):
    res = CliRunner().invoke(main, [*ARGS, "--out", str(tmp_path / "none.nc"), "--resume"])
    assert res.exit_code == 2 and "checkpoint" in res.stderr
