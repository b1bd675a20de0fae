"""Sweeps that scale out: independent cases on a local process pool or a Dask cluster.

Results are stored per case as they finish, so a killed sweep resumes where it stopped.
"""

from softwet.sweep.engine import Case, SweepReport, read_index, run_case, run_sweep

__all__ = ["Case", "SweepReport", "read_index", "run_case", "run_sweep"]
