"""Macroscopic neo-Hookean model (sec:twomodels): finite-strain substrate, drop traction, eq:mueq."""

from softwet.macro.equilibrium import MacroChain, MacroEquilibrium, chain, equilibrium
from softwet.macro.params import MacroParams, NewtonOptions, RefineOptions

__all__ = ["MacroChain", "MacroEquilibrium", "MacroParams", "NewtonOptions", "RefineOptions",
           "chain", "equilibrium"]
