"""Adaptive refinement: the exact embedding into the enriched space, and the geometric
pre-refinement of the held coarse levels (RefineOptions.pre_refine) against the indicator."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from softwet.io.netcdf import read_netcdf, write_netcdf
from softwet.macro import RefineOptions, equilibrium
from softwet.macro.mesh import contact_neighbours
from softwet.macro.model import NUMBERS
from softwet.macro.refine import element_sums, embed, h1_embed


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
