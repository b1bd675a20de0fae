"""Sweeps that scale out: independent cases on a local process pool or a Dask cluster.

Results are stored per case as they finish, so a killed sweep resumes where it stopped.
``Evaluator`` runs one task at keyword sets chosen as the caller goes (a fit's evaluations).
"""

from softwet.sweep.engine import Case, SweepReport, read_index, run_case, run_sweep
from softwet.sweep.evaluator import Evaluator

__all__ = ["Case", "Evaluator", "SweepReport", "read_index", "run_case", "run_sweep"]
