"""The linear-elastic layer oracle itself: boundary conditions, known limits, series convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.macro.linear import LinearLayer, cosine_load_coefficients, drop_surface_displacement

G, W, H, GS = 100.0, 8.0, 8.0, 50.0
LAYER = LinearLayer(G=G, width=W, depth=H, gamma_s=GS)


# -- independent cosh/sinh representation (written here, not taken from the module) ----------------
def brief_basis(k: float, Y: float, m: int) -> np.ndarray:
    """m-th Y-derivative of cosh kY, Y cosh kY, sinh kY, Y sinh kY: (Y g)^(m) = Y g^(m) + m g^(m-1)."""

    def g(fun: str, j: int) -> float:
        if j < 0:
            return 0.0
        even = j % 2 == 0
        name = fun if even else ("sinh" if fun == "cosh" else "cosh")
        return k**j * getattr(math, name)(k * Y)

    return np.array([g("cosh", m), Y * g("cosh", m) + m * g("cosh", m - 1),
                     g("sinh", m), Y * g("sinh", m) + m * g("sinh", m - 1)])


def residual(coef: np.ndarray, k: float, Y: float, weights: dict[int, float], rhs: float = 0.0) -> float:
    """sum_m w_m phi^(m)(Y) - rhs, relative to the sum of the magnitudes of all its terms."""
    total, scale = -rhs, abs(rhs)
    for m, w in weights.items():
        terms = w * coef * brief_basis(k, Y, m)
        total += terms.sum()
        scale += np.abs(terms).sum()
    return abs(total) / scale


def closed_form_compliance(k: np.ndarray, G: float, H: float, gamma_s: float) -> np.ndarray:
    """Style et al.'s incompressible clamped-layer kernel, surface tension in series (moderate kH)."""
    h = k * H
    c0 = (np.sinh(2 * h) - 2 * h) / (2 * G * k * (np.cosh(2 * h) + 1 + 2 * h**2))
    return 1.0 / (1.0 / c0 + gamma_s * k**2)


# -- 1. the solved mode satisfies the four conditions ------------------------------------------------
@pytest.mark.parametrize("kH", [1e-2, 0.7, 1.3, 5.0, 500.0])
def test_mode_satisfies_boundary_conditions(kH: float):
    k, f = kH / H, 1.0
    coef = np.array(LAYER.mode_coefficients(k, f_n=f), float)
    xi = -k * (coef @ brief_basis(k, 0.0, 0))
    tol = 1e-12
    assert residual(coef, k, -H, {0: 1.0}) < tol  # phi(-H) = 0
    assert residual(coef, k, -H, {1: 1.0}) < tol  # phi'(-H) = 0
    assert residual(coef, k, 0.0, {2: 1.0, 0: k**2}) < tol  # no surface shear
    # sigma_yy = -P + 2 G dU_y/dY with P = -G (phi''' - k^2 phi')/k, equal to f_n - gamma_s k^2 xi_n
    sigma = {3: G / k, 1: -G * k - 2 * G * k}
    assert residual(coef, k, 0.0, sigma, rhs=f - GS * k**2 * xi) < tol
    assert xi == pytest.approx(LAYER.mode_response(np.array([k]))[0], rel=1e-12)

    # the same from the module's own (bounded) basis, relative to the size of phi in the layer
    Y = np.linspace(-H, 0.0, 2001)
    phi = LAYER.mode_phi(k, Y, f_n=f)
    size = np.abs(phi).max(axis=1)
    assert abs(phi[0, 0]) < 1e-13 * size[0] and abs(phi[1, 0]) < 1e-13 * size[1]
    assert abs(phi[2, -1] + k**2 * phi[0, -1]) < 1e-13 * (size[2] + k**2 * size[0])


