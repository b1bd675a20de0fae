"""Wetting potential f(h, lam): eq:fhlambda, eq:consistency, eq:meso-mu, eq:meso-upsilon."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.physics import SurfaceEnergies, VanDerWaals
from softwet.physics import wetting as wt

LAM = np.linspace(0.6, 2.0, 57)
H_A = 1e-3
#: (gamma_SL1, gamma_SV1, theta_Y0, lam_inf): symmetric, both asymmetries, no Shuttleworth SV
CASES = [(1 / 3, 1 / 3, 21.06, 1.0), (1 / 3, 1 / 9, 21.06, 1.2), (1 / 3, 1.0, 21.06, 1.2),
         (0.5, 0.0, 48.19, 1.0), (0.0, 0.2, 70.0, 1.1)]


def potential(case, h_a=H_A, gamma_LV=1.0):
    gSL1, gSV1, th, lam_inf = case
    s = SurfaceEnergies(gamma_LV=gamma_LV, gamma_SL0=0.6, gamma_SL1=gSL1, gamma_SV1=gSV1,
                        theta_Y0=th, lam_inf=lam_inf)
    return VanDerWaals(s, h_a)


def admissible(wp, lam=LAM):
    return lam[np.abs(wp.surface.cos_theta_Y(lam)) < 1]


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("gamma_LV", [1.0, 2.5])
def test_consistency_to_roundoff(case, gamma_LV):
    """eq:consistency: gamma_SV(lam) = gamma_LV + gamma_SL(lam) + f(h_a, lam) for every lam."""
    wp = potential(case, gamma_LV=gamma_LV)
    s = wp.surface
    lam = admissible(wp)
    lhs = s.gamma_SV(lam)
    rhs = s.gamma_LV + s.gamma_SL(lam) + wp(H_A, lam)
    # each side is a sum of O(1) terms: agreement to a few ulps
    np.testing.assert_allclose(rhs, lhs, rtol=1e-13, atol=0)


@pytest.mark.parametrize("case", CASES)
def test_adsorption_layer_is_stationary(case):
    """df/dh = 0 at h = h_a; its natural scale is gamma_LV / h_a."""
    wp = potential(case)
    lam = admissible(wp)
    assert np.max(np.abs(wp.df_dh(H_A, lam))) <= 1e-10 * wp.surface.gamma_LV / H_A
    assert wt.shape(H_A, H_A) == pytest.approx(1.0, rel=1e-15)
    # h_a is the minimum of f(., lam) when f(h_a) < 0 (partial wetting): f'' > 0 there
    h = H_A * np.array([0.9, 0.99, 1.01, 1.1])
    for lm in lam[::7]:
        assert np.all(wp(h, lm) > wp(H_A, lm))


def test_closed_form():
    s = SurfaceEnergies(gamma_LV=1.2, gamma_SL1=0.2, gamma_SV1=0.9, theta_Y0=40.0)
    wp = VanDerWaals(s, 2e-3)
    h, lam = 5e-3, 1.3
    expected = ((5 / 3) * (2e-3 / h) ** 2 - (2 / 3) * (2e-3 / h) ** 5) * (
        1.2 * (math.cos(math.radians(40.0)) - 1) + 0.7 * (lam - 1 - math.log(lam)))
    assert wp(h, lam) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("case", CASES)
def test_vanishes_far_from_substrate(case):
    wp = potential(case)
    lam = admissible(wp)
    scale = np.max(np.abs(wp(H_A, lam)))
    for k in (1e2, 1e4, 1e6):
        # f ~ (5/3) (h_a/h)^2 for h >> h_a
        assert np.max(np.abs(wp(k * H_A, lam))) <= 2 * scale / k**2


@pytest.mark.parametrize("case", CASES)
def test_partial_derivatives_vs_fd(case):
    wp = potential(case)
    h = H_A * np.array([0.8, 1.0, 1.3, 2.0, 5.0, 30.0])[:, None]
    lam = admissible(wp)[None, ::4]
    # relative steps; truncation ~ eps^2 ~ 1e-12, round-off ~ 1e-16 / eps ~ 1e-10, so 1e-7
    eps = 1e-6
    dh = eps * h
    fd_h = (wp(h + dh, lam) - wp(h - dh, lam)) / (2 * dh)
    scale_h = np.max(np.abs(fd_h))
    np.testing.assert_allclose(wp.df_dh(h, lam), fd_h, rtol=1e-7, atol=1e-9 * scale_h)
    dl = eps * lam
    fd_l = (wp(h, lam + dl) - wp(h, lam - dl)) / (2 * dl)
    np.testing.assert_allclose(wp.df_dlam(h, lam), fd_l, rtol=1e-7,
                               atol=1e-9 * max(np.max(np.abs(fd_l)), 1e-300))


def _fd_lam(fun, lam, eps=1e-6):
    dl = eps * lam
    return (fun(lam + dl) - fun(lam - dl)) / (2 * dl)


@pytest.mark.parametrize("case", CASES)
def test_meso_mu_and_upsilon_vs_definitions(case):
    """eq:meso-mu, eq:meso-upsilon with the lam-derivative of gamma_SL + f taken numerically."""
    wp = potential(case)
    s = wp.surface
    lam = admissible(wp)
    for h in H_A * np.array([1.0, 1.5, 3.0, 100.0]):
        e = lambda lm, h=h: s.gamma_SL(lm) + wp(h, lm)  # noqa: E731
        de = _fd_lam(e, lam)
        # d/dlam of O(1) functions: FD error ~ 1e-10 absolute
        np.testing.assert_allclose(wp.mu(h, lam), lam**2 * de, rtol=0, atol=1e-8)
        np.testing.assert_allclose(wp.Upsilon(h, lam), e(lam) + lam * de, rtol=0, atol=1e-8)


@pytest.mark.parametrize("case", CASES)
def test_meso_quantities_at_adsorption_layer_are_SV(case):
    """At h = h_a, gamma_SL + f = gamma_SV - gamma_LV: mu = mu_SV, Upsilon = Upsilon_SV - gamma_LV."""
    wp = potential(case)
    s = wp.surface
    lam = admissible(wp)
    np.testing.assert_allclose(wp.mu(H_A, lam), s.mu_SV(lam), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(wp.Upsilon(H_A, lam), s.Upsilon_SV(lam) - s.gamma_LV,
                               rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("case", CASES)
def test_meso_quantities_far_from_film_are_SL(case):
    wp = potential(case)
    s = wp.surface
    lam = admissible(wp)
    prev = np.inf
    for k in (1e1, 1e2, 1e3, 1e4):
        h = k * H_A
        err = max(np.max(np.abs(wp.mu(h, lam) - s.mu_SL(lam))),
                  np.max(np.abs(wp.Upsilon(h, lam) - s.Upsilon_SL(lam))))
        # the deviation is shape(h) times O(1): <= 2 (h_a / h)^2 times the value at h_a
        dev_a = max(np.max(np.abs(s.mu_SV(lam) - s.mu_SL(lam))),
                    np.max(np.abs(s.Upsilon_SV(lam) - s.gamma_LV - s.Upsilon_SL(lam))))
        assert err <= 2 * dev_a / k**2 + 1e-15
        assert err <= prev
        prev = err


@pytest.mark.parametrize("h_a", [0.0, -1e-3, math.nan, math.inf])
def test_rejects_bad_h_a(h_a):
    with pytest.raises(ParameterError, match="h_a"):
        VanDerWaals(SurfaceEnergies(), h_a)
