"""Prototype: softwet's neo-Hookean ridge with other elements and start meshes (issue 12).

Run: python benchmarks/ridge_options.py [--order 3] [--nx 48] [--grade 0.25 --h-cl 0.0833]
     [--fraction 0.15] [--levels 5]

Not part of softwet: a subclass of softwet.macro.equilibria.MacroSolver that changes only the
discretisation, to measure which option pays at equal accuracy of the ridge height xi(R) in
bench_nutils.py (same problem: constant tension 1, 90 deg, full domain, ell_ec = 0.1):

* ``order``: Taylor-Hood P``order``/P``order-1`` (softwet: 2). The indicator of order 3 uses the
  P4/P3 space, into which the P3/P2 state is copied by ``GridFunction.Set`` (exact for a
  contained polynomial; softwet's dof-copy embedding exists for order 2 only).
* ``nx``: start-mesh elements across the width (softwet: 48).
* ``grade``, ``h_cl``: a graded start mesh (softwet.macro.refine.grade_towards_contact_lines,
  softwet's ``RefineOptions.grade``): from the ``nx`` mesh, the triangles larger than
  max(h_cl, grade * distance to the nearest contact line) are bisected until none is.
* ``fraction``: the marking fraction of the residual indicator (softwet: 0.15).
"""

from __future__ import annotations

import argparse
import time
import warnings
from dataclasses import dataclass

import ngsolve as ng
import numpy as np

from softwet.macro.equilibria import LevelStats, MacroSolver
from softwet.macro.mesh import structured_mesh
from softwet.macro.model import MacroModel
from softwet.macro.params import NEWTON, MacroParams, RefineOptions
from softwet.macro.refine import element_sums, grade_towards_contact_lines, symmetrise
from softwet.macro.refine import refine as mark_and_refine

#: the constant-tension ridge of bench_nutils.py ("tension 1": gamma_SL = gamma_SV = gamma_LV)
RIDGE = dict(full_domain=True, gamma_SV1=0.0, gamma_SL1=0.0, gamma_SL0=1.0, theta_Y0=90.0,
             prescribed_angle=90.0, ell_ec=0.1)


@dataclass(frozen=True)
class Discretisation:
    """The options this prototype varies (softwet's defaults: order 2, nx 48, no grading)."""

    order: int = 2
    nx: int = 48
    grade: float | None = None      # element size / distance to the contact line; None: uniform
    h_cl: float = 1.0 / 6.0         # largest contact-line element of the graded start mesh
    fraction: float = 0.15

    def label(self) -> str:
        g = "" if self.grade is None else f", graded {self.grade:g} to h {self.h_cl:.3g}"
        return f"P{self.order}/P{self.order - 1}, nx {self.nx}{g}, fraction {self.fraction:g}"


class OptionSolver(MacroSolver):
    """MacroSolver on another discretisation (the physics and the level loop are softwet's)."""

    def __init__(self, params: MacroParams, disc: Discretisation,
                 refine_opts: RefineOptions) -> None:
        # MacroSolver.__init__ without its default mesh and P2 spaces (they would only cost)
        self.params, self.refine_opts, self.newton_opts = params, refine_opts, NEWTON
        self.disc = disc
        self.mesh = structured_mesh(params.width, params.depth, disc.nx, params.full_domain)
        if disc.grade is not None:
            grade_towards_contact_lines(self.mesh, disc.grade, disc.h_cl, params.full_domain)
        self.model = MacroModel(self.mesh, params, order=disc.order)
        self.enriched = MacroModel(self.mesh, params, order=disc.order + 1)
        self.gf = ng.GridFunction(self.model.fes, autoupdate=True)
        self.gf3 = ng.GridFunction(self.enriched.fes, autoupdate=True)
        self.model.homogeneous_state(self.gf)
        self.ell_ec, self.ell_ec_target = None, params.ell_ec
        self.levels, self.newton_stats, self.refinements = [], [], 0
        self.coarse, self.limited, self.converged = False, None, []

    def refine(self, geometric: bool = False) -> int:
        if geometric or self.disc.order == 2:
            return super().refine(geometric)
        self.converged = []
        m, e = self.model, self.enriched
        for name in ("G", "gamma_SV1", "mu_active", "theta0", "d_in", "d_out"):
            getattr(e, name).Set(getattr(m, name).Get())
        for k in (0, 1):
            self.gf3.components[k].Set(self.gf.components[k])
        self.gf3.vec.FV().NumPy()[e.number_dofs()] = self.gf.vec.FV().NumPy()[m.number_dofs()]
        res = self.gf3.vec.CreateVector()
        e.form.Apply(self.gf3.vec, res)
        r2 = res.FV().NumPy() ** 2
        r2[~np.array(list(e.fes.FreeDofs()), dtype=bool)] = 0.0
        r2[e.number_dofs()] = 0.0
        eta = element_sums(e.fes, self.mesh, r2)
        if self.params.full_domain:
            eta = symmetrise(self.mesh, eta)
        self.refinements += 1
        return mark_and_refine(self.mesh, eta, self.refine_opts.fraction)


def levels(disc: Discretisation, n_levels: int, ell_ec: float = 0.1) -> tuple[list[LevelStats], float]:
    """Run levels 0..n_levels (fewer when Newton meets the fold); returns them and the wall time,
    which includes the post-processing (``result``) as ``softwet.macro.equilibrium``'s does."""
    t0 = time.perf_counter()
    params = MacroParams().with_(**{**RIDGE, "ell_ec": ell_ec})
    ro = RefineOptions(levels=n_levels, ell_resolution=0, nx=disc.nx, fraction=disc.fraction)
    sol = OptionSolver(params, disc, ro)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # the expected constant-gamma warning
        sol.run_levels(ell_ec)
        if sol.limited is None:
            sol.result(0.0)
    return sol.levels, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--order", type=int, default=2)
    ap.add_argument("--nx", type=int, default=48)
    ap.add_argument("--grade", type=float, default=None)
    ap.add_argument("--h-cl", type=float, default=1.0 / 6.0)
    ap.add_argument("--fraction", type=float, default=0.15)
    ap.add_argument("--levels", type=int, default=5)
    a = ap.parse_args()
    disc = Discretisation(a.order, a.nx, a.grade, a.h_cl, a.fraction)
    sts, total = levels(disc, a.levels)
    print(disc.label(), f"total {total:.2f} s")
    for s in sts:
        print(f"{s.level} {s.elements} {s.dofs} {s.h_min:.4g} {s.newton_iterations} "
              f"{s.seconds:.2f} {s.ridge_height:.9f}", flush=True)


if __name__ == "__main__":
    main()
