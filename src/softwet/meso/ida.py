"""The gradient dynamics integrated with SUNDIALS IDA (scikit-sundae): a check on our BDF2.

IDA (variable-order BDF, orders 1-5) gets the same implicit system F(y, y') = 0 and the same
analytic Jacobian dF/dy + cj dF/dy' as ``softwet.meso.integrate.bdf2``. Linear solver, measured on
the spreading drop of benchmarks/bench_dynamics.py (201, 801 and 2001 nodes, to t = 100):

* ``'sparse'`` (SuperLU_MT; the default): our CSC Jacobian scattered into the sparsity pattern of
  the initial Jacobian, O(nnz) memory, and the only choice for periodic meshes (wrap-around
  corners). As fast as 'band' within the ~20% timing noise (faster at 2001 nodes, rtol 1e-6)
  with OMP_NUM_THREADS=1. Without it, the OpenMP runtime bundled with scikit-sundae spins
  worker threads that compete with numpy's BLAS threads: sparse runs were erratically up to
  2.5x slower on a 2-core machine. Set OMP_NUM_THREADS=1 (or OMP_WAIT_POLICY=PASSIVE).
* ``'band'`` (non-periodic only): scikit-sundae 1.2 hands the Jacobian callback a dense N x N
  template and copies its band, so memory is 8 N^2 bytes (82 MB at 801 nodes, 0.5 GB at 2001);
  we write the nonzeros of ``system.jacobian`` into it and zero them on the next call.
  Bandwidths are read off the Jacobian (7 and 7 here).
* 'band' with IDA's difference-quotient Jacobian (not offered) was ~10% slower than 'band'.

scikit-sundae 1.2 reports only residual and Jacobian evaluations; the steps are counted here by
stepping with ``method='onestep'`` (stop time t_eval[-1], as ``IDA.solve`` does) and
interpolating at the output times. IDA evaluates the residual once per Newton iteration, so
``residual_evaluations`` ~ Newton iterations; its error test failures are not exposed.
The pressures p and the Dirichlet rows are declared algebraic; IDA's error test includes them
(scikit-sundae does not expose ``IDASetSuppressAlg``), unlike bdf2's.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.sparse as sps
from sksundae.ida import IDA

from softwet.errors import ConvergenceError, ParameterError


@dataclass
class IDAResult:
    """Solution at the output times (``y[k]`` at ``t[k]``, ``t[0]`` the initial state)."""

    t: np.ndarray
    y: np.ndarray
    stats: dict[str, int] = field(default_factory=dict)
    success: bool = True
    message: str = ""


def initial_derivative(system: Any, y0: np.ndarray) -> np.ndarray:
    """y' consistent with y0: -F(y0, 0) / diag(dF/dy') on differential rows, 0 on algebraic."""
    M = (system.jacobian(y0, 1.0) - system.jacobian(y0, 0.0)).diagonal()
    F = system.residual(y0, np.zeros_like(y0))
    yp = np.zeros_like(y0)
    diff = M != 0
    yp[diff] = -F[diff] / M[diff]
    return yp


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
            J = system.jacobian(y, cj).tocoo()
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
                  max_steps: int = 1_000_000) -> IDAResult:
    """Integrate ``system`` from the consistent state ``y0`` at ``t_eval[0]`` to ``t_eval[-1]``.

    ``linsolver`` is 'sparse' or (non-periodic systems only) 'band'. Raises ParameterError for
    bad input and ConvergenceError when IDA fails or takes more than ``max_steps`` steps.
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
                             "(build it with system.state)")
    J0 = system.jacobian(y0, 1.0)
    jac, opts = _jacfn(system, J0, linsolver)

    def res(t: float, y: np.ndarray, yp: np.ndarray, out: np.ndarray) -> None:
        out[:] = system.residual(y, yp)

    alg = np.union1d(system.algebraic, system.dirichlet).astype(int)
    with warnings.catch_warnings():  # "sparse Jacobian approximation ignored": jacfn is ours
        warnings.filterwarnings("ignore", "Custom sparse Jacobian", UserWarning)
        solver = IDA(res, jacfn=jac, algebraic_idx=alg, rtol=rtol, atol=atol, max_step=max_step,
                     first_step=first_step, **opts)
    sol = solver.init_step(t_eval[0], y0, yp0)
    ys, k, steps = [y0], 1, 0
    t_end = t_eval[-1]
    while k < t_eval.size:
        sol = solver.step(t_end, method="onestep", tstop=t_end)
        if not sol.success:
            raise ConvergenceError(f"IDA failed at t = {float(np.ravel(sol.t)[0]):.6g} after "
                                   f"{steps} steps: {sol.message}")
        steps += 1
        t_now = float(np.ravel(sol.t)[0])
        while k < t_eval.size and t_eval[k] <= t_now:
            ys.append(sol.y if t_eval[k] == t_now else solver.step(t_eval[k]).y)
            k += 1
        if steps >= max_steps and k < t_eval.size:
            raise ConvergenceError(f"IDA reached max_steps = {max_steps} at t = {t_now:.6g}")
    stats = {"steps": steps, "residual_evaluations": int(sol.nfev),
             "jacobian_evaluations": int(sol.njev)}
    return IDAResult(t_eval.copy(), np.array([np.ravel(v) for v in ys]), stats, True, sol.message)
