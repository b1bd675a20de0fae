"""Newton's method on bordered banded systems.

The Jacobian of the mesoscopic equations is a banded Hessian H bordered by a few constraint
rows/columns (volume, phase condition, arclength): [[H, B], [C, D]]. It is solved by block
elimination: one banded LU (LAPACK gbsv via scipy) with the borders as extra right-hand sides,
then a k x k Schur complement. Cost is linear in the number of nodes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded

from softwet.errors import ConvergenceError
from softwet.solvers import NewtonOptions, NewtonStats


@dataclass
class Bordered:
    """The matrix [[H, B], [C, D]] with H banded (storage ab, bands (l, u))."""

    ab: np.ndarray
    bands: tuple[int, int]
    B: np.ndarray  # (n, k)
    C: np.ndarray  # (k, n)
    D: np.ndarray  # (k, k)

    @property
    def n(self) -> int:
        return self.ab.shape[1]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        rhs = np.asarray(rhs, dtype=float)
        vec = rhs.ndim == 1
        R = rhs[:, None] if vec else rhs
        n, k = self.n, self.B.shape[1]
        X = solve_banded(self.bands, self.ab, np.column_stack([R[:n], self.B]),
                         overwrite_ab=False, check_finite=False)
        X0, XB = X[:, : R.shape[1]], X[:, R.shape[1]:]
        if k:
            S = self.D - self.C @ XB
            Y = np.linalg.solve(S, R[n:] - self.C @ X0)
            sol = np.vstack([X0 - XB @ Y, Y])
        else:
            sol = X0
        return sol[:, 0] if vec else sol

    def extend(self, col: np.ndarray, row: np.ndarray, corner: float) -> Bordered:
        """One more border: [[M, col], [row, corner]] (used by arclength continuation)."""
        n = self.n
        k = self.B.shape[1]
        B = np.column_stack([self.B, col[:n]])
        C = np.vstack([self.C, row[None, :n]])
        D = np.zeros((k + 1, k + 1))
        D[:k, :k] = self.D
        D[:k, k] = col[n:]
        D[k, :k] = row[n:]
        D[k, k] = corner
        return Bordered(self.ab, self.bands, B, C, D)


def _norms(R: np.ndarray, scale: np.ndarray) -> tuple[float, float]:
    s = np.abs(R * scale)
    return float(s.max()), float(np.sqrt(np.mean(s**2)))


def newton(fun: Callable[[np.ndarray], tuple[np.ndarray, Bordered]], z0: np.ndarray,
           scale: Callable[[np.ndarray], np.ndarray], admissible: Callable[[np.ndarray], bool],
           opts: NewtonOptions, what: str = "Newton", mass: np.ndarray | None = None,
           tau0: float = 0.0, roundoff: Callable[[np.ndarray], float] | None = None,
           residual: Callable[[np.ndarray], np.ndarray] | None = None
           ) -> tuple[np.ndarray, NewtonStats]:
    """Damped Newton; raises ConvergenceError (with the residual history) on failure.

    Converged when max |scale(z) * R| <= tol; the line search backtracks on the (smooth) merit
    ||scale * R||_2 with an Armijo condition, rejecting inadmissible trial states.

    A stagnating residual is accepted below ``floor * tol`` or below ``roundoff(z)``, the
    round-off level of the residual if the problem knows it.

    With ``tau0 > 0`` it is pseudo-transient continuation from a poor initial guess: the
    Jacobian gets ``mass / tau`` added to its diagonal (an implicit gradient-flow step of
    pseudo-time tau), and tau grows with the residual decrease (switched evolution relaxation)
    until the iteration is plain Newton.

    ``residual(z)``, the residual alone where it is cheaper than ``fun``, evaluates the trial
    states that are likely rejected (the damped ones, and the full step after an iteration
    that needed damping); the accepted one then gets its Jacobian from ``fun``.
    """
    t0 = time.perf_counter()
    st = NewtonStats()
    z = np.array(z0, dtype=float)
    G, J = fun(z)
    r, m = _norms(G, scale(z))
    st.residuals.append(r)
    tau = tau0
    backtracked = False  # the last iteration's line search needed damping

    def floor(z: np.ndarray) -> float:
        """The residual below which a stagnating Newton has reached round-off."""
        return max(opts.floor * opts.tol, roundoff(z) if roundoff else 0.0)

    def fail(msg: str) -> None:
        st.seconds = time.perf_counter() - t0
        raise ConvergenceError(f"{what}: {msg}", st.residuals)

    while True:
        if not np.isfinite(r):
            fail("residual is not finite")
        if r <= opts.tol:
            st.converged = True
            break
        if st.iterations >= opts.max_iter:
            fail(f"no convergence in {opts.max_iter} iterations (tol {opts.tol:g})")
        st.iterations += 1
        if tau > 0 and tau < 1e12 and mass is not None:
            # pseudo-transient step: accept any admissible state that does not blow up
            while True:
                Jp = Bordered(J.ab.copy(), J.bands, J.B, J.C, J.D)
                Jp.ab[J.bands[1]] += mass / tau
                zt = z - Jp.solve(G)
                st.linear_solves += 1
                if admissible(zt):
                    Gt, Jt = fun(zt)
                    rt, mt = _norms(Gt, scale(zt))
                    if np.isfinite(mt) and mt < 2 * m:
                        break
                tau /= 4
                st.backtracks += 1
                if tau < 1e-14:
                    fail("pseudo-transient step size underflow")
            tau *= min(max(m / mt, 0.25), 10.0)
        else:
            dz = -J.solve(G)
            st.linear_solves += 1
            alpha, backtracks = 1.0, st.backtracks
            while True:
                zt = z + alpha * dz
                if admissible(zt):
                    damped = residual is not None and (alpha < 1.0 or backtracked)
                    Gt, Jt = (residual(zt), None) if damped else fun(zt)
                    rt, mt = _norms(Gt, scale(zt))
                    if np.isfinite(mt) and mt <= (1 - opts.armijo * alpha) * m:
                        if damped:
                            Gt, Jt = fun(zt)
                            rt, mt = _norms(Gt, scale(zt))
                        break
                    if alpha == 1.0 and rt > 0.5 * r and r <= floor(z):
                        # the full Newton step does not lower a residual already at the
                        # round-off floor: converged here (backtracking would only find a
                        # step that lowers it by round-off)
                        st.converged = True
                        st.seconds = time.perf_counter() - t0
                        return z, st
                alpha /= 2
                st.backtracks += 1
                if alpha < opts.min_damping:
                    fail(f"line search failed (damping < {opts.min_damping:g})")
            backtracked = st.backtracks > backtracks
        stagnated = rt > 0.5 * r and rt <= floor(zt)
        z, G, J, r, m = zt, Gt, Jt, rt, mt
        st.residuals.append(r)
        if stagnated:  # Newton has reached the round-off level of the residual
            st.converged = True
            break
    st.seconds = time.perf_counter() - t0
    return z, st
