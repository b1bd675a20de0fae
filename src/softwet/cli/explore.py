"""``softwet explore``: the live explorer, a local web page over the mesoscopic model."""

from __future__ import annotations

from typing import Any

import click

from softwet.cli.common import UserError, user_errors
from softwet.cli.options import OptionGroup, apply
from softwet.explore.engine import Controls

#: the start values of the sliders (their ranges are the Specs of Controls)
CONTROLS = OptionGroup(Controls, units=False)  # the sliders' values, dimensionless


@click.command("explore")
@click.option("--port", type=click.IntRange(1, 65535), default=5006, show_default=True,
              help="the port on 127.0.0.1 to serve the page on")
@click.option("--open", "open_browser", is_flag=True,
              help="open the page in the default web browser")
@lambda f: apply(f, CONTROLS.options())
def explore(port: int, open_browser: bool, **kw: Any) -> None:
    """Serve the live explorer at http://127.0.0.1:PORT/ until Ctrl-C.

    Sliders for theta_Y^0, ell_ec / R (log), gamma_SV^1 / gamma_SL^1, lam_inf and the geometry;
    each move solves the mesoscopic equilibrium, warm-started from the nearest state solved
    before, and shows the drop, the substrate, xi, u, lam and theta_L against the Young and
    Neumann angles (docs/explorer.md). The options set the sliders' start values. The page is
    served to this machine only (127.0.0.1).
    """
    with user_errors():
        controls = CONTROLS.collect(kw)
        try:
            from softwet.explore.page import serve
        except ImportError as err:
            raise UserError(f"the explorer needs Panel ({err}): pip install 'softwet[explore]'"
                            ) from None
        click.echo("softwet explore: solving the start state ...", err=True)
        try:
            serve(port=port, controls=controls, show=open_browser,
                  ready=lambda: click.echo(f"softwet explore: serving http://127.0.0.1:{port}/ "
                                           "(Ctrl-C stops)", err=True))
        except KeyboardInterrupt:  # a second Ctrl-C while the server shuts down
            pass
        click.echo("softwet explore: stopped", err=True)

