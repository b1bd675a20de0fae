"""The thin-layer Winkler mapping of the mesoscopic model (issue 14, docs/meso.md "Thin layers
(Winkler mapping)") against an independent oracle: the plane-strain surface compliance of a
bonded elastic layer, solved here per Fourier mode from Navier's equations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from softwet.errors import ParameterError
from softwet.meso import MesoParams, equilibrium
from softwet.meso.params import parameter_derivatives


def layer_compliance(k: float, H: float, G: float, nu: float) -> tuple[float, float]:
    """Surface compliances (normal, tangential) of the layer -H < z < 0 bonded at z = -H, at
    wavenumber k: -w(0) / p under the normal load sigma_zz = -p cos(kx), u(0) / tau under the
    shear sigma_xz = tau sin(kx). Navier's equations (plane strain) for u = U(z) sin(kx),
    w = W(z) cos(kx) have the solutions U = (a1 + a2 z) e^{kz} + (a3 + a4 z) e^{-kz},
    W = (-a1 + (chi / k - z) a2) e^{kz} + (a3 + (chi / k + z) a4) e^{-kz}, chi = 3 - 4 nu
    (Kolosov); the four boundary conditions fix a."""
    chi, lam = 3 - 4 * nu, 2 * G * nu / (1 - 2 * nu)

    def rows(z: float) -> tuple[np.ndarray, ...]:
        e1, e2 = math.exp(k * z), math.exp(-k * z)
        U = np.array([e1, z * e1, e2, z * e2])
        dU = np.array([k * e1, (1 + k * z) * e1, -k * e2, (1 - k * z) * e2])
        W = np.array([-e1, (chi / k - z) * e1, e2, (chi / k + z) * e2])
        dW = np.array([-k * e1, (chi - 1 - k * z) * e1, -k * e2, (1 - chi - k * z) * e2])
        return U, dU, W, dW

    U0, dU0, W0, dW0 = rows(0.0)
    UH, _, WH, _ = rows(-H)
    A = np.array([lam * (k * U0 + dW0) + 2 * G * dW0, G * (dU0 - k * W0), UH, WH])
    normal = np.linalg.solve(A, [-1.0, 0.0, 0.0, 0.0])
    shear = np.linalg.solve(A, [0.0, 1.0, 0.0, 0.0])
    return float(-W0 @ normal), float(U0 @ shear)


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45])
def test_oracle_is_the_half_space_for_short_waves(nu: float) -> None:
    """kH >> 1: Boussinesq's and Cerruti's plane-strain compliance (1 - nu) / (G k)."""
    G, H = 2.0, 0.3
    k = 30 / H
    cn, ct = layer_compliance(k, H, G, nu)
    assert cn == pytest.approx((1 - nu) / (G * k), rel=1e-12)
    assert ct == pytest.approx((1 - nu) / (G * k), rel=1e-12)


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45])
def test_compressible_layer_is_the_long_wave_limit(nu: float) -> None:
    """kappa = (Lambda + 2 G) / H and kappa_t = G / H are 1 / compliance at kH -> 0, with
    G = gamma_LV / ell_ec (ell_ec = gamma_LV / (G R) when a layer is given)."""
    ell, H = 0.5, 0.2
    p = MesoParams(ell_ec=ell, layer_depth=H, poisson=nu)
    cn, ct = layer_compliance(1e-4 / H, H, p.surface.gamma_LV / ell, nu)
    assert p.kappa == pytest.approx(1 / cn, rel=1e-6)
    assert p.kappa_t == pytest.approx(1 / ct, rel=1e-6)


def test_incompressible_layer_is_matched_by_its_point_force_ridge() -> None:
    """nu -> 1/2: the long-wave compliance is H^3 k^2 / (3 G) (no local limit); the kappa
    offered gives the Winkler ridge under a point force F with the tension gamma_LV,
    F / (2 sqrt(kappa gamma_LV)), as high as that compliance's, (F / pi) int C / (1 + gamma_LV
    k^2 C) dk."""
    ell, H, gam = 0.5, 0.2, 1.0
    G = gam / ell
    k = 1e-2 / H
    assert layer_compliance(k, H, G, 0.5 - 1e-10)[0] / k**2 == pytest.approx(H**3 / (3 * G),
                                                                             rel=1e-3)
    p = MesoParams(ell_ec=ell, layer_depth=H)  # poisson = 1/2 by default
    c2 = H**3 / (3 * G)
    ridge = quad(lambda q: c2 * q * q / (1 + gam * c2 * q**4), 0, np.inf)[0] / math.pi
    assert 1 / (2 * math.sqrt(p.kappa * gam)) == pytest.approx(ridge, rel=1e-8)
    assert p.kappa_t == pytest.approx(G / H, rel=1e-15)


def _ridge_ratio(H: float, nu: float, ell: float = 1.0, gam: float = 1.0) -> float:
    """Point-force ridge height with the tension gamma_LV of the exact linear layer over that of
    the mapped Winkler foundation."""
    G = gam / ell
    p = MesoParams(ell_ec=ell, layer_depth=H, poisson=min(nu, 0.5) if nu < 0.49999 else 0.5)

    def f(q: float) -> float:
        c = layer_compliance(q, H, G, nu)[0]
        return c / (1 + gam * q * q * c)

    def half_space(q: float) -> float:  # kH > 30: the layer is a half-space to 1e-26
        c = (1 - nu) / (G * q)
        return c / (1 + gam * q * q * c)

    exact = (quad(f, 1e-9 / H, 30 / H, limit=400)[0] + quad(half_space, 30 / H, np.inf)[0])
    return exact / math.pi * 2 * math.sqrt(p.kappa * gam)


def test_mapping_error_against_the_exact_layer() -> None:
    """The ridge under a point force of the exact linear layer tends to the mapped Winkler
    ridge as H / ell_ec -> 0 (the numbers of docs/meso.md's table): compressible within 0.3 %
    from H = 0.1 ell_ec; incompressible (nu = 1/2 - 1e-7) 7 % low at 0.01, 2.4 % at 0.001."""
    assert abs(_ridge_ratio(0.1, 0.3) - 1) < 3e-3
    assert abs(_ridge_ratio(0.01, 0.0) - 1) < 3e-4
    e2, e3 = (abs(_ridge_ratio(H, 0.5 - 1e-7) - 1) for H in (1e-2, 1e-3))
    assert e3 < 0.03 and e3 < 0.5 * e2


def test_stiffnesses_follow_ell_ec_in_the_continuation() -> None:
    """d log kappa / d log ell_ec: -2 without a layer, -1 for a compressible layer (kappa ~ G),
    -1/2 for the incompressible one (kappa ~ sqrt(G)); kappa_t ~ G: -1 (the homotopy's tangent,
    from energy_parameters' own branch)."""
    for changes, slope, slope_t in ((dict(), -2.0, -2.0),
                                    (dict(layer_depth=0.1, poisson=0.3), -1.0, -1.0),
                                    (dict(layer_depth=0.1), -0.5, -1.0)):
        p = MesoParams(ell_ec=0.2, **changes)
        d = parameter_derivatives("ell_ec", p.physical())
        assert d["kappa"] == pytest.approx(slope * p.kappa, rel=1e-12)
        assert d["kappa_t"] == pytest.approx(slope_t * p.kappa_t, rel=1e-12)


def test_no_layer_is_todays_foundation() -> None:
    p = MesoParams(ell_ec=0.3)
    assert p.kappa == p.kappa_t == p.surface.gamma_LV / 0.3**2


@pytest.mark.parametrize("geom", ["plane", "axisymmetric"])
def test_layer_equilibrium(geom: str) -> None:
    """A soft thin layer (H = 0.05, ell_ec = gamma_LV / G = 1, nu = 0.3) converges and its
    substrate balances the drop's forces (int xi dA = 0 without gravity, sec:mesomodel-summ);
    the stiffer (incompressible-mapped) layer has the lower ridge."""
    soft = equilibrium(ell_ec=1.0, layer_depth=0.05, poisson=0.3, geometry=geom)
    stiff = equilibrium(ell_ec=1.0, layer_depth=0.05, geometry=geom)
    assert stiff.params.kappa > soft.params.kappa
    for res in (soft, stiff):
        s = res.scalars
        assert s["converged"] and abs(s["xi_integral"]) < 1e-9 * s["ridge_height"]
    assert 0 < stiff.scalars["ridge_height"] < soft.scalars["ridge_height"]


@pytest.mark.parametrize("changes, name", [
    (dict(layer_depth=0.0), "layer_depth"),
    (dict(layer_depth=-1.0), "layer_depth"),
    (dict(layer_depth=0.1, poisson=0.6), "poisson"),
    (dict(layer_depth=0.1, poisson=-0.1), "poisson"),
    (dict(poisson=0.3), "poisson"),  # a Poisson ratio without a layer
])
def test_bad_layer_input(changes: dict, name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        MesoParams(**changes)
