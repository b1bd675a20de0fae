"""Neo-Hookean model: invariants and limits fixed by theory, at cheap refinement depths.

The deep (13-level) validations are in test_validation.py (slow suite).
"""

from __future__ import annotations

import math
from dataclasses import replace

import ngsolve as ng
import numpy as np
import pytest

from softwet.errors import ConvergenceError, ParameterError
from softwet.macro import NEWTON, MacroParams, RefineOptions, chain, equilibrium, solver
from softwet.macro.equilibria import MacroSolver
from softwet.macro.linear import drop_surface_displacement
from softwet.macro.mesh import contact_neighbours, structured_mesh, top_nodes


def _run(levels: int, **kw):
    return equilibrium(refine_opts=RefineOptions(levels=levels, ell_resolution=0), **kw)


@pytest.fixture(scope="module")
def prestretched():
    """gamma_SV^1 = 3 gamma_SL^1, 1/3 gamma_SL^1 and symmetric at lam_inf = 1.2, ell_ec = 0.3."""
    return {ratio: _run(6, ell_ec=0.3, gamma_SV1=ratio / 3, lam_inf=1.2) for ratio in (1 / 3, 1, 3)}


def test_start_mesh_has_the_contact_lines_as_vertices():
    mesh = structured_mesh(8.0, 8.0, 48, full_domain=True)
    top = top_nodes(mesh)
    assert np.min(np.abs(top - 1.0)) < 1e-14 and np.min(np.abs(top + 1.0)) < 1e-14
    assert mesh.ne == 2 * 48 * 48
    assert contact_neighbours(mesh) == pytest.approx((1 / 6, 1 / 6))


def test_linear_limit_matches_the_linear_elastic_layer():
    """Constant equal tensions, 90 deg, gamma_LV / G = 0.01: xi within 2% of the exact series."""
    gs = 10.0
    res = _run(4, ell_ec=0.01, theta_Y0=90.0, gamma_SL0=gs, gamma_SL1=0.0, gamma_SV1=0.0,
               prescribed_angle=90.0)
    p = res.profiles
    xi_lin = drop_surface_displacement(p["X"], G=100.0, width=8.0, depth=8.0, R=1.0, gamma_s=gs)
    err = np.max(np.abs(p["xi"] - xi_lin)) / np.max(np.abs(xi_lin))
    assert err < 0.02
    # a wrong load (no Laplace pressure) would be far off: the comparison can fail
    assert np.max(np.abs(xi_lin)) > 1e-3


def test_half_and_full_domain_agree():
    kw = dict(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)
    half, full = _run(1, **kw), _run(1, full_domain=True, **kw)
    assert full.elements == 2 * half.elements
    for k in ("theta_L_deg", "r", "ridge_height", "lam_SL", "lam_SV", "energy"):
        assert getattr(full, k) == pytest.approx(getattr(half, k), rel=1e-8, abs=1e-10), k


def test_incompressibility_mu_continuity_and_prestretch(prestretched):
    for ratio, res in prestretched.items():
        assert abs(res.substrate_area_change) < 1e-8
        assert res.mu_SL == pytest.approx(res.mu_SV, abs=1e-9)
        p = res.profiles
        assert p["x"][-1] == pytest.approx(1.2 * p["X"][-1], abs=1e-9)   # sides hold the prestretch
        far = np.abs(p["X"] - 3.9) < 0.1
        assert np.allclose(p["lam"][far], 1.2, atol=1e-2), ratio


def test_stretch_jump_and_horizontal_displacement_follow_the_asymmetry(prestretched):
    """claims.md items 7-8: jump towards the smaller gamma^1; u inward / outward / small."""
    weak_sv, sym, strong_sv = prestretched[1 / 3], prestretched[1], prestretched[3]
    assert sym.lam_SL == pytest.approx(sym.lam_SV, abs=1e-8)
    assert weak_sv.lam_SV > weak_sv.lam_SL + 0.05        # larger stretch outside
    assert strong_sv.lam_SL > strong_sv.lam_SV + 0.05    # larger stretch inside

    def u_cl(res):
        p = res.profiles
        return p["u_rel"][np.argmin(np.abs(p["X"] - 1.0))]

    assert u_cl(weak_sv) < 0 < u_cl(strong_sv)
    assert abs(u_cl(sym)) < 0.5 * abs(u_cl(weak_sv)) and abs(u_cl(sym)) < 0.2 * abs(u_cl(strong_sv))


