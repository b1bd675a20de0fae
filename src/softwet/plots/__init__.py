"""Figures in the style of the paper (matplotlib, no pyplot state)."""

from softwet.plots.meso import plot_branch, plot_equilibrium, save_figure

__all__ = ["plot_branch", "plot_equilibrium", "save_figure"]
