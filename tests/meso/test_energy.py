"""The discrete mesoscopic energy (eq:thinfilm, eq:winklerstretch, eq:stretch) and its derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from softwet.meso.energy import NFIELD, PARAMS, MesoEnergy, banded_to_dense, lam_of
from softwet.meso.params import MesoParams
from softwet.physics import Axisymmetric, Plane, SurfaceEnergies, VanDerWaals

H_A = 0.02
#: symmetric, asymmetric (both signs) and prestretched parameter sets
SURFACES = {
    "default": SurfaceEnergies(),
    "asym_prestretch": SurfaceEnergies(gamma_SV1=1.0, lam_inf=1.2),
    "asym_neg": SurfaceEnergies(gamma_SL1=0.5, gamma_SV1=0.1, theta_Y0=40.0, lam_inf=0.9),
}
ELL = {"default": 0.1, "asym_prestretch": 0.05, "asym_neg": 0.3}


def make_par(name: str) -> dict:
    return MesoParams(surface=SURFACES[name], ell_ec=ELL[name], h_a=H_A).energy_params()


def make_mesh(n: int = 14, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    dx = 0.02 * rng.uniform(0.5, 1.5, n - 1)
    return np.concatenate([[0.1], 0.1 + np.cumsum(dx)])


def make_state(x: np.ndarray, par: dict, seed: int = 1, amp: float = 1.0) -> np.ndarray:
    """Smooth random h (> h_a, within a few h_a), xi and u around the prestretched state."""
    rng = np.random.default_rng(seed)
    t = (x - x[0]) / (x[-1] - x[0])
    c = rng.uniform(-1, 1, (3, 3))
    modes = np.array([np.sin(np.pi * k * t) for k in (1, 2, 3)])
    y = np.zeros((x.size, NFIELD))
    y[:, 0] = par["h_a"] * (1.0 + amp * (1.5 + c[0] @ modes) ** 2)
    y[:, 1] = amp * 0.01 * (c[1] @ modes)
    y[:, 2] = par["du_inf"] * x + amp * 0.005 * (c[2] @ modes)
    return y.ravel()


def steps(y: np.ndarray, par: dict, rel: float) -> np.ndarray:
    """FD step per dof: relative to h_a for h (f varies on the scale h_a), to 1e-2 otherwise."""
    s = np.empty_like(y)
    s[0::NFIELD] = rel * par["h_a"]
    s[1::NFIELD] = rel * 1e-2
    s[2::NFIELD] = rel * 1e-2
    return s


CASES = [(lw, name) for lw in (False, True) for name in SURFACES]
IDS = [f"{'lw' if lw else 'full'}-{name}" for lw, name in CASES]


@pytest.fixture(params=CASES, ids=IDS)
def case(request):
    lw, name = request.param
    par = make_par(name)
    x = make_mesh(seed=list(SURFACES).index(name))
    E = MesoEnergy(x, long_wave=lw)
    return E, par, make_state(x, par, seed=len(name))


def test_gradient_vs_fd_of_energy(case):
    E, par, y = case
    g = E.gradient(y, par)
    s = steps(y, par, 1e-5)
    fd = np.empty_like(y)
    for i in range(y.size):
        d = np.zeros_like(y)
        d[i] = s[i]
        fd[i] = (E.value(y + d, par) - E.value(y - d, par)) / (2 * s[i])
    # step 1e-5 of the dof scale: truncation ~ 1e-10, round-off ~ 1e-16 E / s ~ 1e-9 of |g|max
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(g)))
    G2, _ = E.gradient_and_hessian(y, par)
    np.testing.assert_allclose(G2, g, rtol=1e-13, atol=1e-14 * np.max(np.abs(g)))


@pytest.mark.parametrize("geometry", [Plane(), Axisymmetric()], ids=["plane", "axisymmetric"])
def test_value_and_solid_gradient_are_the_full_ones(case, geometry):
    """value() (the total densities: the integrator's energy test) is the sum of parts(), and
    gradient_solid() (the dissipations D_xi, D_u) the xi and u columns of gradient()."""
    E0, par, y = case
    E = MesoEnergy(E0.x, E0.long_wave, geometry)
    par = {**par, "rho_g": 3.0}  # gravity's nodal density as well
    parts = E.parts(y, par)
    assert parts["grav"] != 0.0
    assert E.value(y, par) == pytest.approx(sum(parts.values()), rel=1e-13)
    G = E.gradient(y, par).reshape(-1, NFIELD)
    np.testing.assert_allclose(E.gradient_solid(y, par), G[:, 1:], rtol=1e-12,
                               atol=1e-13 * np.max(np.abs(G)))


def _fd_hessian(E, y, par, s):
    cols = []
    for i in range(y.size):
        d = np.zeros_like(y)
        d[i] = s[i]
        cols.append((E.gradient(y + d, par) - E.gradient(y - d, par)) / (2 * s[i]))
    return np.array(cols).T


def test_hessian_vs_fd_of_gradient(case):
    E, par, y = case
    _, ab = E.gradient_and_hessian(y, par)
    Hm = banded_to_dense(ab)
    Hfd = _fd_hessian(E, y, par, steps(y, par, 1e-5))
    # truncation ~ 1e-10, round-off ~ 1e-16 |g| / s; 1e-5 of the largest entry leaves a margin
    # while every entry of the analytic band is compared (out-of-band FD entries are exactly 0)
    np.testing.assert_allclose(Hm, Hfd, rtol=1e-5, atol=1e-5 * np.max(np.abs(Hm)))
    np.testing.assert_allclose(Hm, Hm.T, rtol=0, atol=1e-12 * np.max(np.abs(Hm)))


def test_dgradient_in_every_parameter(case):
    E, par, y = case
    for name in PARAMS:
        # f varies on the scale h_a (truncation error ~ (ds/h_a)^2): small step there; the
        # energy is polynomial-like in the other parameters, where round-off dominates
        ds = 1e-6 * par[name] if name == "h_a" else 1e-4 * max(abs(par[name]), 0.1)
        pp, pm = dict(par), dict(par)
        pp[name] += ds
        pm[name] -= ds
        fd = (E.gradient(y, pp) - E.gradient(y, pm)) / (2 * ds)
        an = E.dgradient(y, par, name)
        scale = max(np.max(np.abs(fd)), np.max(np.abs(an)))
        assert scale > 0, name
        # measured errors <= 1e-9 relative (round-off / truncation), 1e-6 leaves a margin
        np.testing.assert_allclose(an, fd, rtol=1e-6, atol=1e-6 * scale, err_msg=name)


def test_dgradient_dilation(case):
    E, par, y = case
    e = 1e-6
    Ep = MesoEnergy((1 + e) * E.x, E.long_wave)
    Em = MesoEnergy((1 - e) * E.x, E.long_wave)
    fd = (Ep.gradient(y, par) - Em.gradient(y, par)) / (2 * e)
    an = E.dgradient_dilation(y, par)
    np.testing.assert_allclose(an, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(an)))


def test_unknown_parameter_name():
    E = MesoEnergy(make_mesh())
    par = make_par("default")
    with pytest.raises(KeyError):
        E.dgradient(make_state(E.x, par), par, "theta_Y0")


# -- physics of the discrete energy ------------------------------------------------------------
def flat_state(x: np.ndarray, par: dict) -> np.ndarray:
    y = np.zeros((x.size, NFIELD))
    y[:, 0] = par["h_a"]
    y[:, 2] = par["du_inf"] * x
    return y.ravel()


@pytest.mark.parametrize("long_wave", [False, True])
@pytest.mark.parametrize("name", list(SURFACES))
def test_flat_prestretched_state_is_solid_vapour(long_wave, name):
    """Per unit length F = gamma_LV + gamma_SL(lam_inf) + f(h_a, lam_inf) = gamma_SV(lam_inf)."""
    s = SURFACES[name]
    par = make_par(name)
    x = make_mesh(20, seed=3)
    E = MesoEnergy(x, long_wave)
    y = flat_state(x, par)
    length = x[-1] - x[0]
    lam = lam_of(np.zeros(x.size - 1), np.diff(y[2::3]) / np.diff(x), long_wave)
    np.testing.assert_allclose(lam, s.lam_inf, rtol=1e-13)
    wp = VanDerWaals(s, H_A)
    parts = E.parts(y, par)
    assert parts["el"] == pytest.approx(0.0, abs=1e-28)
    # sums of O(1) terms over 19 elements: round-off ~ 1e-15
    assert parts["LV"] / length == pytest.approx(s.gamma_LV, rel=1e-13)
    assert parts["SL"] / length == pytest.approx(s.gamma_SL(s.lam_inf), rel=1e-13)
    assert parts["wet"] / length == pytest.approx(wp(H_A, s.lam_inf), rel=1e-13)
    assert E.value(y, par) / length == pytest.approx(s.gamma_SV(s.lam_inf), rel=1e-13)
    # stationary in the interior (every field); only the u ends feel the solid tension
    G = E.gradient(y, par).reshape(-1, NFIELD)
    scale = s.gamma_LV
    assert np.max(np.abs(G[1:-1])) <= 1e-12 * scale
    assert np.max(np.abs(G[:, :2])) <= 1e-12 * scale
    # the end u-rows carry -/+ the solid stress d(lam gamma)/dlam-type term, nonzero unless
    # it vanishes by accident; their sum is zero (no net force on a uniform state)
    assert G[0, 2] == pytest.approx(-G[-1, 2], abs=1e-12)


@pytest.mark.parametrize("name", list(SURFACES))
def test_long_wave_agrees_for_small_slopes(name):
    """m(z) = 1 + z^2/2 vs sqrt(1 + z^2) differ by z^4/8: the energy changes relative to the flat
    state (which are O(slope^2), the flat state being stationary) agree to relative O(slope^2)."""
    par = make_par(name)
    x = make_mesh(30, seed=5)
    t = (x - x[0]) / (x[-1] - x[0])
    bump = np.sin(np.pi * t) ** 2  # vanishes with its slope at both ends
    flat = flat_state(x, par)
    rel = {}
    for amp in (1e-2, 1e-3):
        y = flat.reshape(-1, NFIELD).copy()
        y[:, 0] += amp * H_A * bump
        y[:, 1] += amp * (x[-1] - x[0]) * np.sin(2 * np.pi * t) * bump
        y[:, 2] += 0.3 * amp * (x[-1] - x[0]) * bump
        y = y.ravel()
        dE = {lw: MesoEnergy(x, lw).value(y, par) - MesoEnergy(x, lw).value(flat, par)
              for lw in (False, True)}
        # the metric enters through q = xi' and p + q = (h + xi)'; (m_lw - m)/(m - 1) ~ q^2/4
        q = np.diff(y[1::3]) / np.diff(x)
        pq = q + np.diff(y[0::3]) / np.diff(x)
        slope2 = max(np.max(q**2), np.max(pq**2))
        rel[amp] = abs(dE[True] - dE[False]) / abs(dE[False])
        assert rel[amp] <= slope2, (amp, rel[amp], slope2)
    # and it is O(slope^2): 10x smaller amplitude, ~100x smaller discrepancy
    assert 30 <= rel[1e-2] / rel[1e-3] <= 300


def test_translation_leaves_capillary_parts_unchanged():
    """On a uniform mesh, shifting a compactly supported state by one node permutes the element
    contributions of LV, SL and wet (no explicit x dependence); only the Winkler part sees x."""
    par = make_par("asym_prestretch")
    x = np.linspace(0.0, 0.5, 41)
    E = MesoEnergy(x)
    t = np.clip((x - 0.1) / 0.25, 0, 1)
    bump = np.sin(np.pi * t) ** 2
    y = flat_state(x, par).reshape(-1, NFIELD)
    y[:, 0] += 3 * H_A * bump
    y[:, 1] += 0.01 * bump
    y[:, 2] += 0.005 * bump
    ys = flat_state(x, par).reshape(-1, NFIELD)
    ys[1:, 0] = y[:-1, 0]
    ys[1:, 1] = y[:-1, 1]
    ys[1:, 2] = y[:-1, 2] - par["du_inf"] * x[:-1] + par["du_inf"] * x[1:]
    a, b = E.parts(y.ravel(), par), E.parts(ys.ravel(), par)
    for k in ("LV", "SL", "wet"):
        assert b[k] == pytest.approx(a[k], rel=1e-13), k
    assert b["el"] == pytest.approx(a["el"], rel=1e-12)  # u - du x and xi are shifted too


def test_nodal_weights_are_trapezoidal():
    x = make_mesh(9, seed=7)
    w = Plane().nodal_weights(x)
    assert w.sum() == pytest.approx(x[-1] - x[0], rel=1e-14)
    f = 2.0 + 3.0 * x  # trapezoid is exact for linear functions
    assert np.dot(w, f) == pytest.approx(2.0 * (x[-1] - x[0]) + 1.5 * (x[-1] ** 2 - x[0] ** 2),
                                         rel=1e-13)


def test_lam_of_matches_stretch_definition():
    q = np.array([0.0, 0.1, -0.3])
    v = np.array([0.0, 0.2, -0.1])
    np.testing.assert_allclose(lam_of(q, v, False), np.sqrt(1 + q**2) / (1 - v), rtol=1e-15)
    np.testing.assert_allclose(lam_of(q, v, True), (1 + q**2 / 2) / (1 - v), rtol=1e-15)


def test_pull_back_is_dx_Bt_g_and_dx_Bt_H_B(case):
    # the element maps applied by the structure of B (differences, selections) against B
    # itself: locals (h', xi', u', h_a, h_b) = B (h, xi, u at node a, then at node b)
    E, _, _ = case
    ne = E.n - 1
    rng = np.random.default_rng(3)
    g, he = list(rng.standard_normal((5, ne))), list(rng.standard_normal((25, ne)))
    B = np.zeros((ne, 5, 2 * NFIELD))
    for k in range(NFIELD):
        B[:, k, k], B[:, k, NFIELD + k] = -1 / E.dx, 1 / E.dx
    B[:, 3, 0] = B[:, 4, NFIELD] = 1.0
    H = np.array(he).reshape(5, 5, ne).transpose(2, 0, 1)
    K = E.dx[:, None, None] * np.einsum("eki,ekl,elj->eij", B, H, B)
    np.testing.assert_allclose(E._pull_back2(he).transpose(2, 0, 1), K, rtol=1e-12,
                               atol=1e-13 * np.abs(K).max())
    el = E.dx[:, None] * np.einsum("ek,eki->ei", np.array(g).T, B)
    np.testing.assert_allclose(E._pull_back(g).T, el, rtol=1e-12, atol=1e-13 * np.abs(el).max())