@pytest.mark.parametrize("kH", [0.7, 3.0])
def test_mode_phi_derivatives_are_consistent(kH: float):
    """The module's derivative tables agree with finite differences (both bases, kH < 1 and > 1)."""
    k = kH / H
    step = 1e-4 / k
    Y = np.linspace(-0.9 * H, -0.1 * H, 9)
    for j in range(3):
        fd = (LAYER.mode_phi(k, Y + step)[j] - LAYER.mode_phi(k, Y - step)[j]) / (2 * step)
        exact = LAYER.mode_phi(k, Y)[j + 1]
        assert np.max(np.abs(fd - exact)) < 1e-6 * np.max(np.abs(exact))


def test_naive_cosh_sinh_solve_agrees():
    """At moderate kH the textbook 4x4 solve in the cosh/sinh basis gives the same compliance."""
    for kH in (0.3, 2.0, 10.0):
        k = kH / H
        M = np.array([brief_basis(k, -H, 0), brief_basis(k, -H, 1),
                      brief_basis(k, 0.0, 2) + k**2 * brief_basis(k, 0.0, 0),
                      G * (brief_basis(k, 0.0, 3) / k - 3 * k * brief_basis(k, 0.0, 1))
                      - GS * k**3 * brief_basis(k, 0.0, 0)])
        coef = np.linalg.solve(M, [0.0, 0.0, 0.0, 1.0])
        naive = -k * coef @ brief_basis(k, 0.0, 0)
        assert LAYER.mode_response(np.array([k]))[0] == pytest.approx(naive, rel=1e-11)


def test_matches_closed_form_kernel_and_upward_sign():
    for layer in (LAYER, LinearLayer(G=G, width=W, depth=H)):
        k = np.logspace(-1.5, 1.5, 41) / H
        c = layer.mode_response(k)
        np.testing.assert_allclose(c, closed_form_compliance(k, G, H, layer.gamma_s), rtol=1e-12)
        assert np.all(layer.mode_response(np.logspace(-8, 6, 50)) > 0)  # f_n > 0 lifts the surface
    assert LAYER.mode_phi(1.0, np.array([0.0]), f_n=1.0)[0, 0] < 0  # xi = -k phi(0) > 0


# -- 2. half-space limit --------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma_s", [0.0, GS])
def test_half_space_limit(gamma_s: float):
    layer = LinearLayer(G=G, width=W, depth=H, gamma_s=gamma_s)
    k = np.array([50.0 / H, 1e3, 1e5])  # kH = 50 and far beyond (k ~ 1e5: no overflow, full accuracy)
    np.testing.assert_allclose(layer.mode_response(k), 1.0 / (2 * G * k + gamma_s * k**2), rtol=1e-10)


# -- 3. thin-layer (lubrication) limit --------------------------------------------------------------
def test_thin_layer_limit():
    """Thin clamped layer with a shear-free top: G U_x'' = dP/dX, U_x(-H) = 0, U_x'(0) = 0 gives the
    flux q = -H^3 P_X / (3 G), and xi = -q_X with P = -f: xi_n / f_n = H^3 k^2 / (3 G). The kernel's
    expansion sinh 2h - 2h = 4h^3/3 (1 + h^2/5), cosh 2h + 1 + 2h^2 = 2 (1 + 2h^2) gives the next term,
    a factor 1 - 9 h^2 / 5, checked too (so the prefactor 1/3 is not just approximately right)."""
    layer = LinearLayer(G=G, width=W, depth=H)
    for kH in (1e-3, 1e-2):
        k = kH / H
        ratio = layer.mode_response(np.array([k]))[0] / (H**3 * k**2 / (3 * G))
        assert abs(ratio - 1) < 2e-4
        assert (ratio - 1) / (-9 * kH**2 / 5) == pytest.approx(1.0, rel=1e-3)
    # gamma_s adds in series: 1/c = 3 G/(H^3 k^2) + gamma_s k^2 (kH = 1e-4: still full accuracy)
    k = 1e-4 / H
    expected = 1.0 / (3 * G / (H**3 * k**2) + GS * k**2)
    assert LAYER.mode_response(np.array([k]))[0] == pytest.approx(expected, rel=1e-7)


