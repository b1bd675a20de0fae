"""The sweep tasks of the figure pipeline and smoke runs of fig5-fig8 (softwet.reproduce).

Fast: the theta_L root finder (synthetic, meso, coarse NH), its bracketing error, and fig5 / fig6
built from coarse (1-level) NH cases. Slow (-m slow): the real quick cases of fig5-fig8 with the
claims they check (claims.md items 7-9 and 12).
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from softwet.errors import ConvergenceError
from softwet.reproduce import tasks
from softwet.reproduce.base import RATIOS, THETA_COMPARE, ratio_tag, surface_kwargs


class FakeResults:
    """The runner's results object: ``load(name)`` returns the case's Dataset."""

    def __init__(self) -> None:
        self.data: dict[str, xr.Dataset] = {}

    def load(self, name: str) -> xr.Dataset:
        return self.data[name]


def run_cases(cases: list[Any], results: FakeResults, **override: Any) -> None:
    """Run cases in-process (each name once); ``override`` changes the kwargs of NH cases."""
    for case in cases:
        if case.name in results.data:
            continue
        mod, fn = case.task.split(":")
        kw = dict(case.kwargs)
        if fn == "macro_at_angle":
            kw.update(override)
        results.data[case.name] = getattr(importlib.import_module(mod), fn)(**kw)


def figure(name: str) -> Any:
    return importlib.import_module(f"softwet.reproduce.{name}").FIGURE


def check_outputs(out: Path, name: str, checks: dict[str, Any]) -> None:
    for ext in ("png", "pdf", "nc"):
        assert (out / f"{name}.{ext}").stat().st_size > 0
    assert checks and all(isinstance(v, bool | int | float) for v in checks.values())


# -- root finder ------------------------------------------------------------------------------
def test_find_angle_illinois_on_a_synthetic_transition() -> None:
    """A tanh transition in log ell_ec like fig:transition's: few evaluations, within tol."""
    def theta_of(ell: float) -> float:
        return 15.5 - 5.0 * math.tanh(math.log10(ell) / 1.5)

    hist = tasks._find_angle(theta_of, 16.0, 1e-2, 1e2, 1e-4)
    assert abs(hist[-1][1] - 16.0) < 1e-4
    assert len(hist) <= 8
    ell = np.array([e for e, _ in hist])
    assert np.all((ell >= 1e-2) & (ell <= 1e2))


def test_find_angle_refuses_an_unbracketed_target() -> None:
    with pytest.raises(ConvergenceError, match=r"not bracketed.*ell_ec > 10"):
        tasks._find_angle(lambda ell: 20.0 - math.log10(ell), 5.0, 0.1, 10.0, 0.01)
    with pytest.raises(ConvergenceError, match=r"not bracketed.*ell_ec < 0.1"):
        tasks._find_angle(lambda ell: 20.0 - math.log10(ell), 25.0, 0.1, 10.0, 0.01)


# -- the tasks ---------------------------------------------------------------------------------
def test_meso_at_angle_hits_16_deg() -> None:
    ds = tasks.meso_at_angle(THETA_COMPARE, 0.1, 3.0, **surface_kwargs(3.0, 1.2))
    assert abs(float(ds["theta_L_deg"]) - THETA_COMPARE) < 0.01
    assert ds.attrs["theta_target"] == THETA_COMPARE
    assert ds["iteration_ell_ec"].size == ds.attrs["iterations"] >= 2
    assert float(ds["iteration_theta_L_deg"][-1]) == pytest.approx(float(ds["theta_L_deg"]))
    assert ds.attrs["ell_ec"] == pytest.approx(float(ds["iteration_ell_ec"][-1]))


def test_meso_at_angle_not_bracketed() -> None:
    """theta_L > 17.5 deg for every ell_ec <= 0.2 (fig:transition): 16 deg is out of reach."""
    with pytest.raises(ConvergenceError, match="not bracketed"):
        tasks.meso_at_angle(THETA_COMPARE, 0.05, 0.2, **surface_kwargs(1.0, 1.2))


def test_macro_at_angle_hits_16_deg_on_a_coarse_mesh() -> None:
    ds = tasks.macro_at_angle(THETA_COMPARE, 0.1, 10.0, levels=4, ell_resolution=0.0,
                              **surface_kwargs(1.0, 1.0))
    assert abs(float(ds["theta_L_deg"]) - THETA_COMPARE) < 0.05
    assert ds.attrs["theta_target"] == THETA_COMPARE and ds.attrs["iterations"] >= 1
    assert ds.attrs["ell_ec"] == pytest.approx(float(ds["iteration_ell_ec"][-1]))
    assert 0.3 < ds.attrs["ell_ec"] < 3.0
    assert {"grid_x", "grid_y", "u_rel", "lam"} <= set(ds.data_vars)


