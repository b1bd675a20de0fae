"""Equilibria against the limits theory fixes (claims.md items 1, 2, 5, 10; issue 2, section 5)."""

import math

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.meso.equilibria import equilibrium
from softwet.meso.mesh import MeshOptions

ASYM = [1 / 3, 1.0, 3.0]  # gamma_SV1 / gamma_SL1 (fig:transition), gamma_SL1 = gamma_SL0 = 1/3


@pytest.mark.parametrize("ratio", ASYM)
@pytest.mark.parametrize("lam_inf", [1.0, 1.2])
def test_rigid_limit_is_young_at_prestretch(ratio, lam_inf):
    # claims.md item 1: theta_L = theta_Y(lam_inf) for ell_ec / r << 1
    res = equilibrium(ell_ec=1e-3, lam_inf=lam_inf, gamma_SV1=ratio / 3)
    assert res.ell_ec_over_r == pytest.approx(1e-3, rel=0.1)
    assert abs(res.theta_L_deg - res.params.theta_Y_inf_deg) < 0.1
    # cos theta_Y(lam) = cos theta_Y0 + (gamma_SV1 - gamma_SL1) g(lam) / gamma_LV
    g = lam_inf - 1 - math.log(lam_inf)
    expect = math.degrees(math.acos(math.cos(math.radians(21.06)) + (ratio / 3 - 1 / 3) * g))
    assert res.params.theta_Y_inf_deg == pytest.approx(expect, abs=1e-9)


@pytest.mark.parametrize("ratio", ASYM)
@pytest.mark.parametrize("lam_inf", [1.0, 1.2])
def test_soft_limit_obeys_neumann(ratio, lam_inf):
    # claims.md item 2: theta_L follows Neumann's balance of the local tensions at the tip
    res = equilibrium(ell_ec=40.0, lam_inf=lam_inf, gamma_SV1=ratio / 3)
    assert res.ell_ec_over_r >= 30
    assert abs(res.theta_L_deg - res.theta_neumann_deg) < 0.3


def test_soft_limit_symmetric_angles_near_paper():
    # paper: 10.3 deg (lam_inf = 1) and 11.1 deg (lam_inf = 1.2) with gamma_SL0 = 1/3 (our choice)
    a = equilibrium(ell_ec=100.0).theta_L_deg
    b = equilibrium(ell_ec=100.0, lam_inf=1.2).theta_L_deg
    assert abs(a - 10.3) < 0.15 and abs(b - 11.1) < 0.1
    assert b > a


def test_mu_continuous_and_stretch_jump():
    # claims.md item 8: the larger stretch is on the side with the smaller gamma^1; mu continuous
    sym = equilibrium(ell_ec=0.3, lam_inf=1.2)
    lo = equilibrium(ell_ec=0.3, lam_inf=1.2, gamma_SV1=1 / 9)
    hi = equilibrium(ell_ec=0.3, lam_inf=1.2, gamma_SV1=1.0)
    assert abs(sym.lam_SL - sym.lam_SV) < 2e-3
    assert lo.lam_SV > lo.lam_SL + 0.05
    assert hi.lam_SL > hi.lam_SV + 0.05
    for res in (sym, lo, hi):
        mu = res.mu
        assert np.max(np.abs(np.diff(mu))) < 0.02 * np.max(np.abs(mu))  # no jump anywhere
    # claims.md item 7: u - (lam_inf - 1) X inward for SV1 < SL1, outward for SV1 > SL1
    def du(res):  # u - (lam_inf - 1) X at the right contact line, X = x - u (eq:defu1)
        d = res.u - (1.2 - 1) * (res.x - res.u)
        return d[np.argmin(np.abs(res.x - res.r))]

    assert du(lo) < 0 < du(hi)
    assert abs(du(sym)) < 0.2 * min(abs(du(lo)), abs(du(hi)))


def test_invariants_of_steady_state():
    res = equilibrium(ell_ec=0.5, lam_inf=1.2, gamma_SV1=1.0)
    # claims.md item 10: zero total vertical displacement (Winkler, Neumann boundaries)
    assert abs(res.xi_integral) <= 1e-8 * np.trapezoid(np.abs(res.xi), res.x)
    assert res.volume == pytest.approx(res.params.volume_value, rel=1e-12)
    assert res.stats.converged and res.admissible


