"""Stretch-dependent surface energies: eq:rheology, eq:surftens, eq:gammamu, eq:Youngzero."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.physics import surface
from softwet.physics.surface import SurfaceEnergies

LAM = np.linspace(0.55, 3.0, 50)
G0, G1 = 0.7, 0.45

# Central differences of smooth functions of O(1) with step H have truncation error
# ~ H^2 f'''/6 ~ 1e-10 and round-off ~ 1e-16 / H ~ 1e-11 (first derivative); for second
# differences the round-off is ~ 1e-16 / H^2 ~ 1e-6 with H2 = 1e-5, so a tolerance of 1e-7 resp.
# 1e-5 leaves a margin of ~100 while a wrong formula is off by O(1).
H, H2 = 1e-5, 1e-4


def fd1(fun, x, h=H):
    return (fun(x + h) - fun(x - h)) / (2 * h)


def fd2(fun, x, h=H2):
    return (fun(x + h) - 2 * fun(x) + fun(x - h)) / h**2


# -- the Shuttleworth function g and the derived quantities -------------------------------------
def test_g_minimum_at_one():
    assert surface.g(1.0) == 0.0
    assert np.all(surface.g(LAM) >= 0)
    assert np.all(surface.g(LAM[LAM != 1.0]) > 0)
    assert surface.dg(1.0) == 0.0


def test_g_derivatives_match_finite_differences():
    np.testing.assert_allclose(surface.dg(LAM), fd1(surface.g, LAM), rtol=0, atol=1e-8)
    np.testing.assert_allclose(surface.d2g(LAM), fd2(surface.g, LAM), rtol=1e-5, atol=0)
    np.testing.assert_allclose(surface.d2g(LAM), fd1(surface.dg, LAM), rtol=1e-8)


def test_gamma_upsilon_mu_match_definitions():
    gam = surface.gamma(LAM, G0, G1)
    np.testing.assert_allclose(gam, G0 + G1 * (LAM - 1 - np.log(LAM)), rtol=1e-15)
    dgam = fd1(lambda s: surface.gamma(s, G0, G1), LAM)
    # eq:surftens: Upsilon = gamma + lam dgamma/dlam; and its closed form
    np.testing.assert_allclose(surface.upsilon(LAM, G0, G1), gam + LAM * dgam, rtol=1e-8)
    np.testing.assert_allclose(surface.upsilon(LAM, G0, G1),
                               G0 + G1 * (2 * (LAM - 1) - np.log(LAM)), rtol=1e-13)
    # eq:gammamu: mu = lam^2 dgamma/dlam = gamma1 lam (lam - 1)
    np.testing.assert_allclose(surface.mu(LAM, G1), LAM**2 * dgam, rtol=0, atol=1e-8)
    np.testing.assert_allclose(surface.mu(LAM, G1), G1 * LAM * (LAM - 1), rtol=0, atol=1e-14)


def test_energy_per_reference_length_convex_above_half():
    """d2/dlam2 [lam gamma(lam)] = gamma1 (2 - 1/lam): > 0 exactly for lam > 1/2."""
    lam_gamma = lambda s: s * surface.gamma(s, G0, G1)  # noqa: E731
    np.testing.assert_allclose(fd2(lam_gamma, LAM), G1 * (2 - 1 / LAM), rtol=1e-5)
    assert np.all(fd2(lam_gamma, LAM) > 0)
    below = np.linspace(0.2, 0.45, 6)
    assert np.all(fd2(lam_gamma, below) < 0)
    assert surface.LAM_CONVEX_MIN == 0.5


def test_gamma_sympy_namespace():
    import sympy as sp

    s = sp.Symbol("s", positive=True)
    expr = surface.gamma(s, G0, G1, sp)
    assert float(expr.subs(s, 1.7)) == pytest.approx(float(surface.gamma(1.7, G0, G1)), rel=1e-14)


# -- SurfaceEnergies --------------------------------------------------------------------------
ASYM = dict(gamma_SL1=1 / 3, gamma_SV1=1.0)


@pytest.mark.parametrize("theta", [21.06, 48.19, 90.0, 120.0])
def test_youngzero(theta):
    s = SurfaceEnergies(theta_Y0=theta, gamma_SL0=1.0, **ASYM)
    # eq:Youngzero: gamma_SV0 - gamma_SL0 = gamma_LV cos theta_Y0
    assert s.gamma_SV0_value == pytest.approx(
        s.gamma_SL0 + s.gamma_LV * math.cos(math.radians(theta)), rel=1e-15)
    assert s.cos_theta_Y(1.0) == pytest.approx(math.cos(math.radians(theta)), abs=1e-15)
    assert s.theta_Y(1.0) == pytest.approx(theta, abs=1e-10)
    assert s.theta_Y0_deg == pytest.approx(theta, abs=1e-10)


@pytest.mark.parametrize("gSL1, gSV1", [(1 / 3, 1 / 9), (1 / 3, 1.0), (0.0, 0.5), (0.5, 0.0)])
def test_cos_theta_Y_of_stretch(gSL1, gSV1):
    s = SurfaceEnergies(gamma_LV=1.3, gamma_SL1=gSL1, gamma_SV1=gSV1)
    lam = np.linspace(0.8, 1.3, 11)
    expected = math.cos(math.radians(21.06)) + (gSV1 - gSL1) * surface.g(lam) / 1.3
    np.testing.assert_allclose(s.cos_theta_Y(lam), expected, rtol=0, atol=1e-14)
    assert s.dgamma1 == pytest.approx(gSV1 - gSL1)


def test_symmetric_young_angle_independent_of_stretch():
    s = SurfaceEnergies(gamma_SL1=0.7, gamma_SV1=0.7)
    np.testing.assert_allclose(s.theta_Y(LAM), 21.06, rtol=0, atol=1e-10)


def test_gamma_SV0_instead_of_theta_Y0():
    a = SurfaceEnergies(theta_Y0=35.0, lam_inf=1.2, **ASYM)
    b = SurfaceEnergies(theta_Y0=None, gamma_SV0=a.gamma_SV0_value, lam_inf=1.2, **ASYM)
    lam = np.linspace(0.7, 1.6, 9)
    for name in ("gamma_SL", "gamma_SV", "Upsilon_SL", "Upsilon_SV", "mu_SL", "mu_SV",
                 "cos_theta_Y", "theta_Y"):
        np.testing.assert_allclose(getattr(b, name)(lam), getattr(a, name)(lam), rtol=1e-14,
                                   atol=1e-12, err_msg=name)
    for name in ("gamma_SV0_value", "cos_theta_Y0", "theta_Y0_deg", "dgamma1", "du_inf"):
        assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-13), name


def test_surface_methods_are_the_module_functions():
    s = SurfaceEnergies(gamma_LV=1.1, gamma_SL0=0.4, gamma_SL1=0.2, gamma_SV1=0.6, lam_inf=1.2)
    np.testing.assert_allclose(s.Upsilon_SV(LAM), surface.upsilon(LAM, s.gamma_SV0_value, 0.6))
    np.testing.assert_allclose(s.mu_SL(LAM), 0.2 * LAM * (LAM - 1), atol=1e-15)
    assert s.du_inf == pytest.approx(1 - 1 / 1.2)
    assert 1 / (1 - s.du_inf) == pytest.approx(1.2, rel=1e-15)  # eq:winklerstretch


# -- validation -------------------------------------------------------------------------------
BAD = [
    ("gamma_LV", dict(gamma_LV=0.0)),
    ("gamma_LV", dict(gamma_LV=-1.0)),
    ("gamma_LV", dict(gamma_LV=math.inf)),
    ("gamma_SL0", dict(gamma_SL0=0.0)),
    ("gamma_SL0", dict(gamma_SL0=-0.2)),
    ("gamma_SL1", dict(gamma_SL1=-1e-3)),
    ("gamma_SL1", dict(gamma_SL1=math.nan)),
    ("gamma_SV1", dict(gamma_SV1=-1e-3)),
    ("theta_Y0", dict(theta_Y0=0.0)),
    ("theta_Y0", dict(theta_Y0=180.0)),
    ("theta_Y0", dict(theta_Y0=-10.0)),
    ("theta_Y0", dict(theta_Y0=200.0)),
    ("theta_Y0", dict(theta_Y0=math.nan)),
    ("gamma_SV0", dict(theta_Y0=None)),                 # neither
    ("gamma_SV0", dict(gamma_SV0=0.5)),                 # both (theta_Y0 has a default)
    ("theta_Y0", dict(theta_Y0=None)),
    ("gamma_SV0", dict(theta_Y0=None, gamma_SV0=0.0)),
    ("gamma_SV0", dict(theta_Y0=None, gamma_SV0=-0.1)),
    ("lam_inf", dict(lam_inf=0.5)),
    ("lam_inf", dict(lam_inf=0.3)),
    ("lam_inf", dict(lam_inf=-1.0)),
    ("lam_inf", dict(lam_inf=math.nan)),
    ("lam_inf", dict(gamma_SV1=30.0, lam_inf=2.0)),     # complete wetting at lam_inf
    ("lam_inf", dict(gamma_SL1=30.0, lam_inf=2.0)),     # cos theta_Y < -1 at lam_inf
    ("theta_Y0", dict(gamma_SL0=0.1, theta_Y0=170.0)),  # gamma_SV0 = 0.1 + cos 170 deg < 0
]


@pytest.mark.parametrize("name, kw", BAD, ids=[f"{n}-{i}" for i, (n, _) in enumerate(BAD)])
def test_invalid_parameters_named(name, kw):
    with pytest.raises(ParameterError, match=name):
        SurfaceEnergies(**kw)


def test_with_revalidates():
    s = SurfaceEnergies()
    assert s.with_(lam_inf=1.2).lam_inf == 1.2
    with pytest.raises(ParameterError, match="lam_inf"):
        s.with_(lam_inf=0.4)


def test_check_stretch():
    s = SurfaceEnergies(theta_Y0=60.0, **ASYM)
    s.check_stretch(np.array([0.51, 1.0, 1.5]))
    for bad in (0.5, 0.49, -1.0, math.nan, np.array([1.0, 0.45, 1.1])):
        with pytest.raises(ParameterError, match="lam_local"):
            s.check_stretch(bad, "lam_local")
    with pytest.raises(ParameterError, match="lam"):
        SurfaceEnergies(gamma_SV1=30.0).check_stretch(2.0)


def test_admissible_stretch_range_brackets_partial_wetting():
    s = SurfaceEnergies(gamma_SV1=3.0, lam_inf=1.1)
    lo, hi = s.admissible_stretch_range()
    assert lo < 1.1 < hi
    assert np.all(np.abs(s.cos_theta_Y(np.linspace(lo, hi, 101))) < 1)
    # just outside the range the Young angle leaves partial wetting (grid spacing ~ 5e-4)
    assert abs(s.cos_theta_Y(hi + 2e-3)) >= 1 or hi + 2e-3 > 10


# -- Neumann's triangle -------------------------------------------------------------------------
def _tensions_for(theta_deg, a_sv_deg, a_sl_deg, gamma_LV=1.0):
    """Upsilon_SV, Upsilon_SL that balance gamma_LV at liquid angle theta (right contact line).

    Forces on the tip: gamma_LV (-cos th, sin th) + U_SV (cos a_sv, sin a_sv)
    - U_SL (cos a_sl, sin a_sl) = 0, with a = atan(dxi/dx) on each side.
    """
    th, asv, asl = map(math.radians, (theta_deg, a_sv_deg, a_sl_deg))
    A = np.array([[math.cos(asv), -math.cos(asl)], [math.sin(asv), -math.sin(asl)]])
    U_SV, U_SL = np.linalg.solve(A, gamma_LV * np.array([math.cos(th), -math.sin(th)]))
    return float(U_SV), float(U_SL)


def _constant_tensions(U_SV, U_SL, gamma_LV=1.0):
    # gamma^1 = 0: the surface tensions equal the (constant) surface energies
    return SurfaceEnergies(gamma_LV=gamma_LV, gamma_SL0=U_SL, gamma_SL1=0.0, gamma_SV1=0.0,
                           theta_Y0=None, gamma_SV0=U_SV)


def test_neumann_equilateral_triangle():
    """Three equal tensions on a flat solid: 60 degrees (hand-computed)."""
    s = _constant_tensions(0.999999, 1.0)  # gamma_SV0 must keep |cos theta_Y| < 1
    assert s.theta_neumann(1.0, 1.0) == pytest.approx(60.0, abs=1e-4)


@pytest.mark.parametrize("theta, a_sv, a_sl", [(30.0, -10.0, 20.0), (16.0, -5.0, 8.0),
                                                (45.0, -20.0, 15.0)])
def test_neumann_slopes_given_recovers_triangle(theta, a_sv, a_sl):
    U_SV, U_SL = _tensions_for(theta, a_sv, a_sl)
    s = _constant_tensions(U_SV, U_SL)
    got = s.theta_neumann(1.0, 1.0, math.tan(math.radians(a_sv)), math.tan(math.radians(a_sl)))
    assert got == pytest.approx(theta, abs=1e-10)


def test_neumann_triangle_branch_flat_sv():
    U_SV, U_SL = _tensions_for(30.0, 0.0, 25.0)
    s = _constant_tensions(U_SV, U_SL)
    assert s.theta_neumann(1.0, 1.0, 0.0) == pytest.approx(30.0, abs=1e-10)


def test_neumann_triangle_branch_tilted_sv():
    theta, a_sv, a_sl = 30.0, -10.0, 20.0
    U_SV, U_SL = _tensions_for(theta, a_sv, a_sl)
    s = _constant_tensions(U_SV, U_SL)
    slope_sv = math.tan(math.radians(a_sv))
    both = s.theta_neumann(1.0, 1.0, slope_sv, math.tan(math.radians(a_sl)))
    assert both == pytest.approx(theta, abs=1e-10)
    assert s.theta_neumann(1.0, 1.0, slope_sv) == pytest.approx(theta, abs=1e-10)


def test_neumann_uses_local_surface_tensions():
    """Branches evaluate Upsilon (not gamma) at the one-sided stretches lam_SL, lam_SV."""
    s = SurfaceEnergies(theta_Y0=60.0, gamma_SL1=0.4, gamma_SV1=0.8)
    lam_SL, lam_SV = 1.15, 1.3
    U_SV, U_SL = float(s.Upsilon_SV(lam_SV)), float(s.Upsilon_SL(lam_SL))
    c = (U_SV**2 + 1 - U_SL**2) / (2 * U_SV)
    assert s.theta_neumann(lam_SL, lam_SV) == pytest.approx(math.degrees(math.acos(c)), abs=1e-12)


def test_neumann_triangle_inequality():
    s = _constant_tensions(0.3, 0.4)  # U_SV + U_SL < gamma_LV: no triangle
    with pytest.raises(ParameterError, match="Upsilon_SV"):
        s.theta_neumann(1.0, 1.0)


def test_wetted_stretches_need_convexity_not_partial_wetting():
    """A wetted surface is not in contact with the vapour: only lam gamma(lam) convex counts
    there (the axisymmetric rigid limit at gamma_SV^1 = 3 gamma_SL^1, lam_inf = 1.2 has J_SL =
    1.66, beyond complete wetting of a dry surface at that stretch)."""
    from softwet.errors import InadmissibleError
    from softwet.physics.surface import check_admissible

    s = SurfaceEnergies(gamma_SV1=1.0, lam_inf=1.2)
    assert abs(s.cos_theta_Y(1.66)) >= 1
    check_admissible(s, 10.0, np.array([1.2, 1.3]), "here", lam_wet=np.array([1.66]))
    with pytest.raises(InadmissibleError, match="partial wetting"):
        check_admissible(s, 10.0, np.array([1.2, 1.66]), "here")
    with pytest.raises(InadmissibleError, match="convex"):
        check_admissible(s, 10.0, np.array([1.2]), "here", lam_wet=np.array([0.4]))
