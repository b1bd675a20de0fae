"""``softwet reproduce``: the paper's figures, one sweep for all (softwet.reproduce)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from softwet.cli.common import engine_options, fmt, user_errors


class FigureFailed(click.ClickException):
    """A figure could not be made (its cases or its maker failed); the others were written."""

    exit_code = 3


def _figure_names() -> tuple[str, ...]:
    from softwet.reproduce.runner import FIGURE_NAMES

    return FIGURE_NAMES


def print_reproduce_summary(results: dict[str, dict[str, Any]]) -> None:
    """Every figure's checks (a false check marked), then the time its cases took per model."""
    for name, entry in results.items():
        click.echo(f"{name}: {entry['status']}" + (f" ({entry['error']})" if entry.get("error") else ""))
        for key, v in entry["checks"].items():
            shown = ("yes" if v else "NO") if isinstance(v, bool) else fmt(v) if v is not None else "-"
            click.echo(f"  {key:<44} {shown}")
    click.echo("")
    click.echo(f"  {'figure':<8} {'status':<7} {'cases':>5} {'cases [s]':>10} {'NH [s]':>9} "
               f"{'meso [s]':>9} {'make [s]':>9}")
    for name, e in results.items():
        t = e["timing"]
        click.echo(f"  {name:<8} {e['status']:<7} {e['cases']:>5} {t['seconds']:>10.1f} "
                   f"{t['nh_seconds']:>9.1f} {t['meso_seconds']:>9.1f} "
                   f"{t.get('make_seconds', 0.0):>9.1f}")


def _sweep_options(default_out: str):
    """The options ``reproduce`` and ``study`` share (one sweep engine, one output layout)."""
    options = [
        click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
                     default=Path(default_out), show_default=True,
                     help="output directory: <figure>.png/.pdf/.nc, checks.json and the sweep/ "
                     "cases"),
        click.option("--quick", is_flag=True,
                     help="coarse settings (minutes, not the paper's accuracy)"),
        *engine_options(2),
        click.option("--resume", is_flag=True,
                     help="keep the finished cases in OUT/sweep, run the rest"),
    ]

    def apply(fun):
        for option in reversed(options):
            fun = option(fun)
        return fun
    return apply


def _run(chosen: list[str], out_dir: Path, quick: bool, workers: int, scheduler: str | None,
         scheduler_security: str | None, resume: bool) -> None:
    from softwet.reproduce.runner import ReproduceError, reproduce

    failed: ReproduceError | None = None
    with user_errors():
        try:
            results = reproduce(chosen, out_dir, quick=quick, workers=workers, scheduler=scheduler,
                                security=scheduler_security, resume=resume, progress=True)
        except ReproduceError as err:
            failed, results = err, err.results
    print_reproduce_summary(results)
    click.echo(f"wrote {out_dir / 'checks.json'}", err=True)
    if failed is not None:
        raise FigureFailed(str(failed))


@click.command("reproduce")
@click.argument("figures", nargs=-1, required=True,
                type=click.Choice([*_figure_names(), "all"], case_sensitive=False))
@_sweep_options("reproduce")
def reproduce_cmd(figures: tuple[str, ...], out_dir: Path, quick: bool, workers: int,
                  scheduler: str | None, scheduler_security: str | None, resume: bool) -> None:
    """Compute and draw the paper's figures (FIGURES: fig1 fig4 ... or all), one sweep for all.

    Writes OUT/<figure>.png, .pdf and .nc (the figure's data) and OUT/checks.json (the checks
    against claims.md and the time per figure and model), then prints them. A failed case does
    not stop the others: the figures it belongs to are reported and the exit status is 3.
    The progress bar over the cases is drawn on stderr.
    """
    names = [n.lower() for n in figures]
    chosen = list(_figure_names()) if "all" in names else list(dict.fromkeys(names))
    _run(chosen, out_dir, quick, workers, scheduler, scheduler_security, resume)


def _study_names() -> tuple[str, ...]:
    from softwet.reproduce.runner import STUDIES

    return tuple(STUDIES)


@click.command("study")
@click.argument("studies", nargs=-1, required=True,
                type=click.Choice(_study_names(), case_sensitive=False))
@_sweep_options("study")
def study_cmd(studies: tuple[str, ...], out_dir: Path, quick: bool, workers: int,
              scheduler: str | None, scheduler_security: str | None, resume: bool) -> None:
    """Studies beyond the paper (STUDIES: transition-3d, substrates), on the engine of
    ``reproduce``.

    transition-3d: theta_L against ell_ec / r for the three asymmetries and lam_inf = 1, 1.2,
    both models, plane and axisymmetric. substrates: theta_L and the ridge height against
    ell_ec / r of the neo-Hookean drop for Poisson ratios 1/2, 0.3, 0, depths 8, 1, 0.1 R and
    Bond numbers 0, 0.1, 1, 10 (docs/studies.md). The same outputs as ``reproduce``:
    OUT/<study>.png/.pdf/.nc, OUT/checks.json, the cases in OUT/sweep (cases shared with fig4
    have its names: with the same OUT and --resume, a reproduce run's cases are reused).
    """
    _run(list(dict.fromkeys(n.lower() for n in studies)), out_dir, quick, workers, scheduler,
         scheduler_security, resume)
