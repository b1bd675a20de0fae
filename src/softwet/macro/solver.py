"""Newton's method for the neo-Hookean drop problem, with the scalar unknowns bordered.

The six scalar unknowns (theta_L, r, one-sided tangents) couple to every wetted dof through the
Laplace pressure; left inside the sparse matrix they make the direct solver ten times slower.
So the bulk block K is factorised alone (UMFPACK: the follower pressure makes it unsymmetric)
and the scalars are eliminated through their 6 x 6 Schur complement.
"""

from __future__ import annotations

import time

import ngsolve as ng
import numpy as np

from softwet.errors import ConvergenceError
from softwet.macro.model import MacroModel
from softwet.solvers import NewtonOptions, NewtonStats


def _numpy(vec: ng.BaseVector) -> np.ndarray:
    return vec.FV().NumPy()


class BorderedSolver:
    """Solve J dz = b with J = [[K, B], [C, D]] split at the scalar dofs ``nums``."""

    def __init__(self, mat: ng.BaseMatrix, free: ng.BitArray, nums: np.ndarray) -> None:
        self.mat, self.nums = mat, nums
        bulk = ng.BitArray(free)
        for k in nums:
            bulk[int(k)] = False
        self.bulk = np.array(list(bulk), dtype=bool)
        self.Kinv = mat.Inverse(bulk, inverse="umfpack")
        n = len(nums)
        e = mat.CreateColVector()
        col = mat.CreateColVector()
        self.KinvB = []
        self.C = np.zeros((n, len(self.bulk)))
        self.D = np.zeros((n, n))
        tmp = mat.CreateColVector()
        for j, k in enumerate(nums):
            _numpy(e)[:] = 0.0
            _numpy(e)[k] = 1.0
            col.data = mat * e
            B = _numpy(col).copy()
            self.D[:, j] = B[nums]
            B[~self.bulk] = 0.0
            if np.any(B):               # the tangent unknowns do not enter the bulk rows
                _numpy(tmp)[:] = B
                x = mat.CreateColVector()
                x.data = self.Kinv * tmp
                B = _numpy(x).copy()
            self.KinvB.append(B)
            col.data = mat.T * e
            row = _numpy(col).copy()
            row[~self.bulk] = 0.0
            self.C[j] = row
        self.KinvB = np.array(self.KinvB)          # (n, ndof)
        self.S = self.D - self.C @ self.KinvB.T    # Schur complement on the scalars

    def solve(self, b: np.ndarray) -> np.ndarray:
        rhs = self.mat.CreateColVector()
        bb = b.copy()
        bb[~self.bulk] = 0.0
        _numpy(rhs)[:] = bb
        y = self.mat.CreateColVector()
        y.data = self.Kinv * rhs
        yv = _numpy(y).copy()
        dn = np.linalg.solve(self.S, b[self.nums] - self.C @ yv)
        z = yv - self.KinvB.T @ dn
        z[self.nums] = dn
        return z


def newton(model: MacroModel, gf: ng.GridFunction, opts: NewtonOptions, label: str = "") -> NewtonStats:
    """Solve the residual form of ``model`` for ``gf`` in place, from its current value.

    Backtracking line search on the Euclidean norm of the free residual; raises ConvergenceError
    (with the residual history) when it fails, leaving ``gf`` at the last iterate.
    """
    t0 = time.perf_counter()
    a, fes = model.form, model.fes
    free = fes.FreeDofs()
    mask = np.array(list(free), dtype=bool)
    nums = model.number_dofs()
    res = gf.vec.CreateVector()
    trial = gf.vec.CreateVector()
    stats = NewtonStats()

    def residual(vec: ng.BaseVector) -> tuple[np.ndarray, float]:
        a.Apply(vec, res)
        r = _numpy(res).copy()
        r[~mask] = 0.0
        return r, float(np.linalg.norm(r)) if np.all(np.isfinite(r)) else float("inf")

    r, rn = residual(gf.vec)
    stats.residuals.append(rn)
    while rn > opts.tol:
        if stats.iterations >= opts.max_iter:
            raise ConvergenceError(f"Newton{label} did not converge in {opts.max_iter} iterations",
                                   stats.residuals)
        a.AssembleLinearization(gf.vec)
        dz = BorderedSolver(a.mat, free, nums).solve(r)
        x0 = _numpy(gf.vec).copy()
        if np.max(np.abs(dz)) < 1e-13 * (1 + np.max(np.abs(x0))) and rn < opts.floor * opts.tol:
            break   # the residual sits at its round-off floor
        alpha = 1.0
        while True:
            _numpy(trial)[:] = x0 - alpha * dz
            r_new, rn_new = residual(trial)
            if rn_new < (1 - opts.armijo * alpha) * rn or rn_new < opts.tol:
                break
            alpha /= 2
            stats.backtracks += 1
            if alpha < opts.min_damping:
                raise ConvergenceError(f"Newton{label}: line search failed at iteration "
                                       f"{stats.iterations}", stats.residuals + [rn_new])
        _numpy(gf.vec)[:] = _numpy(trial)
        r, rn = r_new, rn_new
        stats.iterations += 1
        stats.linear_solves += 1
        stats.residuals.append(rn)
    stats.seconds = time.perf_counter() - t0
    stats.converged = True
    return stats
