"""``softwet study transition-3d`` (issue 13) and ``substrates`` (issue 14): the cases (fast),
then the quick studies end to end (slow: python -m pytest -m slow)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from click.testing import CliRunner

from softwet.cli import main
from softwet.reproduce import fig4, runner, substrates, transition3d
from softwet.reproduce.base import RATIOS


def test_the_plane_cases_are_fig4s_and_the_round_ones_differ_only_by_geometry():
    for quick in (False, True):
        mine = {c.name: c for c in transition3d.cases(quick)}
        plane = {c.name: c for c in fig4.cases(quick)}
        assert len(mine) == 2 * 2 * len(RATIOS) * len(fig4.LAMS)
        for name, case in mine.items():
            if "_axi_" in name:
                twin = plane[name.replace("transition3d_", "fig4_").replace("_axi", "")]
                extra = {"geometry": "axisymmetric"} | (
                    {"until_lost": True} if "_nh" in name else {})
                assert case.kwargs == twin.kwargs | extra and case.task == twin.task
            else:
                assert case == plane[name]       # shared with reproduce: computed once


def test_young_angle_of_the_study_uses_the_area_prestretch():
    assert transition3d.young(1.0, 1.0, "axisymmetric") == pytest.approx(21.06)
    plane, axi = transition3d.young(3.0, 1.2, "plane"), transition3d.young(3.0, 1.2, "axisymmetric")
    assert axi < plane                          # J = 1.44 > 1.2 raises gamma_SV - gamma_SL more
    # eq:Young with eq:rheology at J = 1.44: cos theta = cos theta_Y^0 + (gamma_SV1 - gamma_SL1) g(J)
    J = 1.44
    cos_theta = math.cos(math.radians(21.06)) + (1.0 - 1 / 3) * (J - 1 - math.log(J))
    assert axi == pytest.approx(math.degrees(math.acos(cos_theta)), abs=1e-9)


def test_study_cli_help_and_unknown_study():
    res = CliRunner().invoke(main, ["study", "--help"])
    assert res.exit_code == 0 and "transition-3d" in res.output and "--resume" in res.output
    assert CliRunner().invoke(main, ["study", "transition-2d"]).exit_code == 2
    assert "transition-3d" in runner.STUDIES


@pytest.mark.slow
def test_study_transition_3d_quick(tmp_path: Path):
    out = tmp_path / "study"
    res = CliRunner().invoke(main, ["study", "transition-3d", "--quick", "--out", str(out)])
    assert res.exit_code == 0, res.output
    entry = json.loads((out / "checks.json").read_text())["figures"]["transition-3d"]
    c = entry["checks"]
    assert entry["status"] == "ok" and c["all_rigid_ok"]
    for ext in ("png", "pdf", "nc"):
        assert (out / f"transition-3d.{ext}").stat().st_size > 0
    # a round drop is wetted more: Young's angle at J = lam_inf^2, and (lam_inf = 1, where both
    # start at theta_Y^0) the doubled Laplace pressure lowers theta_L in the soft limit
    for ratio in RATIOS:
        tag = fig4.tag(ratio, 1.0)
        assert c[f"{tag}_nh_axi_minus_plane_at_soft"] < 0


def test_the_soft_limit_pair_refuses_a_round_drop():
    from softwet.compare import soft_limit_pair
    from softwet.errors import ParameterError

    with pytest.raises(ParameterError, match="geometry"):
        soft_limit_pair(geometry="axisymmetric")


def test_substrate_cases_change_one_parameter_of_fig4s_chain():
    for quick in (False, True):
        ref = {c.name: c for c in fig4.cases(quick)}[
            fig4.case_name(substrates.RATIO, substrates.LAM, "nh", quick)]
        mine = {c.name: c for c in substrates.cases(quick)}
        assert mine[ref.name] == ref                   # the reference is fig4's: computed once
        n_variants = sum(len(v) - 1 for v in substrates.VARIANTS.values())
        assert len(mine) == 1 + n_variants
        for param, values in substrates.VARIANTS.items():
            for value in values[1:]:
                case = mine[substrates.case_name(param, value, quick)]
                assert case.task == ref.task
                assert case.kwargs == ref.kwargs | {param: value, "until_lost": True}
    # every variant is a valid neo-Hookean parameter set (the sweep would fail late otherwise)
    from softwet.macro import MacroParams

    for c in substrates.cases(False):
        kw = {k: v for k, v in c.kwargs.items()
              if k not in ("ell_ec_values", "levels", "ell_resolution", "until_lost")}
        MacroParams().with_(**kw)


@pytest.mark.slow
def test_study_substrates_quick(tmp_path: Path):
    out = tmp_path / "study"
    res = CliRunner().invoke(main, ["study", "substrates", "--quick", "--out", str(out)])
    assert res.exit_code == 0, res.output
    entry = json.loads((out / "checks.json").read_text())["figures"]["substrates"]
    c = entry["checks"]
    assert entry["status"] == "ok" and c["all_rigid_ok"]
    assert (out / "substrates.nc").stat().st_size > 0
    # the quick chains start at ell_ec = 1e-2: rigid for every drop but the heaviest
    assert "bond1_rigid_ok" in c and "bond10_rigid_ok" not in c
    # the soft limit is Neumann's: the substrate's compressibility hardly moves it (0.03 deg
    # measured), while a 0.1 R layer is still far from it at ell_ec / r ~ 70
    assert abs(c["poisson0_theta_soft"] - c["poisson0.5_theta_soft"]) < 0.2
    assert c["depth0.1_theta_soft"] - c["poisson0.5_theta_soft"] > 3
