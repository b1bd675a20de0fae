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

from softwet.macro.mesh import element_vertices, vertices
from softwet.macro.model import NUMBERS, MacroModel


def indicators(model: MacroModel, enriched: MacroModel, gf: ng.GridFunction,
               gf3: ng.GridFunction) -> np.ndarray:
    """Squared residual of ``gf`` in the enriched space, summed over each element's dofs."""
    enriched.G.Set(model.G.Get())
    enriched.gamma_SV1.Set(model.gamma_SV1.Get())
    enriched.mu_active.Set(model.mu_active.Get())
    enriched.theta0.Set(model.theta0.Get())
    enriched.set_contact_segments(model.d_in.Get(), model.d_out.Get())
    for k in range(2):
        gf3.components[k].Set(gf.components[k])
    for k in range(len(NUMBERS)):
        gf3.components[2 + k].vec[0] = gf.components[2 + k].vec[0]
    res = gf3.vec.CreateVector()
    enriched.form.Apply(gf3.vec, res)
    r2 = res.FV().NumPy() ** 2
    r2[~np.array(list(enriched.fes.FreeDofs()), dtype=bool)] = 0.0
    r2[enriched.number_dofs()] = 0.0
    fes = enriched.fes
    return np.array([r2[[d for d in fes.GetDofNrs(el) if d >= 0]].sum()
                     for el in model.mesh.Elements(ng.VOL)])


def symmetrise(mesh: ng.Mesh, eta: np.ndarray) -> np.ndarray:
    """max(eta(T), eta(mirror T)) on the full domain, so that marking keeps the mirror symmetry."""
    c = vertices(mesh)[element_vertices(mesh)].mean(axis=1)
    key = {(round(cx, 11), round(cy, 11)): i for i, (cx, cy) in enumerate(c)}
    mirror = np.array([key.get((round(-cx, 11), round(cy, 11)), i) for i, (cx, cy) in enumerate(c)])
    return np.maximum(eta, eta[mirror])


def refine(mesh: ng.Mesh, eta: np.ndarray, fraction: float) -> int:
    """Bisect the elements with eta >= fraction * max(eta); returns how many were marked."""
    mark = eta >= fraction * eta.max()
    for el in mesh.Elements(ng.VOL):
        mesh.SetRefinementFlag(el, bool(mark[el.nr]))
    mesh.Refine()
    return int(mark.sum())
