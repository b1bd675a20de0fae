"""softwet's mesoscopic model written in bice's API (used by benchmarks/bench_bice.py).

bice (the Thiele group's continuation and time-stepping package, ``pip install bice``, 0.4.x)
describes a problem as a ``bice.Problem`` holding ``Equation`` objects with ``rhs(u)`` and
``jacobian(u)`` (M du/dt = rhs), discretised here by its ``FiniteDifferencesEquation`` (findiff
matrices on the given, graded, nodes), with its ``VolumeConstraint``, its pseudo-arclength
continuation, its Newton solver and its time steppers. What is written here:

* the energy density of eq:thinfilm per unit length, phi(h, h', xi', u') = gamma_LV m(h' + xi')
  + m(xi') [gamma_SL(lam) + f(h, lam)] with lam = m(xi') / (1 - u') (eq:stretch), the paper's
  potential f (eq:fhlambda) and gamma_SL = gamma_SL^0 + gamma_SL^1 g(lam); m(z) = sqrt(1 + z^2)
  (full curvature, softwet's default) or 1 + z^2 / 2 (long wave). It is written again here from
  the paper (not imported from softwet) so that the comparison checks the equations as well;
* its Euler-Lagrange equations in strong form, dF/dh = phi_h - (phi_p)', dF/dxi = kappa xi -
  (phi_q)', dF/du = kappa (u - u'_inf x) - (phi_v)' (eq:varimeso-h .. eq:varimeso-u, with the
  Shuttleworth terms: (phi_q)' = (Upsilon xi' / m)' and phi_v = mu), the outer derivatives
  expanded by the chain rule into h', h'', xi'', u'' so that every second derivative is bice's
  ``laplace`` operator (a finite-difference user's usual non-conservative form, as in
  app-longwave: Upsilon' xi' + Upsilon xi''; second derivatives by the compact 3-point
  stencil, see MesoEquation.operators); sympy generates the residual and the exact
  partial derivatives, from which the sparse Jacobian is assembled (bice's default would be a
  dense finite-difference Jacobian, N residual evaluations per Newton iteration);
* boundary conditions as a bice ``FDBoundaryConditions`` subclass: ghost nodes mirrored at
  both ends (h, xi even; on the half domain u - u'_inf x odd about the symmetry axis);
* equilibria (``MesoBranch``): -dF/d(h, xi, u) = 0 with bice's VolumeConstraint (its Lagrange
  multiplier is the Laplace pressure) on the half domain, continued in log ell_ec (kappa =
  gamma_LV / ell_ec^2) by bice's PseudoArclengthContinuation, Newton by bice's MyNewtonSolver
  with the analytical Jacobian;
* dynamics (``MesoSpreading``): eq:graddyn1 .. eq:graddyn3 on the full domain, h_t = (Q p')'
  with Q = h^3 / (3 eta) and p = dF/dh evaluated inside rhs (bice's adaptive ``BDF`` stepper,
  scipy's variable-order BDF, takes no mass matrix, so p cannot be an algebraic unknown as in
  softwet's mixed form), xi_t = -dF/dxi / zeta, u_t = -dF/du / zeta.

What bice cannot express (so not done here): a mesh that moves with the contact line during a
continuation (softwet dilates its mesh and pins the contact line to a node, meso/problem.py),
or remeshing by softwet's spacing rule; bice's own ``adapt()`` refines by curvature instead.
The bice mesh is therefore softwet's graded mesh with its fine window widened to cover the
contact line's travel along the branch.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache
from typing import Any

import numdifftools.fornberg as fornberg
import numpy as np
import scipy.sparse as sps
import sympy as sy
from bice import Problem, time_steppers
from bice.continuation import VolumeConstraint
from bice.core.solvers import MyNewtonSolver
from bice.pde import FiniteDifferencesEquation
from bice.pde.finite_differences import FDBoundaryConditions

#: local values the strong form depends on, per node: fields and their first two derivatives
LOCAL = ("h", "hx", "hxx", "xi", "xix", "xixx", "w", "wx", "wxx")
#: parameters of the energy (as in softwet.meso.params.energy_parameters)
PARAMS = ("gamma_LV", "gamma_SL0", "gamma_SL1", "dgamma1", "cos_theta_Y0", "h_a", "kappa",
          "du_inf")


@cache
def strong_form(long_wave: bool) -> tuple[Callable[..., list], Callable[..., list]]:
    """(E, dE): the variations (dF/dh, dF/dxi, dF/du) as functions of LOCAL and PARAMS, and their
    partial derivatives dE[a][k] with respect to LOCAL[k] (flattened a-major)."""
    loc = sy.symbols(LOCAL, real=True)
    h, hx, hxx, xi, xix, xixx, w, wx, wxx = loc
    c = dict(zip(PARAMS, sy.symbols(PARAMS, real=True), strict=True))
    p, q, v = sy.symbols("p q v", real=True)  # h', xi', u'

    def m(z: Any) -> Any:
        return 1 + z**2 / 2 if long_wave else sy.sqrt(1 + z**2)

    lam = m(q) / (1 - v)  # eq:stretch
    g = lam - 1 - sy.log(lam)  # eq:rheology
    s = c["h_a"] / h
    f = (sy.Rational(5, 3) * s**2 - sy.Rational(2, 3) * s**5) * (
        c["gamma_LV"] * (c["cos_theta_Y0"] - 1) + c["dgamma1"] * g)  # eq:fhlambda
    phi = c["gamma_LV"] * m(p + q) + m(q) * (c["gamma_SL0"] + c["gamma_SL1"] * g + f)

    def ddx(e: Any) -> Any:
        """d/dx of a function of (h, h', xi', u') along the profile (u'' = w'')."""
        return sy.diff(e, h) * hx + sy.diff(e, p) * hxx + sy.diff(e, q) * xixx + sy.diff(e, v) * wxx

    E = [sy.diff(phi, h) - ddx(sy.diff(phi, p)),
         c["kappa"] * xi - ddx(sy.diff(phi, q)),
         c["kappa"] * w - ddx(sy.diff(phi, v))]
    sub = {p: hx, q: xix, v: c["du_inf"] + wx}  # u = u'_inf x + w
    E = [e.subs(sub) for e in E]
    dE = [sy.diff(e, a) for e in E for a in loc]
    args = (*loc, *c.values())
    return (sy.lambdify(args, E, modules="numpy", cse=True),
            sy.lambdify(args, dE, modules="numpy", cse=True))


class MirrorBC(FDBoundaryConditions):
    """One ghost node at each end, the mirror image of the first interior node: an even field
    (zero slope) or an odd one (ghost 2 u_0 - u_1, the point reflection; an odd field's own
    equation then holds it at zero on a symmetry axis). bice's NeumannBC would impose u' = 0 at
    the ghost node by a one-sided stencil, which is first-order on a symmetry axis."""

    def __init__(self, odd_left: bool = False, odd_right: bool = False) -> None:
        super().__init__()
        self.odd = (odd_left, odd_right)

    def update(self, x: np.ndarray, approx_order: int) -> None:
        n = len(x)
        rows = [0, *range(1, n + 1), n + 1]
        cols = [1, *range(n), n - 2]
        vals = [-1.0 if self.odd[0] else 1.0, *np.ones(n), -1.0 if self.odd[1] else 1.0]
        if self.odd[0]:
            rows, cols, vals = [*rows, 0], [*cols, 0], [*vals, 2.0]
        if self.odd[1]:
            rows, cols, vals = [*rows, n + 1], [*cols, n - 1], [*vals, 2.0]
        self.Q = sps.csr_matrix((vals, (rows, cols)), shape=(n + 2, n))
        self.G = 0.0

    def pad_x(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate(([2 * x[0] - x[1]], x, [2 * x[-1] - x[-2]]))


class MesoEquation(FiniteDifferencesEquation):
    """The fields (h, xi, w = u - u'_inf x) on nodes x; rhs = -dF/d(h, xi, u) (equilibria)."""

    def __init__(self, x: np.ndarray, fields: np.ndarray, par: dict[str, float],
                 long_wave: bool = False, symmetric: bool = True, compact: bool = True) -> None:
        #: 2: h and xi only (no Shuttleworth effect, lam_inf = 1: u = 0 is then exact)
        self.nfield = len(fields)
        super().__init__(shape=(self.nfield, x.size))
        #: Jacobian evaluations (one per Newton iteration, failed continuation attempts included)
        self.jacobians = 0
        self.x = [np.asarray(x, dtype=float)]
        self.u = np.array(fields, dtype=float)
        self.par = dict(par)
        #: continuation parameter: log ell_ec, kappa = gamma_LV / ell_ec^2 (as softwet's t)
        self.log_ell = 0.5 * math.log(self.par["gamma_LV"] / self.par["kappa"])
        self.E, self.dE = strong_form(long_wave)
        # operators for even fields, then for the odd w of the half domain (bice keeps one set
        # per equation object, so the first is taken out before building the second)
        self.bc = MirrorBC()
        even = self.operators(compact)
        self.bc = MirrorBC(odd_left=symmetric)
        odd = self.operators(compact)
        self.bc = MirrorBC()
        self.build_FD_matrices_1d(approx_order=2)  # bice's nabla/laplace: the even ones
        #: per field, the operators giving (value, first, second derivative)
        self.ops = (even, even, odd)

    def operators(self, compact: bool) -> list[sps.csr_matrix]:
        """Identity, d/dx and d2/dx2 with the current boundary conditions (self.bc).

        bice builds d2/dx2 with findiff, which on a non-uniform grid composes two first
        derivatives: a 5-point stencil that does not see the grid-scale (odd-even) mode, so
        that Newton's method converges only linearly at the contact line, where the wetting
        potential makes h'' large. ``compact``: the 3-point second derivative on the same
        nodes (Fornberg weights, as bice's boundary conditions use), applied to the same
        ghost-padded vector."""
        ops = [op.Q.tocsr() for op in self.build_FD_matrices_1d(approx_order=2)]
        if compact:
            assert self.bc is not None and self.x is not None
            xp = self.bc.pad_x(self.x[0])
            n = self.x[0].size
            w = np.array([fornberg.fd_weights(xp[i:i + 3], xp[i + 1], n=2) for i in range(n)])
            rows = np.repeat(np.arange(n), 3)
            cols = (np.arange(n)[:, None] + np.arange(3)[None, :]).ravel()
            L = sps.csr_matrix((w.ravel(), (rows, cols)), shape=(n, n + 2))
            ops[2] = (L @ self.bc.Q).tocsr()
        return ops

    def parameters(self) -> list[float]:
        # numpy's exp: a diverging corrector then yields inf/NaN residuals, which bice's
        # continuation treats as non-convergence (halving its step), not an exception
        with np.errstate(over="ignore"):
            kappa = self.par["gamma_LV"] * float(np.exp(-2 * self.log_ell))
        par = dict(self.par, kappa=kappa)
        return [par[k] for k in PARAMS]

    def locals_of(self, u: np.ndarray) -> list[np.ndarray]:
        out = [op @ u[i] for i in range(self.nfield) for op in self.ops[i]]
        return out + [np.zeros(u.shape[1])] * (9 - len(out))

    def variations(self, u: np.ndarray) -> np.ndarray:
        """dF/dh, dF/dxi, dF/du at the nodes (pointwise, units of gamma_LV / length)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            out = self.E(*self.locals_of(u), *self.parameters())
        return np.array([np.broadcast_to(e, u[0].shape) for e in out[: self.nfield]])

    def variation_jacobian(self, u: np.ndarray) -> list[list[sps.csr_matrix]]:
        """d(dF/dy_a)/dy_b as sparse blocks [a][b]: sum over the locals of field b of
        diag(dE_a / d local) times the local's operator."""
        n = u.shape[1]
        with np.errstate(invalid="ignore", divide="ignore"):
            d = self.dE(*self.locals_of(u), *self.parameters())
        self.jacobians += 1
        blocks = []
        for a in range(self.nfield):
            row = []
            for b in range(self.nfield):
                J = sps.csr_matrix((n, n))
                for k, op in enumerate(self.ops[b]):
                    coef = np.broadcast_to(d[9 * a + 3 * b + k], (n,))
                    if np.any(coef):
                        J = J + sps.diags(coef) @ op
                row.append(J)
            blocks.append(row)
        return blocks

    def rhs(self, u: np.ndarray) -> np.ndarray:
        return -self.variations(u)

    def jacobian(self, u: np.ndarray) -> sps.csr_matrix:
        return -sps.bmat(self.variation_jacobian(u), format="csr")


class MesoBranch(Problem):
    """Equilibria at fixed volume on the half domain, continued in log ell_ec."""

    def __init__(self, x: np.ndarray, fields: np.ndarray, par: dict[str, float],
                 volume_half: float, long_wave: bool = False, tol: float = 1e-9) -> None:
        super().__init__()
        self.meso = MesoEquation(x, fields, par, long_wave, symmetric=True)
        self.add_equation(self.meso)
        self.volume = VolumeConstraint(self.meso, variable=0)
        # bice integrates h itself by the trapezoidal rule: the film h_a counts as liquid
        self.volume.fixed_volume = volume_half + par["h_a"] * float(x[-1] - x[0])
        self.add_equation(self.volume)
        self.continuation_parameter = (self.meso, "log_ell")
        self.newton_solver = MyNewtonSolver()
        self.newton_solver.convergence_tolerance = tol
        self.newton_solver.max_iterations = 40
        self.continuation_stepper.convergence_tolerance = tol
        self.settings.neigs = 0  # no stability analysis: softwet's branch computes none either

    def fields(self) -> np.ndarray:
        """h, xi, u on the half domain."""
        h, xi = self.meso.u[:2]
        w = self.meso.u[2] if self.meso.nfield == 3 else 0 * h
        return np.array([h, xi, w + self.meso.par["du_inf"] * self.meso.x[0]])

    @property
    def pressure(self) -> float:
        return float(self.volume.u[0])

    def residual_max(self) -> float:
        """max |dF/dy - P dV/dy| at the nodes (units of gamma_LV / length), volume excluded."""
        return float(np.abs(self.rhs(self.u)[:-1]).max())


class MesoDynamicsEquation(MesoEquation):
    """eq:graddyn1 .. eq:graddyn3 on the full domain: rhs = (h_t, xi_t, u_t)."""

    def __init__(self, x: np.ndarray, fields: np.ndarray, par: dict[str, float],
                 eta: float = 1.0, zeta: float = 1.0, long_wave: bool = False) -> None:
        super().__init__(x, fields, par, long_wave, symmetric=False)
        self.eta, self.zeta = eta, zeta
        # the flux Q p' is odd at the walls (zero there): its divergence takes odd ghosts
        self.bc = MirrorBC(odd_left=True, odd_right=True)
        self.div = self.build_FD_matrices_1d(approx_order=2)[1].Q.tocsr()
        self.bc = MirrorBC()
        self.build_FD_matrices_1d(approx_order=2)
        self.Dx = self.ops[0][1]

    def rhs(self, u: np.ndarray) -> np.ndarray:
        E = self.variations(u)
        Q = u[0] ** 3 / (3 * self.eta)
        ht = self.div @ (Q * (self.Dx @ E[0]))
        return np.array([ht, -E[1] / self.zeta, -E[2] / self.zeta])

    def jacobian(self, u: np.ndarray) -> sps.csr_matrix:
        E = self.variations(u)
        B = self.variation_jacobian(u)
        h = u[0]
        left = self.div @ sps.diags(h**3 / (3 * self.eta)) @ self.Dx
        rows = [[left @ B[0][b] for b in range(3)],
                [-B[1][b] / self.zeta for b in range(3)],
                [-B[2][b] / self.zeta for b in range(3)]]
        rows[0][0] = rows[0][0] + self.div @ sps.diags(h**2 / self.eta * (self.Dx @ E[0]))
        return sps.bmat(rows, format="csr")


class MesoSpreading(Problem):
    """The gradient dynamics from an initial state, stepped by bice's adaptive BDF (scipy's
    variable-order BDF with the analytical sparse Jacobian)."""

    def __init__(self, x: np.ndarray, fields: np.ndarray, par: dict[str, float],
                 rtol: float, atol: float, eta: float = 1.0, zeta: float = 1.0,
                 long_wave: bool = False) -> None:
        super().__init__()
        self.meso = MesoDynamicsEquation(x, fields, par, eta, zeta, long_wave)
        self.add_equation(self.meso)
        self.time_stepper = time_steppers.BDF(self)
        self.time_stepper.rtol, self.time_stepper.atol = rtol, atol
        self.time_stepper.factory_reset()  # the scipy solver is built with the tolerances

    def run(self, t_end: float) -> tuple[np.ndarray, int]:
        """Step to t_end; the state at t_end from BDF's dense output. Returns it and the steps."""
        steps = 0
        while self.time < t_end:
            self.time_step()
            steps += 1
        bdf = self.time_stepper.bdf
        assert bdf is not None
        y = bdf.dense_output()(t_end).reshape(self.meso.shape)
        return y, steps