# -- 4. convergence of the series ----------------------------------------------------------------------
def test_series_converges_like_one_over_n_with_surface_tension():
    """Tail at X = R: sum_{N<n<=2N} (4F/W) cos^2(k_n R) / (gamma_s k_n^2) -> F W / (4 pi^2 gamma_s N)."""
    X = np.concatenate([np.linspace(-W / 2, W / 2, 201), [1.0, -1.0]])
    N = np.array([250, 500, 1000, 2000])
    diff = np.array([np.abs(LAYER.surface_displacement(X, 1.0, n_modes=n)
                            - LAYER.surface_displacement(X, 1.0, n_modes=2 * n)).max() for n in N])
    assert np.all(np.diff(diff) < 0)
    np.testing.assert_allclose(diff[:-1] / diff[1:], 2.0, rtol=0.05)
    assert N[-1] * diff[-1] == pytest.approx(W / (4 * math.pi**2 * GS), rel=0.02)


def test_point_force_diverges_logarithmically_without_surface_tension():
    """gamma_s = 0: each doubling of the modes adds F ln 2 / (2 pi G) at X = R (2D Boussinesq ln)."""
    layer = LinearLayer(G=G, width=W, depth=H)
    xi = [layer.surface_displacement(np.array([1.0]), 1.0, n_modes=n)[0] for n in (1000, 2000, 4000)]
    np.testing.assert_allclose(np.diff(xi), math.log(2) / (2 * math.pi * G), rtol=2e-3)


# -- 5. symmetry and shape of the drop's imprint ------------------------------------------------------
def test_symmetry_and_shape():
    X = np.linspace(-W / 2, W / 2, 401)
    xi = LAYER.surface_displacement(X, 1.0, n_modes=4000)
    np.testing.assert_allclose(xi, xi[::-1], rtol=0, atol=1e-14 * np.abs(xi).max())
    at = LAYER.surface_displacement(np.array([0.0, 1.0]), 1.0, n_modes=4000)
    assert at[1] > 0 > at[0]  # ridge at the contact line, dimple under the Laplace pressure
    same = drop_surface_displacement(X, G=G, width=W, depth=H, R=1.0, gamma_s=GS, n_modes=4000)
    np.testing.assert_array_equal(same, xi)


def test_drop_coefficients_and_linearity():
    k, f = LAYER.drop_coefficients(1.0, gamma_LV=2.0, theta_deg=90.0, n_modes=5)
    np.testing.assert_allclose(k, 2 * np.pi * np.arange(1, 6) / W)
    np.testing.assert_allclose(f, (2 / W) * (4.0 * np.cos(k) - 4.0 * np.sin(k) / k))
    X = np.array([0.0, 0.5, 1.0])
    xi1 = LAYER.surface_displacement(X, 1.0, n_modes=500)
    np.testing.assert_allclose(LAYER.surface_displacement(X, 1.0, gamma_LV=3.0, n_modes=500), 3 * xi1)
    xi30 = LAYER.surface_displacement(X, 1.0, theta_deg=30.0, n_modes=500)
    np.testing.assert_allclose(xi30, 0.5 * xi1)


# -- 6. bad input ----------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, name", [
    ({"G": 0.0}, "G"), ({"G": float("nan")}, "G"), ({"width": -1.0}, "width"),
    ({"depth": 0.0}, "depth"), ({"gamma_s": -1e-3}, "gamma_s"),
])
def test_bad_layer_raises(kwargs: dict, name: str):
    with pytest.raises(ParameterError) as err:
        LinearLayer(**({"G": G, "width": W, "depth": H} | kwargs))
    assert err.value.name == name


@pytest.mark.parametrize("kwargs, name", [
    ({"R": 0.0}, "R"), ({"R": W / 2}, "R"), ({"R": -1.0}, "R"), ({"n_modes": 0}, "n_modes"),
    ({"n_modes": 2.5}, "n_modes"), ({"theta_deg": 200.0}, "theta_deg"), ({"gamma_LV": -1.0}, "gamma_LV"),
])
def test_bad_drop_raises(kwargs: dict, name: str):
    args = {"R": 1.0} | kwargs
    with pytest.raises(ParameterError) as err:
        LAYER.surface_displacement(np.zeros(3), **args)
    assert err.value.name == name
    with pytest.raises(ParameterError):
        drop_surface_displacement(np.zeros(3), G=G, width=W, depth=H, gamma_s=GS, **args)


