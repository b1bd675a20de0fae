"""Graded meshes around the contact line (softwet.meso.mesh)."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.meso.mesh import KINK, MeshOptions, front_zone, graded_mesh, zone_slope

#: (r_cl, h_a, ell_ec, options): default, coarse, soft (domain set by ell_ec, spacing capped)
CASES = [
    (1.0, 1e-3, 0.1, MeshOptions()),
    (1.0, 1e-2, 0.1, MeshOptions(dx_cl=2, window=10, growth=0.3)),
    (0.5, 1e-3, 2.0, MeshOptions()),
    (1.3, 2e-3, 0.01, MeshOptions(growth=0.2, dx_max=0.05, L_min=2.0)),
]
IDS = ["default", "coarse", "soft", "capped"]
# Node positions are sums of spacings >= 1e-4 on domains <= 31: round-off in a spacing
# (difference of two nodes) is ~ 1e-14 absolute, so 1e-9 relative is exact up to round-off.
RT = 1e-9


def dx_max_eff(r_cl, h_a, ell_ec, o):
    return max(o.dx_max * max(1.0, ell_ec / r_cl) * r_cl, o.dx_cl * h_a)


def law(x, r_cl, h_a, ell_ec, o):
    """The documented spacing: dx_cl h_a in the window, + growth * distance, capped."""
    d = np.maximum(np.abs(x - r_cl) - o.window * h_a, 0.0)
    return np.minimum(o.dx_cl * h_a + o.growth * d, dx_max_eff(r_cl, h_a, ell_ec, o))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_contact_line_node_and_domain(case):
    r_cl, h_a, ell_ec, o = case
    x, i = graded_mesh(r_cl, h_a, ell_ec, o)
    assert x[i] == r_cl
    assert x[0] == 0.0
    assert np.all(np.diff(x) > 0)
    L = max(o.L_min * r_cl, r_cl + o.L_ell * ell_ec)
    assert o.domain_length(r_cl, ell_ec) == L
    assert x[-1] == pytest.approx(L, rel=1e-15)


def test_domain_length_branches():
    o = MeshOptions(L_min=3.0, L_ell=15.0)
    assert o.domain_length(1.0, 0.1) == 3.0          # L_min r
    assert o.domain_length(0.5, 2.0) == 30.5         # r + L_ell ell_ec
    x, _ = graded_mesh(1.0, 1e-3, 0.1, o, L=5.0)
    assert x[-1] == 5.0
    with pytest.raises(ParameterError, match="r_cl"):
        graded_mesh(6.0, 1e-3, 0.1, o, L=5.0)
    for bad in (0.0, -1.0):
        with pytest.raises(ParameterError, match="r_cl"):
            graded_mesh(bad, 1e-3, 0.1, o)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_window_spacing(case):
    r_cl, h_a, ell_ec, o = case
    x, i = graded_mesh(r_cl, h_a, ell_ec, o)
    half, fine = o.window * h_a, o.dx_cl * h_a
    inside = np.abs(x - r_cl) <= half * (1 + 1e-12)
    both = inside[:-1] & inside[1:]
    d = np.diff(x)
    np.testing.assert_allclose(d[both], fine, rtol=RT)
    # the window is filled: about 2 window / dx_cl fine elements around the contact line
    assert both.sum() >= 2 * math.floor(o.window / o.dx_cl) - 2
    assert both[i - 1] and both[i]


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_grading_law_and_ratios(case):
    r_cl, h_a, ell_ec, o = case
    x, i = graded_mesh(r_cl, h_a, ell_ec, o)
    d = np.diff(x)
    # each interior element has the spacing of the law at its node nearer to the contact line
    near = np.where(np.arange(d.size) < i, x[1:], x[:-1])
    interior = slice(1, d.size - 1)
    np.testing.assert_allclose(d[interior], law(near, r_cl, h_a, ell_ec, o)[interior], rtol=RT)
    # neighbouring ratios within [1/(1+g), 1+g] away from the two end elements
    ratio = d[1:] / d[:-1]
    inner = ratio[1:-1]
    assert inner.max() <= (1 + o.growth) * (1 + RT)
    assert inner.min() >= 1 / (1 + o.growth) / (1 + RT)
    # the end node is placed at the domain end when <= 1.5 spacings remain: end elements lie in
    # (0.5, 1.5 (1+g)] of their neighbour
    for end, prev in ((d[0], d[1]), (d[-1], d[-2])):
        assert 0.5 < end / prev <= 1.5 * (1 + o.growth) * (1 + RT)
    assert d.max() <= 1.5 * dx_max_eff(r_cl, h_a, ell_ec, o) * (1 + RT)


def test_spacing_cap_is_reached_when_soft():
    r_cl, h_a, ell_ec, o = CASES[2]
    x, _ = graded_mesh(r_cl, h_a, ell_ec, o)
    cap = dx_max_eff(r_cl, h_a, ell_ec, o)
    assert cap == pytest.approx(o.dx_max * ell_ec)  # dx_max scales with ell_ec / r when soft
    assert np.sum(np.isclose(np.diff(x), cap, rtol=RT)) > 10


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_full_mesh_is_mirror_symmetric(case):
    r_cl, h_a, ell_ec, o = case
    xh, ih = graded_mesh(r_cl, h_a, ell_ec, o)
    x, i = graded_mesh(r_cl, h_a, ell_ec, o, full=True)
    assert x.size == 2 * xh.size - 1
    np.testing.assert_array_equal(x, -x[::-1])
    np.testing.assert_array_equal(x[xh.size - 1:], xh)
    assert x[i] == r_cl and i == ih + xh.size - 1
    assert x[x.size - 1 - i] == -r_cl
    assert np.all(np.diff(x) > 0)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_refined_halves_spacings(case):
    r_cl, h_a, ell_ec, o = case
    ref = o.refined()
    assert (ref.dx_cl, ref.growth, ref.dx_max) == (o.dx_cl / 2, o.growth / 2, o.dx_max / 2)
    assert (ref.window, ref.L_min, ref.L_ell, ref.max_dilation) == (
        o.window, o.L_min, o.L_ell, o.max_dilation)
    x0, _ = graded_mesh(r_cl, h_a, ell_ec, o)
    x1, i1 = graded_mesh(r_cl, h_a, ell_ec, ref)
    assert x1[-1] == pytest.approx(x0[-1], rel=1e-15)  # same domain
    # the spacing law is halved pointwise
    np.testing.assert_allclose(law(x1, r_cl, h_a, ell_ec, ref), law(x1, r_cl, h_a, ell_ec, o) / 2,
                               rtol=1e-13)
    d1 = np.diff(x1)
    near = np.where(np.arange(d1.size) < i1, x1[1:], x1[:-1])
    np.testing.assert_allclose(d1[1:-1], law(near, r_cl, h_a, ell_ec, ref)[1:-1], rtol=RT)
    # so about twice the nodes (grading zones of width ~ 1/growth are integrated over)
    assert 1.7 <= (x1.size - 1) / (x0.size - 1) <= 2.3


NAMES = [f.name for f in fields(MeshOptions)]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_options_validation_names_parameter(name, bad):
    with pytest.raises(ParameterError, match=f"mesh.{name}"):
        MeshOptions(**{name: bad})


@pytest.mark.parametrize("name, bad", [("growth", 0.6), ("L_min", 1.2), ("L_min", 1.0)])
def test_options_range_checks(name, bad):
    with pytest.raises(ParameterError, match=f"mesh.{name}"):
        MeshOptions(**{name: bad})
    MeshOptions(growth=0.5, L_min=1.21)  # the limits themselves are accepted


def test_fine_spacing_follows_the_front_slope():
    o = MeshOptions()
    assert o.fine_spacing(1e-3) == o.fine_spacing(1e-3, 0.8) == pytest.approx(o.dx_cl * 1e-3)
    assert o.fine_spacing(1e-3, 4.0) == pytest.approx(o.dx_cl * 1e-3 / 8)
    x, i = graded_mesh(1.0, 1e-3, 0.1, o, front_slope=4.0)
    assert np.diff(x)[i] == pytest.approx(o.dx_cl * 1e-3 / 8, rel=1e-9)


# -- the graded window of steep fronts (curvature_spacing) -------------------------------------

def steep_profile(r_cl, h_a, slope, tip=0.1):
    """A front of slope ``slope`` reaching h = 2 h_a at r_cl (the drop at x < r_cl), and a
    solid ridge whose slope peaks over ``tip`` h_a at the contact line, on a fine grid."""
    x = np.unique(np.concatenate([np.linspace(0, 3 * r_cl, 3001),
                                  r_cl + h_a * np.linspace(-60, 60, 120_001)]))
    h = h_a + h_a * np.logaddexp(0, slope * np.log(2) * (r_cl - x) / h_a) / np.log(2)
    xi = 5 * h_a * np.tanh((r_cl - x) / (tip * h_a)) * np.exp(-np.abs(x - r_cl) / (50 * h_a))
    return x, np.column_stack([h, xi, np.zeros_like(x)])


def test_graded_window_uniform_across_contact_line():
    r_cl, h_a, slope = 1.0, 1e-3, 5.0
    o = MeshOptions()
    xp, f = steep_profile(r_cl, h_a, slope)
    x, i = graded_mesh(r_cl, h_a, 0.1, o, front_slope=slope, profile=(xp, f))
    d = np.diff(x)
    lo, hi = front_zone(xp, f[:, 0], r_cl, h_a, o)
    assert hi - r_cl == pytest.approx(r_cl - lo)  # symmetric about the contact line
    assert r_cl - lo == pytest.approx(o.zone * h_a / slope, rel=0.05)  # the wet side: h = 11 h_a
    inside = (x[:-1] >= lo) & (x[1:] <= hi)
    assert inside.sum() > 20 and inside[i - 1] and inside[i]
    # one spacing in the zone, between the slope rule of KINK times the front and of the front
    np.testing.assert_allclose(d[inside], d[i], rtol=1e-9)
    assert o.fine_spacing(h_a, KINK * slope) <= d[i] <= o.fine_spacing(h_a, slope)
    # the tip's peak (a slope change of ~50 over 0.1 h_a) asks for more than the slope rule
    assert d[i] < 0.5 * o.fine_spacing(h_a, slope)
    # never coarser than the window of a gentle front, and graded no faster than the growth rule
    assert np.all(d[1:-1] <= law(np.where(np.arange(d.size) < i, x[1:], x[:-1]), r_cl, h_a,
                                 0.1, o)[1:-1] * (1 + RT))
    ratio = d[1:] / d[:-1]
    assert ratio[1:-1].max() <= (1 + o.growth) * (1 + 1e-6)
    assert ratio[1:-1].min() >= (1 - o.growth) * (1 - 1e-6)
    # far fewer nodes than the uniform window of the slope rule for the tip's spacing
    uniform, _ = graded_mesh(r_cl, h_a, 0.1, replace(o, graded=False),
                             front_slope=(o.dx_cl * h_a / d[i]) ** (2 / 3))
    assert x.size < uniform.size / 5


def test_graded_window_follows_the_state():
    r_cl, h_a, slope = 1.0, 1e-3, 5.0
    o = MeshOptions()
    xp, f = steep_profile(r_cl, h_a, slope)
    x, i = graded_mesh(r_cl, h_a, 0.1, o, front_slope=slope, profile=(xp, f))
    # a sharper tip asks for a finer zone, a finer rule (curvature) too
    sharper, j = graded_mesh(r_cl, h_a, 0.1, o, front_slope=slope,
                             profile=steep_profile(r_cl, h_a, slope, tip=0.025))
    assert np.diff(sharper)[j] < 0.5 * np.diff(x)[i]
    finer, k = graded_mesh(r_cl, h_a, 0.1, o.refined(), front_slope=slope, profile=(xp, f))
    assert np.diff(finer)[k] == pytest.approx(np.diff(x)[i] / 2, rel=0.05)
    assert 1.7 <= finer.size / x.size <= 2.3


def test_gentle_or_uniform_window_ignores_the_profile():
    # fronts of slope <= 1 (theta_Y^0 = 21 deg) keep the uniform window node for node
    r_cl, h_a = 1.0, 1e-3
    xp, f = steep_profile(r_cl, h_a, 5.0)
    for o, slope in ((MeshOptions(), 0.8), (MeshOptions(graded=False), 5.0)):
        a, i = graded_mesh(r_cl, h_a, 0.1, o, front_slope=slope)
        b, j = graded_mesh(r_cl, h_a, 0.1, o, front_slope=slope, profile=(xp, f))
        np.testing.assert_array_equal(a, b)
        assert i == j


def test_zone_slope_is_the_front_not_a_spike():
    r_cl, h_a, slope = 1.0, 1e-3, 4.0
    xp, f = steep_profile(r_cl, h_a, slope, tip=1.0)
    h = f[:, 0].copy()
    o = MeshOptions()
    chord = zone_slope(xp, h, r_cl, h_a, o)
    assert 0.7 * slope < chord < slope  # the front's slope, lower at its foot
    k = np.searchsorted(xp, r_cl + 0.1 * h_a)  # a one-element step of the film on the dry side
    h[k:] -= 0.2 * h_a * np.exp(-(xp[k:] - xp[k]) / h_a)
    assert np.max(np.abs(np.diff(h) / np.diff(xp))) > 50 * slope
    assert zone_slope(xp, h, r_cl, h_a, o) == pytest.approx(chord, rel=1e-3)


def test_refined_halves_the_curvature_rule():
    o = MeshOptions()
    assert o.refined().curvature == o.curvature / 2 and o.refined().zone == o.zone
    assert o.refined_front().dx_cl == o.dx_cl / 2
    assert o.refined_front().curvature == o.curvature / 2
    for name, bad in (("curvature", 1.5), ("zone", 0.5), ("graded", 1)):
        with pytest.raises(ParameterError, match=f"mesh.{name}"):
            MeshOptions(**{name: bad})
