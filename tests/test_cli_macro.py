"""`softwet macro equilibrium|chain` (click.testing.CliRunner) and the macro figures.

Small meshes only (--levels <= 2, a few seconds per solve): these check the plumbing, the
outputs and the error handling, not the converged angles (tests/macro does that).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner, Result

from softwet.cli import main
from softwet.io.netcdf import read_netcdf

REQUIRED = {"theta_L_deg", "r", "ell_ec_over_r", "ridge_height", "lam_SL", "lam_SV", "mu_SL",
            "mu_SV", "neumann_residual", "substrate_area_change", "levels", "elements", "dofs",
            "converged", "seconds", "params"}


def invoke(*args: str) -> Result:
    return CliRunner().invoke(main, list(args))


@pytest.mark.parametrize("cmd", [["macro"], ["macro", "equilibrium"], ["macro", "chain"]])
def test_help(cmd: list[str]) -> None:
    res = invoke(*cmd, "--help")
    assert res.exit_code == 0, res.output
    assert "Usage:" in res.stdout


def test_defaults_are_the_library_defaults(monkeypatch) -> None:
    """Options left out give MacroParams(), RefineOptions() and NewtonOptions() exactly."""
    import softwet.macro as macro
    from softwet.errors import ConvergenceError

    seen: dict[str, object] = {}

    def fake(**kw: object) -> None:
        seen.update(kw)
        raise ConvergenceError("stop here")

    monkeypatch.setattr(macro, "equilibrium", fake)
    res = invoke("macro", "equilibrium")
    assert res.exit_code == 3 and "stop here" in res.stderr
    assert seen["params"] == macro.MacroParams()
    assert seen["refine_opts"] == macro.RefineOptions()
    assert seen["newton_opts"] == macro.NEWTON
    res = invoke("macro", "equilibrium", "--help")
    assert f"[default: {macro.RefineOptions().levels}]" in res.stdout


@pytest.fixture(scope="module")
def eq_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("macro_eq")
    res = invoke("macro", "equilibrium", "--levels", "2", "--ell-resolution", "0", "--json",
                 "--out", str(d / "eq.nc"), "--vtk", str(d / "vtk" / "eq.vtu"),
                 "--plot", str(d / "fig" / "eq.png"))
    return res, d


def test_equilibrium_json(eq_run) -> None:
    res, _ = eq_run
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert REQUIRED <= set(out)
    assert out["converged"] is True and out["levels"] == 2
    assert 10 < out["theta_L_deg"] < 25
    assert abs(out["substrate_area_change"]) < 1e-8
    assert out["params"]["ell_ec"] == 0.1
    assert len(out["level_stats"]) == 3


def test_equilibrium_files(eq_run) -> None:
    from softwet.plots import plot_macro_equilibrium

    res, d = eq_run
    assert res.exit_code == 0, res.output
    ds = read_netcdf(d / "eq.nc")
    assert {"xi", "lam", "u_rel", "grid_x", "grid_y"} <= set(ds.data_vars)
    assert math.isclose(float(ds["theta_L_deg"]), json.loads(res.stdout)["theta_L_deg"])
    vtu = (d / "vtk" / "eq.vtu").read_bytes()  # XML with appended binary data
    assert vtu.startswith(b"<?xml") and b"UnstructuredGrid" in vtu
    assert (d / "fig" / "eq.png").stat().st_size > 1000
    plot_macro_equilibrium(ds, d / "again.png")  # redrawn from the file
    assert (d / "again.png").stat().st_size > 1000


def test_prescribed_angle_from_config(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("levels = 2\nell-resolution = 0\nprescribed-angle = 45\n[solver]\nmax-iter = 30\n")
    res = invoke("macro", "equilibrium", str(cfg), "--prescribed-angle", "30", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["theta_L_deg"] == pytest.approx(30.0, abs=1e-9)  # the option wins over the file
    assert out["levels"] == 2 and out["params"]["prescribed_angle"] == 30.0


def test_table_full_domain(tmp_path) -> None:
    res = invoke("macro", "equilibrium", "--levels", "0", "--ell-resolution", "0", "--full-domain",
                 "--plot", str(tmp_path / "full.png"))
    assert res.exit_code == 0, res.output
    assert "liquid angle theta_L" in res.stdout and "Neumann residual" in res.stdout
    assert "level" in res.stdout and "h_min" in res.stdout
    assert (tmp_path / "full.png").stat().st_size > 1000


@pytest.mark.parametrize("args, names", [
    (["--ell-ec", "-1"], ["ell_ec"]),
    (["--width", "1.5"], ["width", "contact lines"]),
    (["--levels", "1", "--min-element", "1e-5"], ["levels"]),
    (["--gamma-sl1", "0", "--gamma-sv1", "0"], ["prescribed_angle"]),
    (["--theta-y0", "200"], ["theta_Y0"]),
    (["--fraction", "2"], ["fraction"]),
])
def test_bad_input(args: list[str], names: list[str]) -> None:
    res = invoke("macro", "equilibrium", "--levels", "0", *args)
    assert res.exit_code == 2, res.output
    assert "Error:" in res.stderr and all(n in res.stderr for n in names), res.stderr
    assert "Traceback" not in res.output


def test_bad_config(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("stiffness = 3\n")
    res = invoke("macro", "equilibrium", str(cfg))
    assert res.exit_code == 2 and "stiffness" in res.stderr and "levels" in res.stderr


def test_no_convergence() -> None:
    res = invoke("macro", "equilibrium", "--levels", "0", "--ell-resolution", "0", "--max-iter", "1")
    assert res.exit_code == 3, res.output
    assert "Error: no equilibrium" in res.stderr and "did not converge" in res.stderr
    assert "Traceback" not in res.output


def test_chain(tmp_path) -> None:
    from softwet.plots import plot_macro_chain

    res = invoke("macro", "chain", "--ell-ec-start", "0.01", "--ell-ec-stop", "0.1", "--points",
                 "2", "--levels", "2", "--ell-resolution", "0", "--out", str(tmp_path / "c.nc"),
                 "--plot", str(tmp_path / "c.png"), "--until-lost")
    assert res.exit_code == 0, res.output
    assert "theta_L" in res.stdout and "no equilibrium" not in res.stdout  # nothing lost
    ds = read_netcdf(tmp_path / "c.nc")
    ell = ds["ell_ec"].values       # --until-lost may insert points where Newton needs them
    assert ell[0] == pytest.approx(0.01) and ell[-1] == pytest.approx(0.1)
    assert np.all(np.diff(ell) > 0)
    theta = ds["theta_L_deg"].values
    assert np.all(np.diff(theta) < 0)  # softer substrate, lower angle
    assert (tmp_path / "c.png").stat().st_size > 1000
    plot_macro_chain(ds, tmp_path / "again.png")  # Young's angle from the file
    assert (tmp_path / "again.png").stat().st_size > 1000


@pytest.mark.parametrize("args, text", [
    (["--points", "1"], "--points"),
    (["--ell-ec-start", "0.1", "--ell-ec-stop", "0.1"], "differ"),
    (["--ell-ec-start", "0"], "--ell-ec-start"),
])
def test_chain_bad_input(args: list[str], text: str) -> None:
    res = invoke("macro", "chain", "--levels", "0", *args)
    assert res.exit_code == 2, res.output
    assert "Error:" in res.stderr and text in res.stderr


def test_both_models_print_the_shared_vocabulary(eq_run) -> None:
    """`--json` of both models holds every shared quantity, with the same meaning where the
    physics fixes it (theta_Y(lam_inf) from the same surface energies)."""
    from softwet.vocabulary import SHARED_NAMES

    res, _ = eq_run
    nh = json.loads(res.stdout)
    meso = json.loads(invoke("meso", "equilibrium", "--json", "--ell-ec", "0.01").stdout)
    assert set(SHARED_NAMES) <= set(nh) & set(meso)
    assert nh["theta_Y_inf_deg"] == pytest.approx(meso["theta_Y_inf_deg"], rel=1e-14)
    for out in (nh, meso):
        assert out["converged"] is True and out["energy"] > 0 and out["volume"] > 0


def test_axisymmetric_equilibrium(tmp_path) -> None:
    res = invoke("macro", "equilibrium", "--geometry", "axisymmetric", "--levels", "1",
                 "--ell-resolution", "0", "--ell-ec", "0.3", "--json", "--out",
                 str(tmp_path / "axi.nc"), "--plot", str(tmp_path / "axi.png"))
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["params"]["geometry"] == "axisymmetric" and out["converged"] is True
    assert out["pressure"] == pytest.approx(2 * math.sin(math.radians(out["theta_L_deg"]))
                                            / out["r"])   # two curvatures
    assert abs(out["substrate_area_change"]) < 1e-8
    ds = read_netcdf(tmp_path / "axi.nc")
    assert ds.attrs["geometry"] == "axisymmetric" and float(ds["X"].max()) == pytest.approx(8.0)
    assert (tmp_path / "axi.png").stat().st_size > 1000
    res = invoke("macro", "equilibrium", "--geometry", "axisymmetric", "--full-domain")
    assert res.exit_code == 2 and "full_domain" in res.stderr
