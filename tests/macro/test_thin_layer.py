"""Thin elastic layers and wide substrates in the neo-Hookean model (issue 14; docs/macro.md,
"Thin layers"): the start mesh scaled to the depth (macro/grid.py), the linear limit against the
exact layer solution of macro/linear.py at depths 0.05 R and 0.1 R, the refusals, and (slow)
the convergence with the level down to 0.02 R and out to 64 R."""

from __future__ import annotations

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.macro import MacroParams, RefineOptions, equilibrium
from softwet.macro.grid import (
    AXISYMMETRIC_FAR_FIELD,
    FAR_FIELD_SIZE,
    GROWTH,
    MAX_START_ELEMENTS,
    start_elements,
    start_grid,
)
from softwet.macro.linear import LinearCylinder, LinearLayer
from softwet.macro.mesh import contact_neighbours, layer_mesh, structured_mesh, vertices

RO = RefineOptions()
GS = 10.0                     # the constant solid tension of the linear-limit tests
ELL = 0.01                    # gamma_LV / G: small load


def _layer_grid(depth: float, width: float = 8.0):
    return start_grid(width, width, depth, RO.nx, RO.layer_elements, RO.aspect)


@pytest.mark.parametrize("extent, width, full", [(8.0, 8.0, False), (8.0, 8.0, True),
                                                 (16.0, 8.0, False)])
def test_the_papers_start_mesh_is_kept_node_for_node(extent, width, full):
    """At the default 8R x 8R (plane half and full domain, and the cylinder of radius 8R
    without its far-field coarsening) the start mesh is the paper's 48 x 48 squares, identical
    to structured_mesh: the existing results stay bit for bit."""
    new = layer_mesh(extent, width, 8.0, RO.nx, full, RO.layer_elements, RO.aspect)
    old = structured_mesh(extent, 8.0, round(RO.nx * extent / width), full)
    assert new.ne == old.ne == 2 * round(24 * extent / 8) * 48 * (2 if full else 1)
    assert np.array_equal(vertices(new), vertices(old))


def test_the_axisymmetric_far_field_is_coarsened_and_the_drop_keeps_the_papers_squares():
    """Around an axis (extent 16R: the cylinder of radius 8R) the squares of side 8R/48 within
    AXISYMMETRIC_FAR_FIELD of the axis and the surface, then elements growing by GROWTH up to
    FAR_FIELD_SIZE times them, the ends exact; the counted elements are the built ones."""
    far, h = AXISYMMETRIC_FAR_FIELD, 8.0 / RO.nx
    xr, ys = start_grid(16.0, 8.0, 8.0, RO.nx, RO.layer_elements, RO.aspect, far_field=far)
    for nodes in (xr, -ys[::-1]):             # from the axis outwards, from the surface down
        d = np.diff(nodes)
        near = nodes[1:] <= far * (1 + 1e-12)
        assert np.allclose(d[near], h) and nodes[0] == 0.0 and nodes[-1] == 8.0
        assert np.all(d[1:] / d[:-1] < GROWTH * 1.15) and d.max() <= FAR_FIELD_SIZE * h * 1.34
        assert d[~near].max() > 2 * h          # coarsened
    mesh = layer_mesh(16.0, 8.0, 8.0, RO.nx, False, RO.layer_elements, RO.aspect,
                      far_field=far)
    n = start_elements(16.0, 8.0, 8.0, RO.nx, RO.layer_elements, RO.aspect, False,
                       far_field=far)
    assert mesh.ne == n < 2 * 48 * 48 / 2  # under half of the paper's squares on the cylinder


@pytest.mark.parametrize("width", [8.0, 64.0])
@pytest.mark.parametrize("depth", [0.02, 0.05, 0.1, 0.2])
def test_a_thin_layer_start_mesh_resolves_the_layer(depth, width):
    """LAYER_ELEMENTS rows across the depth, contact-line elements at most ASPECT times their
    height, R a node, neighbouring columns within the growth ratio, ends exact, and fewer
    elements than the paper's start mesh."""
    xr, ys = _layer_grid(depth, width)
    dy, dx = np.diff(ys), np.diff(xr)
    assert len(dy) == RO.layer_elements and np.allclose(dy, depth / RO.layer_elements)
    k = int(np.argmin(np.abs(xr - 1.0)))
    assert xr[k] == 1.0 and xr[0] == 0.0 and xr[-1] == width / 2
    assert max(dx[k - 1], dx[k]) <= RO.aspect * dy[0] * (1 + 1e-9)
    assert np.all(dx[1:] / dx[:-1] < GROWTH * 1.1) and np.all(dx[:-1] / dx[1:] < GROWTH * 1.1)
    assert dx.max() <= width / RO.nx * 1.5     # far field: the paper's W / nx (grid.graded_sizes)
    assert start_elements(width, width, depth, RO.nx, RO.layer_elements, RO.aspect,
                          False) < 2 * 48 * 48


