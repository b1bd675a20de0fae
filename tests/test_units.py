"""Physical units (softwet.units, issue 15 item 1): the conversion to the dimensionless groups
against the formulas computed by hand in floats, the same case dimensionless and in units (meso
and macro equilibria, identical to round-off), SI outputs against pint's own conversions, and
every unit error (named by its input, on the command line by its option)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import softwet
from softwet.cli import main
from softwet.errors import ParameterError
from softwet.units import convert, to_dimensionless

Q_ = softwet.Q_
#: a glycerol drop (gamma_LV = 63 mN/m) of R = 50 um on a 3 kPa gel (docs/units.md)
GLYCEROL = {"gamma_LV": "63 mN/m", "radius": "50 um"}
GAMMA, R, G = 63e-3, 50e-6, 3e3  # SI, the oracle's floats
GLYCEROL_ARGS = ("--gamma-lv", "63 mN/m", "--radius", "50 um")


# -- the groups, against the formulas in plain floats ------------------------------------------
def test_modulus_gives_ell_ec_gamma_over_G_R() -> None:
    params, text = to_dimensionless("macro", **GLYCEROL, shear_modulus="3 kPa")
    assert params["gamma_LV"] == 1.0
    assert params["ell_ec"] == pytest.approx(GAMMA / (G * R), rel=1e-15)  # = 0.42
    assert "ell_ec = gamma_LV / (G R)" in text and "0.42" in text


def test_winkler_stiffness_gives_ell_ec_sqrt_gamma_over_kappa_over_R() -> None:
    kappa = 1e9  # 1 kPa/um in N/m^3
    params = convert("meso", **GLYCEROL, winkler_stiffness="1 kPa/um").params
    assert params["ell_ec"] == pytest.approx(math.sqrt(GAMMA / kappa) / R, rel=1e-15)


def test_thin_meso_layer_takes_the_modulus() -> None:
    params = convert("meso", **GLYCEROL, shear_modulus="3 kPa", layer_depth="5 um").params
    assert params["ell_ec"] == pytest.approx(GAMMA / (G * R), rel=1e-15)
    assert params["layer_depth"] == pytest.approx(0.1, rel=1e-15)


def test_tensions_become_ratios_to_gamma_LV() -> None:
    params = convert("meso", **GLYCEROL, gamma_SL0="21 mN/m", gamma_SV1=Q_(0.063, "N/m"),
                     gamma_SL1="0.0315 J/m^2", gamma_SV0="42 mN/m").params
    assert params["gamma_SL0"] == pytest.approx(1 / 3, rel=1e-15)
    assert params["gamma_SV1"] == pytest.approx(1.0, rel=1e-15)
    assert params["gamma_SL1"] == pytest.approx(0.5, rel=1e-15)
    assert params["gamma_SV0"] == pytest.approx(2 / 3, rel=1e-15)
    assert params["theta_Y0"] is None  # gamma_SV^0 replaces Young's angle (eq:Youngzero)


def test_density_and_gravity_give_the_bond_number() -> None:
    params = convert("macro", **GLYCEROL, density="1260 kg/m^3").params
    assert params["bond"] == pytest.approx(1260 * 9.80665 * R**2 / GAMMA, rel=1e-14)
    moon = convert("macro", **GLYCEROL, density="1.26 g/cm^3", gravity="1.62 m/s^2").params
    assert moon["bond"] == pytest.approx(1260 * 1.62 * R**2 / GAMMA, rel=1e-14)


def test_lengths_volumes_and_angles() -> None:
    macro = convert("macro", **GLYCEROL, width="0.4 mm", depth="400 um", ell_ec="21 um",
                    theta_Y0="0.5 rad", prescribed_angle="30 deg").params
    assert macro["width"] == pytest.approx(8.0, rel=1e-15)
    assert macro["depth"] == pytest.approx(8.0, rel=1e-15)
    assert macro["ell_ec"] == pytest.approx(0.42, rel=1e-15)
    assert macro["theta_Y0"] == pytest.approx(math.degrees(0.5), rel=1e-15)
    assert macro["prescribed_angle"] == pytest.approx(30.0, rel=1e-15)
    plane = convert("meso", **GLYCEROL, volume="2500 um^2", h_a="25 nm").params
    assert plane["volume"] == pytest.approx(1.0, rel=1e-15)
    assert plane["h_a"] == pytest.approx(5e-4, rel=1e-15)
    axis = convert("meso", "axisymmetric", **GLYCEROL, volume="0.125 nL").params
    assert axis["volume"] == pytest.approx(1.25e-13 / R**3, rel=1e-14)


def test_plain_numbers_pass_unchanged() -> None:
    conv = convert("meso", ell_ec=0.3, lam_inf=1.2, gamma_SV1=1.0, geometry="plane")
    assert conv.params == {"ell_ec": 0.3, "lam_inf": 1.2, "gamma_SV1": 1.0, "geometry": "plane"}
    assert not conv.physical and conv.scales() == {}


# -- the same case dimensionless and in units ----------------------------------------------------
@pytest.fixture(scope="module")
def meso_pair() -> tuple:
    """A meso plane equilibrium dimensionless and in units (h_a = 5e-3 R keeps it fast)."""
    conv = convert("meso", **GLYCEROL, winkler_stiffness="0.25 kPa/um", h_a="250 nm",
                   gamma_SL0="21 mN/m", lam_inf=1.2)
    plain = softwet.meso.equilibrium(ell_ec=math.sqrt(GAMMA / 0.25e9) / R, h_a=5e-3,
                                     gamma_SL0=1 / 3, lam_inf=1.2)
    return conv, plain, softwet.meso.equilibrium(**conv.params)


def test_meso_equilibrium_in_units_is_the_dimensionless_one(meso_pair: tuple) -> None:
    conv, plain, units = meso_pair
    for k in ("theta_L_deg", "r", "ridge_height", "energy", "pressure", "lam_SL", "lam_SV"):
        assert units.scalars[k] == pytest.approx(plain.scalars[k], rel=1e-10, abs=1e-14), k
    assert np.allclose(units.xi, plain.xi, rtol=0, atol=1e-12)


def test_si_outputs_are_pint_conversions(meso_pair: tuple) -> None:
    conv, plain, units = meso_pair
    ds = softwet.io.with_si(units.to_xarray(), conv.scales(), conv.attrs())
    R_q, g_q = Q_(GLYCEROL["radius"]), Q_(GLYCEROL["gamma_LV"])
    expect = {"ridge_height": R_q, "r": R_q, "ell_ec": R_q, "energy": g_q * R_q,
              "pressure": g_q / R_q, "volume": R_q**2, "mu_SL": g_q, "Upsilon_SV": g_q}
    for name, scale in expect.items():
        var = ds[f"{name}_si"]
        want = (float(ds[name]) * scale).to(var.attrs["units"]).magnitude
        assert float(var) == pytest.approx(want, rel=1e-14), name
        # the CF units attribute has the dimension of the physical quantity
        assert Q_(1, var.attrs["units"]).dimensionality == scale.dimensionality, name
    assert np.allclose(ds["xi_si"].values, ds["xi"].values * R, rtol=1e-14, atol=0)
    assert ds["theta_L_deg"].attrs["units"] == "degree" and "theta_L_deg_si" not in ds
    assert ds.attrs["si_radius_m"] == pytest.approx(R, rel=1e-15)


def test_axisymmetric_scales_energy_by_gamma_R2_and_volume_by_R3() -> None:
    scales = convert("meso", "axisymmetric", **GLYCEROL, winkler_stiffness="1 kPa/um").scales()
    assert scales["energy"] == (pytest.approx(GAMMA * R**2, rel=1e-15), "J")
    assert scales["volume"] == (pytest.approx(R**3, rel=1e-15), "m^3")
    plane = convert("macro", **GLYCEROL).scales()
    assert plane["energy"] == (pytest.approx(GAMMA * R, rel=1e-15), "J/m")
    assert plane["pressure"] == (pytest.approx(GAMMA / R, rel=1e-15), "Pa")


def test_macro_equilibrium_in_units_is_the_dimensionless_one() -> None:
    from softwet.macro import RefineOptions

    ro = RefineOptions(levels=0, ell_resolution=0)  # the start mesh: fast, same in both
    conv = convert("macro", **GLYCEROL, shear_modulus="3 kPa", lam_inf=1.2, width="0.4 mm")
    plain = softwet.macro.equilibrium(ell_ec=0.42, lam_inf=1.2, width=8.0, refine_opts=ro)
    units = softwet.macro.equilibrium(refine_opts=ro, **conv.params)
    for k in ("theta_L_deg", "r", "ridge_height", "energy", "lam_SL", "lam_SV"):
        assert units.scalars[k] == pytest.approx(plain.scalars[k], rel=1e-9, abs=1e-13), k


# -- errors, named by the input -----------------------------------------------------------------
ERRORS = [
    ("macro", {"shear_modulus": "3 kPa", "gamma_LV": "63 mN/m"}, "shear_modulus", "radius"),
    ("macro", {"shear_modulus": "3 kPa", "radius": "50 um"}, "shear_modulus", "gamma_LV"),
    ("macro", {"shear_modulus": "3 kPa", "radius": "50 um", "gamma_LV": 1.0}, "shear_modulus",
     "plain number"),
    ("macro", {**GLYCEROL, "shear_modulus": "3 kPa", "ell_ec": 0.3}, "shear_modulus", "ell_ec"),
    ("macro", {**GLYCEROL, "shear_modulus": "3 um"}, "shear_modulus", "pressure"),
    ("macro", {"gamma_LV": "50 um"}, "gamma_LV", "tension"),
    ("macro", {"radius": "3 kPa"}, "radius", "length"),
    ("macro", {"radius": 50}, "radius", "units"),
    ("macro", {"gamma_LV": "63 mN/m", "width": "1 mm"}, "width", "radius"),
    ("macro", {"radius": "50 um", "gamma_SL1": "20 mN/m"}, "gamma_SL1", "gamma_LV"),
    ("macro", {**GLYCEROL, "density": "1 g/cm^3", "bond": 0.1}, "density", "bond"),
    ("macro", {**GLYCEROL, "gravity": "9.81 m/s^2"}, "gravity", "density"),
    ("macro", {**GLYCEROL, "density": "1 kg/m^2"}, "density", "density"),
    ("macro", {**GLYCEROL, "gamma_SV0": "40 mN/m", "theta_Y0": 30.0}, "gamma_SV0", "theta_Y0"),
    ("macro", {**GLYCEROL, "winkler_stiffness": "1 kPa/um"}, "winkler_stiffness", "shear_mod"),
    ("macro", {"gamma_LV": "63 mN/mm^"}, "gamma_LV", "pint"),
    ("macro", {"gamma_LV": "63 mN/parsec_x"}, "gamma_LV", "pint"),
    ("meso", {**GLYCEROL, "shear_modulus": "3 kPa"}, "shear_modulus", "layer_depth"),
    ("meso", {**GLYCEROL, "winkler_stiffness": "3 kPa"}, "winkler_stiffness", "modulus"),
    ("meso", {**GLYCEROL, "winkler_stiffness": "1 kPa/um", "layer_depth": 0.1},
     "winkler_stiffness", "layer_depth"),
    ("meso", {**GLYCEROL, "winkler_stiffness": "1 kPa/um", "shear_modulus": "3 kPa",
              "layer_depth": 0.1}, "winkler_stiffness", "shear_modulus"),
    ("meso", {**GLYCEROL, "volume": "1 um^3"}, "volume", "area"),
    ("meso", {**GLYCEROL, "width": "1 mm"}, "width", "neo-Hookean"),
]


@pytest.mark.parametrize(("model", "inputs", "name", "says"), ERRORS,
                         ids=[f"{m}-{n}-{s}" for m, _, n, s in ERRORS])
def test_unit_errors_name_the_input(model: str, inputs: dict, name: str, says: str) -> None:
    with pytest.raises(ParameterError) as err:
        convert(model, **inputs)
    assert err.value.name == name
    assert says in str(err.value)


def _cli(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, list(args))
    return res.exit_code, res.output


CLI_ERRORS = [
    (("meso", "equilibrium", "--gamma-lv", "63 mN/m", "--shear-modulus", "3 kPa", "--radius",
      "50 um"), "--shear-modulus"),
    (("meso", "equilibrium", "--gamma-lv", "63 mN/m", "--winkler-stiffness", "3 kPa",
      "--radius", "50 um"), "--winkler-stiffness"),
    (("macro", "equilibrium", "--gamma-lv", "63 mN/m", "--shear-modulus", "3 kPa"),
     "--shear-modulus"),
    (("macro", "equilibrium", "--gamma-lv", "63 mN/m", "--shear-modulus", "3 kPa", "--radius",
      "50 um", "--ell-ec", "0.3"), "--shear-modulus"),
    (("macro", "equilibrium", "--gamma-lv", "63 mN/m", "--shear-modulus", "3 mPa", "--radius",
      "50 um"), "--shear-modulus"),  # gives ell_ec = 4.2e5, outside its range
    (("macro", "chain", "--gamma-lv", "63 mN/m", "--shear-modulus", "3 kPa", "--radius",
      "50 um"), "--shear-modulus"),  # the chain sets ell_ec itself
    (("macro", "equilibrium", "--width", "3 smoots_x"), "--width"),
    (("macro", "equilibrium", "--lam-inf", "1.2 m"), "--lam-inf"),  # no units for a stretch
]


@pytest.mark.parametrize(("args", "option"), CLI_ERRORS, ids=[a[-1] + "-" + o for a, o in
                                                             CLI_ERRORS])
def test_cli_unit_errors_exit_2_naming_the_option(args: tuple, option: str) -> None:
    code, out = _cli(*args, "--explain-units")
    assert code == 2, out
    assert option in out, out


def test_explain_units_prints_the_mapping() -> None:
    code, out = _cli("macro", "equilibrium", "--gamma-lv", "63 mN/m", "--shear-modulus", "3 kPa",
                     "--radius", "50 um", "--density", "1260 kg/m^3", "--explain-units")
    assert code == 0, out
    assert "ell_ec = gamma_LV / (G R)" in out and "ell_ec = 0.42" in out
    bond = 1260 * 9.80665 * R**2 / GAMMA
    assert f"bond = {bond:.10g}" in out
    assert "pressure  gamma_LV / R = 1260 Pa" in out


def test_toml_config_takes_quantities(tmp_path: Path) -> None:
    cfg = tmp_path / "glycerol.toml"
    cfg.write_text('lam-inf = 1.2\n[surface]\ngamma-lv = "63 mN/m"\ngamma-sl0 = "21 mN/m"\n'
                   '[units]\nradius = "50 um"\nwinkler-stiffness = "1 kPa/um"\n')
    code, out = _cli("meso", "equilibrium", str(cfg), "--explain-units")
    assert code == 0, out
    assert f"ell_ec = {math.sqrt(GAMMA / 1e9) / R:.10g}" in out
    assert "gamma_SL0 = 0.3333333333" in out


def test_cli_meso_run_writes_si_variables(tmp_path: Path, meso_pair: tuple) -> None:
    conv, plain, units = meso_pair
    out = tmp_path / "glycerol.nc"
    code, text = _cli("meso", "equilibrium", "--gamma-lv", "63 mN/m", "--winkler-stiffness",
                      "0.25 kPa/um", "--radius", "50 um", "--h-a", "250 nm", "--gamma-sl0",
                      "21 mN/m", "--lam-inf", "1.2", "--out", str(out), "--json")
    assert code == 0, text
    summary = json.loads(next(line for line in text.splitlines() if line.startswith("{")))
    assert summary["theta_L_deg"] == pytest.approx(plain.theta_L_deg, rel=1e-10)
    assert summary["si"]["ridge_height"] == [pytest.approx(plain.scalars["ridge_height"] * R,
                                                           rel=1e-10), "m"]
    ds = softwet.io.read_netcdf(out)
    assert float(ds["ridge_height_si"]) == pytest.approx(plain.scalars["ridge_height"] * R,
                                                         rel=1e-10)
    assert ds["energy_si"].attrs["units"] == "J/m"


# -- ranges of a branch or a chain, and the SI variables of a run ------------------------------
@pytest.mark.parametrize(("model", "name", "value", "expected"), [
    ("macro", "ell_ec", "5 um", 0.1),
    ("macro", "ell_ec", "3 kPa", GAMMA / (G * R)),
    ("meso", "ell_ec", "1 kPa/um", math.sqrt(GAMMA / 1e9) / R),
    ("meso", "bond", "1260 kg/m^3", 1260 * 9.80665 * R**2 / GAMMA),
    ("meso", "gamma_SV1", "31.5 mN/m", 0.5),
    ("meso", "lam_inf", "1.2", 1.2),
])
def test_a_range_value_in_units_is_the_parameter(model: str, name: str, value: str,
                                                  expected: float) -> None:
    assert softwet.units.convert_value(model, "plane", name, value, **GLYCEROL) == \
        pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize(("model", "name", "value", "says"), [
    ("macro", "ell_ec", "1 kPa/um", "shear_modulus"),   # a Winkler stiffness: meso only
    ("meso", "lam_inf", "1.2 m", "a plain number"),
    ("macro", "ell_ec", "3 kPa", "gamma_LV"),            # no gamma_LV in units to scale it
])
def test_a_range_value_of_the_wrong_kind_is_refused(model: str, name: str, value: str,
                                                    says: str) -> None:
    inputs = {"radius": "50 um"} if says == "gamma_LV" else GLYCEROL
    with pytest.raises(ParameterError, match=says):
        softwet.units.convert_value(model, "plane", name, value, **inputs)


def test_cli_branch_range_in_units_is_the_dimensionless_branch(tmp_path: Path) -> None:
    """ell_ec from 5 to 10 um for R = 50 um is the branch 0.1 .. 0.2; the stop given as the
    Winkler stiffness that makes ell_ec = 0.2 (kappa = gamma_LV / (0.2 R)^2) is the same."""
    base = ("meso", "branch", "--param", "ell-ec", "--h-a", "5e-3", "--points", "3")
    kappa = f"{GAMMA / (0.2 * R) ** 2} N/m^3"
    runs = {"plain": ("--start", "0.1", "--stop", "0.2"),
            "units": ("--start", "5 um", "--stop", kappa, *GLYCEROL_ARGS)}
    ds = {}
    for key, args in runs.items():
        code, text = _cli(*base, *args, "--out", str(tmp_path / f"{key}.nc"))
        assert code == 0, text
        ds[key] = softwet.io.read_netcdf(tmp_path / f"{key}.nc")
    np.testing.assert_allclose(ds["units"]["ell_ec"], ds["plain"]["ell_ec"], rtol=1e-12)
    np.testing.assert_allclose(ds["units"]["theta_L_deg"], ds["plain"]["theta_L_deg"],
                               rtol=1e-10)
    assert ds["units"]["ell_ec"][[0, -1]].values == pytest.approx([0.1, 0.2], rel=1e-12)
    code, text = _cli(*base, "--start", "5 um", "--stop", "0.2", "--explain-units")
    assert code == 2 and "--start" in text and "radius" in text, text  # a length needs R


def test_cli_chain_range_as_moduli(tmp_path: Path) -> None:
    """--ell-ec-start/stop as shear moduli: the chain runs at ell_ec = gamma_LV / (G R)."""
    out = tmp_path / "chain.nc"
    code, text = _cli("macro", "chain", "--ell-ec-start", "30 kPa", "--ell-ec-stop", "3 kPa",
                      "--points", "2", "--levels", "0", *GLYCEROL_ARGS, "--out", str(out))
    assert code == 0, text
    ds = softwet.io.read_netcdf(out)
    assert ds["ell_ec"].values == pytest.approx([GAMMA / (3e4 * R), GAMMA / (G * R)], rel=1e-12)
    code, text = _cli("macro", "chain", "--ell-ec-start", "3 mPa", "--levels", "0",
                      *GLYCEROL_ARGS)
    assert code == 2 and "--ell-ec-start" in text, text  # ell_ec = 4.2e5: outside its range


def test_cli_evolve_writes_si_variables(tmp_path: Path) -> None:
    out = tmp_path / "run.nc"
    code, text = _cli("meso", "evolve", "--h-a", "5e-3", "--mesh-dx-cl", "1", "--mesh-growth",
                      "0.2", "--t-end", "1", "--snapshots", "2", "--winkler-stiffness",
                      "0.25 kPa/um", *GLYCEROL_ARGS, "--out", str(out))
    assert code == 0, text
    ds = softwet.io.read_netcdf(out)
    for name in ("h", "xi", "u", "x"):
        np.testing.assert_allclose(ds[f"{name}_si"], ds[name] * R, rtol=1e-14)
        assert ds[f"{name}_si"].attrs["units"] == "m"
    np.testing.assert_allclose(ds["energy_si"], ds["energy"] * GAMMA * R, rtol=1e-14)
    assert ds["energy_si"].attrs["units"] == "J/m"
