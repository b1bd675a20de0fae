"""Run many independent cases on a local process pool or a Dask cluster, resumably.

A case is the unit of work that must not be split: one equilibrium, a whole continuation branch
or a warm-started chain. Each case's result is written by the worker, atomically, to
``out_dir/cases/<name>.nc`` the moment it finishes, so a sweep that is killed keeps everything
finished so far and ``resume=True`` runs only what is missing. ``out_dir/index.json`` (rewritten
atomically by the parent after each completion) says what is done, failed or pending.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr
from tqdm import tqdm

from softwet.errors import ParameterError
from softwet.io.files import write_json
from softwet.io.netcdf import read_netcdf, write_netcdf
from softwet.signals import sigterm_as_interrupt

NAME = re.compile(r"[A-Za-z0-9_.-]+")
TASK = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*")
CASES = "cases"
INDEX = "index.json"
#: the modules whose public functions a case may name as its task; any other module must be
#: allowed explicitly (``allow_modules``, ``--allow-module``): a case file is data, not code
TASK_MODULES = ("softwet.sweep.tasks", "softwet.reproduce.tasks", "softwet.compare")


@dataclass(frozen=True)
class Case:
    """One unit of work: ``task`` ("package.module:function") called with ``kwargs``.

    The name becomes the file name of the result, so it must be unique within a sweep and
    file-safe; kwargs must be JSON so that they can be stored with the result and compared on
    resume.
    """

    name: str
    task: str
    kwargs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not NAME.fullmatch(self.name) or self.name[0] == ".":
            raise ParameterError("name", self.name, "letters, digits and '_.-' (not starting with '.')",
                                 "the name is the result's file name")
        if not isinstance(self.task, str) or not TASK.fullmatch(self.task):
            raise ParameterError("task", self.task, "'package.module:function'", f"case {self.name}")
        if not isinstance(self.kwargs, dict) or not all(isinstance(k, str) for k in self.kwargs):
            raise ParameterError("kwargs", self.kwargs, "a dict with str keys", f"case {self.name}")
        try:
            json.dumps(self.kwargs)
        except (TypeError, ValueError) as err:
            raise ParameterError("kwargs", self.kwargs, "JSON-serialisable values",
                                 f"case {self.name}: {err}") from err

    @property
    def kwargs_json(self) -> str:
        """Canonical JSON of the kwargs, as stored in the result (sorted keys)."""
        return json.dumps(self.kwargs, sort_keys=True)

    @classmethod
    def from_dict(cls, spec: dict[str, Any]) -> Case:
        """A case from a {"name", "task", "kwargs"} mapping (a JSON sweep spec entry)."""
        if not isinstance(spec, dict) or not {"name", "task"} <= set(spec) \
                or not set(spec) <= {"name", "task", "kwargs"}:
            raise ParameterError("case", spec, 'a mapping with keys "name", "task", optional "kwargs"')
        return cls(spec["name"], spec["task"], spec.get("kwargs", {}))


@dataclass
class SweepReport:
    """What a sweep did; ``case_seconds`` holds the cases run now (not the skipped ones)."""

    out_dir: Path
    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0
    case_seconds: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.failed

    def path(self, name: str) -> Path:
        return case_path(self.out_dir, name)

    def load(self, name: str) -> xr.Dataset:
        """The result of case ``name`` (run now or skipped), read into memory."""
        if name in self.failed:
            raise ParameterError("name", name, "a case that completed",
                                 f"it failed: {self.failed[name]}")
        if name not in self.done and name not in self.skipped:
            raise ParameterError("name", name, "a case of this sweep")
        return read_netcdf(self.path(name))

    def summary(self) -> str:
        """One line of counts, then every failure with its message."""
        lines = [f"sweep {self.out_dir}: {len(self.done)} done, {len(self.skipped)} skipped "
                 f"(already complete), {len(self.failed)} failed in {self.seconds:.1f} s"]
        ran = {n: s for n, s in self.case_seconds.items() if n in self.done}
        if ran:
            slow = max(ran, key=ran.__getitem__)
            lines.append(f"slowest case: {slow} ({ran[slow]:.1f} s)")
        if self.failed:
            lines.append("failed cases (rerun with resume=True / --resume to retry them):")
            lines += [f"  {name}: {msg}" for name, msg in self.failed.items()]
        return "\n".join(lines)


def case_path(out_dir: str | os.PathLike[str], name: str) -> Path:
    return Path(out_dir) / CASES / f"{name}.nc"


def describe(err: BaseException) -> str:
    """Type and text of an error and where it was raised (the last traceback line)."""
    msg = f"{type(err).__name__}: {err}"
    tb = traceback.extract_tb(err.__traceback__)
    if tb:
        last = tb[-1]
        msg += f" (at {Path(last.filename).name}:{last.lineno} in {last.name})"
    return msg


def check_task(task: str, allow_modules: Sequence[str] = ()) -> None:
    """Refuse a task outside TASK_MODULES and ``allow_modules`` before anything is imported."""
    module, _, name = task.partition(":")
    allowed = (*TASK_MODULES, *allow_modules)
    if not TASK.fullmatch(task) or module not in allowed or name.startswith("_"):
        raise ParameterError("task", task, "a public function of " + ", ".join(allowed),
                             "a case names its task as 'module:function'; other modules must "
                             "be allowed explicitly (allow_modules, --allow-module)")


def resolve(task: str, allow_modules: Sequence[str] = ()) -> Callable[..., xr.Dataset]:
    """The task's function (checked by check_task first)."""
    check_task(task, allow_modules)
    module, _, name = task.partition(":")
    fun = getattr(importlib.import_module(module), name, None)
    if not callable(fun):
        raise ParameterError("task", task, f"a function of {module}", "there is none of that name")
    return fun


