"""``softwet fit CONFIG.toml``: fit model parameters to measured angles and profiles (thin: the
work is softwet.fit)."""

from __future__ import annotations

from pathlib import Path

import click

from softwet.cli.common import echo_json, engine_options, user_errors
from softwet.cli.options import apply


@click.command("fit")
@click.argument("config", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="the result (JSON) [default: the config's 'out', else CONFIG with .fit.json]")
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="the figure of data against the fit (.png, .pdf) [default: the config's]")
@click.option("--profile-ci/--no-profile-ci", default=None,
              help="profile-likelihood 95 % intervals [default: the config's, else on]")
@click.option("--sweep-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="keep the neo-Hookean equilibria here; the same fit run again reads back "
              "what is there (resume) [default: the config's, else a temporary directory]")
@lambda f: apply(f, engine_options(None))
@click.option("--json", "as_json", is_flag=True, help="print the summary as JSON")
def fit_cmd(config: Path, out: Path | None, plot: Path | None, profile_ci: bool | None,
            sweep_dir: Path | None, workers: int | None, scheduler: str | None,
            scheduler_security: str | None, as_json: bool) -> None:
    """Fit the unknowns of CONFIG (TOML: model, [known], [unknowns], [[data]]; docs/fitting.md)
    to its data sets; print the estimates, standard errors and 95 % intervals.

    The neo-Hookean model's equilibria run on the sweep engine: --workers local processes
    [default: the config's, else 1] or a Dask --scheduler; the mesoscopic model's are
    warm-started in this process. Warnings (a parameter the data do not determine) print as
    'Warning: ...'.
    """
    from softwet.fit.config import fit_config
    from softwet.fit.core import fit

    with user_errors():
        kw = fit_config(config)
        kw["out"] = out or kw.get("out") or config.with_suffix(".fit.json")
        given = {"plot": plot, "profile_ci": profile_ci, "sweep_dir": sweep_dir,
                 "workers": workers, "scheduler": scheduler, "security": scheduler_security}
        kw.update({k: v for k, v in given.items() if v is not None})
        res = fit(**kw)
    if as_json:
        echo_json(res.summary())
        return
    for name, p in res.summary()["params"].items():
        lo, hi = p["ci95"]
        click.echo(f"{name:>10} = {p['estimate']:.6g} +- {p['stderr']:.3g}   "
                   f"95% [{lo:.6g}, {hi:.6g}]" + ("" if p["identifiable"] else
                                                  "   (not identifiable)"))
    click.echo(f"chi2 = {res.chi2:.4g} with {res.dof} degrees of freedom; result: {kw['out']}")
