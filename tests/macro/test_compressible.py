"""The compressible neo-Hookean substrate (issue 14, ``poisson``) and its linear-elastic oracle
(macro/linear.py, ``surface_compliance``): limits of the compliance fixed by theory, the
prestretched state, the neo-Hookean linear limit against the oracle, and the vertical surface
displacement of an asymmetric Shuttleworth pull on a compressible substrate.

The deep comparisons are in the slow suite (python -m pytest -m slow)."""

from __future__ import annotations

import math

import ngsolve as ng
import numpy as np
import pytest
from scipy.optimize import brentq

from softwet.errors import ParameterError
from softwet.macro import MacroParams, RefineOptions, equilibrium
from softwet.macro.linear import LinearCylinder, LinearLayer, surface_compliance
from softwet.macro.mesh import structured_mesh
from softwet.macro.model import MacroModel, energy_densities
from softwet.physics.geometry import geometry

G, H, GS = 100.0, 8.0, 10.0


def _c0(k: np.ndarray, G: float, H: float, gamma_s: float) -> np.ndarray:
    """Style et al.'s incompressible clamped-layer kernel with the tension in series."""
    h = k * H
    c0 = (np.sinh(2 * h) - 2 * h) / (2 * G * k * (np.cosh(2 * h) + 1 + 2 * h**2))
    return 1.0 / (1.0 / c0 + gamma_s * k**2)


# -- the oracle's per-mode compliance --------------------------------------------------------------
def test_incompressible_limit_is_the_stream_function_and_c0():
    k = np.geomspace(1e-4, 1e4, 41) / H
    C = surface_compliance(k, G, H, 0.5, GS)
    old = LinearLayer(G, 2 * H, H, GS).mode_response(k)
    assert np.max(np.abs(C[:, 0, 0] / old - 1)) < 1e-12
    moderate = (k * H > 0.05) & (k * H < 20)
    assert np.max(np.abs(C[moderate, 0, 0] / _c0(k[moderate], G, H, GS) - 1)) < 1e-10
    # continuous as nu -> 1/2: the mixed entries of the system have no 1 / (1 - 2 nu)
    for eps in (1e-4, 1e-6):
        near = surface_compliance(k, G, H, 0.5 - eps, GS)
        assert np.max(np.abs(near - C) / np.abs(C).max(axis=(1, 2))[:, None, None]) < 10 * eps


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45, 0.5])
def test_half_space_is_boussinesq_and_cerruti(nu):
    """Deep layer (kH >= 40): the plane-strain line-load (Flamant-Boussinesq, Cerruti) values per
    mode, xi/f = U/tau = (1 - nu) / (G k), xi/tau = U/f = (1 - 2 nu) / (2 G k), and with a
    surface tension, g = gamma_s k / G, the denominators 1 + g (1 - nu)."""
    k = np.geomspace(40, 4e5, 9) / H
    for gs in (0.0, GS):
        C = surface_compliance(k, G, H, nu, gs)
        g = gs * k / G
        den = G * k * (1 + g * (1 - nu))
        np.testing.assert_allclose(C[:, 0, 0], (1 - nu) / den, rtol=1e-12)
        np.testing.assert_allclose(C[:, 0, 1], (1 - 2 * nu) / (2 * den), rtol=1e-12, atol=1e-30)
        np.testing.assert_allclose(C[:, 1, 0], C[:, 0, 1], rtol=1e-12, atol=1e-30)
        np.testing.assert_allclose(C[:, 1, 1], (1 - nu + g * (3 - 4 * nu) / 4) / den,
                                   rtol=1e-12)


