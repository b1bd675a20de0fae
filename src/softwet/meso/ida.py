"""The gradient dynamics integrated with SUNDIALS IDA (scikit-sundae): evolve(integrator='ida').

IDA (variable-order BDF, orders 1-5) gets the same implicit system F(y, y') = 0 and the same
analytic Jacobian dF/dy + cj dF/dy' as ``softwet.meso.integrate.bdf2`` (the default integrator,
which rejects any step that would raise the energy; IDA is the cross-check). ``ida_integrate``
steps with ``method='onestep'`` (stop time t_eval[-1], as ``IDA.solve`` does), interpolates at
the output times and calls ``on_step(t, y)`` after every internal step (it may stop the run),
so that steps can be counted and recorded; scikit-sundae 1.2 itself reports only residual and
Jacobian evaluations (its error test and Newton failures are not exposed). IDA evaluates the
residual once per Newton iteration, so ``residual_evaluations`` ~ Newton iterations.

Error test: the pressures p and the Dirichlet rows are declared algebraic, and by default
(``suppress_alg=True``) they are left out of the error test as bdf2 does, through an absolute
tolerance of SUPPRESS (1e300) on them (the effect of IDASetSuppressAlg, which scikit-sundae does
not expose; p = dF/dh / w is a function of the differential unknowns, the system has index 1).
With p in the error test IDA over-resolves p (very sensitive to h near h_a) and, restarted late
in a spreading run, stays at low order with a new Jacobian every other step (measured in
docs/benchmarks.md, "IDA"). The same weights enter IDA's Newton test, which so converges p only
through h, like bdf2's. Quantities as sensitive to h errors as the dissipation (quadratic in
the pressure gradients) scatter between IDA's steps by up to ~1% at rtol 1e-4 while F, h, xi
and u stay within the tolerance (tests/meso/test_evolve.py); bdf2's do not, with the same
Newton test and constant (a third of the error tolerance).

Linear solver (``linsolver``):

* ``'sparse'`` (SuperLU_MT; the default): our CSC Jacobian scattered into the sparsity pattern of
  the initial Jacobian, O(nnz) memory, and the only choice for periodic meshes (wrap-around
  corners). Threads: scikit-sundae's ``nthreads`` is the ``nprocs`` of SuperLU_MT, but its
  factorization runs in an OpenMP parallel region of the bundled libgomp whose team has the
  OpenMP default size (the number of cores) whatever ``nthreads`` is; the idle threads
  spin-wait and compete with ours and numpy's BLAS threads. ``ida_integrate`` therefore sets the
  team size of scikit-sundae's *own* copy of the OpenMP runtime (the wheel bundles a libgomp
  under a mangled name, used by SuperLU_MT only) to ``nthreads`` with ``omp_set_num_threads``
  (``limit_openmp_threads``): it touches neither the environment (child processes, libraries
  loaded later) nor numpy's or scipy's BLAS thread pools. Where no bundled runtime is found
  (e.g. a build against the system's libgomp) nothing is changed; set OMP_NUM_THREADS=1 there.
* ``'band'`` (non-periodic only): scikit-sundae 1.2 hands the Jacobian callback a dense N x N
  template and copies its band, so memory is 8 N^2 bytes; we write the nonzeros of
  ``system.jacobian`` into it and zero them on the next call. Bandwidths are read off the
  Jacobian.

Restarts (softwet.meso.evolution restarts IDA at every output time): ``consistent_state`` makes
the algebraic unknowns of a state exact (IDA's own p satisfies its equation only to the Newton
tolerance, more than the 1e-8 accepted as consistent), and ``first_step`` = the result's
``dt_last`` (the last step not shortened to land on the stop time) spares the ramp-up from IDA's
small initial step.
"""

from __future__ import annotations

import ctypes
import functools
import math
import warnings
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import scipy.sparse as sps
import sksundae
from sksundae.ida import IDA

from softwet.errors import ConvergenceError, ParameterError

SUPPRESS = 1e300  # absolute tolerance that takes an unknown out of IDA's error test


@dataclass
class IDAResult:
    """Solution at the output times (``y[k]`` at ``t[k]``, ``t[0]`` the initial state).

    ``t_final``, ``y_final``: the last internal step (t_eval[-1], or where ``on_step`` stopped
    the run, ``stopped``; then ``t`` and ``y`` hold the output times reached before).
    ``dt_last``: the size of the last step not shortened to land on t_eval[-1] (the first step
    of a restart).
    """

    t: np.ndarray
    y: np.ndarray
    stats: dict[str, int] = field(default_factory=dict)
    success: bool = True
    message: str = ""
    t_final: float = math.nan
    y_final: np.ndarray = field(default_factory=lambda: np.empty(0))
    dt_last: float = math.nan
    stopped: bool = False


