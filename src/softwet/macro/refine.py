"""Residual-based adaptive refinement (sec:twomodels).

The current solution is embedded in a refined space and its residual there is the indicator:
the P2/P1 solution is exactly representable in the hierarchical P3/P2 space on the same mesh
(no projection error), so the residual against the added test functions measures how much the
equations are violated locally (a hierarchical, Bank-Weiser-type indicator). Elements whose
indicator exceeds ``fraction`` times the largest are bisected; the contact-line elements, where
the point forces sit, are selected at every level, so each level halves the smallest elements.
"""

from __future__ import annotations

import ngsolve as ng
import numpy as np
import scipy.sparse as sps

from softwet.macro.grid import AXISYMMETRIC_FAR_FIELD
from softwet.macro.mesh import element_sizes, element_vertices, layer_mesh, structured_mesh, vertices
from softwet.macro.model import MacroModel, parallel
from softwet.macro.params import MacroParams, RefineOptions
from softwet.macro.solver import BorderedSolver


def h1_embed(lo: np.ndarray, hi: np.ndarray, nv: int, order: int) -> None:
    """Write an H1 function of ``order`` (1 or 2) into the dofs of order + 1 on a 2D mesh.

    NGSolve numbers H1 dofs as the vertex dofs, then order - 1 per edge in edge order (edges
    of a refined mesh's hierarchy that are no longer in it have none), then the cell dofs; its
    high-order shape functions are hierarchical. So the coefficients copy over exactly (no
    interpolation, unlike GridFunction.Set) and the new ones are zero.
    """
    n_edges = lo.size - nv  # order 2: one dof per edge; order 1: none
    if order not in (1, 2) or (order == 1 and n_edges) or hi.size < nv + order * n_edges:
        raise ValueError(f"h1_embed: {lo.size} and {hi.size} dofs are not H1 spaces of orders "
                         f"{order} and {order + 1} on a mesh of {nv} vertices")
    hi[:] = 0.0
    hi[:nv] = lo[:nv]
    if order == 2:
        hi[nv:nv + 2 * n_edges:2] = lo[nv:]


def embed(model: MacroModel, enriched: MacroModel, gf: ng.GridFunction, gf3: ng.GridFunction) -> None:
    """gf3 := gf, exactly, in the enriched space (order + 1)."""
    mesh, order = model.mesh, model.order
    x, x3 = gf.vec.FV().NumPy(), gf3.vec.FV().NumPy()
    for k, (p, n) in enumerate([(order, 2), (order - 1, 1)]):   # u (2 components), p
        r, r3 = model.fes.Range(k), enriched.fes.Range(k)
        lo, hi = x[r.start:r.stop].reshape(n, -1), x3[r3.start:r3.stop].reshape(n, -1)
        for c in range(n):
            h1_embed(lo[c], hi[c], mesh.nv, p)
    x3[enriched.number_dofs()] = x[model.number_dofs()]


def element_sums(fes: ng.FESpace, mesh: ng.Mesh, values: np.ndarray) -> np.ndarray:
    """Sum of ``values`` (one per dof) over the dofs of each volume element of ``fes``'s
    displacement and pressure (components 0 and 1).

    The element-dof incidence is the sparsity pattern of a mixed form against the piecewise
    constants (one dof per element, in element order): NGSolve's pattern holds every pair of
    an element's dofs, whatever the integrals' values (hierarchical shape functions can
    integrate to zero)."""
    L0 = ng.L2(mesh, order=0)
    (u, p, *_), q = fes.TrialFunction(), L0.TestFunction()
    b = ng.BilinearForm(fes, L0, check_unused=False)
    b += (u[0] + u[1] + p) * q * ng.dx
    with parallel():
        b.Assemble()
    _, col, ind = b.mat.CSR()
    pattern = sps.csr_matrix((np.ones(len(col)), np.asarray(col), np.asarray(ind)),
                             shape=(L0.ndof, fes.ndof))
    return pattern @ values


def indicators(model: MacroModel, enriched: MacroModel, gf: ng.GridFunction,
               gf3: ng.GridFunction) -> np.ndarray:
    """Squared residual of ``gf`` in the enriched space, summed over each element's dofs."""
    enriched.G.Set(model.G.Get())
    enriched.gamma_SV1.Set(model.gamma_SV1.Get())
    enriched.mu_active.Set(model.mu_active.Get())
    enriched.theta0.Set(model.theta0.Get())
    enriched.set_contact_segments(model.d_in.Get(), model.d_out.Get())
    embed(model, enriched, gf, gf3)
    res = gf3.vec.CreateVector()
    enriched.apply(gf3.vec, res)
    r2 = res.FV().NumPy() ** 2
    r2[~enriched.free_mask()] = 0.0
    r2[enriched.number_dofs()] = 0.0
    return element_sums(enriched.fes, model.mesh, r2)