def test_reciprocity_cross_term_and_thin_layer():
    """Betti: the matrix is symmetric at every depth; the half-space cross term is proportional
    to 1 - 2 nu; a thin layer is in uniaxial strain (xi/f -> H (1 - 2 nu) / (2 G (1 - nu))) and
    simple shear (U/tau -> H / G), with relative accuracy down to kH = 1e-5."""
    k = np.geomspace(1e-5, 1e3, 33) / H
    for nu in (0.0, 0.2, 0.4, 0.49):
        C = surface_compliance(k, G, H, nu, GS)
        assert np.max(np.abs(C[:, 0, 1] - C[:, 1, 0]) / np.abs(C).max(axis=(1, 2))) < 1e-12
        deep = surface_compliance(np.array([50.0]), G, H, nu)[0, 0, 1]
        assert deep * 2 * G * 50.0 == pytest.approx(1 - 2 * nu, rel=1e-12)
        kt = np.array([1e-5, 1e-4]) / H
        thin = surface_compliance(kt, G, H, nu)
        np.testing.assert_allclose(thin[:, 0, 0], H * (1 - 2 * nu) / (2 * G * (1 - nu)),
                                   rtol=1e-6)
        np.testing.assert_allclose(thin[:, 1, 1], H / G, rtol=1e-6)


def test_tangential_coefficients_and_linearity():
    lay = LinearLayer(G, 8.0, H, GS, poisson=0.3)
    k, tau = lay.tangential_coefficients(1.0, gamma_LV=2.0, theta_deg=60.0, n_modes=5,
                                         surface_pull=0.5)
    # outward force 0.5 - 2 cos 60 = -0.5 at X = +R (inward), mirrored at -R
    np.testing.assert_allclose(tau, (2 / 8.0) * 2 * (-0.5) * np.sin(k))
    X = np.array([0.0, 0.5, 1.5])
    a = lay.surface_displacement(X, 1.0, surface_pull=0.3)
    b = lay.surface_displacement(X, 1.0, surface_pull=0.0)
    c = lay.surface_displacement(X, 1.0, surface_pull=0.6)
    np.testing.assert_allclose(c - b, 2 * (a - b), rtol=1e-10)
    # None: the vertical loads alone (the oracle before issue 14)
    np.testing.assert_allclose(lay.surface_displacement(X, 1.0),
                               lay.surface_displacement(X, 1.0, surface_pull=0.0), rtol=1e-12)
    assert np.max(np.abs(a - b)) > 1e-5       # the tangential pull moves the surface


# -- the neo-Hookean substrate ---------------------------------------------------------------------
@pytest.mark.parametrize("geom", ["plane", "axisymmetric"])
@pytest.mark.parametrize("nu", [0.0, 0.3])
def test_prestretched_state_is_a_solution(geom, nu):
    """x = lam X, y = t Y with t from sigma_zz = 0 (an independent root of P_zz(t) = 0 of the
    eliminated energy) is an equilibrium of the flat substrate: zero residual, while the
    incompressible thickness stretch is not one."""
    lam = 1.2
    a = lam if geom == "plane" else lam**2
    Lp = G / (1 - 2 * nu)

    def p_zz(t):   # first Piola normal stress of G/2 (I1 - 3) - G (J - 1) + Lp/2 (J - 1)^2
        J = a * t
        return G * t - (G - Lp * (J - 1)) * a

    t_root = brentq(p_zz, 0.1, 2.0, xtol=1e-15)
    area, t = geometry(geom).prestretch(lam, nu)
    assert area == pytest.approx(a, rel=1e-15) and t == pytest.approx(t_root, rel=1e-13)
    prm = MacroParams().with_(lam_inf=lam, poisson=nu, geometry=geom, gamma_SV1=1.0, ell_ec=0.01)
    extent = 2 * prm.geom.substrate_extent(prm.width)
    model = MacroModel(structured_mesh(extent, prm.depth, 24, False), prm)
    gf = ng.GridFunction(model.fes)
    model.homogeneous_state(gf)
    trial = model.fes.TrialFunction()
    W, _, e_dry = energy_densities(trial[0], trial[1], prm, model.G, model.gamma_SV1)
    form = ng.BilinearForm(model.fes)
    form += ng.Variation(W * ng.dx)
    form += ng.Variation(e_dry * ng.ds("wet|dry"))    # the flat substrate without drop
    free = np.array(list(model.fes.FreeDofs()), dtype=bool)

    def residual() -> float:
        r = gf.vec.CreateVector()
        form.Apply(gf.vec, r)
        return float(np.max(np.abs(r.FV().NumPy()[free])))

    assert residual() < 1e-9 * model.G.Get()
    gf.components[0].Set(ng.CF(((lam - 1) * ng.x, (1 / a - 1) * ng.y)))
    assert residual() > 1e-3 * model.G.Get()


