"""Gravity in the neo-Hookean model (issue 14; docs/macro.md, Gravity).

The drop-shape solver (macro/drop.py: quadrature in the plane, Chebyshev collocation around an
axis) against the independent shooting oracle softwet.analysis.sessile and the circular cap;
the coupled model at Bo = 0 and Bo -> 0, in the rigid limit against the oracle, and the vertical
force balance; bad input. Few levels here; the rigid limit with eq:mueq and the full refinement
is in the slow suite.
"""

from __future__ import annotations

import functools
import math

import ngsolve as ng
import numpy as np
import pytest
from click.testing import CliRunner

from softwet.analysis.sessile import sessile_drop
from softwet.errors import ParameterError
from softwet.macro import MacroParams, RefineOptions, chain, equilibrium
from softwet.macro.drop import _axisymmetric, drop_shape
from softwet.macro.model import NUMBERS
from softwet.physics import geometry as geometry_of

GEOMETRIES = ("plane", "axisymmetric")


@functools.cache
def _solve(geometry: str, bond: float, levels: int = 1, **kw):
    return equilibrium(geometry=geometry, bond=bond,
                       refine_opts=RefineOptions(levels=levels, ell_resolution=0), **kw)


# -- the drop-shape solver ---------------------------------------------------------------------
@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("bond", [0.1, 1.0, 10.0])
@pytest.mark.parametrize("theta_deg", [21.06, 60.0, 90.0])
def test_drop_solver_matches_the_shooting_oracle(geometry, bond, theta_deg):
    """Apex height, volume and apex pressure of the same drop (theta, r = 1.2, Bo) by the
    shooting oracle: quadrature / collocation agree to 1e-9 (measured: <= 3e-12)."""
    d = drop_shape(math.radians(theta_deg), 1.2, bond, geometry)
    o = sessile_drop(theta_deg, bond=bond, geometry=geometry, half_width=1.2)
    assert o.half_width == pytest.approx(1.2, rel=1e-12)
    assert d.apex_height == pytest.approx(o.apex_height, rel=1e-9)
    assert d.volume == pytest.approx(o.volume, rel=1e-9)
    assert d.p_apex == pytest.approx(o.pressure, rel=1e-9)
    # the drop's own force balance: p_cl A_base = weight + contact-line pull
    base, line = (2 * 1.2, 2.0) if geometry == "plane" else (math.pi * 1.2**2, 2 * math.pi * 1.2)
    assert d.p_cl * base == pytest.approx(bond * d.volume + line * math.sin(d.theta), rel=1e-12)


@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("theta_deg", [21.06, 120.0, 170.0])
def test_drop_solver_is_the_circular_cap_at_bo_zero_and_first_order_in_bo(geometry, theta_deg):
    g, th, r = geometry_of(geometry), math.radians(theta_deg), 1.3
    d0 = drop_shape(th, r, 0.0, geometry)
    assert d0.p_cl == pytest.approx(g.laplace_pressure(1.0, r, th), rel=1e-13)
    assert d0.volume == pytest.approx(g.cap_volume(r, th), rel=1e-12)
    assert d0.apex_height == pytest.approx(float(g.cap_height(0.0, r, th)), rel=1e-12)
    assert d0.lv_area == pytest.approx(g.cap_surface(r, th), rel=1e-12)
    # gravity at fixed r and theta: a lower, smaller drop, by amounts linear in Bo
    eps = 1e-7   # the 170 deg drop is 15 R high: its second order shows from Bo ~ 1e-5
    d1, d2 = drop_shape(th, r, eps, geometry), drop_shape(th, r, 2 * eps, geometry)
    for f in ("apex_height", "volume"):
        s1 = (getattr(d1, f) - getattr(d0, f)) / eps
        s2 = (getattr(d2, f) - getattr(d0, f)) / (2 * eps)
        assert s1 < 0
        assert s2 == pytest.approx(s1, rel=1e-3)