def test_transition_within_a_decade():
    # claims.md item 5: Young -> Neumann within about one decade around ell_ec / r ~ 1
    young = equilibrium(ell_ec=1e-3).theta_L_deg
    neumann = equilibrium(ell_ec=100.0).theta_L_deg
    lo = equilibrium(ell_ec=0.25).theta_L_deg
    hi = equilibrium(ell_ec=2.5).theta_L_deg
    drop = young - neumann
    assert young - lo < 0.4 * drop and hi - neumann < 0.25 * drop


def test_full_domain_agrees_with_half_domain():
    a = equilibrium(ell_ec=0.3, lam_inf=1.2, gamma_SV1=1.0)
    b = equilibrium(ell_ec=0.3, lam_inf=1.2, gamma_SV1=1.0, full_domain=True)
    assert abs(a.theta_L_deg - b.theta_L_deg) < 1e-3
    assert a.r == pytest.approx(b.r, rel=1e-5)
    assert abs(b.angle["x_center"]) < 1e-8


@pytest.mark.parametrize("ell_ec", [0.1, 3.0])
def test_converged_in_mesh_domain_and_h_a(ell_ec):
    base = equilibrium(ell_ec=ell_ec, lam_inf=1.2, gamma_SV1=1.0)
    finer = equilibrium(ell_ec=ell_ec, lam_inf=1.2, gamma_SV1=1.0, mesh=MeshOptions().refined())
    longer = equilibrium(ell_ec=ell_ec, lam_inf=1.2, gamma_SV1=1.0,
                         mesh=MeshOptions(L_min=6.0, L_ell=30.0))
    thinner = equilibrium(ell_ec=ell_ec, lam_inf=1.2, gamma_SV1=1.0, h_a=base.params.h_a / 2)
    for other in (finer, longer, thinner):
        assert abs(other.theta_L_deg - base.theta_L_deg) < 0.01


@pytest.mark.parametrize("ell_ec", [0.2, 1.0])
def test_steep_front_is_mesh_converged(ell_ec):
    # fig:sinking (theta_Y^0 = 48.19 deg): the front is steep (|h'| = 2 .. 3.5) and at the old fixed
    # spacing 0.25 h_a a state 1.3 deg off coexisted and remeshing failed beyond ell_ec ~ 0.18
    kw = {"ell_ec": ell_ec, "theta_Y0": 48.19, "gamma_SV1": 1 / 3}
    base = equilibrium(**kw)
    finer = equilibrium(**kw, mesh=MeshOptions().refined())
    assert abs(finer.theta_L_deg - base.theta_L_deg) < 0.01
    steep = np.abs(np.diff(base.h) / np.diff(base.x)).max()
    assert steep > 1.5
    assert np.diff(base.x).min() <= MeshOptions().fine_spacing(base.params.h_a, steep) * 1.26


def graded_and_uniform(**kw):
    """The equilibrium on the graded window and on the uniform window of the slope rule (the
    mesh before issue 12, converged where it finishes: docs/meso.md)."""
    return equilibrium(**kw), equilibrium(**kw, mesh=MeshOptions(graded=False))


def test_graded_window_agrees_with_the_uniform_window():
    # theta_Y^0 = 48.19 deg: on graded windows that changed the spacing across the contact line
    # theta_L moved by 0.015 deg here (softwet.meso.mesh.front_zone)
    new, old = graded_and_uniform(theta_Y0=48.19, ell_ec=1.0)
    assert abs(new.theta_L_deg - old.theta_L_deg) < 0.01
    assert new.ridge_height == pytest.approx(old.ridge_height, rel=1e-3)
    assert new.nodes < 0.7 * old.nodes


