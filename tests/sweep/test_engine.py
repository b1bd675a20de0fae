"""The sweep engine: local pool, Dask cluster, resume after a real kill, refusals."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from softwet.errors import ParameterError
from softwet.io.netcdf import read_netcdf
from softwet.sweep import Case, read_index, run_sweep
from softwet.sweep.__main__ import main

SLEEP = "softwet.sweep.tasks:sleep_task"
MESO = "softwet.sweep.tasks:meso_equilibrium"
SRC = Path(__file__).resolve().parents[2] / "src"


def sleeps(n: int, seconds: float, prefix: str = "s") -> list[Case]:
    return [Case(f"{prefix}{i}", SLEEP, {"seconds": seconds, "value": float(i)}) for i in range(n)]


def check_index(out: Path, report) -> dict:
    """index.json agrees with the report and with the files on disk."""
    index = read_index(out)
    for name in report.done + report.skipped:
        assert index[name]["status"] == "done" and index[name]["error"] is None
        assert (out / "cases" / f"{name}.nc").exists()
    for name, msg in report.failed.items():
        assert index[name]["status"] == "failed" and index[name]["error"] == msg
        assert not (out / "cases" / f"{name}.nc").exists()
    assert not any(v["status"] == "pending" for v in index.values())
    return index


def test_local_pool_with_a_failure(tmp_path: Path) -> None:
    cases = [*sleeps(4, 0.3), Case("bad", SLEEP, {"seconds": 0.1, "fail": True})]
    report = run_sweep(cases, tmp_path, workers=2, progress=False)
    assert not report.ok
    assert report.done == ["s0", "s1", "s2", "s3"] and report.skipped == []
    assert list(report.failed) == ["bad"]
    assert "RuntimeError: requested failure" in report.failed["bad"]
    assert "requested failure" in report.summary() and "bad" in report.summary()
    index = check_index(tmp_path, report)
    assert index["s2"]["kwargs"] == {"seconds": 0.3, "value": 2.0} and index["s2"]["task"] == SLEEP
    for i in range(4):
        ds = report.load(f"s{i}")
        assert float(ds["value"]) == i
        assert ds.attrs["case_name"] == f"s{i}" and ds.attrs["case_task"] == SLEEP
        assert json.loads(ds.attrs["case_kwargs"]) == {"seconds": 0.3, "value": float(i)}
        assert ds.attrs["case_seconds"] == pytest.approx(report.case_seconds[f"s{i}"])
        assert ds.attrs["case_seconds"] >= 0.3
    # the pool really ran in other processes, on both workers
    assert {int(report.load(f"s{i}").attrs["pid"]) for i in range(4)} - {os.getpid()}
    with pytest.raises(ParameterError, match="requested failure"):
        report.load("bad")


def numeric(ds: xr.Dataset) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, dtype=float) for k, v in {**ds.data_vars, **ds.coords}.items()}


def test_meso_cases_through_the_pool(tmp_path: Path) -> None:
    from softwet.meso.equilibria import equilibrium

    cases = [Case(f"ell{e}", MESO, {"ell_ec": e}) for e in (0.1, 0.3)]
    report = run_sweep(cases, tmp_path, workers=2, progress=False)
    assert report.ok and report.done == ["ell0.1", "ell0.3"]
    soft, stiff = report.load("ell0.3"), report.load("ell0.1")
    assert float(soft["theta_L_deg"]) < float(stiff["theta_L_deg"])  # softer -> lower angle
    for e, ds in ((0.1, stiff), (0.3, soft)):
        direct = numeric(equilibrium(ell_ec=e).to_xarray())
        got = numeric(ds)
        assert set(direct) <= set(got)
        for k, v in direct.items():
            np.testing.assert_allclose(got[k], v, rtol=1e-12, atol=1e-12, err_msg=k)
        assert ds.attrs["ell_ec"] == e


def test_dask_local_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        client.wait_for_workers(2, timeout=60)
        cases = [*sleeps(4, 1.0), Case("meso", MESO, {"ell_ec": 0.3})]
        report = run_sweep(cases, tmp_path / "a", scheduler=client, progress=False)
        assert report.ok and sorted(report.done) == sorted(c.name for c in cases)
        check_index(tmp_path / "a", report)
        assert [float(report.load(f"s{i}")["value"]) for i in range(4)] == [0, 1, 2, 3]
        assert 10 < float(report.load("meso")["theta_L_deg"]) < 30
        pids = {int(report.load(f"s{i}").attrs["pid"]) for i in range(4)}
        worker_pids = set(client.run(os.getpid).values())
        assert pids <= worker_pids and len(pids) == 2 and os.getpid() not in pids
        # an address string: the engine connects its own client and closes it again
        report2 = run_sweep(sleeps(2, 0.1, "t"), tmp_path / "b", scheduler=cluster.scheduler_address,
                            progress=False)
        assert report2.ok and report2.done == ["t0", "t1"]
        assert client.status == "running"  # the caller's client was left alone


def test_resume_after_kill(tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps([{"name": f"k{i}", "task": SLEEP,
                                 "kwargs": {"seconds": 1.0, "value": i}} for i in range(6)]))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "softwet.sweep", str(spec), "--out", str(out), "--workers", "1",
           "--no-progress"]
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            index = read_index(out) if (out / "index.json").exists() else {}
            if sum(v["status"] == "done" for v in index.values()) >= 2:
                break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
        else:
            pytest.fail("the sweep did not finish 2 cases in time")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    killed_at = time.time()
    assert proc.returncode == -signal.SIGKILL
    present = sorted(p.stem for p in (out / "cases").glob("*.nc"))
    assert 2 <= len(present) < 6
    before = {}
    for name in present:  # atomic writes: every .nc there is complete
        ds = read_netcdf(out / "cases" / f"{name}.nc")
        assert ds.attrs["case_name"] == name and float(ds["value"]) == int(name[1:])
        before[name] = (ds.attrs["started"], ds.attrs["case_seconds"])
    run = subprocess.run([*cmd, "--resume"], env=env, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert f"{6 - len(present)} done, {len(present)} skipped" in run.stdout
    assert not list((out / "cases").glob(".*.tmp"))  # stale temporaries of the killed run are gone
    index = read_index(out)
    assert all(v["status"] == "done" for v in index.values()) and len(index) == 6
    for i in range(6):
        ds = read_netcdf(out / "cases" / f"k{i}.nc")
        assert float(ds["value"]) == i
        if f"k{i}" in before:  # not recomputed
            assert (ds.attrs["started"], ds.attrs["case_seconds"]) == before[f"k{i}"]
        else:
            assert ds.attrs["started"] > killed_at


def test_refusals(tmp_path: Path) -> None:
    cases = sleeps(2, 0.0)
    assert run_sweep(cases, tmp_path, workers=1, progress=False).ok
    with pytest.raises(ParameterError, match="resume"):
        run_sweep(cases, tmp_path, workers=1, progress=False)
    changed = [cases[0], Case("s1", SLEEP, {"seconds": 0.0, "value": 5.0})]
    with pytest.raises(ParameterError, match="case s1"):
        run_sweep(changed, tmp_path, workers=1, progress=False, resume=True)
    other_task = [Case("s0", MESO, cases[0].kwargs)]
    with pytest.raises(ParameterError, match="case s0"):
        run_sweep(other_task, tmp_path, workers=1, progress=False, resume=True)
    report = run_sweep(cases, tmp_path, workers=1, progress=False, resume=True)
    assert report.skipped == ["s0", "s1"] and report.done == [] and report.ok
    index = check_index(tmp_path, report)
    assert index["s1"]["seconds"] == report.load("s1").attrs["case_seconds"]
    # a new case in the same directory is fine without resume; the old files are untouched
    assert run_sweep(sleeps(1, 0.0, "n"), tmp_path, workers=1, progress=False).done == ["n0"]
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps([{"name": c.name, "task": c.task, "kwargs": c.kwargs} for c in cases]))
    assert main([str(spec), "--out", str(tmp_path), "--workers", "1", "--no-progress"]) == 2
    assert main([str(spec), "--out", str(tmp_path), "--resume", "--no-progress"]) == 0


def test_failed_cases_are_retried_on_resume(tmp_path: Path) -> None:
    bad = Case("x", "softwet.sweep.tasks:no_such_task", {})
    report = run_sweep([bad, *sleeps(1, 0.0)], tmp_path, workers=1, progress=False)
    assert "none of that name" in report.failed["x"] and report.done == ["s0"]
    report = run_sweep([bad, *sleeps(1, 0.0)], tmp_path, workers=1, progress=False, resume=True)
    assert list(report.failed) == ["x"] and report.skipped == ["s0"]
    check_index(tmp_path, report)


@pytest.mark.parametrize("name", ["", "a/b", "a b", "../x", ".hidden", "ä", 3])
def test_bad_case_name(name: object) -> None:
    with pytest.raises(ParameterError, match="name"):
        Case(name, SLEEP)  # type: ignore[arg-type]


@pytest.mark.parametrize("task, kwargs", [("nocolon", {}), ("a.b:c d", {}), (SLEEP, {"x": object()}),
                                          (SLEEP, {1: 2})])
def test_bad_case(task: str, kwargs: dict) -> None:
    with pytest.raises(ParameterError):
        Case("ok", task, kwargs)


def test_duplicate_names(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="unique"):
        run_sweep([*sleeps(1, 0.0), *sleeps(1, 0.0)], tmp_path, workers=1, progress=False)


def test_scheduler_security_comes_from_a_dask_configuration_file(tmp_path: Path) -> None:
    """--scheduler-security: Dask's own TLS settings (distributed.comm.tls.*), not ours."""
    from softwet.errors import ParameterError
    from softwet.sweep.cluster import load_security

    cfg = tmp_path / "tls.yaml"
    cfg.write_text("distributed:\n  comm:\n    require-encryption: true\n    tls:\n"
                   "      ca-file: /etc/ca.pem\n      client:\n        cert: /etc/c.pem\n"
                   "        key: /etc/k.pem\n")
    sec = load_security(cfg)
    assert sec.require_encryption and sec.tls_ca_file == "/etc/ca.pem"
    assert (sec.tls_client_cert, sec.tls_client_key) == ("/etc/c.pem", "/etc/k.pem")
    (tmp_path / "bad.yaml").write_text("- a list\n")
    with pytest.raises(ParameterError, match="scheduler_security"):
        load_security(tmp_path / "bad.yaml")
    with pytest.raises(ParameterError, match="scheduler_security"):
        load_security(tmp_path / "missing.yaml")
