"""The Young-Laplace oracle (softwet.analysis.sessile) against what theory fixes: the circular
cap without gravity, the plane and axisymmetric puddle heights, the vertical force balance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softwet.analysis import sessile_drop
from softwet.errors import ParameterError
from softwet.physics import geometry

GEOMS = ("plane", "axisymmetric")


@pytest.mark.parametrize("geom", GEOMS)
@pytest.mark.parametrize("theta", [20.0, 60.0, 120.0])
def test_no_gravity_is_the_circular_cap(geom: str, theta: float) -> None:
    g, t = geometry(geom), math.radians(theta)
    d = sessile_drop(theta, 0.0, geom, half_width=0.7)
    assert d.half_width == pytest.approx(0.7, rel=1e-12)
    assert d.volume == pytest.approx(g.cap_volume(0.7, t), rel=1e-10)
    assert d.apex_height == pytest.approx(float(g.cap_height(0.0, 0.7, t)), rel=1e-10)
    assert d.pressure == pytest.approx(g.laplace_pressure(1.0, 0.7, t), rel=1e-10)
    # the shape: a circle of radius r / sin(theta) through the apex
    rho = 0.7 / math.sin(t)
    assert np.allclose(d.x**2 + (d.z - d.apex_height + rho) ** 2, rho**2, rtol=0, atol=1e-10)


@pytest.mark.parametrize("geom", GEOMS)
def test_small_bond_tends_to_the_cap(geom: str) -> None:
    """The height's change is linear in Bo for Bo -> 0 (a regular perturbation of the cap)."""
    g, t = geometry(geom), math.radians(50.0)
    H0 = float(g.cap_height(0.0, 1.0, t))
    dH = [sessile_drop(50.0, bo, geom).apex_height - H0 for bo in (1e-3, 2e-3)]
    assert dH[0] < 0 and dH[1] / dH[0] == pytest.approx(2.0, rel=2e-3)


@pytest.mark.parametrize("theta", [30.0, 60.0, 150.0])
def test_large_plane_drop_height(theta: float) -> None:
    """The first integral of the plane equation, 1 - cos(theta) = Bo H^2 / 2 on a flat top:
    H = 2 l_c sin(theta / 2), corrections exponentially small in r / l_c."""
    d = sessile_drop(theta, 1e4, "plane")
    assert d.apex_height == pytest.approx(2 * d.capillary_length * math.sin(math.radians(theta)
                                                                               / 2), rel=1e-8)


@pytest.mark.parametrize("theta", [30.0, 60.0])
def test_axisymmetric_puddle_height(theta: float) -> None:
    """Around an axis the edge of a puddle of radius r adds the curvature sin(phi) / r; the first
    integral across the edge with the plane meniscus zeta = 2 l_c sin(phi / 2) gives
    H = 2 l_c sin(theta/2) [1 + (l_c / r) (1 - cos^3(theta/2)) / (3 sin^2(theta/2)) + O(l_c/r)^2]."""
    c, s2 = math.cos(math.radians(theta) / 2), math.sin(math.radians(theta) / 2) ** 2
    for bond in (1e2, 1e4):
        d = sessile_drop(theta, bond, "axisymmetric")
        eps = d.capillary_length / d.half_width
        H_inf = 2 * d.capillary_length * math.sin(math.radians(theta) / 2)
        assert d.apex_height / H_inf - 1 == pytest.approx(eps * (1 - c**3) / (3 * s2),
                                                          abs=0.5 * eps**2)


@pytest.mark.parametrize("geom", GEOMS)
@pytest.mark.parametrize("bond", [0.1, 1.0, 10.0])
def test_vertical_force_balance(geom: str, bond: float) -> None:
    """Pressure on the wetted base = weight + contact-line pull (to the integration tolerance):
    an integrated identity of the shooting, so it checks the volume and height it returns."""
    d = sessile_drop(40.0, bond, geom, half_width=1.3)
    f = d.vertical_forces()
    assert abs(f["residual"]) < 1e-9 * f["pressure"]
    assert f["weight"] > 0 and f["pressure"] > f["pull"]  # the weight is carried by the base


@pytest.mark.parametrize("geom", GEOMS)
def test_volume_and_half_width_are_inverse(geom: str) -> None:
    a = sessile_drop(70.0, 3.0, geom, half_width=1.2)
    b = sessile_drop(70.0, 3.0, geom, volume=a.volume)
    assert b.half_width == pytest.approx(1.2, rel=1e-9)
    assert b.apex_height == pytest.approx(a.apex_height, rel=1e-9)
    assert b.z[-1] == pytest.approx(0.0, abs=1e-12) and b.x[0] == 0.0