def test_gentle_fronts_keep_the_uniform_window():
    # theta_Y^0 = 21 deg (|h'| <= 0.8, fig:transition): the graded window is not used, node for
    # node the same mesh and state as the uniform window
    for kw in ({"ell_ec": 0.1}, {"ell_ec": 30.0, "lam_inf": 1.2, "gamma_SV1": 1.0}):
        a = equilibrium(**kw)
        b = equilibrium(**kw, mesh=MeshOptions(graded=False))
        np.testing.assert_array_equal(a.x, b.x)
        np.testing.assert_array_equal(a.h, b.h)


#: theta_L at theta_Y^0 = 48.19 deg, ell_ec = 100 on the uniform window of the slope rule, from
#: the code before the graded window (commit 596d565, softwet.meso.equilibrium.equilibrium with
#: the default options), the slope it counts capped at 25: MeshOptions.fine_spacing patched to
#: dx_cl h_a / max(1, min(s, 25))^1.5. Uncapped, that rule refines the ridge tip without end
#: (617k nodes and growing, unfinished); the capped run ends at steepest slope 19.25 on
#: REF_NODES_48_100 nodes, a fixed point of the uncapped rule (the same number to 1e-11 from
#: today's code with MeshOptions(graded=False) and the same cap; docs/meso.md).
REF_THETA_48_100 = 19.25773963578401
REF_NODES_48_100 = 99195


@pytest.mark.slow
def test_steep_soft_drop_on_the_graded_window():
    # ell_ec = 10: a zone too coarse for the ridge tip's slope peak gave a state 0.1 deg off
    new, old = graded_and_uniform(theta_Y0=48.19, ell_ec=10.0)
    assert abs(new.theta_L_deg - old.theta_L_deg) < 0.01
    assert new.nodes < 0.2 * old.nodes
    res = equilibrium(theta_Y0=48.19, ell_ec=100.0)
    assert abs(res.theta_L_deg - REF_THETA_48_100) < 0.01
    assert res.nodes < 12_000 < REF_NODES_48_100
    finer = equilibrium(theta_Y0=48.19, ell_ec=100.0, mesh=MeshOptions().refined())
    assert abs(finer.theta_L_deg - res.theta_L_deg) < 0.01


def test_long_wave_rigid_limit():
    # long-wave Young's law: slope^2 / 2 = 1 - cos theta_Y (small-slope energy m = 1 + z^2/2)
    res = equilibrium(ell_ec=1e-3, long_wave=True)
    slope = math.sqrt(2 * (1 - math.cos(math.radians(21.06))))
    assert abs(res.theta_L_deg - math.degrees(math.atan(slope))) < 0.1


def test_bad_input_names_parameter():
    for kw, name in [({"ell_ec": -1.0}, "ell_ec"), ({"h_a": 0.5}, "h_a"),
                     ({"volume": 0.0}, "volume"), ({"lam_inf": 0.4}, "lam_inf"),
                     ({"gamma_SV1": 30.0, "lam_inf": 2.0}, "lam_inf")]:
        with pytest.raises(ParameterError, match=name):
            equilibrium(**kw)


@pytest.mark.parametrize("theta_Y0", [2.0, 60.0, 85.0])
def test_the_whole_range_of_young_angles_converges(theta_Y0):
    """theta_Y^0 from 2 to 85 deg at every softness from 1e-3 to 1e2 (well posed: gamma_SL^0 =
    gamma_LV, docs/meso.md): the rigid end at Young's angle, theta_L falling with softness."""
    theta = []
    for ell in (1e-3, 0.1, 1.0, 100.0):
        res = equilibrium(theta_Y0=theta_Y0, gamma_SL0=1.0, ell_ec=ell)
        assert res.converged and 0 < res.theta_L_deg < 90
        theta.append(res.theta_L_deg)
    assert abs(theta[0] - theta_Y0) < 0.1
    assert all(np.diff(theta) < 0)


def test_an_ill_posed_angle_is_refused_with_the_remedy():
    """Upsilon_SV - gamma_LV < 0: the dry substrate under the adsorption layer would wrinkle."""
    with pytest.raises(ParameterError, match=r"gamma_SL0 to >= 0\.5"):
        equilibrium(theta_Y0=60.0)
    with pytest.raises(ParameterError, match="neo-Hookean"):
        equilibrium(theta_Y0=88.0, gamma_SL0=1.0)
