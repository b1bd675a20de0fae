"""Newton's method for the neo-Hookean drop problem, with the scalar unknowns bordered.

The six scalar unknowns (theta_L, r, one-sided tangents; with gravity a seventh, the
contact-line height) couple to every wetted dof through the Laplace pressure; left inside the
sparse matrix they would make the direct solver much slower. So the bulk block K is factorised
alone and the scalars are eliminated through their small Schur complement: J = [[K, B], [C, D]].

The linear algebra works on the assembled matrix as scipy CSR arrays (views of NGSolve's), from
which scipy's indexing takes the blocks K, B, C, D. K is factorised by MKL PARDISO (pypardiso)
as an unsymmetric matrix (the follower pressure), with weighted matching where pivots would
otherwise be perturbed (the pressure block of the Taylor-Hood pair is zero; class Pardiso).
PARDISO is several times faster than UMFPACK here (docs/benchmarks.md). Where pypardiso is not
installed (it needs MKL: x86_64 only), NGSolve's UMFPACK is used.

Newton reuses a factorisation while it contracts fast (the chord method, as SUNDIALS KINSOL
does): the Jacobian is refreshed only when an iteration reduces the residual by less than
REFRESH, or a line search with the old one fails. From the prolongated state of the previous
level, one factorisation per level is typical.
"""

from __future__ import annotations

import ctypes
import math
import os
import time

import ngsolve as ng
import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from softwet.errors import ConvergenceError
from softwet.macro.model import MacroModel
from softwet.solvers import NewtonOptions, NewtonStats, serial_openblas

#: keep the factorisation while each iteration reduces the residual at least this much
REFRESH = 0.1
#: below NewtonOptions.floor * tol, a fresh Newton step that reduces the residual by less than
#: this has reached the round-off floor (stiff, prestretched substrates: ~6e-10 at G = 1000)
FLOOR_CONTRACTION = 0.5

try:
    import pypardiso
except ImportError:  # no MKL on this platform
    pypardiso = None


class Pardiso:
    """MKL PARDISO (through pypardiso's library handle) with its phases apart: the symbolic
    analysis (phase 11) once per sparsity pattern, the numerical factorisation (22) for each
    Jacobian, the solves (33). pypardiso's own ``factorize``/``solve`` redo the analysis each
    time and copy and compare the matrix at every solve, which costs as much as the solve.

    Real unsymmetric (mtype 11) with scaling. A pattern is first analysed without the maximum
    weighted matching: the ordering then keeps the matrix's structural symmetry, and analysis
    and factorisation take a third and a half of the time with matching (53k dofs). Where the
    factorisation has to perturb pivots (the zero pressure block of the Taylor-Hood pair on
    stiff substrates, ell_ec <~ 1e-2: 249 of 36k at ell_ec = 1e-3, and a relative residual
    of 6e-2 instead of 7e-8), the pattern is analysed again with the matching, which moves
    large entries onto the diagonal before the ordering, and factorised again (measured;
    docs/benchmarks.md). Perturbed solves are never used: near the round-off floor of stiff
    substrates Newton would stall on them. Whether a stiffness needed it is remembered: a new
    pattern at a shear modulus G at least that stiff starts with the matching (the refined
    levels of a stiff solve), a softer one or a smaller pattern (a new start mesh) without.
    """

    def __init__(self) -> None:
        # MKL's OpenMP threads sleep at once after a call instead of spinning for 200 ms on the
        # cores that NGSolve's assembly needs next (read when MKL starts; the user's value wins)
        os.environ.setdefault("KMP_BLOCKTIME", "0")
        self.handle = pypardiso.PyPardisoSolver(mtype=11)
        iparm = self.handle.iparm
        iparm[:] = 0
        iparm[0] = 1     # our settings, not MKL's defaults:
        iparm[1] = 0     # minimum-degree ordering: faster analysis than METIS here, same fill
        iparm[7] = 0     # no iterative refinement: it does not lower the residual of these
        #                  ill-conditioned systems (~4e-9 relative either way), and triples a solve
        iparm[9] = 13    # pivot perturbation 1e-13 (MKL's default for unsymmetric matrices)
        iparm[10] = 1    # scaling; weighted matching (iparm[12]) where needed: factorize
        self.ia = self.ja = None
        self.K: sps.csr_matrix | None = None
        self.G_matching = math.inf  # the softest G whose factorisation needed the matching

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        h = self.handle
        h.set_phase(phase)
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        one = ctypes.byref(ctypes.c_int32(1))
        h._mkl_pardiso(h.pt.ctypes.data_as(ctypes.POINTER(h._pt_type[0])), one, one,
                       ctypes.byref(ctypes.c_int32(h.mtype)), ctypes.byref(ctypes.c_int32(phase)),
                       ctypes.byref(ctypes.c_int32(self.K.shape[0])),
                       self.K.data.ctypes.data_as(f64), self.ia.ctypes.data_as(i32),
                       self.ja.ctypes.data_as(i32), h.perm.ctypes.data_as(i32),
                       ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])),
                       h.iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(0)),
                       b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(err))
        if err.value:
            raise ConvergenceError(f"PARDISO failed in phase {phase} with error {err.value}", [])
        return x

    def factorize(self, K: sps.csr_matrix, G: float = math.inf) -> None:
        """Factorise K, the Jacobian at the shear modulus G; the analysis is redone only when
        K's sparsity pattern is new (a Newton iteration or a chain's next point on the same
        mesh keeps it)."""
        ia = (K.indptr + 1).astype(np.int32)              # PARDISO counts from 1
        ja = (K.indices + 1).astype(np.int32)
        new = self.ia is None or not (np.array_equal(ia, self.ia) and np.array_equal(ja, self.ja))
        empty = np.zeros((K.shape[0], 1))
        if new and self.ia is not None:
            self._call(-1, empty)                         # release the old pattern's memory
            if K.shape[0] < self.ia.size - 1:
                self.G_matching = math.inf
        self.K, self.ia, self.ja = K, ia, ja
        if new:
            self.handle.iparm[12] = int(G >= self.G_matching)
            self._call(11, empty)
        self._call(22, empty)
        if self.handle.iparm[13] > 0 and not self.handle.iparm[12]:  # perturbed pivots
            self.G_matching = min(self.G_matching, G)
            self.handle.iparm[12] = 1
            self._call(11, empty)
            self._call(22, empty)

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """K^-1 b, or K^-T b (the same factors: iparm[11] = 2)."""
        self.handle.iparm[11] = 2 if transposed else 0
        try:
            return np.ascontiguousarray(self._call(33, np.asfortranarray(b)))
        finally:
            self.handle.iparm[11] = 0


