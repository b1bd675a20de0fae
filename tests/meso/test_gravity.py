"""Gravity in the mesoscopic model (issue 14): the hydrostatic energy's discrete variations, the
rigid limit against the Young-Laplace oracle (softwet.analysis.sessile), the vertical force
balance, Bo = 0 unchanged, continuation in Bo, and the dynamics (volume, energy decay)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softwet.analysis import sessile_drop
from softwet.errors import ParameterError
from softwet.meso import CONTINUATION, MesoParams, branch, equilibrium
from softwet.meso.energy import NFIELD, MesoEnergy, banded_to_dense
from softwet.meso.evolution import evolve
from softwet.meso.mesh import MeshOptions

GEOMS = ("plane", "axisymmetric")
COARSE = MeshOptions(dx_cl=1.0, growth=0.2)


def _state(geom: str, n: int = 30, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A generic state: a bump of liquid on a wavy substrate, u near the prestretch."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0 if geom == "axisymmetric" else -1.0, 1.0, n)
    x[1:-1] += 0.2 * (x[1] - x[0]) * rng.uniform(-1, 1, n - 2)  # a non-uniform mesh
    h = 0.02 + 0.1 * np.exp(-4 * x**2) + 1e-3 * rng.standard_normal(n)
    xi = 0.01 * np.cos(3 * x) + 1e-3 * rng.standard_normal(n)
    u = 0.1 * x + 0.01 * np.sin(2 * x) * (1 - x**2)
    return x, np.column_stack([h, xi, u]).ravel()


@pytest.mark.parametrize("geom", GEOMS)
def test_hydrostatic_variations_are_the_nodal_formula(geom: str) -> None:
    """The gravity part of the discrete gradient is, node by node, w_i rho g (h_i + xi_i) (the
    hydrostatic pressure at the liquid surface) in h and w_i rho g (h_i - h_a) (the weight of
    the liquid column above the adsorption layer) in xi, nothing in u; the energy part is
    sum w_i rho g [(h_i^2 - h_a^2)/2 + (h_i - h_a) xi_i]."""
    p0 = MesoParams(ell_ec=0.3, h_a=0.01, geometry=geom).with_(lam_inf=1.1)
    p1 = p0.with_(bond=3.0)
    x, y = _state(geom)
    E = MesoEnergy.of(x, p1)
    par0, par1 = p0.energy_params(), p1.energy_params()
    rho_g = 3.0 * p1.surface.gamma_LV
    assert par1["rho_g"] == rho_g and par0["rho_g"] == 0.0
    h, xi = y[0::NFIELD], y[1::NFIELD]
    w = p1.geom.nodal_weights(x)
    dG = (E.gradient(y, par1) - E.gradient(y, par0)).reshape(-1, NFIELD)
    np.testing.assert_allclose(dG[:, 0], w * rho_g * (h + xi), rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(dG[:, 1], w * rho_g * (h - p1.h_a), rtol=1e-10, atol=1e-15)
    assert np.all(dG[:, 2] == 0.0)
    grav = E.parts(y, par1)["grav"]
    assert grav == pytest.approx(float(np.sum(w * rho_g * ((h**2 - p1.h_a**2) / 2
                                                                 + (h - p1.h_a) * xi))), rel=1e-12)
    assert E.parts(y, par0)["grav"] == 0.0


@pytest.mark.parametrize("geom", GEOMS)
def test_gradient_and_hessian_with_gravity_and_a_layer_vs_finite_differences(geom: str) -> None:
    """The generated gradient and banded Hessian of the whole energy with gravity and a thin
    layer's two stiffnesses (kappa_t != kappa) against central differences."""
    p = MesoParams(ell_ec=0.3, h_a=0.01, geometry=geom, bond=5.0, layer_depth=0.2,
                   poisson=0.3).with_(lam_inf=1.1)
    assert p.kappa != p.kappa_t
    x, y = _state(geom, seed=1)
    E, par = MesoEnergy.of(x, p), p.energy_params()
    G, ab = E.gradient_and_hessian(y, par)
    H = banded_to_dense(ab)
    e = 1e-6
    for k in range(y.size):
        dy = np.zeros_like(y)
        dy[k] = e
        g_fd = (E.value(y + dy, par) - E.value(y - dy, par)) / (2 * e)
        assert G[k] == pytest.approx(g_fd, rel=1e-6, abs=1e-8 * np.abs(G).max())
        h_fd = (E.gradient(y + dy, par) - E.gradient(y - dy, par)) / (2 * e)
        assert np.abs(H[:, k] - h_fd).max() < 1e-6 * np.abs(H).max()


@pytest.fixture(scope="module")
def rigid() -> dict:
    """Rigid-limit (ell_ec / r = 1e-3) equilibria at Bo = 0.1, 1, 10 in both geometries."""
    return {(g, bo): equilibrium(ell_ec=1e-3, bond=bo, geometry=g)
            for g in GEOMS for bo in (0.1, 1.0, 10.0)}


