"""Measured-data files (softwet.io.data): the documented CSV and NetCDF formats, units, errors
with file, line and column."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.io.data import (
    AngleData,
    ProfileData,
    read_csv,
    read_data,
    read_netcdf_data,
    write_csv,
    write_netcdf_data,
)

ANGLES = """# softwet angles data
# substrate = PDMS, 3 kPa
lam_inf,theta_L_deg,sigma_deg
1.0,30.5,0.1
1.25,29.0,0.2
1.5,26.25,0.1
"""


def _write(tmp_path: Path, text: str, name: str = "d.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_angles_csv(tmp_path: Path) -> None:
    d = read_csv(_write(tmp_path, ANGLES), "angles")
    assert isinstance(d, AngleData)
    assert d.lam_inf.tolist() == [1.0, 1.25, 1.5]
    assert d.theta_L_deg.tolist() == [30.5, 29.0, 26.25]
    assert d.sigma_deg is not None and d.sigma_deg.tolist() == [0.1, 0.2, 0.1]
    assert d.meta == {"substrate": "PDMS, 3 kPa"}


def test_angle_units_convert(tmp_path: Path) -> None:
    """theta_L [rad] and sigma [arcmin] are converted to degrees (pint); sigma optional."""
    text = f"lam_inf [1],theta_L [rad],sigma [arcmin]\n1.2,{math.pi / 6!r},6\n"
    d = read_csv(_write(tmp_path, text), "angles")
    assert d.theta_L_deg[0] == pytest.approx(30.0, rel=1e-14)
    assert d.sigma_deg[0] == pytest.approx(0.1, rel=1e-14)
    d2 = read_csv(_write(tmp_path, "lam_inf,theta_L\n1.1,20\n"), "angles")
    assert d2.sigma_deg is None and d2.theta_L_deg[0] == 20.0


def test_profile_units_and_radius(tmp_path: Path) -> None:
    """x [um] and xi [nm] in one file: xi is converted to x's unit, then to drop units by R."""
    text = "# lam_inf = 1.25\nx [um],xi [nm],u [um]\n50,100,0.5\n60,-200,1.0\n"
    d = read_csv(_write(tmp_path, text), "profile")
    assert isinstance(d, ProfileData) and d.units == "um" and d.lam_inf == 1.25
    assert d.xi.tolist() == pytest.approx([0.1, -0.2], rel=1e-14)
    r = d.in_drop_units("50 um")
    assert r.x.tolist() == pytest.approx([1.0, 1.2], rel=1e-14)
    assert r.xi.tolist() == pytest.approx([0.002, -0.004], rel=1e-12)
    assert r.u.tolist() == pytest.approx([0.01, 0.02], rel=1e-12)
    with pytest.raises(ParameterError, match="radius"):
        d.in_drop_units()
    with pytest.raises(ParameterError, match="radius"):
        d.in_drop_units("3 kPa")
    plain = read_csv(_write(tmp_path, "x,xi\n0.9,0.01\n1.0,0.02\n"), "profile")
    assert plain.in_drop_units() is plain  # drop units: as they are


@pytest.mark.parametrize("text, kind, match", [
    ("lam_inf,sigma_deg\n1,0.1\n", "angles", r"line 1.*theta_L"),  # missing column
    ("lam_inf,theta_L_deg,colour\n1,20,red\n", "angles", "colour"),  # unknown column
    ("lam_inf,theta_L [furlongs]\n1,20\n", "angles", "furlongs"),  # unit does not parse
    ("lam_inf,theta_L [m]\n1,20\n", "angles", "angle unit"),  # wrong dimension
    ("x [um],xi [s]\n1,2\n", "profile", "length unit"),
    ("x [um],xi\n1,2\n", "profile", "drop units"),  # mixed drop and physical units
    ("lam_inf,theta_L_deg,theta_L_deg\n1,2,3\n", "angles", "repeated"),
    ("# nothing\n", "angles", "header"),
    ("lam_inf,theta_L_deg\n", "angles", "at least one row"),
    ("lam_inf,theta_L_deg\n0.4,20\n", "angles", "lam_inf"),
    ("lam_inf,theta_L_deg,sigma_deg\n1,20,-1\n", "angles", "sigma"),
])
def test_bad_files_raise_parameter_error(tmp_path: Path, text: str, kind: str, match: str
                                         ) -> None:
    with pytest.raises(ParameterError, match=match):
        read_csv(_write(tmp_path, text), kind)


@pytest.mark.parametrize("text, match", [
    ("lam_inf,theta_L_deg\n1,20\n1.2,abc\n", r"d.csv line 3, column 'theta_L': 'abc'"),
    ("# c\nlam_inf,theta_L_deg\n1,20,3\n", r"line 3: 3 cells, expected 2"),
    ("lam_inf,theta_L_deg\n1,nan\n", r"line 2, column 'theta_L'.*not finite"),
])
def test_bad_cells_name_the_line(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        read_csv(_write(tmp_path, text), "angles")


def test_roundtrip_csv_and_netcdf(tmp_path: Path) -> None:
    a = AngleData(np.array([1.0, 1.5]), np.array([30.0, 27.123456789012345]),
                  np.array([0.1, 0.1]), meta={"note": "x"})
    p = ProfileData(np.linspace(0.5, 1.5, 5), np.linspace(-1e-3, 2e-3, 5), units="1",
                    meta={"lam_inf": 1.5})
    for writer, ext in ((write_csv, "csv"), (write_netcdf_data, "nc")):
        a2 = read_data(writer(a, tmp_path / f"a.{ext}"), "angles")
        p2 = read_data(writer(p, tmp_path / f"p.{ext}"), "profile")
        assert np.array_equal(a2.theta_L_deg, a.theta_L_deg)  # repr: exact round trip
        assert np.array_equal(a2.sigma_deg, a.sigma_deg)
        assert np.array_equal(p2.xi, p.xi) and p2.lam_inf == 1.5
        assert a2.meta["note"] == "x"


def test_netcdf_units_attribute(tmp_path: Path) -> None:
    import xarray as xr

    ds = xr.Dataset({"lam_inf": ("point", [1.0, 1.2]),
                     "theta_L": ("point", [0.5, 0.4], {"units": "rad"})})
    ds.to_netcdf(tmp_path / "a.nc")
    d = read_netcdf_data(tmp_path / "a.nc", "angles")
    assert d.theta_L_deg.tolist() == pytest.approx([math.degrees(0.5), math.degrees(0.4)])
    xr.Dataset({"lam_inf": ("point", [1.0])}).to_netcdf(tmp_path / "b.nc")
    with pytest.raises(ParameterError, match="theta_L"):
        read_netcdf_data(tmp_path / "b.nc", "angles")
    with pytest.raises(ParameterError, match=r"\.csv or \.nc"):
        read_data(tmp_path / "a.xlsx", "angles")
