"""The paper's figures, reproduced: ``reproduce(["fig4"], "out")`` or ``softwet reproduce fig4``.

Each figure module (fig1, fig4, ...) defines a FIGURE (base.py: its sweep cases and its maker);
runner.py runs the cases of all requested figures as one sweep and collects the checks. Only
the light runner is imported here: the figure modules and the tasks load their solvers lazily.
"""

from softwet.reproduce.runner import FIGURE_NAMES, ReproduceError, reproduce

__all__ = ["FIGURE_NAMES", "ReproduceError", "reproduce"]