def test_plane_puddle_height_and_the_collocation_resolution():
    """Large plane drops flatten to H = 2 l_c sin(theta / 2) (first integral; 9e-5 off at
    r / l_c = 10); around an axis 48 and 96 Chebyshev intervals agree to round-off at Bo =
    100, the flattest apex allowed."""
    for theta_deg in (21.06, 90.0, 150.0):
        th = math.radians(theta_deg)
        d = drop_shape(th, 1.0, 100.0, "plane")
        assert d.apex_height == pytest.approx(2 / 10 * math.sin(th / 2), rel=2e-4)
        a, a2 = drop_shape(th, 1.0, 100.0, "axisymmetric"), _axisymmetric(th, 1.0, 100.0, None, 96)
        for f in ("apex_height", "volume", "p_cl", "dp_dtheta", "dp_dr"):
            assert getattr(a, f) == pytest.approx(getattr(a2, f), rel=1e-11)


@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("bond", [0.0, 1.0, 10.0])
def test_pressure_derivatives_are_those_of_the_map(geometry, bond):
    """dp_cl/dtheta and dp_cl/dr (implicit function theorem) against central differences."""
    th, r, h = math.radians(60.0), 1.1, 1e-6
    d = drop_shape(th, r, bond, geometry)

    def p(theta, rr):
        return drop_shape(theta, rr, bond, geometry, start=d).p_cl

    fd_th = (p(th + h, r) - p(th - h, r)) / (2 * h)
    fd_r = (p(th, r + h) - p(th, r - h)) / (2 * h)
    assert d.dp_dtheta == pytest.approx(fd_th, rel=1e-6)
    assert d.dp_dr == pytest.approx(fd_r, rel=1e-6)


# -- the coupled model -------------------------------------------------------------------------
@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_bond_zero_is_the_model_of_before_and_small_bond_continues_it(geometry):
    """bond = 0 builds the forms of before (no y_cl, the uniform Laplace pressure) and gives the
    default results bit for bit; Bo = 1e-9, through the drop solver and the hydrostatic load,
    differs by O(Bo) only."""
    default = equilibrium(geometry=geometry, refine_opts=RefineOptions(levels=0, ell_resolution=0))
    zero = _solve(geometry, 0.0, levels=0)
    assert zero._solver.model.names == NUMBERS and zero._solver.model.gravity is None
    for k, v in default.scalars.items():
        if k != "seconds":
            np.testing.assert_equal(zero.scalars[k], v, err_msg=k)   # NaN == NaN too
    tiny = _solve(geometry, 1e-9, levels=0)
    for k in ("theta_L_deg", "r", "ridge_height", "pressure", "apex_height", "lam_SL", "lam_SV",
              "energy", "volume"):
        assert tiny.scalars[k] == pytest.approx(default.scalars[k], rel=1e-7, abs=1e-12), k


@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("bond", [1.0, pytest.param(10.0, marks=pytest.mark.slow)])
def test_vertical_force_balance(geometry, bond):
    """The drop's pressure on the wetted substrate = contact-line pull + the liquid's weight,
    and the vertical reaction of the bonded bottom (the residual on its fixed dofs) = that
    weight (no gravity in the substrate), both to the solver's tolerance."""
    res = _solve(geometry, bond)
    sol, g = res._solver, geometry_of(geometry)
    th, r = math.radians(res.theta_L_deg), res.r
    weight = bond * res.params.surface.gamma_LV * res.volume
    pull = res.params.surface.gamma_LV * math.sin(th) * (2.0 if g.mirrored else 2 * math.pi * r)
    force = sol.model.wet_integrals(sol.gf)["pressure_force"]
    assert force == pytest.approx(pull + weight, rel=1e-9)
    # the residual against the rigid translation (0, 1): the free dofs carry ~0, the fixed
    # bottom its reaction (the bulk and surface terms do not see a translation)
    R = sol.gf.vec.CreateVector()
    sol.model.form.Apply(sol.gf.vec, R)
    w = ng.GridFunction(sol.model.fes)
    w.components[0].Set(ng.CF((0.0, 1.0)))
    reaction = sol.model.mirror * ng.InnerProduct(R, w.vec)
    assert reaction == pytest.approx(weight, rel=1e-7)