@pytest.mark.parametrize("geom", GEOMS)
@pytest.mark.parametrize("bond", [0.1, 1.0, 10.0])
def test_rigid_limit_is_the_sessile_drop(rigid: dict, geom: str, bond: float) -> None:
    """At the meso drop's volume and Young's angle the oracle's apex height agrees within
    0.5 %; at the measured half-width its volume does; the measured angle (the Young-Laplace
    fit) is Young's within 0.1 deg. (Measured: apex within 1.3e-3, volume within 9e-4, theta_L
    within 0.04 deg; at Bo = 0 the axisymmetric offset is already -8.5e-4, O(h_a).)"""
    s = rigid[geom, bond].scalars
    theta = s["theta_Y_inf_deg"]
    at_volume = sessile_drop(theta, bond, geom, volume=s["volume"])
    at_width = sessile_drop(theta, bond, geom, half_width=s["r"])
    assert s["apex_height"] == pytest.approx(at_volume.apex_height, rel=5e-3)
    assert s["volume"] == pytest.approx(at_width.volume, rel=5e-3)
    assert s["r"] == pytest.approx(at_volume.half_width, rel=5e-3)
    assert s["theta_L_deg"] == pytest.approx(theta, abs=0.1)
    # gravity is seen: the cap of that volume is higher, by much more than the model's error
    g, th = rigid[geom, bond].params.geom, math.radians(theta)
    cap = float(g.cap_height(0.0, g.cap_half_width(s["volume"], th), th))
    assert abs(s["apex_height"] - at_volume.apex_height) < 0.3 * (cap - at_volume.apex_height)


@pytest.mark.parametrize("geom", GEOMS)
def test_substrate_carries_the_weight(rigid: dict, geom: str) -> None:
    """Vertical force balance of the discrete energy: the element terms depend on xi through
    its slope only, so the xi equations sum to kappa int xi dA + rho g V = 0 (the Winkler
    foundation carries the liquid's weight), to the solver's tolerance."""
    for bond in (0.1, 1.0, 10.0):
        res = rigid[geom, bond]
        s = res.scalars
        assert res.params.kappa * s["xi_integral"] == pytest.approx(-bond * s["volume"],
                                                                     rel=1e-9)


def test_bo_zero_is_no_gravity() -> None:
    """bond = 0 adds exact zeros: the scalars equal those of the same equilibrium without the
    gravity parameter spelled out (the default), and the hydrostatic energy is 0.0. (Against
    the code before gravity: all scalars and profiles of four equilibria bit for bit, docs.)"""
    a = equilibrium(ell_ec=0.05)
    b = equilibrium(MesoParams(bond=0.0), ell_ec=0.05)
    assert a.scalars == b.scalars and a.scalars["energy_grav"] == 0.0
    assert a.scalars["apex_height"] == pytest.approx(float(np.max(a.h + a.xi)) - a.params.h_a,
                                                     rel=1e-15)


def test_continuation_in_bond() -> None:
    """A branch from Bo = 0 to 2 (an entry of CONTINUATION): the apex falls monotonically and
    its end is the direct equilibrium at Bo = 2."""
    assert not CONTINUATION["bond"].log
    ds = branch(param="bond", start=0.0, stop=2.0, min_points=5, ell_ec=0.05)
    apex = ds["apex_height"].values
    assert ds["bond"].values[-1] == pytest.approx(2.0) and np.all(np.diff(apex) < 0)
    direct = equilibrium(ell_ec=0.05, bond=2.0)
    # on the branch's own (adapted) mesh: measured 2.4e-5 apart, the discretisation error
    assert apex[-1] == pytest.approx(direct.scalars["apex_height"], rel=1e-4)


@pytest.mark.parametrize("geom", GEOMS)
def test_evolve_with_gravity_conserves_volume_and_energy_decays(geom: str) -> None:
    ds = evolve(h_a=5e-3, mesh=COARSE, bond=3.0, geometry=geom, t_end=10.0, snapshots=4)
    v = ds["volume"].values
    assert np.abs(v / v[0] - 1).max() < 1e-12
    e, t, D = (ds[k].values for k in ("step_energy", "step_time", "step_dissipation"))
    assert ds.attrs["energy_increases"] == 0 and np.all(np.diff(e) <= 0)
    # dF/dt = -(D_h + D_xi + D_u), to the trapezoidal rule on the steps (as without gravity)
    assert e[-1] - e[0] == pytest.approx(-np.trapezoid(D, t), rel=1e-3)


@pytest.mark.parametrize("changes, name", [
    (dict(bond=-0.1), "bond"),
    (dict(bond=200.0), "bond"),
    (dict(bond=math.nan), "bond"),
])
def test_bad_gravity_input(changes: dict, name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        MesoParams(**changes)


@pytest.mark.parametrize("geom", GEOMS)
@pytest.mark.parametrize("bond", [0.1, 1.0, 10.0, 100.0])
def test_cold_start_estimate_is_the_sessile_drop(geom: str, bond: float) -> None:
    """The cold start's contact radius and pressure under gravity (gravity_cap, a fixed-step
    integration) are those of the oracle at the drop's volume and Young's angle."""
    from softwet.meso.initial import gravity_cap

    p = MesoParams(bond=bond, geometry=geom)
    r, P = gravity_cap(p)
    drop = sessile_drop(p.theta_Y_inf_deg, bond, geom, volume=p.volume_value)
    tol = 1e-5 if bond <= 10 else 1e-2  # a puddle's flat apex: still well inside a remesh
    assert r == pytest.approx(drop.half_width, rel=tol)
    assert P == pytest.approx(drop.pressure + bond * drop.apex_height, rel=tol)