def run_case(case: Case, out_dir: str, allow_modules: Sequence[str] = ()) -> dict[str, Any]:
    """Import and call the task, write out_dir/cases/<name>.nc atomically; runs in the worker.

    The result carries attrs 'case_name', 'case_task', 'case_kwargs' (JSON) and 'case_seconds'
    so that a file alone says what it is. A task failure (or a task that returns no Dataset)
    never raises: the status is 'failed' and 'error' holds the message, so one bad case cannot
    take the sweep down.
    """
    t0 = time.perf_counter()
    try:
        ds = resolve(case.task, allow_modules)(**case.kwargs)
        if not isinstance(ds, xr.Dataset):
            raise TypeError(f"task {case.task} returned {type(ds).__name__}, not an xarray.Dataset")
        seconds = time.perf_counter() - t0
        ds = ds.copy()
        ds.attrs.update(case_name=case.name, case_task=case.task, case_kwargs=case.kwargs_json,
                        case_seconds=seconds)
        path = case_path(out_dir, case.name)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_netcdf(ds, path)
    except Exception as err:  # noqa: BLE001 - reported, not hidden
        return {"name": case.name, "seconds": time.perf_counter() - t0, "status": "failed",
                "error": describe(err)}
    return {"name": case.name, "seconds": seconds, "status": "done", "error": None}


def failure(case: Case, error: str) -> dict[str, Any]:
    return {"name": case.name, "seconds": None, "status": "failed", "error": error}


