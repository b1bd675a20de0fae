"""Command line: ``softwet meso equilibrium|branch|evolve``, ``softwet macro equilibrium|chain``,
``softwet plot kymograph|coarsening|dissipation``, ``softwet run`` and ``softwet reproduce``.

One module per group of thin commands; the options of the physical parameters are generated
from their dataclasses (softwet.cli.options). Every command taking physical options accepts an
optional TOML file (softwet.io.config) whose keys are defaults for its options; options given on
the command line win. User errors print ``Error: ...`` and exit with 2 (bad parameter or
configuration) or 3 (no convergence).
"""

from softwet.cli.main import main

__all__ = ["main"]