def test_neumann_balance_improves_with_refinement():
    res = _run(9, ell_ec=0.1)
    resid = [s for s in res.levels]
    assert res.neumann_residual < 5e-3
    thetas = np.array([s.theta_L_deg for s in resid])
    # theta_L converges: the last level changes it far less than the first ones
    assert abs(thetas[-1] - thetas[-2]) < 0.05 * abs(thetas[1] - thetas[0])


def test_prescribed_angle_is_kept():
    res = _run(1, ell_ec=0.2, prescribed_angle=30.0)
    assert res.theta_L_deg == pytest.approx(30.0, abs=1e-10)


def test_jacobian_matches_finite_differences():
    """The linearisation NGSolve derives (incl. the follower pressure) against central differences."""
    sol = MacroSolver(MacroParams().with_(ell_ec=0.2, gamma_SV1=1.0, lam_inf=1.2),
                      RefineOptions(levels=0), NEWTON)
    sol.solve(0.2)
    a, vec = sol.model.form, sol.gf.vec
    rng = np.random.default_rng(1)
    free = np.array(list(sol.model.fes.FreeDofs()), dtype=bool)
    d = vec.CreateVector()
    d.FV().NumPy()[:] = rng.standard_normal(len(free)) * free * 1e-2
    a.AssembleLinearization(vec)
    Jd = vec.CreateVector()
    Jd.data = a.mat * d
    eps = 1e-5
    rp, rm, x = vec.CreateVector(), vec.CreateVector(), vec.CreateVector()
    x.data = vec + eps * d
    a.Apply(x, rp)
    x.data = vec - eps * d
    a.Apply(x, rm)
    fd = (rp.FV().NumPy() - rm.FV().NumPy()) / (2 * eps)
    jd = Jd.FV().NumPy()
    assert np.max(np.abs(fd - jd)[free]) < 1e-6 * max(1.0, np.max(np.abs(jd)))


def test_chain_warm_starts_and_softening_lowers_the_angle():
    ch = chain(ell_ec_values=[0.05, 0.1, 0.2], refine_opts=RefineOptions(levels=3, ell_resolution=0))
    th = [p.theta_L_deg for p in ch.points]
    assert th[0] > th[1] > th[2]
    cold = sum(st.newton_iterations for st in ch.points[0].levels)   # all levels from flat
    assert all(p.levels[-1].newton_iterations < cold / 2 for p in ch.points[1:])
    ds = ch.to_xarray()
    assert ds.sizes["point"] == 3 and np.allclose(ds["theta_L_deg"], th)


def test_tangent_predictor_against_the_secant():
    """A warm start half a decade softer from the tangent dz/dt = -J^-1 dR/dt (MacroSolver
    _predict) converges to the state the secant's start converges to (theta_L, r to Newton's
    tolerance) with fewer Jacobians."""
    out = {}
    for tangent in (True, False):
        sol = MacroSolver(MacroParams().with_(ell_ec=0.05, gamma_SV1=1.0, lam_inf=1.2),
                          RefineOptions(levels=2, ell_resolution=0), NEWTON)
        sol.tangent = tangent
        sol.run_levels(0.05)
        sol.step_to(0.1)  # two converged states on this mesh: the secant has its points
        n0 = len(sol.newton_stats)
        sol.step_to(0.3)
        q = sol.contact_quantities()
        out[tangent] = (q["theta_L_deg"], q["r"], sol.newton_stats[n0].jacobians)
    (th_t, r_t, jac_t), (th_s, r_s, jac_s) = out[True], out[False]
    assert th_t == pytest.approx(th_s, abs=1e-7) and r_t == pytest.approx(r_s, abs=1e-9)
    assert jac_t < jac_s  # measured: 2 against 3


