"""Run the paper's figures as one sweep, then draw them and collect their checks.

All requested figures' cases go into ONE sweep (``out_dir/sweep``), so the workers stay busy
across figures instead of idling at each figure's slowest case. Identical cases shared by
figures run once. A failed case never stops the others: the figures that need it are reported
as failed (their maker is skipped), every other figure is still drawn, and only then does
``reproduce`` raise ReproduceError. ``out_dir/checks.json`` holds, per figure, the checks its
maker returned and the time its cases took, split by model (case names carry "nh" / "meso").
"""

from __future__ import annotations

import importlib
import json
import re
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from softwet.errors import ParameterError
from softwet.reproduce.base import Figure

#: the figures softwet reproduces, in the paper's order (softwet.reproduce.<name>.FIGURE)
FIGURE_NAMES = ("fig1", "fig4", "fig5", "fig6", "fig7", "fig8")
#: studies beyond the paper (``softwet study``): name -> module with its FIGURE, made alike
STUDIES = {"transition-3d": "softwet.reproduce.transition3d",
           "substrates": "softwet.reproduce.substrates"}
CHECKS = "checks.json"
SWEEP = "sweep"
MODELS = ("nh", "meso")


class ReproduceError(RuntimeError):
    """Some figures failed; ``results`` holds every figure's entry (the others were made)."""

    def __init__(self, message: str, results: dict[str, dict[str, Any]]) -> None:
        super().__init__(message)
        self.results = results


def load_figure(name: str) -> Figure:
    """The FIGURE of softwet.reproduce.<name>, imported only when asked for (figures are heavy)."""
    if name not in FIGURE_NAMES and name not in STUDIES:
        raise ParameterError("figure", name, f"one of {', '.join((*FIGURE_NAMES, *STUDIES))}")
    module = STUDIES.get(name, f"softwet.reproduce.{name}")
    try:
        fig = importlib.import_module(module).FIGURE
    except ModuleNotFoundError as err:
        if err.name != module:
            raise
        raise ParameterError("figure", name, "a figure whose module exists",
                             f"{module} is not written yet") from None
    if not isinstance(fig, Figure) or fig.name != name:
        raise ParameterError(f"{module}.FIGURE", fig, f"a Figure named {name!r}")
    return fig


def case_model(name: str) -> str:
    """'nh', 'meso' or 'other': the model a case name says it runs (a token of the name)."""
    tokens = set(re.split(r"[_.-]", name.lower()))
    return next((m for m in MODELS if m in tokens), "other")


def collect_cases(figures: dict[str, Figure], quick: bool) -> tuple[list[Any], dict[str, list[str]]]:
    """All figures' cases, each distinct case once, and the case names of every figure.

    Equal names must mean equal task and kwargs (a case shared on purpose, base.py); the same
    name for different work is an error, since the second result would be the first's file.
    """
    cases: dict[str, Any] = {}
    by_figure: dict[str, list[str]] = {}
    for name, fig in figures.items():
        names = []
        for case in fig.cases(quick):
            old = cases.get(case.name)
            if old is not None and (old.task, old.kwargs_json) != (case.task, case.kwargs_json):
                raise ParameterError(f"case {case.name}", f"{case.task}({case.kwargs_json})",
                                     f"the same work as {old.task}({old.kwargs_json})",
                                     f"two cases of figure {name} and another are named alike")
            cases.setdefault(case.name, case)
            if case.name not in names:
                names.append(case.name)
        by_figure[name] = names
    return list(cases.values()), by_figure


def _all_seconds(report: Any, sweep_dir: Path) -> dict[str, float]:
    """Seconds of every case: those run now (report) and those resumed (their stored time)."""
    from softwet.sweep import read_index

    seconds = {n: float(e["seconds"]) for n, e in read_index(sweep_dir).items()
               if isinstance(e, dict) and e.get("seconds") is not None}
    seconds.update({n: float(s) for n, s in report.case_seconds.items()})
    return seconds