@pytest.mark.parametrize("geom", ["plane", "axisymmetric"])
@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45])
def test_small_strain_energy_has_the_lame_constants(geom, nu):
    """energy_densities at a homogeneous small strain, p at its stationary value
    G - Lambda' (J - 1): W = G eps:eps + lambda/2 (tr eps)^2 with lambda = 2 G nu / (1 - 2 nu), in
    plane strain (eps of a general 2x2 gradient) and in 3D (axisymmetric: eps = diag(a, b, a))."""
    e = 1e-5
    prm = MacroParams().with_(poisson=nu, geometry=geom, ell_ec=0.01)
    mesh = structured_mesh(4.0, 1.0, 8, False)
    fes_u, fes_p = ng.VectorH1(mesh, order=2), ng.H1(mesh, order=1)
    u, p = ng.GridFunction(fes_u), ng.GridFunction(fes_p)
    a_, b_, c_, d_ = 0.3, -0.7, 0.4, 0.2
    if geom == "plane":
        grad = np.array([[a_, c_], [d_, b_]]) * e
        u.Set(ng.CF((grad[0, 0] * ng.x + grad[0, 1] * ng.y, grad[1, 0] * ng.x + grad[1, 1] * ng.y)))
        J = np.linalg.det(np.eye(2) + grad)
        sym = (grad + grad.T) / 2
        eps_eps, tr = float(np.sum(sym * sym)), float(np.trace(sym))
    else:   # u_r = e a r, u_z = e b z: the hoop strain is e a too
        u.Set(ng.CF((e * a_ * ng.x, e * b_ * ng.y)))
        J = (1 + e * a_) ** 2 * (1 + e * b_)
        eps_eps, tr = e**2 * (2 * a_**2 + b_**2), e * (2 * a_ + b_)
    p.Set(G - G / (1 - 2 * nu) * (J - 1))
    W, _, _ = energy_densities(u, p, prm, G)
    meas = prm.geom.measure(ng.x, ng)
    mean = ng.Integrate(W, mesh, order=4) / ng.Integrate(ng.CF(1.0) * meas, mesh, order=4)
    lame = 2 * G * nu / (1 - 2 * nu)
    assert mean == pytest.approx(G * eps_eps + lame / 2 * tr**2, rel=1e-3)


def test_poisson_is_recorded_and_refused_outside_its_range():
    assert MacroParams().poisson == 0.5
    assert MacroParams().with_(poisson=0.3).flat()["poisson"] == 0.3
    for bad in (-0.1, 0.51, math.nan):
        with pytest.raises(ParameterError, match="poisson"):
            MacroParams().with_(poisson=bad)
        with pytest.raises(ParameterError, match="poisson"):
            LinearLayer(G, 8.0, H, poisson=bad)
        with pytest.raises(ParameterError, match="poisson"):
            surface_compliance(1.0, G, H, poisson=bad)
    with pytest.raises(ParameterError, match="poisson"):
        geometry("plane").prestretch(1.2, 0.7)


@pytest.mark.parametrize("command", ["equilibrium", "chain"])
def test_poisson_option_reaches_the_params(monkeypatch, command):
    """--poisson follows from the field (param(...)): offered by both commands, passed on,
    refused outside [0, 1/2] with the parameter named."""
    from click.testing import CliRunner

    import softwet.macro as macro
    from softwet.cli import main
    from softwet.errors import ConvergenceError

    seen: dict[str, object] = {}

    def fake(**kw: object) -> None:
        seen.update(kw)
        raise ConvergenceError("stop here")

    monkeypatch.setattr(macro, command, fake)
    runner = CliRunner()
    assert "--poisson" in runner.invoke(main, ["macro", command, "--help"]).stdout
    res = runner.invoke(main, ["macro", command, "--poisson", "0.3"])
    assert "stop here" in res.stderr and seen["params"].poisson == 0.3
    res = runner.invoke(main, ["macro", command, "--poisson", "0.7"])
    assert res.exit_code != 0 and "poisson" in res.output + res.stderr