def test_a_wide_substrate_keeps_the_papers_elements_at_the_drop():
    """At 64R the elements at the drop are the paper's 8R / 48, not 64R / 48."""
    xr, ys = _layer_grid(8.0, 64.0)
    k = int(np.argmin(np.abs(xr - 1.0)))
    assert max(np.diff(xr)[k - 1:k + 1]) <= 8.0 / 48 * 1.05
    assert np.allclose(np.diff(ys), 8.0 / 48)


def _linear_case(depth: float, geometry: str, levels: int = 3):
    return equilibrium(refine_opts=RefineOptions(levels=levels, ell_resolution=0), ell_ec=ELL,
                       theta_Y0=90.0, gamma_SL0=GS, gamma_SL1=0.0, gamma_SV1=0.0,
                       prescribed_angle=90.0, depth=depth, geometry=geometry)


def _oracle(geometry: str, depth: float, X: np.ndarray, n_modes: int) -> np.ndarray:
    if geometry == "plane":
        return LinearLayer(G=1 / ELL, width=8.0, depth=depth, gamma_s=GS).surface_displacement(
            X, 1.0, n_modes=n_modes)
    return LinearCylinder(G=1 / ELL, radius=8.0, depth=depth, gamma_s=GS).surface_displacement(
        X, 1.0, n_modes=n_modes)


@pytest.mark.parametrize("geometry", ["plane", "axisymmetric"])
@pytest.mark.parametrize("depth", [0.05, 0.1])
def test_linear_limit_of_a_thin_layer_matches_the_exact_layer(depth, geometry):
    """Constant equal tensions gamma_s = 10, 90 deg, gamma_LV / G = 0.01: the surface
    displacement within 2% of max |xi| of the exact series of the same layer, and so the ridge
    (at X = R) and the depression (the lowest point, just inside the ridge on a thin layer).
    40000 modes: the series converges like 1 / N at the tip, 20000 leave 0.25 % there at
    0.02 R (docs/macro.md, Thin layers)."""
    res = _linear_case(depth, geometry)
    p = res.profiles
    xi_lin = _oracle(geometry, depth, p["X"], 40000)
    scale = np.max(np.abs(xi_lin))
    assert np.max(np.abs(p["xi"] - xi_lin)) < 0.02 * scale
    assert abs(res.ridge_height - np.interp(1.0, p["X"], xi_lin)) < 0.02 * scale
    assert abs(np.min(p["xi"]) - np.min(xi_lin)) < 0.02 * scale
    # on a thin layer the depression is local, within a few depths inside the ridge (a uniform
    # pressure does not deform a thin incompressible layer: compliance H^3 k^2 / 3G)
    for xi in (p["xi"], xi_lin):
        assert 1 - 5 * depth < p["X"][np.argmin(xi)] < 1
    # the thick layer's answer is far off: the comparison can fail
    thick = _oracle(geometry, 8.0, p["X"], 20000)
    assert np.max(np.abs(p["xi"] - thick)) > 0.5 * scale


@pytest.mark.parametrize("kw, name", [(dict(depth=0.0), "depth"), (dict(depth=-0.1), "depth"),
                                      (dict(width=2.0), "width"), (dict(width=300.0), "width")])
def test_bad_depths_and_widths_are_named(kw, name):
    with pytest.raises(ParameterError) as err:
        MacroParams().with_(**kw)
    assert err.value.name == name


def test_a_layer_too_thin_for_the_start_mesh_is_refused_with_its_range():
    with pytest.raises(ParameterError) as err:
        equilibrium(ell_ec=0.1, depth=1e-5, width=64.0)
    assert err.value.name == "depth" and "depth >=" in str(err.value)
    # the range it names is the one the start mesh fits in
    d_min = float(err.value.allowed.split("depth >= ")[1].split()[0])
    assert start_elements(64.0, 64.0, d_min * 1.01, RO.nx, RO.layer_elements, RO.aspect,
                          False) <= MAX_START_ELEMENTS


