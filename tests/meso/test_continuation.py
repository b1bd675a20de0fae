"""Pseudo-arclength branches agree with direct equilibria and handle every parameter."""

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.meso.continuation import branch
from softwet.meso.equilibrium import equilibrium


def test_ell_ec_branch_matches_direct_solves():
    ds = branch(param="ell_ec", start=1e-2, stop=3.0, min_points=20, lam_inf=1.2, gamma_SV1=1.0)
    assert ds.attrs["stopped"] == "" and ds.sizes["point"] >= 20
    assert ds.ell_ec.values[-1] == pytest.approx(3.0, rel=1e-12)
    # monotone Young -> Neumann transition along the branch
    assert np.all(np.diff(ds.theta_L_deg.values) < 1e-6)
    direct = equilibrium(ell_ec=3.0, lam_inf=1.2, gamma_SV1=1.0)
    assert abs(ds.theta_L_deg.values[-1] - direct.theta_L_deg) < 1e-3
    assert np.all(np.abs(ds.xi_integral.values) < 1e-9)
    assert ds.h.dims == ("profile", "x_profile")


@pytest.mark.parametrize("param,start,stop", [("lam_inf", 1.0, 1.2), ("gamma_SV1", 1 / 3, 1.0),
                                              ("volume", 0.25, 0.5)])
def test_other_parameters(param, start, stop):
    ds = branch(param=param, start=start, stop=stop, min_points=5, ell_ec=0.3)
    assert ds.attrs["stopped"] == ""
    assert ds[param].values[-1] == pytest.approx(stop, rel=1e-12)
    direct = equilibrium(ell_ec=0.3, **{param: stop})
    assert abs(ds.theta_L_deg.values[-1] - direct.theta_L_deg) < 1e-3
    assert ds.volume.values[-1] == pytest.approx(direct.params.volume_value, rel=1e-10)


def test_bad_parameter_name():
    with pytest.raises(ParameterError, match="param"):
        branch(param="kappa", start=1.0, stop=2.0)