def figure_timing(names: Sequence[str], seconds: dict[str, float]) -> dict[str, float]:
    """Sum of the figure's case times, in total and per model (cf. claims.md: NH vs GD cost)."""
    timing = {"seconds": 0.0, **{f"{m}_seconds": 0.0 for m in (*MODELS, "other")}}
    for n in names:
        s = seconds.get(n, 0.0)
        timing["seconds"] += s
        timing[f"{case_model(n)}_seconds"] += s
    return {k: round(v, 3) for k, v in timing.items()}


def _write_checks(out_dir: Path, results: dict[str, dict[str, Any]], sweep: dict[str, Any]) -> Path:
    """Merge into out_dir/checks.json, so figures run by separate calls accumulate there."""
    from softwet.io.files import write_json

    path = out_dir / CHECKS
    old: dict[str, Any] = {}
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except ValueError:
            old = {}
    figures = {**(old.get("figures") or {}), **results}
    write_json({"figures": figures, "sweep": sweep}, path)
    return path


def reproduce(figures: Sequence[str], out_dir: str | Path, *, quick: bool = False, workers: int = 2,
              scheduler: Any = None, resume: bool = False, progress: bool = True,
              security: Any = None) -> dict[str, dict[str, Any]]:
    """Compute and draw ``figures``; returns {figure: {status, quick, checks, timing, ...}}.

    Figures go to out_dir/<name>.png/.pdf/.nc, the cases to out_dir/sweep (``resume`` runs only
    the missing ones there). Raises ReproduceError after all other figures were made if any
    case or maker failed.
    """
    from softwet.sweep import run_sweep

    names = list(dict.fromkeys(figures))
    if not names:
        raise ParameterError("figures", figures, f"at least one of {', '.join(FIGURE_NAMES)}")
    figs = {n: load_figure(n) for n in names}
    cases, by_figure = collect_cases(figs, quick)
    # the neo-Hookean cases are the long ones: start them first (longest-first keeps both busy)
    cases.sort(key=lambda c: case_model(c.name) != "nh")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = run_sweep(cases, out / SWEEP, workers=workers, scheduler=scheduler, resume=resume,
                       security=security,
                       progress=progress, desc="reproduce " + " ".join(names))
    seconds = _all_seconds(report, out / SWEEP)
    results: dict[str, dict[str, Any]] = {}
    for name, fig in figs.items():
        entry: dict[str, Any] = {"status": "ok", "quick": bool(quick),
                                 "cases": len(by_figure[name]),
                                 "timing": figure_timing(by_figure[name], seconds), "checks": {}}
        failed = {c: report.failed[c] for c in by_figure[name] if c in report.failed}
        if failed:
            entry.update(status="failed", failed_cases=failed,
                         error=f"{len(failed)} of its cases failed")
        else:
            t0 = time.perf_counter()
            try:
                entry["checks"] = dict(fig.make(report, out, quick))
            except Exception as err:  # noqa: BLE001 - reported; the other figures go on
                from softwet.sweep.engine import describe

                entry.update(status="failed", error=f"making the figure: {describe(err)}")
            entry["timing"]["make_seconds"] = round(time.perf_counter() - t0, 3)
        results[name] = entry
    sweep = {"dir": str(out / SWEEP), "seconds": round(report.seconds, 3), "workers": workers,
             "scheduler": None if scheduler is None else str(scheduler), "cases": len(cases),
             "run": len(report.done), "resumed": len(report.skipped), "failed": len(report.failed)}
    _write_checks(out, results, sweep)
    bad = {n: e for n, e in results.items() if e["status"] != "ok"}
    if bad:
        lines = [f"{n}: {e['error']}" + "".join(f"\n  {c}: {m}" for c, m in
                                                e.get("failed_cases", {}).items())
                 for n, e in bad.items()]
        raise ReproduceError(f"{len(bad)} of {len(results)} figures failed "
                             f"(the others were written to {out}):\n" + "\n".join(lines), results)
    return results