def _linear_limit(geom: str, nu: float, levels: int):
    """Constant equal tensions, 90 deg, gamma_LV / G = 0.01 (the incompressible tests' setup)."""
    res = equilibrium(geometry=geom, refine_opts=RefineOptions(levels=levels, ell_resolution=0),
                      ell_ec=0.01, theta_Y0=90.0, gamma_SL0=GS, gamma_SL1=0.0, gamma_SV1=0.0,
                      prescribed_angle=90.0, poisson=nu)
    p = res.profiles
    if geom == "plane":
        oracle = LinearLayer(G, 8.0, H, GS, poisson=nu)
    else:
        oracle = LinearCylinder(G, 8.0, H, GS, poisson=nu)
    return res, p, oracle.surface_displacement(p["X"], 1.0)


def test_linear_limit_of_a_compressible_layer():
    """nu = 0.3 in the plane at 2 levels: xi within 2% of max |xi| of the compressible oracle,
    which differs from the incompressible one by more than that (the test can fail)."""
    res, p, xi_lin = _linear_limit("plane", 0.3, 2)
    scale = np.max(np.abs(xi_lin))
    assert np.max(np.abs(p["xi"] - xi_lin)) < 0.02 * scale
    incompressible = LinearLayer(G, 8.0, H, GS).surface_displacement(p["X"], 1.0)
    assert np.max(np.abs(p["xi"] - incompressible)) > 0.1 * scale
    assert res.params.poisson == 0.3 and res.to_xarray().attrs["poisson"] == 0.3


@pytest.mark.slow
@pytest.mark.parametrize("geom, levels", [("plane", 4), ("axisymmetric", 2)])
@pytest.mark.parametrize("nu", [0.45, 0.3, 0.0])
def test_linear_limit_matches_the_compressible_oracle(geom, levels, nu):
    """Issue 14: within 2% of max |xi| for nu = 0.45, 0.3, 0 in the plane and around an axis
    (measured 0.15-0.6% plane, 0.13-0.95% around an axis, docs/macro.md)."""
    _, p, xi_lin = _linear_limit(geom, nu, levels)
    assert np.max(np.abs(p["xi"] - xi_lin)) < 0.02 * np.max(np.abs(xi_lin))


def test_nu_one_half_is_the_incompressible_model():
    """poisson = 1/2 leaves the forms untouched (the default, bit for bit); just below it the
    mixed form converges to that model without locking."""
    kw = dict(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2,
              refine_opts=RefineOptions(levels=0, ell_resolution=0))
    default, half, near = equilibrium(**kw), equilibrium(poisson=0.5, **kw), \
        equilibrium(poisson=0.5 - 1e-8, **kw)
    for name in ("theta_L_deg", "ridge_height", "lam_SL", "lam_SV", "energy"):
        assert getattr(half, name) == getattr(default, name), name
        assert getattr(near, name) == pytest.approx(getattr(default, name), rel=1e-6, abs=1e-9)
    np.testing.assert_array_equal(half.profiles["xi"], default.profiles["xi"])
    assert abs(default.substrate_area_change) < 1e-8