def read_index(out_dir: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """The index of a sweep directory ({} if there is none)."""
    path = Path(out_dir) / INDEX
    if not path.exists():
        return {}
    try:
        index = json.loads(path.read_text())
    except (OSError, ValueError):
        warnings.warn(f"{path} is unreadable; starting a new index", RuntimeWarning, stacklevel=2)
        return {}
    return index if isinstance(index, dict) else {}


def _stored(case: Case, path: Path) -> dict[str, Any] | None:
    """The attrs of this case's stored result (None if unreadable); another case's is an error."""
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            attrs = dict(ds.attrs)
    except Exception as err:  # noqa: BLE001 - an unreadable file is recomputed
        warnings.warn(f"{path} is unreadable ({describe(err)}); case {case.name} is run again",
                      RuntimeWarning, stacklevel=3)
        return None
    try:
        same = (attrs.get("case_task") == case.task
                and json.loads(attrs.get("case_kwargs", "null")) == json.loads(case.kwargs_json))
    except ValueError:
        same = False
    if not same:
        raise ParameterError(
            f"case {case.name}", f"{case.task}({case.kwargs_json})",
            f"the stored {attrs.get('case_task')}({attrs.get('case_kwargs')})",
            f"{path} holds a different case of that name: use a new name or a new out_dir")
    return attrs


class Tracker:
    """Index file, report and progress bar, updated in the parent as cases finish."""

    def __init__(self, out: Path, index: dict, report: SweepReport, bar: tqdm) -> None:
        self.out, self.index, self.report, self.bar = out, index, report, bar
        self.running = 0
        self.started: set[str] = set()

    def show(self) -> None:
        self.bar.set_postfix({"done": len(self.report.done), "running": self.running,
                              "failed": len(self.report.failed)}, refresh=True)

    def start(self, case: Case) -> None:
        self.started.add(case.name)

    def interrupted(self) -> None:
        """Mark the cases that were running when the sweep was interrupted."""
        for name in self.started:
            if self.index[name]["status"] == "pending":
                self.index[name].update(status="interrupted", error="the sweep was interrupted")
        write_json(self.index, self.out / INDEX)

    def finish(self, res: dict[str, Any]) -> None:
        name = res["name"]
        if res["status"] == "done":
            self.report.done.append(name)
        else:
            self.report.failed[name] = res["error"]
        if res["seconds"] is not None:
            self.report.case_seconds[name] = res["seconds"]
        self.index[name].update(status=res["status"], seconds=res["seconds"], error=res["error"])
        write_json(self.index, self.out / INDEX)
        self.bar.update(1)
        self.show()


def _entry(case: Case, status: str, seconds: float | None = None) -> dict[str, Any]:
    return {"status": status, "seconds": seconds, "error": None, "task": case.task,
            "kwargs": case.kwargs}


def run_sweep(cases: Sequence[Case], out_dir: str | Path, *, workers: int = 2,
              scheduler: str | Any | None = None, resume: bool = False, progress: bool = True,
              desc: str = "sweep", allow_modules: Sequence[str] = (),
              security: Any = None, pool: Any = None) -> SweepReport:
    """Run ``cases``, each result stored as it finishes; returns the report (also on failures).

    ``scheduler=None`` uses a local spawn process pool of ``workers`` (``workers=1`` runs in
    this process); a "tcp://host:port" address or a ``distributed.Client`` sends the cases to
    a Dask cluster (which must be trusted: it exchanges pickles; ``security`` is a
    ``distributed.Security`` or the path of a Dask configuration file with its TLS settings,
    see ``load_security``). ``resume=True`` skips the cases whose result exists (failed ones are
    retried); without it existing results of the same names are an error, never overwritten.
    Tasks must be functions of TASK_MODULES or of ``allow_modules`` (checked before anything is
    imported). SIGTERM (and Ctrl-C) stop the sweep cleanly: the workers are ended, the index
    says which cases were interrupted, and ``resume=True`` runs them again. ``pool``: a
    ``softwet.sweep.pool.LocalPool`` to run on and keep open (instead of a pool of ``workers``
    for this sweep only).
    """
    t0 = time.perf_counter()
    cases = list(cases)
    for c in cases:
        check_task(c.task, allow_modules)
    from softwet.sweep.cluster import connect

    own = connect(scheduler, security) if isinstance(scheduler, str) else None
    try:
        return _sweep(cases, Path(out_dir), workers, own or scheduler, resume, progress, desc,
                      tuple(allow_modules), t0, pool)
    finally:
        if own is not None:
            own.close()


def _sweep(cases: list[Case], out: Path, workers: int, scheduler: Any, resume: bool,
           progress: bool, desc: str, allowed: tuple[str, ...], t0: float,
           keep: Any = None) -> SweepReport:
    names = [c.name for c in cases]
    if dup := sorted({n for n in names if names.count(n) > 1}):
        raise ParameterError("cases", dup, "unique case names")
    if not isinstance(workers, int) or workers < 1:
        raise ParameterError("workers", workers, "an integer >= 1")
    if scheduler is not None and not hasattr(scheduler, "submit"):
        raise ParameterError("scheduler", scheduler, 'None, an address "tcp://host:port" or a '
                                                     "distributed.Client")
    existing = [c for c in cases if case_path(out, c.name).exists()]
    if existing and not resume:
        shown = ", ".join(c.name for c in existing[:5]) + (", ..." if len(existing) > 5 else "")
        raise ParameterError("resume", False, "resume=True (--resume) or a new out_dir",
                             f"{out} already holds results of {len(existing)} of these cases "
                             f"({shown}); they are never overwritten")
    report = SweepReport(out_dir=out)
    stored = {c.name: a for c in existing if (a := _stored(c, case_path(out, c.name))) is not None}
    (out / CASES).mkdir(parents=True, exist_ok=True)
    index = read_index(out)
    todo = []
    for c in cases:
        if c.name in stored:
            report.skipped.append(c.name)
            seconds = stored[c.name].get("case_seconds")
            index[c.name] = _entry(c, "done", None if seconds is None else float(seconds))
        else:
            todo.append(c)
            index[c.name] = _entry(c, "pending")
            for tmp in (out / CASES).glob(f".{c.name}.nc.*.tmp"):  # left by a killed worker
                tmp.unlink(missing_ok=True)
    write_json(index, out / INDEX)
    bar = tqdm(total=len(todo), desc=desc, unit="case", file=sys.stderr, disable=not progress,
               dynamic_ncols=True)
    tracker = Tracker(out, index, report, bar)
    from softwet.sweep import cluster, pool

    try:
        with sigterm_as_interrupt():
            if todo and scheduler is not None:
                cluster.run_dask(todo, str(out), scheduler, tracker, allowed)
            elif todo and workers == 1 and keep is None:
                pool.run_inline(todo, str(out), tracker, allowed)
            elif todo:
                pool.run_pool(todo, str(out), workers, tracker, allowed, keep)
    except KeyboardInterrupt:
        tracker.interrupted()
        raise
    finally:
        bar.close()
    order = {n: i for i, n in enumerate(names)}
    report.done.sort(key=order.__getitem__)
    report.failed = dict(sorted(report.failed.items(), key=lambda kv: order[kv[0]]))
    report.seconds = time.perf_counter() - t0
    return report
