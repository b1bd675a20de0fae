"""Slow validations of the neo-Hookean model at the paper's depth (python -m pytest -m slow).

13 refinement levels (more on stiff substrates, RefineOptions.ell_resolution), 48 x 48 start
mesh on 8R x 8R: claims.md items 1, 2, 4-6 and 11 and issue 4's acceptance numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from softwet.macro import chain, equilibrium

pytestmark = pytest.mark.slow

RATIOS = (1 / 3, 1.0, 3.0)        # gamma_SV^1 / gamma_SL^1 of fig:transition


@pytest.mark.parametrize("geometry", ["plane", "axisymmetric"])
@pytest.mark.parametrize("lam_inf", [1.0, 1.2])
@pytest.mark.parametrize("ratio", RATIOS)
def test_rigid_limit_is_young_at_the_prestretch(ratio, lam_inf, geometry):
    """claims.md item 1 at ell_ec / R = 1e-3; Neumann and eq:mueq hold at the deepest level.
    Around an axis Young's angle is that of the area prestretch J = lam_inf^2 (issue 13)."""
    res = equilibrium(ell_ec=1e-3, gamma_SV1=ratio / 3, lam_inf=lam_inf, geometry=geometry)
    assert abs(res.theta_L_deg - res.params.theta_Y_inf_deg) < 0.1
    assert res.neumann_residual < 1e-3
    assert abs(res.mu_SL - res.mu_SV) < 1e-9
    assert abs(res.substrate_area_change) < 1e-8
    assert len(res.levels) - 1 >= 13


def test_depth_doubling_changes_nothing():
    """claims.md item 6: 8R -> 16R changes theta_L by ~5e-5 deg and the ridge by ~1e-6 R."""
    a, b = equilibrium(ell_ec=0.1), equilibrium(ell_ec=0.1, depth=16.0)
    assert abs(a.theta_L_deg - b.theta_L_deg) < 1e-3
    assert abs(a.ridge_height - b.ridge_height) < 1e-5
    # and theta_L converged in the levels far below that
    assert a.theta_L_error < 1e-4
    thetas = np.array([s.theta_L_deg for s in a.levels])
    assert np.all(np.abs(np.diff(thetas[-4:])) < 1e-3)


def test_transition_spans_two_to_three_decades_and_ends_at_neumann():
    """claims.md items 2 and 5: Young at ell_ec/r = 1e-3, Neumann (10.3 deg) at 1e2, a slow NH
    transition: theta_L covers 10% to 90% of the change over more than two decades."""
    ell = np.geomspace(1e-3, 1e2, 11)
    ch = chain(ell_ec_values=ell)
    th = np.array([p.theta_L_deg for p in ch.points])
    x = np.array([p.ell_ec_over_r for p in ch.points])
    assert np.all(np.diff(th) < 0)
    young = ch.points[0].params.theta_Y_inf_deg
    assert abs(th[0] - young) < 0.1
    assert th[-1] == pytest.approx(10.3, abs=0.5)
    assert all(p.neumann_residual < 1e-3 for p in ch.points)
    frac = (young - th) / (young - th[-1])
    lo, hi = np.interp(0.1, frac, np.log10(x)), np.interp(0.9, frac, np.log10(x))
    assert hi - lo > 2.0


def test_soft_limit_with_prestretch():
    """claims.md item 2: 11.1 deg at lam_inf = 1.2 in the soft limit (symmetric case)."""
    res = equilibrium(ell_ec=100.0, lam_inf=1.2)
    assert res.theta_L_deg == pytest.approx(11.1, abs=0.5)
    assert res.lam_SL == pytest.approx(res.lam_SV, abs=1e-8)
    assert res.neumann_residual < 1e-3


def test_chain_towards_stiffer_substrates_refines_and_matches_a_direct_solve():
    ch = chain(ell_ec_values=[0.1, 1e-3], gamma_SV1=1.0, lam_inf=1.2)
    direct = equilibrium(ell_ec=1e-3, gamma_SV1=1.0, lam_inf=1.2)
    stiff = ch.points[-1]
    assert stiff.h_min < 2 * direct.h_min
    assert stiff.theta_L_deg == pytest.approx(direct.theta_L_deg, abs=2e-3)


@pytest.mark.parametrize("lam_inf", [1.0, 1.2])
def test_soft_limit_of_a_round_drop_is_neumann_at_the_tip(lam_inf):
    """Issue 13: at the deepest level Neumann's balance of the local tensions holds within
    1e-3 gamma_LV (measured 5e-8) and eq:mueq at the area stretch to the solver tolerance."""
    res = equilibrium(ell_ec=100.0, lam_inf=lam_inf, geometry="axisymmetric")
    assert res.neumann_residual < 1e-3
    assert abs(res.mu_SL - res.mu_SV) < 1e-9
    assert abs(res.theta_L_deg - res.theta_neumann_deg) < 0.01
    assert abs(res.substrate_area_change) < 1e-8
