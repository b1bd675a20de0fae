"""Macroscopic neo-Hookean model (sec:twomodels): finite-strain substrate, drop traction, eq:mueq."""

import os

# NGSolve's bundled OpenBLAS is read when ngsolve loads: on few cores its threads slow the sparse
# direct solver down (measured 1.6x on 2 cores, docs/macro.md). The user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from softwet.macro.equilibrium import MacroChain, MacroEquilibrium, chain, equilibrium  # noqa: E402
from softwet.macro.params import MacroParams, NewtonOptions, RefineOptions  # noqa: E402

__all__ = ["MacroChain", "MacroEquilibrium", "MacroParams", "NewtonOptions", "RefineOptions",
           "chain", "equilibrium"]
