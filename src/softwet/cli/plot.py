"""``softwet plot kymograph|coarsening|dissipation``: figures of runs written by `meso evolve`."""

from __future__ import annotations

from pathlib import Path

import click

from softwet.cli.common import UserError, user_errors


@click.group()
def plot() -> None:
    """Figures of runs written by `softwet meso evolve`."""


def _figure_path(run: Path, out: Path | None, what: str) -> Path:
    return out if out is not None else run.with_name(f"{run.stem}-{what}.png")


_RUN = click.Path(exists=True, dir_okay=False, path_type=Path)
_FIG = click.Path(dir_okay=False, path_type=Path)


def _plot_run(run: Path, out: Path | None, what: str, plotter: str) -> None:
    from softwet.io.netcdf import read_netcdf
    from softwet.plots import dynamics

    path = _figure_path(run, out, what)
    with user_errors():
        getattr(dynamics, plotter)(read_netcdf(run), path)
    click.echo(f"wrote {path}", err=True)


@plot.command("kymograph")
@click.argument("run", type=_RUN)
@click.option("--out", type=_FIG, help="figure file [default: RUN-kymograph.png]")
def kymograph_cmd(run: Path, out: Path | None) -> None:
    """Space-time plots of h, xi and u - (lam_inf - 1) X, X = x - u (fig:dynamics (a)-(c))."""
    _plot_run(run, out, "kymograph", "plot_kymograph")


@plot.command("coarsening")
@click.argument("run", type=_RUN)
@click.option("--out", type=_FIG, help="figure file [default: RUN-coarsening.png]")
def coarsening_cmd(run: Path, out: Path | None) -> None:
    """Number of drops and mean drop size against time (dewetting and coarsening of a film)."""
    _plot_run(run, out, "coarsening", "plot_coarsening")


@plot.command("dissipation")
@click.argument("runs", type=_RUN, nargs=-1, required=True)
@click.option("--out", type=_FIG, help="figure file [default: RUN-dissipation.png]")
@click.option("--labels", type=str, default=None, help="comma-separated legend labels")
@click.option("--which", type=str, default="D_u", show_default=True,
              help="comma-separated dissipations among D_u, D_h, D_xi")
def dissipation_cmd(runs: tuple[Path, ...], out: Path | None, labels: str | None,
                    which: str) -> None:
    """Dissipation against time, several runs on one plot (fig:dynamics (d))."""
    from softwet.io.netcdf import read_netcdf
    from softwet.plots.dynamics import plot_dissipation

    names = labels.split(",") if labels is not None else None
    if names is not None and len(names) != len(runs):
        raise UserError(f"--labels: {len(names)} labels for {len(runs)} runs")
    path = _figure_path(runs[0], out, "dissipation")
    with user_errors():
        plot_dissipation([read_netcdf(r) for r in runs], names, path,
                         tuple(w.strip() for w in which.split(",")))
    click.echo(f"wrote {path}", err=True)
