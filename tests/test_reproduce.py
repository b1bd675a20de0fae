"""The figure pipeline: runner.py with fake figures (fast), then `softwet reproduce all --quick`.

The fake figures run softwet.sweep.tasks:sleep_task, so the runner's bookkeeping (one sweep,
shared cases run once, failures reported per figure, timing per model, checks.json) is tested
in seconds. The end-to-end test runs every figure of FIGURE_NAMES in quick mode on 2 workers
(about 4 minutes on 2 cores) and checks the physics claims.md asks of fig:sinking and
fig:transition.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import types
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner, Result

from softwet.cli import main
from softwet.errors import ParameterError
from softwet.reproduce import runner
from softwet.reproduce.base import RATIOS, Figure, ratio_tag
from softwet.sweep import Case

SLEEP = "softwet.sweep.tasks:sleep_task"


def invoke(*args: str) -> Result:
    return CliRunner().invoke(main, list(args))


def fake_figure(name: str, cases: list[Case], fail_make: bool = False) -> Figure:
    """A figure of sleep cases whose maker writes the three files and sums the case values."""

    def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
        if fail_make:
            raise RuntimeError("maker broke")
        total = sum(float(results.load(c.name)["value"]) for c in cases)
        for ext in ("png", "pdf", "nc"):
            (Path(out_dir) / f"{name}.{ext}").write_text("x")
        return {"total": total, "quick": quick, "positive": total > 0}

    return Figure(name, lambda quick: list(cases), make)


@pytest.fixture
def figures(monkeypatch: pytest.MonkeyPatch):
    """Register fake figure modules softwet.reproduce.<name> and allow their names."""

    def register(*figs: Figure) -> None:
        for fig in figs:
            mod = types.ModuleType(f"softwet.reproduce.{fig.name}")
            mod.FIGURE = fig
            monkeypatch.setitem(sys.modules, mod.__name__, mod)
        monkeypatch.setattr(runner, "FIGURE_NAMES", tuple(f.name for f in figs))

    return register


def sleep(name: str, value: float = 1.0, fail: bool = False) -> Case:
    return Case(name, SLEEP, {"seconds": 0.01, "value": value, "fail": fail})


def test_case_model() -> None:
    assert runner.case_model("fig4_r1_lam1_nh_quick") == "nh"
    assert runner.case_model("cmp-meso-r3-lam1") == "meso"
    assert runner.case_model("fig7-spread-r1") == "other"
    assert runner.case_model("enhance_mesonic") == "other"  # tokens, not substrings


def test_shared_case_runs_once_and_timing_by_model(figures, tmp_path: Path) -> None:
    shared = sleep("shared_meso", 2.0)
    figures(fake_figure("fa", [sleep("fa_nh", 1.0), shared]),
            fake_figure("fb", [shared, sleep("fb_meso", 3.0)]))
    res = runner.reproduce(["fa", "fb"], tmp_path, quick=True, workers=1, progress=False)
    assert res["fa"]["checks"] == {"total": 3.0, "quick": True, "positive": True}
    assert res["fb"]["checks"]["total"] == 5.0
    index = json.loads((tmp_path / "sweep" / "index.json").read_text())
    assert sorted(index) == ["fa_nh", "fb_meso", "shared_meso"]  # the shared case ran once
    t = res["fa"]["timing"]
    assert t["nh_seconds"] > 0 and t["meso_seconds"] > 0 and t["other_seconds"] == 0
    assert t["seconds"] == pytest.approx(t["nh_seconds"] + t["meso_seconds"], abs=2e-3)
    on_disk = json.loads((tmp_path / "checks.json").read_text())
    assert set(on_disk["figures"]) == {"fa", "fb"} and on_disk["sweep"]["cases"] == 3
    assert on_disk["figures"]["fb"]["status"] == "ok"


def test_same_name_different_work_is_an_error(figures, tmp_path: Path) -> None:
    figures(fake_figure("fa", [sleep("c", 1.0)]), fake_figure("fb", [sleep("c", 2.0)]))
    with pytest.raises(ParameterError, match="case c"):
        runner.reproduce(["fa", "fb"], tmp_path, workers=1, progress=False)
    assert not (tmp_path / "sweep").exists()  # refused before anything ran


def test_failed_case_fails_its_figure_only(figures, tmp_path: Path) -> None:
    figures(fake_figure("fa", [sleep("fa_meso", fail=True), sleep("fa_nh")]),
            fake_figure("fb", [sleep("fb_nh")]))
    with pytest.raises(runner.ReproduceError, match="1 of 2 figures failed") as info:
        runner.reproduce(["fa", "fb"], tmp_path, workers=2, progress=False)
    res = info.value.results
    assert res["fa"]["status"] == "failed" and res["fa"]["checks"] == {}
    assert "requested failure" in res["fa"]["failed_cases"]["fa_meso"]
    assert "fa_meso" in str(info.value) and "requested failure" in str(info.value)
    assert res["fb"]["status"] == "ok" and (tmp_path / "fb.png").exists()
    assert not (tmp_path / "fa.png").exists()  # its maker was skipped
    on_disk = json.loads((tmp_path / "checks.json").read_text())
    assert on_disk["figures"]["fa"]["status"] == "failed"
    assert on_disk["figures"]["fb"]["checks"]["total"] == 1.0


def test_failed_maker_is_reported_after_the_others(figures, tmp_path: Path) -> None:
    figures(fake_figure("fa", [sleep("fa_x")], fail_make=True), fake_figure("fb", [sleep("fb_x")]))
    with pytest.raises(runner.ReproduceError, match="maker broke") as info:
        runner.reproduce(["fa", "fb"], tmp_path, workers=1, progress=False)
    assert info.value.results["fb"]["status"] == "ok" and (tmp_path / "fb.pdf").exists()


def test_resume_and_accumulated_checks(figures, tmp_path: Path) -> None:
    figures(fake_figure("fa", [sleep("fa_nh")]), fake_figure("fb", [sleep("fb_nh")]))
    runner.reproduce(["fa"], tmp_path, workers=1, progress=False)
    with pytest.raises(ParameterError, match="resume"):
        runner.reproduce(["fa"], tmp_path, workers=1, progress=False)
    res = runner.reproduce(["fa", "fb"], tmp_path, workers=1, progress=False, resume=True)
    assert res["fa"]["timing"]["nh_seconds"] > 0  # the stored time of the resumed case
    on_disk = json.loads((tmp_path / "checks.json").read_text())
    assert on_disk["sweep"]["resumed"] == 1 and on_disk["sweep"]["run"] == 1
    assert set(on_disk["figures"]) == {"fa", "fb"}


def test_reproduce_on_a_dask_cluster(figures, tmp_path: Path) -> None:
    # `softwet reproduce --scheduler tcp://...`: the cases run on the cluster's workers
    distributed = pytest.importorskip("distributed")
    figures(fake_figure("fa", [sleep("fa_nh", 1.0), sleep("fa_meso", 2.0)]))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        res = invoke("reproduce", "all", "--scheduler", cluster.scheduler_address,
                     "--out", str(tmp_path))
    assert res.exit_code == 0, res.output
    on_disk = json.loads((tmp_path / "checks.json").read_text())
    assert on_disk["sweep"]["scheduler"] == cluster.scheduler_address
    assert on_disk["figures"]["fa"]["checks"]["total"] == 3.0


def test_unknown_and_missing_figures(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ParameterError, match="figure"):
        runner.load_figure("fig99")
    monkeypatch.setattr(runner, "FIGURE_NAMES", (*runner.FIGURE_NAMES, "fig_absent"))
    with pytest.raises(ParameterError, match="not written yet"):
        runner.load_figure("fig_absent")


def test_cli_help_and_user_errors(tmp_path: Path) -> None:
    res = invoke("reproduce", "--help")
    assert res.exit_code == 0 and "--quick" in res.output and "--scheduler" in res.output
    assert invoke("reproduce", "fig99").exit_code == 2
    assert invoke("reproduce").exit_code == 2
    res = invoke("reproduce", "fig1", "--workers", "0", "--out", str(tmp_path))
    assert res.exit_code == 2


def test_cli_failed_figure_exits_3(figures, tmp_path: Path) -> None:
    figures(fake_figure("fa", [sleep("fa_meso", fail=True)]), fake_figure("fb", [sleep("fb_nh")]))
    res = invoke("reproduce", "all", "--workers", "1", "--out", str(tmp_path))
    assert res.exit_code == 3, res.output
    assert "fa" in res.output and "requested failure" in res.output
    assert "total" in res.stdout and (tmp_path / "fb.png").exists()  # the rest was written
    res = invoke("reproduce", "all", "--workers", "1", "--out", str(tmp_path))
    assert res.exit_code == 2 and "resume" in res.output  # never overwritten silently


# -- end to end -----------------------------------------------------------------------------------
def _missing_figures() -> list[str]:
    return [n for n in runner.FIGURE_NAMES
            if importlib.util.find_spec(f"softwet.reproduce.{n}") is None]


def _check_fig4(c: dict[str, Any]) -> None:
    """claims.md items 1 and 4 at quick settings (fig:transition)."""
    for ratio in RATIOS:
        for lam in (1.0, 1.2):
            t = f"{ratio_tag(ratio)}_lam{lam:g}"
            assert abs(c[f"{t}_meso_rigid_error"]) < 0.1, t
            assert abs(c[f"{t}_nh_rigid_error"]) < 0.5, t
            assert abs(c[f"{t}_soft_diff"]) < 1.5, t  # meso unbounded, NH 8R wide
            # item 4 in the soft limit, both models on the NH's substrate
            assert abs(c[f"{t}_soft_matched_diff"]) < 1.0, t
            assert abs(c[f"{t}_pair_lam_in_diff"]) < 0.02 and abs(c[f"{t}_pair_lam_out_diff"]) < 0.02
            assert c[f"{t}_nh_width_decades"] > c[f"{t}_meso_width_decades"], t  # item 5
    assert c["r0.333_meso_prestretch_raises"]  # item 3
    assert c["r3_meso_prestretch_soft_small"] and c["r3_nh_prestretch_soft_small"]


def _check_fig1(c: dict[str, Any]) -> None:
    """claims.md item 13 (fig:sinking): the angles reached, the drop sinks as it softens."""
    for model in ("nh", "meso"):
        for target in (42, 32, 22):
            assert abs(c[f"{model}_theta{target}"] - target) < 1.0, (model, target)
        assert c[f"{model}_softens"] and c[f"{model}_sinks"], model
        assert c[f"{model}_ridge_grows_42_to_32"], model


def test_reproduce_all_quick(tmp_path: Path) -> None:
    missing = _missing_figures()
    if missing:
        pytest.skip(f"figure modules not written yet: {', '.join(missing)}")
    out = tmp_path / "rep"
    res = invoke("reproduce", "all", "--quick", "--workers", "2", "--out", str(out))
    assert res.exit_code == 0, res.output
    checks = json.loads((out / "checks.json").read_text())["figures"]
    assert set(checks) == set(runner.FIGURE_NAMES)
    for name in runner.FIGURE_NAMES:
        assert checks[name]["status"] == "ok", name
        assert checks[name]["quick"] and checks[name]["timing"]["seconds"] > 0, name
        for ext in ("png", "pdf", "nc"):
            assert (out / f"{name}.{ext}").stat().st_size > 0, (name, ext)
    _check_fig4(checks["fig4"]["checks"])
    _check_fig1(checks["fig1"]["checks"])
    assert "fig4" in res.stdout and "meso [s]" in res.stdout
