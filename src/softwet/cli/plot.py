"""``softwet plot kymograph|coarsening|dissipation``: figures of runs written by `meso evolve`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from softwet.cli.common import UserError, check_outputs, user_errors, wrote


@click.group()
def plot() -> None:
    """Figures of runs written by `softwet meso evolve`."""


def _figure_path(run: Path, out: Path | None, what: str) -> Path:
    return out if out is not None else run.with_name(f"{run.stem}-{what}.png")


_RUN = click.Path(exists=True, dir_okay=False, path_type=Path)
_FIG = click.Path(dir_okay=False, path_type=Path)


#: the variables each figure needs from a run
NEEDS = {"kymograph": ("h", "xi", "u"), "coarsening": ("n_drops", "mean_drop_size"),
         "dissipation": ("D_u", "D_h", "D_xi")}


def read_run(path: Path, what: str) -> Any:
    """A run of `softwet meso evolve` with what figure ``what`` needs, or a UserError that says
    what the file is instead."""
    from softwet.io.netcdf import read_netcdf

    try:
        ds = read_netcdf(path)
    except (OSError, ValueError, RuntimeError) as err:
        raise UserError(f"{path} is not a NetCDF file softwet can read ({err})") from None
    kind = ds.attrs.get("kind")
    if kind != "meso_evolve":
        what_it_is = f"a {kind} result" if kind else "not a softwet result"
        raise UserError(f"{path} is {what_it_is}; `softwet plot {what}` needs a run of "
                        "`softwet meso evolve`")
    missing = [v for v in ("time", *NEEDS[what]) if v not in ds.variables]
    if missing or ds.sizes.get("time", 0) < 2:
        raise UserError(f"{path} is a run with {ds.sizes.get('time', 0)} snapshots and without "
                        f"{', '.join(missing) or 'nothing'}; `softwet plot {what}` needs at "
                        f"least 2 snapshots of {', '.join(NEEDS[what])}")
    return ds


def _plot_run(run: Path, out: Path | None, what: str, plotter: str) -> None:
    from softwet.plots import dynamics

    path = _figure_path(run, out, what)
    check_outputs(plot=path)
    ds = read_run(run, what)
    with user_errors():
        getattr(dynamics, plotter)(ds, path)
    wrote(path)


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
    from softwet.plots.dynamics import plot_dissipation

    names = labels.split(",") if labels is not None else None
    if names is not None and len(names) != len(runs):
        raise UserError(f"--labels: {len(names)} labels for {len(runs)} runs")
    path = _figure_path(runs[0], out, "dissipation")
    check_outputs(plot=path)
    datasets = [read_run(r, "dissipation") for r in runs]
    with user_errors():
        plot_dissipation(datasets, names, path, tuple(w.strip() for w in which.split(",")))
    wrote(path)