def test_the_resolution_check_starts_from_the_thin_layers_elements():
    """min_element counts halvings from the start mesh's contact-line elements: 2 x 0.02 R
    (ASPECT x depth / LAYER_ELEMENTS) at depth 0.02 R, 8R / 48 at the paper's depth."""
    ro = RefineOptions(levels=11, min_element=2e-5)
    ro.check_resolution(8.0, 0.02)                      # 0.04 / 2^11 = 2.0e-5
    with pytest.raises(ParameterError) as err:
        ro.check_resolution(8.0, 8.0)                   # (1/6) / 2^11 = 8.1e-5: too coarse
    assert err.value.name == "levels" and "levels >= 14" in str(err.value)
    with pytest.raises(ParameterError) as err:
        RefineOptions(grade=0.5).check_resolution(8.0, 0.05)
    assert err.value.name == "grade"


def test_start_contact_segments_follow_the_depth():
    """The solver's start mesh at 0.05 R: contact-line segments ASPECT x 0.05 / LAYER_ELEMENTS
    (up to the fitting factor of the graded columns)."""
    res = equilibrium(ell_ec=0.1, depth=0.05,
                      refine_opts=RefineOptions(levels=0, ell_resolution=0))
    d_in, d_out = contact_neighbours(res._solver.mesh)
    h_cl = RO.aspect * 0.05 / RO.layer_elements
    assert 0.8 * h_cl < min(d_in, d_out) and max(d_in, d_out) <= 1.1 * h_cl


# -- slow: convergence with the level (13 levels) -----------------------------------------------
#: the case of benchmarks/bench_thin.py (and bench_macro's side-by-side runs)
CASE = dict(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)


@pytest.mark.slow
@pytest.mark.parametrize("geometry", ["plane", "axisymmetric"])
@pytest.mark.parametrize("depth", [0.1, 0.02])
def test_thin_layer_converges_at_every_level(depth, geometry):
    """Every level converges; theta_L converges to first order in the contact-line element
    size (the changes fall by about half per level: measured 0.44-0.56; the last one 1.4e-3 deg
    at 0.1 R, 2.9e-4 at 0.02 R, 4.5e-3 and 1.0e-3 around an axis), the ridge height to 1e-3
    of itself; Neumann's balance holds at the tip and mu_SL = mu_SV (eq:mueq) to the solver
    tolerance."""
    res = equilibrium(**CASE, depth=depth, geometry=geometry)
    solved = [s for s in res.levels if s.angle == "mu"]
    assert len(res.levels) - 1 >= 13 and len(solved) >= 9
    th = np.array([s.theta_L_deg for s in solved])
    ridge = np.array([s.ridge_height for s in solved])
    dth = np.abs(np.diff(th))
    assert dth[-1] < 1e-2 and np.all(dth[-5:] / dth[-6:-1] < 0.7)
    assert abs(ridge[-1] - ridge[-2]) < 1e-3 * ridge[-1]
    assert res.neumann_residual < 1e-3
    assert abs(res.mu_SL - res.mu_SV) < 1e-9


@pytest.mark.slow
def test_a_thin_layer_does_not_feel_the_width():
    """A thin layer's response is local (it decays within a few depths of the contact line:
    compliance H^3 k^2 / 3G for long waves), so 8R and 64R give the same theta_L and ridge
    (measured: 1.0e-4 deg, 1e-8 R: the first-order discretisation error, as the meshes differ)."""
    narrow, wide = (equilibrium(**CASE, depth=0.02, width=w) for w in (8.0, 64.0))
    assert abs(narrow.theta_L_deg - wide.theta_L_deg) < 1e-3
    assert abs(narrow.ridge_height - wide.ridge_height) < 1e-6


def test_the_command_line_takes_thin_layers_and_refuses_too_thin_ones():
    """--depth, --layer-elements and --aspect reach the start mesh; a too thin layer exits
    with status 2 naming the depth and its range."""
    import json

    from click.testing import CliRunner

    from softwet.cli import main

    run = CliRunner().invoke(main, ["macro", "equilibrium", "--depth", "0.05", "--levels", "0",
                                    "--ell-resolution", "0", "--layer-elements", "3",
                                    "--aspect", "2", "--json"])
    assert run.exit_code == 0, run.output
    out = json.loads(run.stdout)
    assert out["params"]["depth"] == 0.05
    assert out["elements"] == start_elements(8.0, 8.0, 0.05, RO.nx, 3, 2.0, False)
    bad = CliRunner().invoke(main, ["macro", "equilibrium", "--depth", "1e-5", "--width", "64",
                                    "--levels", "0"])
    assert bad.exit_code == 2 and "depth" in bad.stderr and "depth >=" in bad.stderr
    assert "Traceback" not in bad.output
