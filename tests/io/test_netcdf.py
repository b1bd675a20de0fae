"""NetCDF round trip of an equilibrium."""

from __future__ import annotations

import numpy as np
import pytest

from softwet.io.netcdf import read_netcdf, write_netcdf
from softwet.meso.equilibria import MesoEquilibrium, equilibrium


@pytest.fixture(scope="module")
def res() -> MesoEquilibrium:
    return equilibrium(ell_ec=0.01, lam_inf=1.2)


def test_dataset_layout(res: MesoEquilibrium) -> None:
    ds = res.to_xarray()
    assert {ds[k].dims for k in ("h", "xi", "u")} == {("x",)}
    assert {ds[k].dims for k in ("lam", "mu", "Upsilon")} == {("x_mid",)}
    summary = res.summary()
    scalars = {k for k, v in summary.items() if not isinstance(v, dict)}
    assert scalars <= set(ds.data_vars)
    assert ds.attrs["kind"] == "meso_equilibrium"
    assert ds.attrs["long_wave"] == 0 and isinstance(ds.attrs["long_wave"], int)
    assert ds.attrs["stats_converged"] == 1
    assert "softwet_version" in ds.attrs


def test_round_trip(res: MesoEquilibrium, tmp_path) -> None:
    ds = res.to_xarray()
    path = tmp_path / "eq.nc"
    assert write_netcdf(ds, path) == path
    back = read_netcdf(path)
    for k in ("x", "h", "xi", "u", "x_mid", "lam", "mu", "Upsilon"):
        np.testing.assert_array_equal(back[k].values, ds[k].values)
    assert float(back["theta_L_deg"]) == res.theta_L_deg
    assert bool(back["converged"]) is True
    for k, v in ds.attrs.items():
        assert back.attrs[k] == v, k
    # atomic: only the result is left, and the file is closed (can be replaced again)
    write_netcdf(back, path)
    assert [p.name for p in tmp_path.iterdir()] == ["eq.nc"]


def test_failed_write_leaves_no_temp_file(res: MesoEquilibrium, tmp_path, monkeypatch) -> None:
    def fail(src, dst) -> None:
        assert src.exists()  # the data went to a temporary file first
        raise OSError("disk full")

    monkeypatch.setattr("softwet.io.files.os.replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_netcdf(res.to_xarray(), tmp_path / "eq.nc")
    assert list(tmp_path.iterdir()) == []


def test_files_of_older_versions_read_with_the_shared_names(tmp_path) -> None:
    """Meso files named the contact values lam_in, mu_out, slope_in, ...; neo-Hookean files kept
    their scalars in attributes (theta_Y_inf among them): read_netcdf translates both."""
    import math

    import xarray as xr

    meso = xr.Dataset({"lam_in": ((), 1.1), "lam_out": ((), 1.2), "mu_in": ((), 0.1),
                       "slope_out": ((), 0.5), "theta_L_deg": ((), 15.0)},
                      attrs={"kind": "meso_equilibrium"})
    meso.to_netcdf(tmp_path / "meso.nc")
    back = read_netcdf(tmp_path / "meso.nc")
    assert float(back["lam_SL"]) == 1.1 and float(back["lam_SV"]) == 1.2
    assert float(back["mu_SL"]) == 0.1 and "lam_in" not in back
    assert float(back["phi_SV_deg"]) == pytest.approx(math.degrees(math.atan(0.5)))
    nh = xr.Dataset({"xi": ("X", np.zeros(3))}, coords={"X": np.arange(3.0)},
                    attrs={"model": "neo-Hookean", "theta_L_deg": 16.0, "theta_Y_inf": 21.0,
                           "r": 1.1, "lam_inf": 1.2})
    nh.to_netcdf(tmp_path / "nh.nc")
    back = read_netcdf(tmp_path / "nh.nc")
    assert float(back["theta_L_deg"]) == 16.0 and float(back["theta_Y_inf_deg"]) == 21.0
    assert float(back["r"]) == 1.1 and back.attrs["lam_inf"] == 1.2
    assert back.attrs["model"] == "macro" and "theta_L_deg" not in back.attrs