_PARDISO: list[Pardiso] = []


def _pardiso() -> Pardiso:
    """One PARDISO instance per process (making one searches the disk for MKL: slow)."""
    if not _PARDISO:
        _PARDISO.append(Pardiso())
    return _PARDISO[0]


def _numpy(vec: ng.BaseVector) -> np.ndarray:
    return vec.FV().NumPy()


def csr(mat: ng.BaseMatrix) -> sps.csr_matrix:
    """The assembled NGSolve matrix as scipy CSR (its arrays, not a copy of them)."""
    val, col, ind = mat.CSR()
    return sps.csr_matrix((np.asarray(val), np.asarray(col), np.asarray(ind)),
                          shape=(mat.height, mat.width))


class BorderedSolver:
    """A factorisation of J = [[K, B], [C, D]] (see the module docstring) and its solves.

    K is the principal submatrix of the free dofs other than ``nums``.
    """

    def __init__(self, A: sps.csr_matrix, free: np.ndarray, nums: np.ndarray,
                 mat: ng.BaseMatrix | None = None, free_bits: ng.BitArray | None = None,
                 G: float = math.inf) -> None:
        is_num = np.zeros(A.shape[0], bool)
        is_num[nums] = True
        self.bulk = np.flatnonzero(free & ~is_num)
        self.nums, self.n = nums, A.shape[0]
        rows = A[self.bulk]
        self.K = rows[:, self.bulk]
        B = rows[:, nums].toarray()
        scal = A[nums]
        self.C = scal[:, self.bulk].toarray()
        self.D = scal[:, nums].toarray()
        if pypardiso is not None:
            self._lu, self.G = _pardiso(), G
            self._lu.factorize(self.K, G)
        else:  # NGSolve's UMFPACK on the free non-scalar dofs
            bits = ng.BitArray(free_bits)
            for k in nums:
                bits[int(k)] = False
            self._inv, self._mat = mat.Inverse(bits, inverse="umfpack"), mat
        self.KinvB = np.zeros_like(B)                 # (nb, ns); the tangent columns are empty
        live = np.flatnonzero(np.any(B != 0, axis=0))
        if live.size:
            self.KinvB[:, live] = self._solve_K(B[:, live])
        self.S = self.D - self.C @ self.KinvB         # Schur complement on the scalars

    def _solve_K(self, rhs: np.ndarray, transposed: bool = False) -> np.ndarray:
        if pypardiso is not None:
            if self._lu.K is not self.K:  # the process's PARDISO has factorised another matrix since
                self._lu.factorize(self.K, self.G)
            return self._lu.solve(rhs, transposed)
        if transposed:  # NGSolve's inverse has no transposed solve: scipy's SuperLU (rare path)
            return spla.splu(self.K.tocsc()).solve(rhs, trans="T")
        out = np.empty_like(rhs)
        v, x = self._mat.CreateColVector(), self._mat.CreateColVector()
        cols = rhs.reshape(rhs.shape[0], -1)
        for j in range(cols.shape[1]):
            _numpy(v)[:] = 0.0
            _numpy(v)[self.bulk] = cols[:, j]
            x.data = self._inv * v
            out.reshape(cols.shape)[:, j] = _numpy(x)[self.bulk]
        return out

    def solve(self, b: np.ndarray) -> np.ndarray:
        bulk = self.bulk
        y = self._solve_K(b[bulk])
        dn = np.linalg.solve(self.S, b[self.nums] - self.C @ y)
        z = np.zeros(self.n)
        z[bulk] = y - self.KinvB @ dn
        z[self.nums] = dn
        return z

    def solve_transposed(self, g: np.ndarray) -> np.ndarray:
        """J^-T g (a dual solution: J^T z = dQ/dx for a goal Q, RefineOptions.goal).

        J^T = [[K^T, C^T], [B^T, D^T]] with the Schur complement S^T on the scalars:
        S^T z_n = g_n - (K^-1 B)^T g_b, then K^T z_b = g_b - C^T z_n."""
        bulk = self.bulk
        zn = np.linalg.solve(self.S.T, g[self.nums] - self.KinvB.T @ g[bulk])
        z = np.zeros(self.n)
        z[bulk] = self._solve_K(g[bulk] - self.C.T @ zn, transposed=True)
        z[self.nums] = zn
        return z


