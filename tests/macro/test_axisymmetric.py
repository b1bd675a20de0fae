"""The axisymmetric neo-Hookean drop (issue 13): the linear limit against the Fourier-Bessel
oracle, conservation, eq:mueq with the area stretch, the equibiaxial prestretch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.macro import MacroParams, RefineOptions, chain, equilibrium
from softwet.macro.linear import LinearCylinder, drop_surface_displacement


def _run(levels: int, **kw):
    return equilibrium(geometry="axisymmetric", refine_opts=RefineOptions(levels=levels,
                                                                          ell_resolution=0), **kw)


def test_linear_limit_matches_the_linear_elastic_cylinder():
    """Constant equal tensions, 90 deg, gamma_LV / G = 0.01 on the 8R x 8R cylinder: xi within
    2% of the exact Fourier-Bessel series (macro/linear.py, LinearCylinder)."""
    gs = 10.0
    res = _run(2, ell_ec=0.01, theta_Y0=90.0, gamma_SL0=gs, gamma_SL1=0.0, gamma_SV1=0.0,
               prescribed_angle=90.0)
    p = res.profiles
    xi_lin = LinearCylinder(G=100.0, radius=8.0, depth=8.0, gamma_s=gs).surface_displacement(
        p["X"], 1.0)
    assert np.max(np.abs(p["xi"] - xi_lin)) < 0.02 * np.max(np.abs(xi_lin))
    # the plane layer's answer is far off (the Laplace pressure doubles): the test can fail
    plane = drop_surface_displacement(p["X"], G=100.0, width=16.0, depth=8.0, R=1.0, gamma_s=gs)
    assert np.max(np.abs(p["xi"] - plane)) > 0.2 * np.max(np.abs(xi_lin))
    assert res.scalars["pressure"] == pytest.approx(2 * 1.0 / res.r)   # 2 gamma_LV sin / r


@pytest.mark.parametrize("gamma_SV1, lam_inf", [(1 / 3, 1.2), (1.0, 1.0)])
def test_conservation_mu_continuity_and_the_equibiaxial_prestretch(gamma_SV1, lam_inf):
    res = _run(3, ell_ec=0.3, gamma_SV1=gamma_SV1, lam_inf=lam_inf)
    assert abs(res.substrate_area_change) < 1e-8           # the substrate's volume
    assert res.mu_SL == pytest.approx(res.mu_SV, abs=1e-9)  # eq:mueq with J = lam_s r / R
    p = res.profiles
    assert p["x"][-1] == pytest.approx(lam_inf * p["X"][-1], abs=1e-9)  # the wall holds
    far = np.abs(p["X"] - 7.5) < 0.3
    assert np.allclose(p["J"][far], lam_inf**2, atol=2e-2)  # equibiaxial: J = lam_inf^2
    if gamma_SV1 == 1 / 3:       # symmetric Shuttleworth effect: no stretch jump
        assert res.lam_SL == pytest.approx(res.lam_SV, abs=1e-8)
    else:                        # the larger stretch on the side of the smaller gamma^1
        assert res.lam_SL > res.lam_SV + 0.005
    assert res.theta_L_deg < res.params.theta_Y_inf_deg     # softness lowers the angle


def test_young_angle_of_the_area_prestretch_and_refusals():
    def params(**kw):
        return MacroParams().with_(**kw)

    p = params(geometry="axisymmetric", lam_inf=1.2, gamma_SV1=1.0)
    assert p.J_inf == pytest.approx(1.44)
    assert p.theta_Y_inf_deg == pytest.approx(float(p.surface.theta_Y(1.44)))
    assert p.theta_Y_inf_deg < params(lam_inf=1.2, gamma_SV1=1.0).theta_Y_inf_deg
    with pytest.raises(ParameterError, match="full_domain"):
        params(geometry="axisymmetric", full_domain=True)
    with pytest.raises(ParameterError, match="area prestretch"):
        params(geometry="axisymmetric", lam_inf=1.3, gamma_SV1=1.0)
    assert math.isclose(params(lam_inf=1.3, gamma_SV1=1.0).J_inf, 1.3)  # plane: fine


@pytest.mark.slow
def test_a_chain_until_lost_ends_where_neumanns_triangle_closes():
    """gamma_SV1 = 3 gamma_SL1 with the equibiaxial prestretch 1.2 (J = 1.44): theta_L falls to
    zero near ell_ec / r ~ 0.85, where Upsilon_SV - Upsilon_SL reaches gamma_LV at the tip; the
    chain stops there (``until_lost``) instead of raising (without it) or returning theta_L <= 0."""
    kw = dict(geometry="axisymmetric", theta_Y0=21.06, gamma_SL0=1 / 3, gamma_SL1=1 / 3,
              gamma_SV1=1.0, lam_inf=1.2, refine_opts=RefineOptions(levels=5, ell_resolution=50))
    ch = chain(ell_ec_values=[0.1, 1.0, 10.0], until_lost=True, **kw)
    last = ch.points[-1]
    assert 0.1 < last.ell_ec < ch.lost_at <= 1.0
    assert 0 < last.theta_L_deg < 3.0
    assert last.Upsilon_SV - last.Upsilon_SL > 0.99 * last.params.surface.gamma_LV
    assert all(p.neumann_residual < 2e-3 for p in ch.points)
    assert "lost_at" in ch.to_xarray().attrs
