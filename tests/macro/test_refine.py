"""Adaptive refinement: the exact embedding into the enriched space, and the geometric
pre-refinement of the held coarse levels (RefineOptions.pre_refine) against the indicator."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.io.netcdf import read_netcdf, write_netcdf
from softwet.macro import RefineOptions, chain, equilibrium
from softwet.macro.equilibria import MacroSolver
from softwet.macro.mesh import contact_neighbours
from softwet.macro.model import NUMBERS
from softwet.macro.params import NEWTON, MacroParams
from softwet.macro.refine import element_sums, embed, h1_embed
from softwet.macro.solver import csr, jacobian


def test_embedding_equals_interpolation_on_a_refined_mesh():
    res = equilibrium(ell_ec=0.3, gamma_SV1=1.0, lam_inf=1.2,
                      refine_opts=RefineOptions(levels=3, ell_resolution=0))
    sol = res._solver
    embed(sol.model, sol.enriched, sol.gf, sol.gf3)
    mine = sol.gf3.vec.FV().NumPy().copy()
    for k in range(2):                          # NGSolve's interpolation (what embed replaces)
        sol.gf3.components[k].Set(sol.gf.components[k])
    for k in range(len(NUMBERS)):
        sol.gf3.components[2 + k].vec[0] = sol.gf.components[2 + k].vec[0]
    ref = sol.gf3.vec.FV().NumPy()
    assert np.max(np.abs(mine - ref)) < 1e-10 * np.max(np.abs(ref))


def test_element_sums_add_each_elements_dofs_of_the_enriched_space():
    """The pattern of the mixed form against the piecewise constants is the element-dof
    incidence: the same sums as the dofs NGSolve lists for each element."""
    import ngsolve as ng

    res = equilibrium(ell_ec=0.3, gamma_SV1=1.0, lam_inf=1.2,
                      refine_opts=RefineOptions(levels=2, ell_resolution=0))
    sol = res._solver
    fes, mesh = sol.enriched.fes, sol.model.mesh
    values = np.random.default_rng(1).random(fes.ndof)
    values[sol.enriched.number_dofs()] = 0.0    # the numbers live on the surface only
    listed = [[d for d in fes.GetDofNrs(el) if d >= 0] for el in mesh.Elements(ng.VOL)]
    ref = np.array([values[d].sum() for d in listed])
    assert min(len(d) for d in listed) == 2 * 10 + 6    # P3 displacement, P2 pressure
    assert np.max(np.abs(element_sums(fes, mesh, values) - ref)) < 1e-12 * ref.max()


def test_h1_embed_refuses_spaces_that_do_not_match():
    with pytest.raises(ValueError, match="are not H1 spaces"):
        h1_embed(np.zeros(10), np.zeros(12), nv=6, order=2)


@pytest.mark.parametrize("ell_ec", [0.1, 0.02])
def test_pre_refinement_builds_the_same_mesh_and_result(ell_ec):
    """Bisecting the contact-line elements of the held levels without solving gives the mesh
    the indicator builds (same elements and dofs) and the same theta_L and ridge height."""
    kw = dict(ell_ec=ell_ec, gamma_SV1=1.0, lam_inf=1.2)
    runs = {pre: equilibrium(refine_opts=RefineOptions(levels=7, pre_refine=pre), **kw)
            for pre in (False, True)}
    off, on = runs[False], runs[True]
    skipped = [st for st in on.levels if st.angle == "pre-refined"]
    assert skipped and all(math.isnan(st.theta_L_deg) and st.newton_iterations == 0
                           for st in skipped)
    assert [st.elements for st in on.levels] == [st.elements for st in off.levels]
    assert on.dofs == off.dofs
    assert on.theta_L_deg == pytest.approx(off.theta_L_deg, abs=1e-8)
    assert on.ridge_height == pytest.approx(off.ridge_height, rel=1e-7)


def test_pre_refined_levels_are_written_and_read(tmp_path):
    res = equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2,
                      refine_opts=RefineOptions(levels=6))
    path = tmp_path / "eq.nc"
    write_netcdf(res.to_xarray(), path)
    ds = read_netcdf(path)
    angles = [str(a) for a in ds["level_angle"].values]
    assert "pre-refined" in angles and angles[-1] == "mu"
    assert np.isnan(ds["level_theta_L_deg"].values[angles.index("pre-refined")])
    assert float(ds["theta_L_deg"]) == pytest.approx(res.theta_L_deg, abs=1e-12)
    json.loads(json.dumps(res.scalars))     # the scalars stay finite and JSON-encodable


def test_graded_start_mesh_resolves_the_contact_line_and_converges_to_the_same_state():
    """RefineOptions.grade: the contact-line elements are at most W / nx (as on the uniform
    start mesh), the far field W / nx_far, and the result agrees with the uniform mesh's to
    the first-order error estimate 6 d / ell_ec deg (RefineOptions) of the coarser of the two."""
    case = dict(ell_ec=1.0, gamma_SV1=1.0, lam_inf=1.2)
    graded = equilibrium(**case, refine_opts=RefineOptions(levels=3, ell_resolution=0, grade=0.5))
    uniform = equilibrium(**case, refine_opts=RefineOptions(levels=5, ell_resolution=0))
    assert graded.levels[0].dofs < uniform.levels[0].dofs / 3
    start = equilibrium(**case, refine_opts=RefineOptions(levels=0, grade=0.5, ell_resolution=0))
    assert max(contact_neighbours(start._solver.mesh)) <= 8.0 / 48 * (1 + 1e-9)
    d = 8.0 / 48 / 2**5                       # the uniform run's contact-line elements
    assert abs(graded.theta_L_deg - uniform.theta_L_deg) < 6 * d / case["ell_ec"] * 1.5
    assert abs(graded.ridge_height / uniform.ridge_height - 1) < 2e-3


# -- refinement for theta_L (RefineOptions.goal) ------------------------------------------------

def _solved(ell_ec: float = 0.2, **kw) -> MacroSolver:
    sol = MacroSolver(MacroParams().with_(ell_ec=ell_ec, gamma_SV1=1.0, lam_inf=1.2, **kw),
                      RefineOptions(levels=0), NEWTON)
    sol.solve(ell_ec)
    return sol


@pytest.mark.parametrize("backend", ["pardiso", "fallback"])
def test_transposed_bordered_solve_inverts_the_transposed_jacobian(backend, monkeypatch):
    """With PARDISO (iparm[11] = 2) and with the fallback where MKL is missing (NGSolve's
    UMFPACK for the bordering, scipy's SuperLU for the transposed solve)."""
    from softwet.macro import solver

    if backend == "fallback":
        monkeypatch.setattr(solver, "pypardiso", None)
    elif solver.pypardiso is None:
        pytest.skip("pypardiso (MKL) is not installed on this platform")
    sol = _solved(bond=1.0, geometry="axisymmetric")    # seven bordered scalars
    J = jacobian(sol.model, sol.gf)
    A = csr(sol.model.form.mat)
    free = np.flatnonzero(sol.model.free_mask())
    g = np.zeros(J.n)
    g[free] = np.random.default_rng(2).standard_normal(free.size)
    z = J.solve_transposed(g)
    assert np.all(z[~sol.model.free_mask()] == 0)
    Aff = A[free][:, free]
    assert np.max(np.abs(Aff.T @ z[free] - g[free])) < 1e-8 * np.max(np.abs(g))


def test_dual_solution_is_the_sensitivity_of_theta_L():
    """J^T z = e_theta makes z the derivative of theta_L with respect to the residual:
    d theta_L / d G = -z . dR/dG, against central differences of two solves."""
    sol = _solved(bond=1.0, geometry="axisymmetric")
    model, vec = sol.model, sol.gf.vec
    z = jacobian(model, sol.gf).solve_transposed(
        np.eye(model.fes.ndof)[model.number_dofs()[0]])
    G, eps = model.G.Get(), 1e-5
    res = vec.CreateVector()
    dR = []
    for s in (1, -1):
        model.G.Set(G * (1 + s * eps))
        model.apply(vec, res)
        dR.append(res.FV().NumPy().copy())
    model.G.Set(G)
    dR_dG = (dR[0] - dR[1]) / (2 * eps * G)
    predicted = -z @ dR_dG
    theta = []
    for s in (1, -1):    # G = gamma_LV / ell_ec
        sol.solve(0.2 / (1 + s * eps))
        theta.append(model.numbers(sol.gf)["theta"])
    measured = (theta[0] - theta[1]) / (2 * eps * G)
    assert predicted == pytest.approx(measured, rel=1e-6)


def test_goal_theta_L_reaches_the_energy_meshs_angle_with_far_fewer_dofs():
    """Under gravity the energy-norm indicator refines the far field of the drop's weight; the
    dual-weighted one does not, and theta_L agrees within 1e-4 deg (measured 5.5e-5), far below
    the level's first-order contact-line error, 6 d / ell_ec = 1.7e-3 deg (RefineOptions;
    docs/macro.md, Refinement for theta_L)."""
    kw = dict(ell_ec=0.1, geometry="axisymmetric", bond=10.0)
    energy = equilibrium(**kw, refine_opts=RefineOptions(goal="energy"))
    goal = equilibrium(**kw)    # the default, "auto": theta_L for one equilibrium
    assert goal.to_xarray().attrs["refine_goal"] == "theta_L"
    assert goal.dofs < 0.4 * energy.dofs
    assert goal.theta_L_deg == pytest.approx(energy.theta_L_deg, abs=1e-4)
    assert goal.ridge_height == pytest.approx(energy.ridge_height, rel=1e-4)
    assert goal.volume == pytest.approx(energy.volume, rel=1e-4)


def test_goal_theta_L_with_a_prescribed_angle_or_in_a_chain_is_refused():
    with pytest.raises(ParameterError, match="goal"):
        equilibrium(ell_ec=0.2, prescribed_angle=30.0,
                    refine_opts=RefineOptions(goal="theta_L", levels=1))
    with pytest.raises(ParameterError, match="goal.*chain"):
        chain(ell_ec_values=[0.1, 0.2], refine_opts=RefineOptions(goal="theta_L", levels=1))


def test_auto_goal_is_energy_where_the_mesh_is_kept_or_the_angle_prescribed():
    ro = RefineOptions()
    assert ro.goal == "auto"
    assert ro.for_mesh(False, False).goal == "theta_L"
    assert ro.for_mesh(True, False).goal == "energy"
    assert ro.for_mesh(False, True).goal == "energy"
    assert RefineOptions(goal="energy").for_mesh(False, False).goal == "energy"
    res = chain(ell_ec_values=[0.2, 0.3], refine_opts=RefineOptions(levels=1))
    assert {p.refine_opts.goal for p in res.points} == {"energy"}
