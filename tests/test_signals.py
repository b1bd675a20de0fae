"""Signals and processes: a case file cannot run code, workers die with their parent, SIGTERM
and Ctrl-C end sweeps and runs cleanly with what was computed kept (a final checkpoint)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

SLEEP = "softwet.sweep.tasks:sleep_task"


def sweep(spec: list[dict], tmp_path: Path, *args: str) -> subprocess.Popen:
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    return subprocess.Popen([sys.executable, "-m", "softwet.sweep", "spec.json", "--out", "out",
                             "--no-progress", *args], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("task", ["os:system", "subprocess:run", "builtins:exec",
                                  "softwet.sweep.engine:run_sweep",
                                  "softwet.sweep.tasks:_private"])
def test_a_case_file_cannot_run_code(task: str, tmp_path: Path) -> None:
    spec = [{"name": "a", "task": task, "kwargs": {"command": "touch PWNED", "args": "touch PWNED",
                                                   "shell": True}}]
    p = sweep(spec, tmp_path)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "Error:" in err and "task" in err and "Traceback" not in err
    assert not (tmp_path / "PWNED").exists() and not (tmp_path / "out").exists()


def test_allow_module_admits_a_users_own_tasks(tmp_path: Path) -> None:
    (tmp_path / "mytasks.py").write_text(
        "import xarray as xr\n\ndef twice(v):\n    return xr.Dataset({'v': ((), 2 * v)})\n")
    spec = [{"name": "a", "task": "mytasks:twice", "kwargs": {"v": 3.0}}]
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    refused = subprocess.run([sys.executable, "-m", "softwet.sweep", "spec.json", "--out", "o1",
                              "--workers", "1", "--no-progress"], cwd=tmp_path, env=env,
                             capture_output=True, text=True)
    assert refused.returncode == 2 and "--allow-module" in refused.stderr
    ok = subprocess.run([sys.executable, "-m", "softwet.sweep", "spec.json", "--out", "o2",
                         "--workers", "1", "--no-progress", "--allow-module", "mytasks"],
                        cwd=tmp_path, env=env, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    import xarray as xr

    with xr.open_dataset(tmp_path / "o2" / "cases" / "a.nc") as ds:
        assert float(ds["v"]) == 6.0


def _workers(p: subprocess.Popen, n: int, timeout: float = 60.0) -> list[psutil.Process]:
    """The worker processes of the sweep once ``n`` are running."""
    parent = psutil.Process(p.pid)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        kids = [c for c in parent.children(recursive=True) if "resource_tracker" not in
                " ".join(c.cmdline())]
        if len(kids) >= n:
            time.sleep(3.0)  # let them start their cases
            return parent.children(recursive=True)
        time.sleep(0.2)
    raise AssertionError("the workers did not start")


def _all_gone(procs: list[psutil.Process], timeout: float = 15.0) -> bool:
    _, alive = psutil.wait_procs(procs, timeout=timeout)
    return not alive


def test_sigkill_of_the_parent_ends_every_worker(tmp_path: Path) -> None:
    spec = [{"name": f"s{i}", "task": SLEEP, "kwargs": {"seconds": 60.0}} for i in range(4)]
    p = sweep(spec, tmp_path, "--workers", "2")
    kids = _workers(p, 2)
    os.kill(p.pid, signal.SIGKILL)
    p.communicate(timeout=30)  # its pipes close: no worker holds them open
    assert _all_gone(kids), [k.cmdline() for k in kids if k.is_running()]


def test_sigterm_of_the_parent_shuts_the_pool_down(tmp_path: Path) -> None:
    spec = [{"name": f"s{i}", "task": SLEEP, "kwargs": {"seconds": 60.0}} for i in range(4)]
    p = sweep(spec, tmp_path, "--workers", "2")
    kids = _workers(p, 2)
    t0 = time.monotonic()
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err
    assert time.monotonic() - t0 < 20 and _all_gone(kids)
    index = json.loads((tmp_path / "out" / "index.json").read_text())
    assert {e["status"] for e in index.values()} <= {"interrupted", "pending"}
    assert sum(e["status"] == "interrupted" for e in index.values()) == 2


def test_ctrl_c_of_a_sweep_is_no_traceback(tmp_path: Path) -> None:
    spec = [{"name": "s0", "task": SLEEP, "kwargs": {"seconds": 60.0}}]
    p = sweep(spec, tmp_path, "--workers", "1")
    time.sleep(4.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 130 and "Traceback" not in err and "--resume" in err


def test_sigterm_of_a_run_writes_a_final_checkpoint_and_it_resumes(tmp_path: Path) -> None:
    # minutes of work at these tolerances: it is interrupted long before the end
    cmd = [sys.executable, "-m", "softwet.cli", "meso", "evolve", "--rtol", "1e-8", "--atol",
           "1e-10", "--t-end", "1e6", "--snapshots", "200", "--out", "run.nc",
           "--checkpoint-every", "3600"]
    p = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    nc = tmp_path / "run.nc"
    t0 = time.monotonic()
    while not nc.exists() and time.monotonic() - t0 < 60:
        time.sleep(0.2)
    time.sleep(3.0)  # a few snapshots, long before the first timed checkpoint
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err
    with np.load(tmp_path / "run.nc.ckpt.npz") as ck:
        assert str(ck["status"]) == "interrupted" and float(ck["t"]) > 0
        t_stop = float(ck["t"])
    # the same run goes on from the checkpoint (stopped early here once it is steady)
    res = subprocess.run([*cmd, "--resume", "--until-steady", "1e-2", "--rtol", "1e-4"],
                         cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    import xarray as xr

    with xr.open_dataset(nc) as ds:
        t = ds["time"].values
        assert t[-1] > t_stop and np.all(np.diff(t) > 0)
