"""The geometry seam's formulas against direct integration (plane and axisymmetric)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from softwet.errors import ParameterError
from softwet.physics.geometry import Axisymmetric, Plane, geometry

GEOMS = [Plane(), Axisymmetric()]


@pytest.mark.parametrize("geom", GEOMS, ids=lambda g: g.name)
@pytest.mark.parametrize("theta_deg", [20.0, 90.0, 140.0])
def test_cap_volume_and_surface_integrate_the_cap(geom, theta_deg):
    th, r = math.radians(theta_deg), 0.7
    vol = quad(lambda s: geom.cap_height(np.array(s), r, th) * geom.measure(s), 0, r)[0]
    rho = r / math.sin(th)
    # the arc from the apex to the contact line: s = rho sin(phi), ds along it = rho dphi
    arc = quad(lambda p: geom.measure(rho * math.sin(p)) * rho, 0, th)[0]
    if geom.name == "plane":   # the half-domain integrals: the cap is symmetric
        vol, arc = 2 * vol, 2 * arc
    if theta_deg <= 90:        # beyond, the cap overhangs its base: no height function
        assert geom.cap_volume(r, th) == pytest.approx(vol, rel=1e-10)
    assert geom.cap_surface(r, th) == pytest.approx(arc, rel=1e-10)
    assert geom.cap_half_width(geom.cap_volume(r, th), th) == pytest.approx(r, rel=1e-12)


@pytest.mark.parametrize("geom", GEOMS, ids=lambda g: g.name)
def test_laplace_pressure_is_the_work_of_the_surface_on_the_volume(geom):
    """Laplace's law as virtual work, gamma dA = dP dV, varying the angle at a fixed base."""
    th, r, d = 0.6, 1.0, 1e-6
    dA = geom.cap_surface(r, th + d) - geom.cap_surface(r, th - d)
    dV = geom.cap_volume(r, th + d) - geom.cap_volume(r, th - d)
    assert geom.laplace_pressure(1.0, r, th) == pytest.approx(dA / dV, rel=1e-7)


def test_plane_nodal_weights_integrate_linear_interpolants_exactly():
    geom = Plane()
    x = np.sort(np.random.default_rng(0).uniform(0, 2, 40))
    h = np.sin(3 * x) + 2
    exact = sum(quad(lambda s, i=i: (h[i] + (h[i + 1] - h[i]) * (s - x[i]) / (x[i + 1] - x[i]))
                     * geom.measure(s), x[i], x[i + 1])[0] for i in range(x.size - 1))
    assert np.dot(geom.nodal_weights(x), h) == pytest.approx(exact, rel=1e-12)


def test_axisymmetric_nodal_weights_are_the_annuli_between_midpoints():
    """Each node's weight is the exact area of its dual cell on the disc (the trapezoid's dual
    cells in the plane); sum(w h) is second order for smooth h."""
    geom = Axisymmetric()
    x = np.concatenate([[0.0], np.sort(np.random.default_rng(0).uniform(0, 2, 39))])
    m = np.concatenate([[0.0], (x[1:] + x[:-1]) / 2, [x[-1]]])
    np.testing.assert_allclose(geom.nodal_weights(x), math.pi * np.diff(m**2), rtol=1e-13)
    errors = []
    for n in (101, 201):
        xs = np.linspace(0, 2, n)
        errors.append(abs(np.dot(geom.nodal_weights(xs), np.cos(xs))
                          - quad(lambda s: np.cos(s) * geom.measure(s), 0, 2)[0]))
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_axisymmetric_invariants_of_an_equibiaxial_stretch():
    """A surface stretch lam in every direction of the plane and lam^-2 across: J = 1, I_1 - 3 =
    2 lam^2 + lam^-4 - 3; the hoop stretch is x / X and the area stretch lam_s x / X."""
    import ngsolve as ng  # the CoefficientFunction algebra the models use

    lam = 1.2
    F = ng.CF((lam, 0, 0, lam**-2), dims=(2, 2))
    X, x = 0.5, 0.5 * lam
    i1, det = Axisymmetric().bulk_invariants(F, X, x, ng)
    mesh = ng.Mesh(ng.unit_square.GenerateMesh(maxh=0.5))
    assert i1(mesh(0.3, 0.3)) == pytest.approx(2 * lam**2 + lam**-4 - 3, rel=1e-14)
    assert det(mesh(0.3, 0.3)) == pytest.approx(1.0, rel=1e-14)
    assert Axisymmetric().area_stretch(1.1, X, x) == pytest.approx(1.1 * lam)


def test_geometries_by_name_and_the_mesoscopic_refusal():
    assert geometry("axisymmetric") == Axisymmetric() and geometry(Plane()) == Plane()
    with pytest.raises(ParameterError, match="geometry"):
        geometry("spherical")
    from softwet.meso import MesoParams

    assert MesoParams(geometry="axisymmetric").J_inf == 1.0  # supported (issue 13)
    with pytest.raises(ParameterError, match="full_domain"):  # the domain ends at the axis
        MesoParams(geometry="axisymmetric", full_domain=True)


@pytest.mark.parametrize("geom", GEOMS, ids=lambda g: g.name)
def test_element_quadrature_is_the_share_of_the_nodal_weights(geom):
    """dx element_average summed over the elements is nodal_weights; dx element_measure the
    integral of the measure over the element; both weights of degree ``dimension`` in x."""
    x = np.sort(np.random.default_rng(1).uniform(0, 2, 30))
    h = np.cos(2 * x) + 2
    a, b = x[:-1], x[1:]
    assert np.sum((b - a) * geom.element_average(h[:-1], h[1:], a, b)) == pytest.approx(
        np.dot(geom.nodal_weights(x), h), rel=1e-13)
    one = np.ones_like(a)
    np.testing.assert_allclose((b - a) * geom.element_average(one, one, a, b),
                               (b - a) * geom.element_measure(a, b), rtol=1e-13)
    exact = [quad(geom.measure, lo, hi)[0] for lo, hi in zip(a, b, strict=True)]
    np.testing.assert_allclose((b - a) * geom.element_measure(a, b), exact, rtol=1e-12)
    np.testing.assert_allclose(geom.nodal_weights(1.3 * x),
                               1.3**geom.dimension * geom.nodal_weights(x), rtol=1e-13)