def goal_weights(model: MacroModel, J: BorderedSolver) -> np.ndarray:
    """Dual weights of the goal theta_L (RefineOptions.goal), one per element:
    h_T times the root-mean-square gradient of the dual displacement z_u on T.

    The dual solution z solves J^T z = e_theta with the Jacobian J of the converged level
    (the factors Newton kept: one transposed solve); z_u is how a load on the substrate moves
    theta_L. Weighting the residual with the local interpolation error of z, h_T |grad z|,
    is the dual-weighted residual estimate of the error in theta_L (Becker and Rannacher's
    approximate weights): elements far from the contact line, whose residual does not reach
    theta_L, are left alone. Under gravity these are the far field of the drop's weight,
    which the energy-norm indicator refines (docs/macro.md, Refinement for theta_L)."""
    mesh = model.mesh
    g = np.zeros(J.n)
    g[model.number_dofs()[0]] = 1.0
    z = ng.GridFunction(model.fes)
    z.vec.FV().NumPy()[:] = J.solve_transposed(g)
    zu = z.components[0]
    grad2 = ng.Integrate(ng.InnerProduct(ng.Grad(zu), ng.Grad(zu)), mesh, element_wise=True)
    area = ng.Integrate(ng.CF(1.0), mesh, element_wise=True)
    return element_sizes(mesh) * np.sqrt(grad2.NumPy() / area.NumPy())


def symmetrise(mesh: ng.Mesh, eta: np.ndarray) -> np.ndarray:
    """max(eta(T), eta(mirror T)) on the full domain, so that marking keeps the mirror symmetry."""
    c = vertices(mesh)[element_vertices(mesh)].mean(axis=1)
    key = {(round(cx, 11), round(cy, 11)): i for i, (cx, cy) in enumerate(c)}
    mirror = np.array([key.get((round(-cx, 11), round(cy, 11)), i) for i, (cx, cy) in enumerate(c)])
    return np.maximum(eta, eta[mirror])


def contact_line_elements(mesh: ng.Mesh, R: float = 1.0) -> np.ndarray:
    """Mask of the triangles with a vertex at a contact line (X = +-R on the surface Y = 0)."""
    xy = vertices(mesh)
    at_cl = (np.abs(np.abs(xy[:, 0]) - R) < 1e-12 * R) & (np.abs(xy[:, 1]) < 1e-13)
    return at_cl[element_vertices(mesh)].any(axis=1)


def refine(mesh: ng.Mesh, eta: np.ndarray, fraction: float) -> int:
    """Bisect the elements with eta >= fraction * max(eta); returns how many were marked."""
    mark = eta >= fraction * eta.max()
    mesh.SetRefinementFlags(mark.tolist())
    mesh.Refine()
    return int(mark.sum())


def grade_towards_contact_lines(mesh: ng.Mesh, grade: float, h_cl: float, full_domain: bool,
                                R: float = 1.0) -> int:
    """Bisect (conforming, no solve) until every triangle's longest edge is at most
    max(h_cl, grade * distance of its nearest vertex to a contact line (+-R, 0)); returns the
    number of bisection sweeps. The full domain keeps its mirror symmetry."""
    for sweep in range(64):
        v = vertices(mesh)[element_vertices(mesh)]
        h = element_sizes(mesh)
        d = np.hypot(np.abs(v[..., 0]) - R, v[..., 1]).min(axis=1)
        mark = (h > np.maximum(h_cl, grade * d) * (1 + 1e-9)).astype(float)
        if not mark.any():
            return sweep
        if full_domain:
            mark = symmetrise(mesh, mark)
        mesh.SetRefinementFlags((mark > 0).tolist())
        mesh.Refine()
    raise RuntimeError("grading the start mesh did not terminate")


def start_mesh(params: MacroParams, ro: RefineOptions) -> ng.Mesh:
    """The level-0 mesh: the paper's uniform squares (around an axis coarsened in the far field,
    grid.AXISYMMETRIC_FAR_FIELD; optionally graded towards the contact lines, ``ro.grade``), or,
    for a thin layer or a substrate wider than 8R, the tensor grid graded in x of
    ``grid.start_grid``. Checks first (RefineOptions.check_resolution)."""
    # the plane's full width, or twice the radius around an axis, at the same element size
    extent = 2 * params.geom.substrate_extent(params.width)
    far = AXISYMMETRIC_FAR_FIELD if params.geometry == "axisymmetric" else None
    ro.check_resolution(params.width, params.depth, extent, params.full_domain, far)
    if ro.grade > 0:
        mesh = structured_mesh(extent, params.depth, round(ro.nx_far * extent / params.width),
                               params.full_domain)
        grade_towards_contact_lines(mesh, ro.grade, params.width / ro.nx, params.full_domain)
        return mesh
    return layer_mesh(extent, params.width, params.depth, ro.nx, params.full_domain,
                      ro.layer_elements, ro.aspect, far_field=far)