@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_outputs_and_newton_with_gravity(geometry):
    """The free surface in the profiles and the NetCDF, the apex on it; Newton with the drop
    solver in the loop needs at most one iteration more per level than without gravity."""
    res, ref = _solve(geometry, 1.0), _solve(geometry, 0.0)
    p = res.profiles
    assert np.max(p["drop_y"]) == pytest.approx(res.apex_height, rel=1e-12)
    assert p["drop_x"][-1] == pytest.approx(res.r, rel=1e-12)
    assert p["drop_y"][-1] == pytest.approx(res.ridge_height, abs=1e-12)
    assert res.apex_height < ref.apex_height and res.pressure > 0
    ds = res.to_xarray()
    assert ds["drop_x"].dims == ("drop_point",) and ds.attrs["bond"] == 1.0
    assert float(ds["volume"]) == res.volume
    assert res.energy_gravity > 0                  # the liquid sits above y = 0
    for a, b in zip(res.levels, ref.levels, strict=True):
        assert a.newton_iterations <= b.newton_iterations + 1


def test_chain_with_gravity_warm_starts_to_the_direct_solve():
    """A stiffness chain under gravity (warm starts through the drop solver's start shape)
    ends where a direct solve on the same levels (and the chain's energy indicator) does."""
    ro = RefineOptions(levels=1, ell_resolution=0, goal="energy")
    ch = chain(ell_ec_values=[0.3, 0.1], bond=1.0, refine_opts=ro)
    assert [p.ell_ec for p in ch.points] == [0.3, 0.1]
    direct = equilibrium(geometry="plane", bond=1.0, refine_opts=ro)
    assert ch.points[-1].theta_L_deg == pytest.approx(direct.theta_L_deg, abs=1e-6)
    assert ch.points[-1].apex_height == pytest.approx(direct.apex_height, rel=1e-6)
    assert ch.points[0].apex_height < direct.apex_height     # softer: the drop sinks deeper


def _rigid(geometry: str, bond: float, ell_ec: float, **kw):
    res = equilibrium(geometry=geometry, bond=bond, ell_ec=ell_ec, **kw)
    theta_Y, lam = res.params.theta_Y_inf_deg, res.params.surface.lam_inf
    return res, sessile_drop(theta_Y, bond=bond, geometry=geometry, half_width=lam)


@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_rigid_limit_at_young_angle(geometry):
    """ell_ec = 1e-4 with theta_L held at theta_Y: the rigid sessile drop at Bo = 10 within
    0.1 % (apex and volume; the substrate's depression makes them 0.06 % larger at 1e-4, ten
    times that at 1e-3: slow test below)."""
    res, o = _rigid(geometry, 10.0, 1e-4, prescribed_angle=21.06,
                    refine_opts=RefineOptions(levels=2, ell_resolution=0))
    assert res.r == pytest.approx(1.0, abs=1e-5)       # the contact line stays at R
    assert res.apex_height == pytest.approx(o.apex_height, rel=1e-3)
    assert res.volume == pytest.approx(o.volume, rel=1e-3)
    assert res.apex_height > o.apex_height and res.volume > o.volume   # ridge and depression


@pytest.mark.slow
@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("bond", [0.1, 1.0, 10.0])
def test_rigid_limit_with_eq_mueq(geometry, bond):
    """ell_ec = 1e-3 with eq:mueq and the default refinement (17 levels at this stiffness):
    theta_L -> theta_Y(lam_inf), apex height and volume within 0.5 % of the rigid drop
    (measured: theta_L 0.03 .. 0.095 deg below, apex and volume within 0.31 %; docs/macro.md)."""
    res, o = _rigid(geometry, bond, 1e-3)
    assert res.theta_L_deg == pytest.approx(res.theta_Y_inf_deg, abs=0.15)
    assert res.apex_height == pytest.approx(o.apex_height, rel=5e-3)
    assert res.volume == pytest.approx(o.volume, rel=5e-3)


# -- bad input ---------------------------------------------------------------------------------
def test_bad_input_names_the_parameter():
    with pytest.raises(ParameterError, match="bond"):
        MacroParams(bond=-1.0)
    with pytest.raises(ParameterError, match="bond"):
        MacroParams(bond=1e3)
    with pytest.raises(ParameterError, match="full_domain"):
        MacroParams(bond=1.0, full_domain=True)
    with pytest.raises(ParameterError, match="theta_L"):
        drop_shape(0.0, 1.0, 1.0, "plane")
    with pytest.raises(ParameterError, match="geometry"):
        drop_shape(1.0, 1.0, 1.0, "sphere")
    from softwet.cli import main

    out = CliRunner().invoke(main, ["macro", "equilibrium", "--levels", "0", "--bond", "-1"])
    assert out.exit_code == 2 and "bond" in out.stderr and "Traceback" not in out.output
