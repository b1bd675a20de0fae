"""The ``softwet`` command: the groups of both models, plots, the paper's figures, ``run``."""

from __future__ import annotations

import signal
from pathlib import Path

import click

from softwet import __version__
from softwet.cli.common import user_errors, write_outputs
from softwet.cli.explore import explore
from softwet.cli.fit import fit_cmd
from softwet.cli.macro import macro
from softwet.cli.meso import meso, print_summary
from softwet.cli.plot import plot
from softwet.cli.reproduce import reproduce_cmd, study_cmd


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="softwet")
def main() -> None:
    """softwet: liquid drops on soft solids with a stretch-dependent surface energy."""
    # a batch scheduler's SIGTERM ends a command like Ctrl-C: checkpoints and results are kept
    signal.signal(signal.SIGTERM, _interrupt)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


@main.command()
@click.option("--out-dir", type=click.Path(file_okay=False, path_type=Path), default=Path("."),
              show_default=True, help="where softwet-result.nc and softwet-result.png go")
def run(out_dir: Path) -> None:
    """The main job on a small default case: one equilibrium at ell_ec = 0.1.

    Writes softwet-result.nc and softwet-result.png to OUT_DIR and prints the summary.
    """
    from softwet.meso import equilibrium
    from softwet.plots import plot_equilibrium

    with user_errors():
        out_dir.mkdir(parents=True, exist_ok=True)
        res = equilibrium(ell_ec=0.1)
        write_outputs(res.to_xarray(), out_dir / "softwet-result.nc",
                      out_dir / "softwet-result.png", plot_equilibrium)
    print_summary(res.summary())


for group in (meso, macro, plot, reproduce_cmd, study_cmd, fit_cmd):
    main.add_command(group)
main.add_command(explore)  # softwet explore (docs/explorer.md)