def jacobian(model: MacroModel, gf: ng.GridFunction, mask: np.ndarray | None = None
             ) -> BorderedSolver:
    """The factorised Jacobian of ``model`` at the state ``gf`` (which has a drop shape);
    ``mask``: model.free_mask(), if the caller has it."""
    model.update_load(_numpy(gf.vec))
    model.linearize(gf.vec)
    mat = model.form.mat
    return BorderedSolver(csr(mat), model.free_mask() if mask is None else mask,
                          model.number_dofs(), mat, model.fes.FreeDofs(), model.G.Get())


@serial_openblas
def newton(model: MacroModel, gf: ng.GridFunction, opts: NewtonOptions, label: str = "",
           max_jacobians: int | None = None, keep: list | None = None) -> NewtonStats:
    """Solve the residual form of ``model`` for ``gf`` in place, from its current value.

    ``max_jacobians`` bounds the factorisations (the cost of an attempt that a continuation can
    take over when it fails). ``keep``: a list that receives the last factorisation (a Jacobian
    near the solution, for a tangent predictor).

    Newton with a backtracking line search on the Euclidean norm of the free residual, reusing
    a factorisation while it contracts by REFRESH per iteration. Converged below ``opts.tol``,
    or below ``opts.floor * tol`` where a step with a fresh Jacobian no longer descends (the
    round-off floor). Raises ConvergenceError (with the residual history) when it fails,
    leaving ``gf`` at the last iterate.
    """
    t0 = time.perf_counter()
    mask = model.free_mask()
    res = gf.vec.CreateVector()
    trial = gf.vec.CreateVector()
    stats = NewtonStats()
    J: BorderedSolver | None = None

    def residual(vec: ng.BaseVector) -> tuple[np.ndarray, float]:
        # gravity: the drop's pressure is refreshed at every state evaluated, so that the
        # residual is exact (MacroModel.update_load; a state without a drop shape is rejected)
        if not model.update_load(_numpy(vec)):
            return _numpy(res).copy() * 0.0, float("inf")
        model.apply(vec, res)
        r = _numpy(res).copy()
        r[~mask] = 0.0
        return r, float(np.linalg.norm(r)) if np.all(np.isfinite(r)) else float("inf")

    def fresh_jacobian() -> BorderedSolver:
        stats.jacobians += 1
        return jacobian(model, gf, mask)

    r, rn = residual(gf.vec)
    stats.residuals.append(rn)
    while rn > opts.tol:
        if stats.iterations >= opts.max_iter:
            raise ConvergenceError(f"Newton{label} did not converge in {opts.max_iter} iterations",
                                   stats.residuals)
        fresh = J is None
        if fresh:
            if max_jacobians is not None and stats.jacobians >= max_jacobians:
                raise ConvergenceError(f"Newton{label} did not converge with {max_jacobians} "
                                       f"Jacobians", stats.residuals)
            J = fresh_jacobian()
            if keep is not None:
                keep[:] = [J]
        dz = J.solve(r)
        stats.linear_solves += 1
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
                break
        if alpha < opts.min_damping:
            if not fresh:  # an old factorisation: try again with the Jacobian of this state
                J = None
                continue
            if rn < opts.floor * opts.tol:
                break      # no descent with a fresh Jacobian: the residual's round-off floor
            raise ConvergenceError(f"Newton{label}: line search failed at iteration "
                                   f"{stats.iterations}", stats.residuals + [rn_new])
        _numpy(gf.vec)[:] = _numpy(trial)
        at_floor = fresh and rn < opts.floor * opts.tol and rn_new > FLOOR_CONTRACTION * rn
        if alpha < 1.0 or rn_new > REFRESH * rn:
            J = None  # slow contraction: refresh the Jacobian at the next iteration
        r, rn = r_new, rn_new
        stats.iterations += 1
        stats.residuals.append(rn)
        if at_floor:  # a fresh Newton step that hardly helps below FLOOR * tol: round-off
            break
    stats.seconds = time.perf_counter() - t0
    stats.converged = True
    return stats