def test_bad_wavenumber_and_position_raise():
    with pytest.raises(ParameterError) as err:
        LAYER.mode_response(np.array([1.0, -1.0]))
    assert err.value.name == "k"
    with pytest.raises(ParameterError) as err:
        LAYER.surface_displacement(np.array([W]), 1.0)
    assert err.value.name == "X"


def test_unbalanced_load_raises():
    k = np.array([1.0, 2.0])
    cosine_load_coefficients(k, W, 1.0, point_force=1.0, pressure=1.0)  # balanced: fine
    with pytest.raises(ValueError, match="net vertical load"):
        cosine_load_coefficients(k, W, 1.0, point_force=1.0, pressure=1.0 + 1e-9)


# -- the axisymmetric oracle (LinearCylinder) ---------------------------------------------------------
def test_cylinder_series_tends_to_the_hankel_transform_of_a_wide_cylinder():
    """On a wide cylinder the Fourier-Bessel series is a Riemann sum of the Hankel integral
    xi(r) = int c(k) f^(k) J0(k r) k dk, f^ the Hankel transform of the ring force and the
    pressure, computed here by Gauss quadrature (another path to the same solution)."""
    from scipy.special import j0, j1

    from softwet.macro.linear import LinearCylinder

    G, H, gs, R, F = 100.0, 8.0, 10.0, 1.0, 1.0
    W, k_max = 64.0, 300.0
    cyl = LinearCylinder(G, W, H, gs)
    n = int(k_max * W / np.pi)
    r = np.array([0.0, 0.5, 1.5, 3.0])
    series = cyl.surface_displacement(r, R, n_modes=n)
    # 16-point Gauss-Legendre on 600 panels up to the series' last wavenumber (J0(k r) turns
    # over once per 2 pi / r >= 2 in k: 4 panels per turn)
    x, w = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(0.0, cyl.drop_coefficients(R, n_modes=n)[0][-1], 601)
    mid, half = (edges[1:] + edges[:-1]) / 2, np.diff(edges) / 2
    k = (mid[:, None] + half[:, None] * x).ravel()
    wk = (half[:, None] * w).ravel()
    fh = F * R * j0(k * R) - 2 * F * j1(k * R) / k
    hankel = (wk * cyl.mode_response(k) * fh * k) @ j0(np.outer(k, r))
    assert np.max(np.abs(series - hankel)) < 3e-4 * np.max(np.abs(series))
    assert series[0] < 0 < cyl.surface_displacement(np.array([R]), R)[0]  # pressed in, pulled up


def test_cylinder_modes_meet_the_wall_and_the_load_balances():
    from scipy.special import j0, j1

    from softwet.macro.linear import LinearCylinder, bessel_load_coefficients

    cyl = LinearCylinder(G=1.0, radius=8.0, depth=8.0, gamma_s=1.0)
    k, f = cyl.drop_coefficients(1.0, n_modes=50)
    assert np.max(np.abs(j1(k * 8.0))) < 1e-12              # u_r = sigma_rz = 0 at the wall
    # the Dini coefficients of the pressure part against quadrature of int f J0 r dr / weight
    r = np.linspace(0.0, 1.0, 20001)
    quadr = [np.trapezoid(-2.0 * j0(kk * r) * r, r) for kk in k[:5]]
    mine = bessel_load_coefficients(k[:5], 8.0, 1.0, 1.0, 2.0) * 32.0 * j0(k[:5] * 8.0) ** 2
    assert np.allclose(mine - 1.0 * j0(k[:5]), quadr, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="net vertical load"):
        bessel_load_coefficients(k, 8.0, 1.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match="radius"):
        LinearCylinder(G=1.0, radius=-1.0, depth=8.0)
    with pytest.raises(ParameterError, match="R"):
        cyl.drop_coefficients(9.0)
