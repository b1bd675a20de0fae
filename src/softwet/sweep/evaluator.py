"""One task at many keyword sets, chosen as the caller goes, through the sweep engine.

A fit (softwet.fit) needs one task (a neo-Hookean equilibrium) at parameter sets it picks one
step at a time, several at once (its prestretches, its Jacobian's columns). ``Evaluator.map``
runs such a batch as cases of ``run_sweep`` (this process, a local pool or a Dask cluster),
each named by a hash of its task and keywords: a set computed before, in this run or in an
earlier one on the same directory, is read back instead of computed again, so a fit that died
resumes where it stopped, and a name can never hold another set's result.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import xarray as xr

from softwet.errors import ParameterError
from softwet.sweep.engine import Case, check_task, run_sweep
from softwet.sweep.pool import LocalPool


class Evaluator:
    """Runs ``task`` ("module:function" of softwet.sweep.TASK_MODULES) at keyword sets.

    ``out_dir`` keeps the results (``None``: a temporary directory removed by ``close``);
    ``workers`` local processes (1: this process) or ``scheduler`` (an address or a
    ``distributed.Client``, with ``security`` as in run_sweep) run them. ``computed`` and
    ``reused`` count the sets solved now and read back. Local workers stay from one batch to
    the next until ``close``.
    """

    def __init__(self, task: str, out_dir: str | os.PathLike[str] | None = None, *,
                 workers: int = 1, scheduler: Any = None, security: Any = None,
                 prefix: str = "eval") -> None:
        check_task(task)
        if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
            raise ParameterError("workers", workers, "an integer >= 1")
        self.task, self.prefix, self.workers = task, prefix, workers
        self._tmp = None if out_dir is not None else tempfile.TemporaryDirectory(
            prefix="softwet-eval-")
        self.out_dir = Path(out_dir if out_dir is not None else self._tmp.name)
        self._own = None
        if isinstance(scheduler, str):  # one connection for all batches
            from softwet.sweep.cluster import connect

            scheduler = self._own = connect(scheduler, security)
        self.scheduler = scheduler
        # local workers kept from one batch to the next (each imports NGSolve once)
        self._pool = LocalPool(workers) if workers > 1 and scheduler is None else None
        self.computed = self.reused = 0

    @property
    def kept(self) -> bool:
        """Whether the results stay (an ``out_dir`` was given) after ``close``."""
        return self._tmp is None

    def name(self, kwargs: Mapping[str, Any]) -> str:
        """The case name of a keyword set: the prefix and a hash of the task and the keywords
        (canonical JSON, floats exact)."""
        key = json.dumps([self.task, dict(kwargs)], sort_keys=True)
        return f"{self.prefix}-{hashlib.sha256(key.encode()).hexdigest()[:20]}"

    def map(self, kwargs: Sequence[Mapping[str, Any]]) -> list[xr.Dataset | str]:
        """The task's Dataset at each keyword set, or the error message of a failed one
        (failed sets are tried again in the next batch that asks for them)."""
        names = [self.name(k) for k in kwargs]
        cases = list({n: Case(n, self.task, dict(k)) for n, k in zip(names, kwargs,
                                                                     strict=True)}.values())
        report = run_sweep(cases, self.out_dir, workers=self.workers, scheduler=self.scheduler,
                           resume=True, progress=False, pool=self._pool)
        self.computed += len(report.done)
        self.reused += len(report.skipped)
        return [report.failed[n] if n in report.failed else report.load(n) for n in names]

    def close(self) -> None:
        """End its local workers, close the scheduler connection it opened, remove its
        temporary directory."""
        if self._pool is not None:
            self._pool.end()
        if self._own is not None:
            self._own.close()
            self._own = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