def test_energy_and_vtk(tmp_path):
    res = _run(1, ell_ec=0.2)
    e = res.energy_parts
    # the excess over the flat prestretched substrate, the drop's liquid-vapour arc included
    assert res.energy == pytest.approx(e["elastic"] + e["surface_SL"] + e["surface_SV"]
                                       + res.energy_LV - res._solver.model.flat_energy())
    assert e["elastic"] > 0
    path = res.write_vtk(tmp_path / "nh.vtu")
    with open(path, "rb") as fh:
        assert b"UnstructuredGrid" in fh.read(4000)
    ds = res.to_xarray()
    assert float(ds["theta_L_deg"]) == pytest.approx(res.theta_L_deg)
    assert ds["grid_x"].shape == ds["grid_X"].shape


@pytest.mark.parametrize("kw, name", [
    (dict(ell_ec=0.0), "ell_ec"), (dict(ell_ec=-1.0), "ell_ec"), (dict(width=1.5), "width"),
    (dict(depth=0.0), "depth"), (dict(prescribed_angle=190.0), "prescribed_angle"),
    (dict(gamma_SL1=0.0, gamma_SV1=0.0), "prescribed_angle"), (dict(lam_inf=0.4), "lam_inf"),
    (dict(gamma_SL1=-1.0), "gamma_SL1")])
def test_bad_parameters_are_named(kw, name):
    with pytest.raises(ParameterError) as err:
        MacroParams().with_(**kw)
    assert err.value.name == name


def test_too_few_levels_for_the_element_size():
    with pytest.raises(ParameterError) as err:
        equilibrium(refine_opts=RefineOptions(levels=3, min_element=1e-5))
    assert err.value.name == "levels"
    RefineOptions(levels=13, min_element=2.1e-5).check_resolution(8.0)   # the paper's depth


def test_newton_failure_raises_with_history():
    with pytest.raises(ConvergenceError) as err:
        equilibrium(refine_opts=RefineOptions(levels=0), newton_opts=replace(NEWTON, max_iter=1))
    assert len(err.value.history) >= 2 and "residual history" in str(err.value)


def test_energy_densities_are_the_physics_functions():
    """The surface energy density used in the forms is lam gamma(lam) of softwet.physics."""
    from softwet.macro.model import energy_densities
    from softwet.physics import SurfaceEnergies

    s = SurfaceEnergies(gamma_SV1=1.0, lam_inf=1.2)
    mesh = structured_mesh(8.0, 8.0, 8, full_domain=False)
    fes = ng.VectorH1(mesh, order=2)
    u = ng.GridFunction(fes)
    lam = 1.3
    u.Set(ng.CF(((lam - 1) * ng.x, 0.0)))
    _, e_wet, e_dry = energy_densities(u, ng.CF(0.0), MacroParams(surface=s), 1.0)
    wet = ng.Integrate(e_wet, mesh, definedon=mesh.Boundaries("wet"))       # over X in [0, 1]
    dry = ng.Integrate(e_dry, mesh, definedon=mesh.Boundaries("dry"))       # over X in [1, 4]
    assert wet == pytest.approx(lam * float(s.gamma_SL(lam)), rel=1e-12)
    assert dry == pytest.approx(3 * lam * float(s.gamma_SV(lam)), rel=1e-12)
    assert math.isfinite(wet)


def test_without_prestretch_the_shuttleworth_effect_is_weak(prestretched):
    """claims.md item 9: at lam_inf = 1 the horizontal displacements and stretch jumps are much
    smaller than at lam_inf = 1.2, for both asymmetries."""
    for ratio in (1 / 3, 3):
        flat = _run(6, ell_ec=0.3, gamma_SV1=ratio / 3, lam_inf=1.0)
        pre = prestretched[ratio]
        assert abs(flat.lam_SL - flat.lam_SV) < 0.25 * abs(pre.lam_SL - pre.lam_SV)
        assert np.max(np.abs(flat.profiles["u_rel"])) < 0.5 * np.max(np.abs(pre.profiles["u_rel"]))