# -- figures -----------------------------------------------------------------------------------
def test_comparison_cases_are_shared_between_fig5_and_fig6() -> None:
    c5, c6, c8 = (figure(n).cases(True) for n in ("fig5", "fig6", "fig8"))
    assert [(c.name, c.task, c.kwargs) for c in c5] == [(c.name, c.task, c.kwargs) for c in c6]
    names = [c.name for c in c6 + c8 + figure("fig7").cases(True)]
    assert len(names) == len(set(names)) == 15
    nh = [c for c in c6 if c.task.endswith("macro_at_angle")]
    assert all(c.kwargs["levels"] == 5 and c.kwargs["ell_resolution"] == 0 for c in nh)
    assert all(c.kwargs["levels"] == 13 for c in figure("fig6").cases(False)
               if c.task.endswith("macro_at_angle"))


@pytest.fixture(scope="module")
def coarse_lam12() -> FakeResults:
    """fig6's cases with 1-level NH meshes: the structure of the real ones, 4x cheaper."""
    res = FakeResults()
    run_cases(figure("fig6").cases(True), res, levels=1)
    return res


def test_fig5_and_fig6_make_from_coarse_cases(coarse_lam12: FakeResults, tmp_path: Path) -> None:
    c6 = figure("fig6").make(coarse_lam12, tmp_path, True)
    check_outputs(tmp_path, "fig6", c6)
    c5 = figure("fig5").make(coarse_lam12, tmp_path, True)
    check_outputs(tmp_path, "fig5", c5)
    for tag in (ratio_tag(r) for r in RATIOS):
        assert c6[f"meso_theta_reached_{tag}"] and c5[f"meso_theta_reached_{tag}"]
        assert c5[f"nh_u_rel_cl_over_r_{tag}"] == c6[f"nh_u_rel_cl_over_r_{tag}"]
    # claims.md item 7 holds even on the coarse NH mesh
    for model in ("nh", "meso"):
        assert c6[f"{model}_u_inward_r0.333"] and c6[f"{model}_u_outward_r3"]
    ds = xr.open_dataset(tmp_path / "fig6.nc")
    assert "nh_xi_r0p333" in ds and "meso_lam_r3" in ds
    ds.close()


# -- slow: the real quick cases ----------------------------------------------------------------
@pytest.fixture(scope="module")
def quick_results() -> FakeResults:
    res = FakeResults()
    for name in ("fig6", "fig8", "fig7"):
        run_cases(figure(name).cases(True), res)
    return res


@pytest.mark.slow
def test_fig5_fig6_fig8_quick(quick_results: FakeResults, tmp_path: Path) -> None:
    """claims.md items 7-9 on the quick cases, and fig8's effect much weaker than fig6's."""
    checks = {}
    for name in ("fig5", "fig6", "fig8"):
        checks[name] = figure(name).make(quick_results, tmp_path, True)
        check_outputs(tmp_path, name, checks[name])
    c6, c8 = checks["fig6"], checks["fig8"]
    for model in ("nh", "meso"):
        for key in ("u_inward_r0.333", "u_outward_r3", "u_small_r1",
                    "larger_lam_on_smaller_gamma1_r0.333", "larger_lam_on_smaller_gamma1_r3"):
            assert c6[f"{model}_{key}"], f"{model}_{key}"
        assert c8[f"{model}_u_same_sign_all_ratios"]
        for tag in (ratio_tag(r) for r in RATIOS):
            assert c6[f"{model}_theta_reached_{tag}"] and c8[f"{model}_theta_reached_{tag}"]
        for tag in ("r0.333", "r3"):  # item 9: much smaller u and lam variations at lam_inf = 1
            assert c8[f"{model}_max_u_rel_over_r_{tag}"] < 0.4 * c6[f"{model}_max_u_rel_over_r_{tag}"]
            assert c8[f"{model}_lam_jump_{tag}"] < 0.2 * c6[f"{model}_lam_jump_{tag}"]
            # max |lam - lam_inf| also holds the ridge's geometric stretch, as large at lam_inf = 1
            assert c8[f"{model}_max_dlam_{tag}"] < 0.5 * c6[f"{model}_max_dlam_{tag}"]
    assert c6["nh_lam_continuous_r1"] and c6["nh_lam_jumps_r0.333"] and c6["nh_lam_jumps_r3"]
    assert all(c6[f"nh_mu_continuous_{ratio_tag(r)}"] for r in RATIOS)


@pytest.mark.slow
def test_fig7_quick(quick_results: FakeResults, tmp_path: Path) -> None:
    """claims.md items 11 and 12: D_u ordering and the conserved liquid volume."""
    c7 = figure("fig7").make(quick_results, tmp_path, True)
    check_outputs(tmp_path, "fig7", c7)
    assert c7["D_u_largest_for_gamma_SV1_gt_gamma_SL1"] and c7["D_u_smallest_for_symmetric"]
    assert all(c7[f"volume_rel_change_{ratio_tag(r)}"] < 1e-10 for r in RATIOS)
    assert "theta_L_end_at_equilibrium" not in c7