def initial_derivative(system: Any, y0: np.ndarray) -> np.ndarray:
    """y' consistent with y0: -F(y0, 0) / diag(dF/dy') on differential rows, 0 on algebraic.

    F is linear in y' with a diagonal (lumped) dF/dy', read off as F(y0, 1) - F(y0, 0).
    """
    F = system.residual(y0, np.zeros_like(y0))
    M = system.residual(y0, np.ones_like(y0)) - F
    yp = np.zeros_like(y0)
    diff = M != 0
    diff[_algebraic(system)] = False
    yp[diff] = -F[diff] / M[diff]
    return yp


def consistent_state(system: Any, y: np.ndarray) -> np.ndarray:
    """``y`` with its algebraic unknowns solving their equations: p = dF/dh / w, and 0 at the
    Dirichlet rows (whose residual is the value itself).

    A Newton step on the p rows in p, which is exact as they are linear in p with constant
    diagonal coefficients (w p - dF/dh, read off as the change of F under p -> p + 1); the
    differential unknowns (and so the volume and the energy) are not changed.
    """
    y = np.array(y, dtype=float)
    zero = np.zeros_like(y)
    p, fixed = np.asarray(system.algebraic, int), np.asarray(system.dirichlet, int)
    if fixed.size:
        y[fixed] -= system.residual(y, zero)[fixed]
    F = system.residual(y, zero)
    e = zero.copy()
    e[p] = 1.0
    y[p] -= F[p] / (system.residual(y + e, zero)[p] - F[p])
    return y


def _algebraic(system: Any) -> np.ndarray:
    return np.union1d(system.algebraic, system.dirichlet).astype(int)


@functools.cache
def _bundled_openmp() -> ctypes.CDLL | None:
    """scikit-sundae's own OpenMP runtime (auditwheel / delocate copy), if any."""
    root = Path(sksundae.__file__).resolve().parent
    for d in (root.parent / "scikit_sundae.libs", root / ".dylibs"):
        for pattern in ("libgomp*.so*", "libomp*.dylib", "libgomp*.dylib"):
            for lib in sorted(d.glob(pattern)):
                try:
                    dll = ctypes.CDLL(str(lib))
                    dll.omp_set_num_threads.argtypes = [ctypes.c_int]
                    return dll
                except (OSError, AttributeError):
                    continue
    return None


def limit_openmp_threads(n: int = 1) -> bool:
    """Set the OpenMP team size of scikit-sundae's bundled runtime (SuperLU_MT's) to ``n`` for
    the calling thread; False when there is no bundled runtime (nothing is changed)."""
    lib = _bundled_openmp()
    if lib is None:
        return False
    lib.omp_set_num_threads(int(n))
    return True


_PATTERNS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _pattern(system: Any, y0: np.ndarray) -> sps.csc_matrix:
    """The sparsity pattern of dF/dy + cj dF/dy' (sorted CSC), once per system: the structure
    of ``system.jacobian`` does not depend on y (explicit zeros are kept)."""
    try:
        return _PATTERNS[system]
    except (KeyError, TypeError):
        pass
    J0 = system.jacobian(y0, 1.0).tocsc()
    J0.sort_indices()
    try:
        _PATTERNS[system] = J0
    except TypeError:  # not weakly referenceable: no cache
        pass
    return J0


def _jacfn(system: Any, J0: sps.csc_matrix, linsolver: str) -> tuple[Any, dict[str, Any]]:
    """The Jacobian callback and the solver options for ``linsolver``."""
    J0 = J0.tocsc()
    J0.sort_indices()
    N = J0.shape[0]
    if linsolver == "sparse":
        pattern = sps.csc_matrix((np.ones(J0.nnz), J0.indices, J0.indptr), shape=J0.shape)
        # CSC order = sorted col * N + row
        keys = J0.indices + N * np.repeat(np.arange(N, dtype=np.int64), np.diff(J0.indptr))

        def jac(t: float, y: np.ndarray, yp: np.ndarray, res: np.ndarray, cj: float,
                JJ: np.ndarray) -> None:
            J = system.jacobian(y, cj).tocsc()
            J.sort_indices()
            if np.array_equal(J.indptr, J0.indptr) and np.array_equal(J.indices, J0.indices):
                JJ[:] = J.data  # the same structure: the values in the pattern's order
                return
            J = J.tocoo()
            k = J.row + N * J.col.astype(np.int64)
            pos = np.minimum(np.searchsorted(keys, k), keys.size - 1)
            if np.any(keys[pos] != k):
                raise ConvergenceError("Jacobian has entries outside its initial sparsity pattern")
            JJ[:] = np.bincount(pos, J.data, minlength=JJ.size)

        return jac, {"linsolver": "sparse", "sparsity": pattern}
    C = J0.tocoo()
    last = (np.empty(0, int), np.empty(0, int))

    def jac(t: float, y: np.ndarray, yp: np.ndarray, res: np.ndarray, cj: float,
            JJ: np.ndarray) -> None:
        nonlocal last
        J = system.jacobian(y, cj).tocoo()
        JJ[last] = 0.0
        last = (J.row, J.col)
        JJ[last] = J.data  # csc -> coo: no duplicates

    return jac, {"linsolver": "band", "lband": int(np.max(C.row - C.col, initial=0)),
                 "uband": int(np.max(C.col - C.row, initial=0))}


