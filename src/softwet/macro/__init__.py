"""Macroscopic neo-Hookean model (sec:twomodels): finite-strain substrate, drop traction, eq:mueq.

The public API: ``equilibrium``, ``chain``, ``MacroSolver`` (the warm-start state: ``run_levels``,
``step_to``, ``result``), ``MacroParams``, ``RefineOptions``, ``NewtonOptions`` and the model's
default ``NEWTON``. NGSolve is imported on first use of any of them, not with this package.
"""

import os

from softwet.lazy import lazy_exports

# NGSolve's bundled OpenBLAS is read when ngsolve loads: on few cores its threads slow the sparse
# direct solver down (measured 1.6x on 2 cores, docs/macro.md). The user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

_EXPORTS = {"MacroChain": "equilibria", "MacroEquilibrium": "equilibria",
            "MacroSolver": "equilibria", "LevelStats": "equilibria", "chain": "equilibria",
            "equilibrium": "equilibria", "MacroParams": "params", "RefineOptions": "params",
            "NEWTON": "params", "NewtonOptions": "softwet.solvers"}
__all__ = list(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