# -- Shuttleworth meets compressibility ------------------------------------------------------------
def _asymmetry_displacement(geom: str, nu: float, eps: float = 0.005, delta: float = 1.0):
    """The vertical surface displacement caused by an asymmetric Shuttleworth effect: gamma_SV^1 =
    delta, gamma_SL^1 = 0 minus gamma_SV^1 = gamma_SL^1 = 0 on the same mesh, at lam_inf = 1 + eps,
    90 deg, gamma_SL^0 = gamma_SV^0 = 10, G = 100 and a weak drop (gamma_LV = 0.01, so that the
    drop's own load does not couple to the pull); and the oracle's response to the outward
    force T = Upsilon_SV(J_inf) - Upsilon_SL(J_inf) per unit length of the contact line(s)."""
    gLV, lam = 0.01, 1 + eps
    levels = 3 if geom == "plane" else 2
    res = equilibrium(geometry=geom, refine_opts=RefineOptions(levels=levels, ell_resolution=0),
                      ell_ec=gLV / G, gamma_LV=gLV, theta_Y0=90.0, gamma_SL0=GS, gamma_SL1=0.0,
                      gamma_SV1=delta, prescribed_angle=90.0, poisson=nu, lam_inf=lam)
    solver = res._solver
    solver.model.gamma_SV1.Set(0.0)      # the symmetric case on the same mesh
    solver.solve(gLV / G)
    d_xi = res.profiles["xi"] - solver.profiles()["xi"]
    s, J = res.params.surface, res.params.J_inf
    T = float(s.Upsilon_SV(J) - s.Upsilon_SL(J))
    # eq:surftens with eq:rheology written out: Upsilon = gamma^0 + gamma^1 (2 (J - 1) - ln J)
    assert T == pytest.approx(delta * (2 * (J - 1) - math.log(J)), rel=1e-9)
    if geom == "plane":
        lay = LinearLayer(G, 8.0, H, GS, poisson=nu)
    else:
        lay = LinearCylinder(G, 8.0, H, GS, poisson=nu)
    X = res.profiles["X"]
    lin = (lay.surface_displacement(X, 1.0, gamma_LV=gLV, surface_pull=T)
           - lay.surface_displacement(X, 1.0, gamma_LV=gLV, surface_pull=0.0))
    return X, d_xi, lin


@pytest.mark.slow
@pytest.mark.parametrize("geom", ["plane", "axisymmetric"])
def test_an_asymmetric_shuttleworth_pull_moves_a_compressible_surface_vertically(geom):
    """The pull T ~ (gamma_SV^1 - gamma_SL^1) (J_inf - 1) at the contact line raises the surface
    inside and lowers it outside by ~ (1 - 2 nu) T / (2 G) (Cerruti). Neo-Hookean against the
    oracle, relative to the nu = 0 response (measured plane / axisymmetric): within 4% beyond
    0.1 R of the contact line (nu = 0: 2.1 / 2.1%, nu = 0.3: 2.6 / 1.3%; the prestretch's
    initial stress, about 3 (lam_inf - 1), is not in the oracle), within 10% next to it
    (4.7 / 3.8%, 7.6 / 3.9%: the dry side's surface elasticity, Upsilon' = gamma_SV^1 (2 - 1/J),
    spreads the pull over ~ gamma_SV^1 / G there); the step from the centre to the far field in
    the oracle's ratio (nu = 0.3 over nu = 0: 0.407 / 0.406 against 0.409 / 0.411); at nu = 1/2
    nothing of it (the step 0.6 / 1.3% of the nu = 0 step)."""
    runs = {nu: _asymmetry_displacement(geom, nu) for nu in (0.0, 0.3, 0.5)}
    X, d0, lin0 = runs[0.0]
    scale = np.max(np.abs(lin0))
    assert scale > 1e-5                                   # (1 - 2 nu) T / (2 G) ~ 2.5e-5
    away = np.abs(X - 1.0) > 0.1
    far = np.argmax(X)
    steps = {}
    for nu, (_, d, lin) in runs.items():
        steps[nu] = (d[0] - d[far], lin[0] - lin[far])
        if nu < 0.5:
            assert np.max(np.abs(d - lin)[away]) < 0.04 * scale, nu
            assert np.max(np.abs(d - lin)) < 0.10 * scale, nu
            assert d[0] > 0 > d[far]                      # up inside, down outside
    ratio_nh, ratio_lin = steps[0.3][0] / steps[0.0][0], steps[0.3][1] / steps[0.0][1]
    assert ratio_nh == pytest.approx(ratio_lin, abs=0.01)
    assert ratio_lin == pytest.approx(1 - 2 * 0.3, abs=0.05)   # half-space: 1 - 2 nu
    d_half = runs[0.5][1]
    assert abs(steps[0.5][0]) < 0.02 * steps[0.0][0]
    assert np.max(np.abs(d_half)[away]) < 0.02 * scale
    assert np.max(np.abs(d_half)) < 0.08 * scale