def ida_integrate(system: Any, y0: np.ndarray, t_eval: np.ndarray, *, rtol: float = 1e-4,
                  atol: float = 1e-7, max_step: float = 0.0, first_step: float = 0.0,
                  linsolver: Literal["sparse", "band"] = "sparse",
                  max_steps: int = 1_000_000, suppress_alg: bool = True, nthreads: int = 1,
                  on_step: Callable[[float, np.ndarray], bool | None] | None = None
                  ) -> IDAResult:
    """Integrate ``system`` from the consistent state ``y0`` at ``t_eval[0]`` to ``t_eval[-1]``.

    ``linsolver`` is 'sparse' (``nthreads`` threads) or (non-periodic systems only) 'band'.
    ``suppress_alg``: leave the algebraic unknowns out of the error test (module docstring).
    ``on_step(t, y)`` is called after every internal step (``y`` a copy) and may return True
    to stop there (``stopped``, ``t_final``, ``y_final``). ``first_step`` 0 lets IDA choose it.
    Raises ParameterError for bad input and ConvergenceError when IDA fails or takes more than
    ``max_steps`` steps.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    y0 = np.array(y0, dtype=float)
    if t_eval.ndim != 1 or t_eval.size < 2 or np.any(np.diff(t_eval) <= 0):
        raise ParameterError("t_eval", t_eval, "a strictly increasing 1D array of >= 2 times")
    periodic = bool(getattr(system, "periodic", False))
    if linsolver not in ("band", "sparse") or (periodic and linsolver == "band"):
        raise ParameterError("linsolver", linsolver, "'sparse' for periodic systems, 'band' or "
                             "'sparse' otherwise", "the band solver drops wrap-around entries")
    yp0 = initial_derivative(system, y0)
    F0 = system.residual(y0, yp0)
    if np.abs(F0).max() > 1e-8 * max(1.0, np.abs(system.residual(y0, 0 * y0)).max()):
        raise ParameterError("y0", "inconsistent state", "F(y0, y0') = 0 on the algebraic rows "
                             "(build it with system.state, or use consistent_state)")
    jac, opts = _jacfn(system, _pattern(system, y0), linsolver)
    if linsolver == "sparse":
        opts["nthreads"] = int(nthreads)
        limit_openmp_threads(nthreads)

    def res(t: float, y: np.ndarray, yp: np.ndarray, out: np.ndarray) -> None:
        out[:] = system.residual(y, yp)

    alg = _algebraic(system)
    tol: float | np.ndarray = atol
    if suppress_alg:
        tol = np.full(y0.size, float(atol))
        tol[alg] = SUPPRESS
    with warnings.catch_warnings():  # "sparse Jacobian approximation ignored": jacfn is ours
        warnings.filterwarnings("ignore", "Custom sparse Jacobian", UserWarning)
        solver = IDA(res, jacfn=jac, algebraic_idx=alg, rtol=rtol, atol=tol, max_step=max_step,
                     first_step=first_step, **opts)
    sol = solver.init_step(t_eval[0], y0, yp0)
    ys, k, steps = [y0], 1, 0
    t_end, t_now, y_now = t_eval[-1], float(t_eval[0]), y0
    dts: list[float] = []
    stopped = False
    while k < t_eval.size:
        sol = solver.step(t_end, method="onestep", tstop=t_end)
        if not sol.success:
            raise ConvergenceError(f"IDA failed at t = {float(np.ravel(sol.t)[0]):.6g} after "
                                   f"{steps} steps: {sol.message}")
        if float(np.ravel(sol.t)[0]) == t_now:  # IDA first returns to its internal time
            continue                             # after an interpolated output: no step
        steps += 1
        t_prev, t_now, y_now = t_now, float(np.ravel(sol.t)[0]), np.ravel(sol.y).copy()
        dts = [*dts[-1:], t_now - t_prev]
        while k < t_eval.size and t_eval[k] <= t_now:
            ys.append(y_now if t_eval[k] == t_now else np.ravel(solver.step(t_eval[k]).y))
            k += 1
        if on_step is not None and on_step(t_now, y_now.copy()):
            stopped = k < t_eval.size or t_now < t_end
            break
        if steps >= max_steps and k < t_eval.size:
            raise ConvergenceError(f"IDA reached max_steps = {max_steps} at t = {t_now:.6g}")
    stats = {"steps": steps, "residual_evaluations": int(sol.nfev),
             "jacobian_evaluations": int(sol.njev)}
    landed = t_now == t_end and len(dts) > 1  # the last step was shortened to hit t_end
    return IDAResult(t_eval[:k].copy(), np.array([np.ravel(v) for v in ys]), stats, True,
                     sol.message, t_now, y_now, dts[0] if landed else dts[-1], stopped)