@pytest.mark.parametrize("theta_Y0", [110.0, 150.0])
def test_hydrophobic_angles_with_an_admissible_gamma_SL0(theta_Y0):
    """Water on PDMS is hydrophobic: with gamma_SL^0 = 1.5 gamma_LV (gamma_SV^0 > 0) the model
    converges at 110 and 150 deg, a few degrees below Young's angle at ell_ec = 0.1, with
    Neumann's balance at the tip."""
    res = _run(8, ell_ec=0.1, theta_Y0=theta_Y0, gamma_SL0=1.5)
    assert theta_Y0 - 5.0 < res.theta_L_deg < theta_Y0
    assert res.neumann_residual < 0.01 and abs(res.mu_SL - res.mu_SV) < 1e-9
    with pytest.raises(ParameterError, match="gamma_SL0 > 0.342"):
        MacroParams().with_(theta_Y0=110.0)


def test_constant_surface_energies_limit_the_depth_with_a_warning():
    """gamma^1 = 0: the finite-strain contact line is singular; the refinement stops at the last
    level that converged and says why, instead of a generic Newton failure."""
    with pytest.warns(RuntimeWarning, match="singular"):
        res = equilibrium(gamma_SL1=0.0, gamma_SV1=0.0, prescribed_angle=30.0,
                          refine_opts=RefineOptions(levels=8, ell_resolution=0))
    assert res.theta_L_deg == pytest.approx(30.0) and 0 < len(res.levels) - 1 < 8
    assert "singular" in res.to_xarray().attrs["warnings"]


@pytest.mark.skipif(solver.pypardiso is None, reason="PARDISO (pypardiso) is not installed here")
def test_pardiso_takes_the_weighted_matching_only_where_pivots_are_perturbed():
    """A stiff substrate's zero pressure block needs the matching (without it 249 of 36k pivots
    are perturbed at ell_ec = 1e-3 and a solve's residual is 6e-2): its factorisations use it
    and stay accurate; a soft one, on a new start mesh, goes without it again."""
    rng = np.random.default_rng(0)
    for ell_ec, matching in ((1e-3, True), (0.1, False), (1e-3, True)):
        res = equilibrium(ell_ec=ell_ec, gamma_SV1=1.0, lam_inf=1.2,
                          refine_opts=RefineOptions(levels=2))
        lu = solver._pardiso()
        assert bool(lu.handle.iparm[12]) == matching
        # remembered by stiffness (gamma_LV = 1: G = 1 / ell_ec)
        assert lu.G_matching <= 1 / ell_ec if matching else lu.G_matching == math.inf
        J = res._solver._jacobian[0]
        b = rng.standard_normal(J.K.shape[0])
        x = J._solve_K(b)
        assert np.linalg.norm(J.K @ x - b) <= 1e-6 * np.linalg.norm(b)


def test_newton_runs_openblas_serially_and_assembles_on_the_sweep_workers_share(monkeypatch):
    """OpenBLAS runs on one thread inside Newton and gets its threads back after; the task
    manager of an assembly takes the threads MKL_NUM_THREADS gives a sweep worker."""
    from threadpoolctl import threadpool_info

    from softwet.macro.model import parallel
    from softwet.solvers import serial_openblas

    def openblas_threads() -> set[int]:
        return {i["num_threads"] for i in threadpool_info() if i["internal_api"] == "openblas"}

    before = openblas_threads()
    inside = serial_openblas(openblas_threads)()
    assert inside == {1} and openblas_threads() == before
    monkeypatch.setenv("MKL_NUM_THREADS", "1")
    with parallel():
        assert ng.GetNumThreads() == 1
    monkeypatch.setenv("MKL_NUM_THREADS", "2")
    with parallel():
        assert ng.GetNumThreads() == 2
