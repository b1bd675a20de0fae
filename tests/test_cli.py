"""The command-line interface (click.testing.CliRunner)."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner, Result

from softwet.cli import main
from softwet.errors import ConvergenceError
from softwet.io.netcdf import read_netcdf

REQUIRED = {"theta_L_deg", "r", "ell_ec_over_r", "ridge_height", "xi_integral", "volume",
            "energy", "pressure", "converged", "params"}


def invoke(*args: str) -> Result:
    return CliRunner().invoke(main, list(args))


@pytest.mark.parametrize("cmd", [[], ["meso"], ["meso", "equilibrium"], ["meso", "branch"],
                                 ["meso", "evolve"], ["plot"], ["plot", "kymograph"],
                                 ["plot", "dissipation"], ["plot", "coarsening"], ["run"]])
def test_help(cmd: list[str]) -> None:
    res = invoke(*cmd, "--help")
    assert res.exit_code == 0, res.output
    assert "Usage:" in res.stdout


def test_version() -> None:
    res = invoke("--version")
    assert res.exit_code == 0 and "softwet, version" in res.stdout


@pytest.fixture(scope="module")
def eq_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("eq")
    res = invoke("meso", "equilibrium", "--json", "--ell-ec", "0.01", "--out", str(d / "eq.nc"),
                 "--plot", str(d / "fig" / "eq.png"))
    return res, d


def test_equilibrium_json(eq_run) -> None:
    res, _ = eq_run
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert REQUIRED <= set(out)
    assert out["converged"] is True
    assert out["params"]["ell_ec"] == 0.01
    assert 19 < out["theta_L_deg"] < 21.06


def test_equilibrium_files(eq_run) -> None:
    res, d = eq_run
    assert res.exit_code == 0, res.output
    ds = read_netcdf(d / "eq.nc")
    assert ds.attrs["kind"] == "meso_equilibrium" and ds.attrs["ell_ec"] == 0.01
    assert (d / "fig" / "eq.png").stat().st_size > 1000


def test_config_defaults_and_override(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("ell-ec = 0.5\n[surface]\ntheta-y0 = 30\n[mesh]\ndx_cl = 0.3\n")
    res = invoke("meso", "equilibrium", str(cfg), "--ell-ec", "0.01", "--json",
                 "--out", str(tmp_path / "c.nc"))
    assert res.exit_code == 0, res.output
    params = json.loads(res.stdout)["params"]
    assert params["ell_ec"] == 0.01  # the option wins over the file
    assert params["theta_Y0"] == pytest.approx(30.0)  # the file gives the default
    assert read_netcdf(tmp_path / "c.nc").attrs["mesh_dx_cl"] == 0.3


@pytest.mark.parametrize("args, name", [
    (["--lam-inf", "0.3"], "lam_inf"),
    (["--h-a", "-1"], "h_a"),
    (["--theta-y0", "200"], "theta_Y0"),
    (["--gamma-sl0", "0"], "gamma_SL0"),
    (["--gamma-sv1", "30", "--lam-inf", "2"], "gamma_SV1"),  # complete wetting at lam_inf
    (["--mesh-growth", "2"], "growth"),
    (["--tol", "1"], "tol"),
    (["--ell-ec", "abc"], "--ell-ec"),
])
def test_bad_input(args: list[str], name: str) -> None:
    res = invoke("meso", "equilibrium", *args)
    assert res.exit_code == 2, res.output
    assert isinstance(res.exception, SystemExit)
    assert "Error:" in res.stderr and name in res.stderr
    assert "Traceback" not in res.output


def test_bad_config(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("ell-ec = 0.5\nstiffness = 3\n")
    res = invoke("meso", "equilibrium", str(cfg))
    assert res.exit_code == 2 and "stiffness" in res.stderr and "ell_ec" in res.stderr
    res = invoke("meso", "equilibrium", str(tmp_path / "missing.toml"))
    assert res.exit_code == 2 and "does not exist" in res.stderr


def test_no_convergence_exit_code(monkeypatch) -> None:
    def fail(**kw) -> None:
        raise ConvergenceError("Newton: no convergence", [1.0, 0.5])

    monkeypatch.setattr("softwet.meso.equilibria.equilibrium", fail)
    res = invoke("meso", "equilibrium")
    assert res.exit_code == 3
    assert res.stderr.startswith("Error: Newton: no convergence")
    assert "Traceback" not in res.output


def test_run(tmp_path) -> None:
    res = invoke("run", "--out-dir", str(tmp_path / "out"))
    assert res.exit_code == 0, res.output
    assert "liquid angle theta_L" in res.stdout
    assert {p.name for p in (tmp_path / "out").iterdir()} == {"softwet-result.nc",
                                                              "softwet-result.png"}


EVOLVE = ["meso", "evolve", "--h-a", "5e-3", "--mesh-dx-cl", "1", "--mesh-growth", "0.2"]


@pytest.fixture(scope="module")
def evolve_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("evolve")
    res = invoke(*EVOLVE, "--t-end", "1", "--snapshots", "6", "--out", str(d / "run.nc"))
    return res, d


def test_evolve_and_plots(evolve_run) -> None:
    res, d = evolve_run
    assert res.exit_code == 0, res.output
    assert "liquid angle theta_L" in res.stdout and "wrote" in res.stderr
    ds = read_netcdf(d / "run.nc")
    assert ds.sizes["time"] == 7 and ds.attrs["kind"] == "meso_evolve"
    res = invoke("plot", "kymograph", str(d / "run.nc"))
    assert res.exit_code == 0, res.output
    assert (d / "run-kymograph.png").stat().st_size > 1000
    res = invoke("plot", "coarsening", str(d / "run.nc"))
    assert res.exit_code == 0, res.output
    assert (d / "run-coarsening.png").stat().st_size > 1000
    res = invoke("plot", "dissipation", str(d / "run.nc"), str(d / "run.nc"), "--labels", "a,b",
                 "--which", "D_u,D_h,D_xi", "--out", str(d / "fig" / "diss.png"))
    assert res.exit_code == 0, res.output
    assert (d / "fig" / "diss.png").stat().st_size > 1000


def test_evolve_times_and_config(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("eta = 2.0\ntimes = [0.001, 0.01]\ninitial = \"substrate\"\n")
    res = invoke(*EVOLVE, str(cfg), "--out", str(tmp_path / "t.nc"))
    assert res.exit_code == 0, res.output
    ds = read_netcdf(tmp_path / "t.nc")
    assert list(ds["time"].values) == [0.0, 0.001, 0.01]
    assert ds.attrs["eta"] == 2.0 and ds.attrs["initial"] == "substrate"


@pytest.mark.parametrize("args, text", [
    (["--out", "x.nc"], "t_end"),
    (["--t-end", "1", "--out", "x.nc", "--snapshots", "3", "--times", "0.5"], "--times"),
    (["--t-end", "1", "--out", "x.nc", "--initial", "film", "--film-height", "1"], "film_height"),
    (["--t-end", "1", "--out", "x.nc", "--times", "a,b"], "--times"),
    (["--t-end", "1"], "--out"),
])
def test_evolve_bad_input(args: list[str], text: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    res = invoke(*EVOLVE, *args)
    assert res.exit_code == 2, res.output
    assert "Error:" in res.stderr and text in res.stderr
    assert "Traceback" not in res.output


def test_evolve_integration_error_exit_code(monkeypatch, tmp_path) -> None:
    from softwet.meso.evolution import EvolveError

    def fail(**kw) -> None:
        raise EvolveError("time integration failed: step size 1e-15 below dt_min")

    monkeypatch.setattr("softwet.meso.evolution.evolve", fail)
    res = invoke(*EVOLVE, "--t-end", "1", "--out", str(tmp_path / "x.nc"))
    assert res.exit_code == 3
    assert "Error: time integration failed" in res.stderr and "Traceback" not in res.output
