"""Macroscopic neo-Hookean model (sec:twomodels): finite-strain substrate, drop traction, eq:mueq.

The public API: ``equilibrium``, ``chain``, ``MacroSolver`` (the warm-start state: ``run_levels``,
``step_to``, ``result``), ``MacroParams``, ``RefineOptions``, ``NewtonOptions`` and the model's
default ``NEWTON``. NGSolve is imported on first use of any of them, not with this package.
"""

from softwet.lazy import lazy_exports

_EXPORTS = {"MacroChain": "equilibria", "MacroEquilibrium": "equilibria",
            "MacroSolver": "equilibria", "LevelStats": "equilibria", "chain": "equilibria",
            "equilibrium": "equilibria", "MacroParams": "params", "RefineOptions": "params",
            "NEWTON": "params", "NewtonOptions": "softwet.solvers"}
__all__ = list(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