@pytest.mark.parametrize("kwargs, name", [
    (dict(theta_deg=0.0, bond=1.0), "theta_deg"),
    (dict(theta_deg=180.0, bond=1.0), "theta_deg"),
    (dict(theta_deg=60.0, bond=-1.0), "bond"),
    (dict(theta_deg=60.0, bond=1.0, half_width=-1.0), "half_width"),
    (dict(theta_deg=60.0, bond=1.0, volume=0.0), "volume"),
    (dict(theta_deg=60.0, bond=1.0, volume=1.0, half_width=1.0), "volume"),
])
def test_bad_input(kwargs: dict, name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        sessile_drop(**kwargs)


@pytest.mark.parametrize("geom", ["plane", "axisymmetric"])
def test_fit_start_does_not_change_the_fit(geom: str) -> None:
    """fit_sessile's ``start`` (the apex curvature from the drop's pressure) only shortens the
    Gauss-Newton iteration: the fitted angle is the one from the circle's curvature."""
    from softwet.analysis.sessile import fit_sessile

    drop = sessile_drop(30.0, 10.0, geom, half_width=1.0, points=401)
    core = drop.x < 0.7
    x = np.concatenate([-drop.x[core][::-1], drop.x[core]])
    y = np.concatenate([drop.z[core][::-1], drop.z[core]])
    y_star = 0.01 * drop.apex_height
    fits = [fit_sessile(x, y, 10.0, geom, 0.0, y_star, 1.5 * drop.apex_curvature, start)
            for start in (None, 1.01 * drop.apex_curvature)]
    assert fits[1]["apex_curvature"] == pytest.approx(drop.apex_curvature, rel=1e-7)
    assert fits[1]["theta_L_deg"] == pytest.approx(fits[0]["theta_L_deg"], abs=1e-7)


@pytest.mark.parametrize("geom", GEOMS)
@pytest.mark.parametrize("bond", [1.0, 10.0, 100.0])
def test_spectral_graph_is_the_shooting(geom: str, bond: float) -> None:
    """The fit's Chebyshev profile (graph_profile) is the arclength shooting's to its tolerance,
    its d zeta / d log b the finite difference; a profile that turns vertical before the end
    of the interval is refused (the fit then integrates)."""
    from softwet.analysis.sessile import graph_profile, shoot

    drop = sessile_drop(40.0, bond, geom, half_width=1.0)
    b = drop.apex_curvature
    prof = graph_profile(b, bond, geom, 0.7)
    assert prof is not None
    for x in (0.2, 0.5, 0.7):
        sol = shoot(b, bond, geom, width=x)
        assert float(prof(x)) == pytest.approx(sol.y[1, -1], rel=1e-9)
        assert math.asin(float(prof(x, prof.sin))) == pytest.approx(sol.y[2, -1], rel=1e-9)
    step = 1e-6
    up, down = (graph_profile(b * math.exp(e), bond, geom, 0.7) for e in (step, -step))
    fd = (float(up(0.7)) - float(down(0.7))) / (2 * step)
    assert float(prof(0.7, prof.zeta_b)) == pytest.approx(fd, rel=1e-6)
    vertical = shoot(b, bond, geom, angle=math.pi / 2).y[0, -1]
    assert graph_profile(b, bond, geom, 1.1 * vertical) is None


@pytest.mark.parametrize("geom", GEOMS)
def test_spectral_fit_is_the_drop(geom: str) -> None:
    """fit_sessile on the exact profile of a sessile drop returns its apex curvature and, at the
    level of the substrate, its contact angle and half-width."""
    from softwet.analysis.sessile import fit_sessile

    drop = sessile_drop(30.0, 10.0, geom, half_width=1.0, points=401)
    core = drop.x < 0.7
    x = np.concatenate([-drop.x[core][::-1], drop.x[core]])
    y = np.concatenate([drop.z[core][::-1], drop.z[core]])
    fit = fit_sessile(x, y, 10.0, geom, 0.0, 0.0, 1.5 * drop.apex_curvature)
    assert fit["apex_curvature"] == pytest.approx(drop.apex_curvature, rel=1e-8)
    assert fit["theta_L_deg"] == pytest.approx(30.0, abs=1e-8)
    assert fit["r"] == pytest.approx(1.0, rel=1e-9)
