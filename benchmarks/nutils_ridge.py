"""The constant-tension neo-Hookean ridge in Nutils 9 (the paper's engine), for bench_nutils.py.

Run: python benchmarks/nutils_ridge.py [--levels N] [--ell-ec 0.1] [--refine-ring K]
(needs the ``bench`` extra: ``pip install -e .[bench]``, i.e. nutils 9.2 and mkl 2025.3.1).

The same problem as ``softwet.macro.equilibrium(full_domain=True, gamma_SV1=0, gamma_SL1=0,
gamma_SL0=1, theta_Y0=90, prescribed_angle=90)`` (src/softwet/macro/model.py, eq:Echi and
eq:work of the paper), formulated independently here:

* reference substrate X in [-W/2, W/2], Y in [-H, 0] (W = H = 8 R, MacroParams defaults), start
  mesh of 48 x 48 squares (RefineOptions.nx) so that the contact lines X = +-R = +-1 are vertices;
* incompressible neo-Hookean bulk, plane strain, W = G/2 (tr F F^T - 2) - p (det F - 1), with
  Taylor-Hood Q2/Q1 quadrilaterals (hierarchical ``h-std`` bases);
* surface energy gamma lam per reference length on Y = 0, lam = |r'(X)| = |(I + grad U) e_X|,
  constant gamma on both sides (gamma^1 = 0);
* the drop's work eq:work: point forces gamma_LV t at X = +-R, t = (-+cos theta, sin theta), and the
  Laplace pressure Delta P = gamma_LV sin(theta) / r along the current normal lam n = (-y', x')
  on the wetted surface |X| < R, with r = x(R, 0) a scalar unknown (as in softwet); theta
  prescribed (90 deg);
* bottom fixed, sides fixed horizontally; G = gamma_LV / ell_ec.

The result is xi(R) = U_y(R, 0), softwet's ``ridge_height``. Refinement is geometric: each level
bisects (hierarchically, in both directions) the elements within ``ring`` element layers of
either contact line, so each level halves the contact-line elements, as softwet's levels do.
Each level starts from the previous level's solution, L2-projected onto the refined bases, and
Newton (Nutils' LinesearchNewton, MKL PARDISO through Nutils' matrix backend) converges to a
residual norm of ``tol``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import treelog
from nutils import function, matrix, mesh, parallel, solver
from nutils.topology import Topology


@dataclass(frozen=True)
class RidgeParams:
    """Parameters of the constant-tension ridge (names and defaults as in softwet)."""

    ell_ec: float = 0.1          # gamma_LV / G [R]
    gamma_LV: float = 1.0
    gamma_SL: float = 1.0        # constant solid energies = tensions ("tension 1")
    gamma_SV: float = 1.0
    theta_deg: float = 90.0      # prescribed liquid angle
    width: float = 8.0           # MacroParams.width [R]
    depth: float = 8.0           # MacroParams.depth [R]
    nx: int = 48                 # RefineOptions.nx: start elements across the width
    R: float = 1.0               # reference contact-line half-width


@dataclass
class NutilsLevel:
    """One level: its size, work and the contact-line results."""

    level: int
    elements: int
    dofs: int
    h_min: float
    newton_iterations: int
    seconds: float
    theta_L_deg: float
    ridge_height: float
    r: float
    setup_seconds: float = 0.0      # refinement, bases, forms (System), constraints
    prolong_seconds: float = 0.0    # L2 projection of the previous level's state
    newton_seconds: float = 0.0     # assembly and PARDISO of the Newton iterations


def start_mesh(prm: RidgeParams) -> tuple[Topology, function.Array]:
    """Uniform squares of side W / nx; X = +-R must be grid lines (48 on 8 R: h = R / 6)."""
    h = prm.width / prm.nx
    ny = max(1, round(prm.depth / h))
    xs = np.linspace(-prm.width / 2, prm.width / 2, prm.nx + 1)
    if np.min(np.abs(xs - prm.R)) > 1e-12:
        raise ValueError(f"nx = {prm.nx} does not put a vertex at X = R")
    return mesh.rectilinear([xs, np.linspace(-prm.depth, 0.0, ny + 1)])


def element_corners(topo: Topology, geom: function.Array) -> np.ndarray:
    """Corner coordinates of every element, shape (nelems, 4, 2)."""
    smp = topo.sample("bezier", 2)
    xy = smp.eval(geom)
    return np.array([xy[smp.getindex(i)] for i in range(len(topo))])


def near_contact_lines(corners: np.ndarray, R: float, ring: int) -> np.ndarray:
    """Indices of the elements within ``ring`` own-sizes of a contact line (ring 0: touching it)."""
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    size = (hi - lo).max(axis=1)
    pad = ring * size[:, None] + 1e-12
    hit = np.zeros(len(corners), dtype=bool)
    for X in (-R, R):
        hit |= ((lo[:, 0] - pad[:, 0] <= X) & (X <= hi[:, 0] + pad[:, 0])
                & (hi[:, 1] + pad[:, 0] >= 0.0))
    return np.flatnonzero(hit)


class NutilsRidge:
    """Forms, constraints and state of the Nutils model on the current (hierarchical) mesh."""

    def __init__(self, prm: RidgeParams, ring: int = 0, tol: float = 1e-10,
                 prolongate: bool = True) -> None:
        self.prm, self.ring, self.tol, self.prolongate = prm, ring, tol, prolongate
        topo, self.geom = start_mesh(prm)
        self.topo = topo.refined_by([])     # hierarchical from the start: one kind of basis
        self.state: dict[str, np.ndarray] | None = None

    def _setup(self) -> None:
        """Bases, the residual functional and the constraints on ``self.topo``."""
        prm, topo, X = self.prm, self.topo, self.geom
        G = prm.gamma_LV / prm.ell_ec
        self.ubasis = topo.basis("h-std", degree=2)
        self.pbasis = topo.basis("h-std", degree=1)
        u = function.dotarg("u", self.ubasis, shape=(2,))
        # the pressure about the traction-free p = G of the undeformed substrate (lam_inf = 1)
        p = G + function.dotarg("p", self.pbasis)
        r = function.Argument("r", (), float)
        v = function.dotarg("v", self.ubasis, shape=(2,))
        s = function.Argument("s", (), float)
        F = np.eye(2) + function.grad(u, X)
        W = G / 2 * (np.trace(F @ F.T) - 2) - p * (np.linalg.det(F) - 1)
        top = topo.boundary["top"]
        rp = F[:, 0]                                     # r'(X) on Y = 0
        lam = np.linalg.norm(rp)
        wet = function.heaviside(prm.R - abs(X[0]))      # element edges sit at X = +-R
        gamma = prm.gamma_SL * wet + prm.gamma_SV * (1 - wet)
        J = function.J(X)
        energy = topo.integral(W * J, degree=5) + top.integral(gamma * lam * J, degree=6)
        th = math.radians(prm.theta_deg)
        # both contact lines in one sample of the top boundary (locating in its few elements is
        # much cheaper than in the hierarchical volume); side = X / R is +1 at R and -1 at -R
        cl = top.locate(X, [[prm.R, 0.0], [-prm.R, 0.0]], tol=1e-10, weights=np.ones(2))
        side = X[0] / prm.R
        right = (1 + side) / 2
        dP = prm.gamma_LV * math.sin(th) / r
        work = (-prm.gamma_LV * cl.integral(-side * math.cos(th) * v[0] + math.sin(th) * v[1])
                + top.integral(wet * dP * (-rp[1] * v[0] + rp[0] * v[1]) * J, degree=6))
        r_row = cl.integral(right * (r - (X[0] + u[0])) * s)
        residual = function.linearize(energy, "u:v,p:q") + work + r_row
        self.system = solver.System(residual, trial="u,p,r", test="v,q,s")
        self.u, self.p, self.xi = u, p, cl.integral(right * u[1])
        sqr = (topo.boundary["bottom"].integral(u @ u * J, degree=4)
               + topo.boundary["left,right"].integral(u[0] ** 2 * J, degree=4))
        self.cons = solver.System(sqr, trial="u").solve_constraints(droptol=1e-14)

    def _prolongate(self, old_u: function.Array, old_p: function.Array) -> dict[str, np.ndarray]:
        """L2 projection of the previous level's U and p onto the refined bases (exact: the old
        hierarchical spaces are contained in the new ones)."""
        J = function.J(self.geom)
        pr = self.topo.integral(((self.u - old_u) @ (self.u - old_u)
                                 + (self.p - old_p) ** 2) * J, degree=5)
        args = solver.System(pr, trial="u,p").solve(constrain={"u": self.cons["u"]})
        return {"u": args["u"], "p": args["p"], "r": self.state["r"]}

    def solve_level(self) -> int:
        """Newton to ``tol`` on the current mesh; returns the iterations (Jacobians)."""
        its = solver.LinesearchNewton(solver="direct")(self.system, arguments=dict(self.state),
                                                       constrain=self.cons)
        for k, (args, resnorm) in enumerate(its):
            if resnorm <= self.tol:
                self.state = {n: args[n] for n in ("u", "p", "r")}
                return k
            if k >= 50:
                raise solver.SolverError(f"Newton did not converge (residual {resnorm:.3g})")
        raise AssertionError("unreachable: the Newton iterator is endless")

    def levels(self, n_levels: int) -> Iterator[NutilsLevel]:
        """Solve on the start mesh and on ``n_levels`` geometric refinements of it."""
        for level in range(n_levels + 1):
            t0 = time.perf_counter()
            if level and self.prolongate:
                old_u = function.replace_arguments(self.u, {"u": self.state["u"]})
                old_p = function.replace_arguments(self.p, {"p": self.state["p"]})
            if level:
                corners = element_corners(self.topo, self.geom)
                self.topo = self.topo.refined_by(near_contact_lines(corners, self.prm.R,
                                                                    self.ring))
            self._setup()
            t1 = time.perf_counter()
            if level == 0 or not self.prolongate:
                self.state = {"u": np.zeros((len(self.ubasis), 2)),
                              "p": np.zeros(len(self.pbasis)), "r": np.array(self.prm.R)}
            else:
                self.state = self._prolongate(old_u, old_p)
            t2 = time.perf_counter()
            its = self.solve_level()
            t3 = time.perf_counter()
            xi = float(function.eval(self.xi, arguments=self.state))
            corners = element_corners(self.topo, self.geom)
            h_min = float((corners.max(axis=1) - corners.min(axis=1)).max(axis=1).min())
            yield NutilsLevel(level, len(self.topo), 2 * len(self.ubasis) + len(self.pbasis) + 1,
                              h_min, its, time.perf_counter() - t0, self.prm.theta_deg, xi,
                              float(self.state["r"]), t1 - t0, t2 - t1, t3 - t2)


def run(levels: int, prm: RidgeParams | None = None, ring: int = 0, tol: float = 1e-10,
        prolongate: bool = True, nprocs: int = 1) -> list[NutilsLevel]:
    """All levels 0..``levels`` of one Nutils run (MKL PARDISO as the linear solver; ``nprocs``
    processes for the assembly, Nutils' own parallelism)."""
    with (matrix.backend("mkl"), parallel.maxprocs(nprocs), treelog.set(treelog.NullLog())):
        return list(NutilsRidge(prm or RidgeParams(), ring, tol, prolongate).levels(levels))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--ell-ec", type=float, default=0.1)
    ap.add_argument("--refine-ring", type=int, default=0)
    a = ap.parse_args()
    t0 = time.perf_counter()
    with matrix.backend("mkl"), treelog.set(treelog.NullLog()):
        model = NutilsRidge(RidgeParams(ell_ec=a.ell_ec), a.refine_ring)
        for st in model.levels(a.levels):
            print(f"level {st.level}: {st.elements} elements, {st.dofs} dofs, h_min {st.h_min:.3g}, "
                  f"{st.newton_iterations} Newton, {st.seconds:.2f} s, xi(R) = {st.ridge_height:.8f}, "
                  f"r = {st.r:.6f} (set-up {st.setup_seconds:.2f} s, projection "
                  f"{st.prolong_seconds:.2f} s, Newton {st.newton_seconds:.2f} s)", flush=True)
    print(f"total {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
