"""Figures in the style of the paper (matplotlib, no pyplot state)."""

from softwet.plots.dynamics import plot_coarsening, plot_dissipation, plot_kymograph
from softwet.plots.macro import plot_macro_chain, plot_macro_equilibrium
from softwet.plots.meso import plot_branch, plot_equilibrium, save_figure

__all__ = ["plot_branch", "plot_coarsening", "plot_dissipation", "plot_equilibrium",
           "plot_kymograph", "plot_macro_chain", "plot_macro_equilibrium", "save_figure"]
