"""``softwet macro equilibrium|chain``: the neo-Hookean model (NGSolve loads only when it runs)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click

from softwet.cli.common import (
    SUMMARY,
    Command,
    UserError,
    check_outputs,
    echo_json,
    output_options,
    parameter_options,
    print_table,
    user_errors,
    write_outputs,
    wrote,
)
from softwet.cli.options import OptionGroup, SpecType
from softwet.cli.units import UNITS, convert_options, explain_option
from softwet.macro.params import NEWTON, MacroParams, RefineOptions
from softwet.parameters import specs
from softwet.physics import SurfaceEnergies
from softwet.solvers import NewtonOptions

SURFACE = OptionGroup(SurfaceEnergies, table="surface")
MODEL = OptionGroup(MacroParams)
CHAIN_MODEL = OptionGroup(MacroParams, exclude=("ell_ec",))  # the chain sets ell_ec
REFINE = OptionGroup(RefineOptions, table="refine")
SOLVER = OptionGroup(NewtonOptions, table="solver", defaults=NEWTON)
_BAR = "{desc}: {n_fmt}/{total_fmt}|{bar}| {elapsed}{postfix}"
#: ell_ec of a chain: checked as MacroParams.ell_ec is
_ELL = SpecType(specs(MacroParams)["ell_ec"], "ell_ec", units=True)
EXTRA = (("substrate_area_change", "relative substrate area change"),
         ("theta_L_error", "theta_L change at the last level"))


def macro_setup(kw: dict[str, Any], model: OptionGroup = MODEL,
                ranges: dict[str, Any] | None = None) -> dict[str, Any]:
    """Pop the macro options from ``kw``: params, refine_opts and newton_opts keywords (inputs
    with units converted first; ``ranges``: a chain's ell_ec start and stop, converted in place
    and checked)."""
    convert_options(kw, "macro", SURFACE, model, varied="ell_ec" if ranges else None,
                    ranges=ranges)
    for opt, value in (ranges or {}).items():
        ranges[opt] = _ELL.spec.validate(opt, value)
    return {"params": model.collect(kw, surface=SURFACE.collect(kw)),
            "refine_opts": REFINE.collect(kw), "newton_opts": SOLVER.collect(kw)}


def print_macro_summary(summary: dict[str, Any]) -> None:
    """The scalar results, then one row per refinement level (to judge mesh convergence)."""
    print_table(summary, SUMMARY + EXTRA, width=34)
    click.echo(f"  {'elements / dofs':<34} {summary['elements']} / {summary['dofs']}")
    click.echo(f"  {'time [s]':<34} {summary['seconds']:.2f}")
    click.echo("")
    click.echo(f"  {'level':>5} {'elements':>9} {'dofs':>8} {'h_min':>10} {'Newton':>6} "
               f"{'time [s]':>8} {'theta_L':>11} {'ridge':>11}")
    for st in summary["level_stats"]:
        click.echo(f"  {st['level']:>5} {st['elements']:>9} {st['dofs']:>8} {st['h_min']:>10.3g} "
                   f"{st['newton_iterations']:>6} {st['seconds']:>8.2f} "
                   f"{st['theta_L_deg']:>11.7g} {st['ridge_height']:>11.5g}")


@click.group()
def macro() -> None:
    """The macroscopic neo-Hookean model: finite-strain substrate, adaptive finite elements."""


@macro.command("equilibrium", cls=Command)
@parameter_options(SURFACE, MODEL, REFINE, SOLVER, UNITS["macro"])
@explain_option
@output_options
@click.option("--vtk", type=click.Path(dir_okay=False, path_type=Path),
              help="write the deformed mesh and fields for ParaView (.vtu)")
@click.option("--json", "as_json", is_flag=True, help="print the results as one JSON object")
def macro_equilibrium_cmd(out: Path | None, plot: Path | None, vtk: Path | None, as_json: bool,
                          **kw: Any) -> None:
    """Neo-Hookean equilibrium of a drop of half-width R = 1, refined towards the contact line.

    CONFIG is an optional TOML file whose keys (option names, e.g. ell-ec = 0.3 or levels = 8,
    or grouped in [surface], [refine] and [solver] tables) are defaults for the options. The
    progress bar over the refinement levels is drawn on stderr.
    """
    from tqdm import tqdm

    import softwet.macro as api
    from softwet.plots.macro import plot_macro_equilibrium

    check_outputs(out=out, plot=plot, vtk=vtk)
    with user_errors():
        opts = macro_setup(kw)
    with user_errors(), tqdm(total=opts["refine_opts"].levels + 1, desc="macro equilibrium",
                             bar_format=_BAR, file=sys.stderr, leave=False) as bar:

        def on_start(solver: Any) -> None:
            bar.total = solver.planned_levels(opts["params"].ell_ec) + 1
            bar.refresh()

        def on_level(st: Any) -> None:
            bar.set_postfix({"theta_L": f"{st.theta_L_deg:.5g}", "elements": st.elements},
                            refresh=False)
            bar.update(1)

        res = api.equilibrium(on_start=on_start, on_level=on_level, **opts)
    with user_errors():
        summary = res.summary()
        write_outputs(res.to_xarray(), out, plot, plot_macro_equilibrium)
        if vtk is not None:
            wrote(res.write_vtk(str(vtk)))
    if as_json:
        echo_json(summary)
    else:
        print_macro_summary(summary)


@macro.command("chain", cls=Command)
@click.option("--ell-ec-start", type=_ELL, default=1e-3, show_default=True,
              help="first elastocapillary length gamma_LV / G [R]; or with units, a length "
              "('5 um') or a shear modulus ('3 kPa')")
@click.option("--ell-ec-stop", type=_ELL, default=1e2, show_default=True,
              help="last elastocapillary length [R] (as --ell-ec-start)")
@click.option("--points", type=click.IntRange(min=2), default=11, show_default=True,
              help="number of log-spaced values from start to stop")
@click.option("--until-lost", is_flag=True,
              help="end the chain where the equilibrium ends (e.g. theta_L -> 0 when the tip's "
              "Neumann triangle closes) instead of failing there")
@parameter_options(SURFACE, CHAIN_MODEL, REFINE, SOLVER, UNITS["macro"])
@explain_option
@output_options
def macro_chain_cmd(ell_ec_start: Any, ell_ec_stop: Any, points: int, until_lost: bool,
                    out: Path | None, plot: Path | None, **kw: Any) -> None:
    """Follow the stiffness: equilibria at log-spaced ell_ec, each started from the previous one.

    The refinement levels are run at the first value only; the later points reuse its mesh.
    CONFIG is an optional TOML file of option defaults, as for `softwet macro equilibrium`. The
    progress bar over the points is drawn on stderr.
    """
    from tqdm import tqdm

    import softwet.macro as api
    from softwet.plots.macro import plot_macro_chain

    check_outputs(out=out, plot=plot)
    with user_errors():
        ranges = {"--ell-ec-start": ell_ec_start, "--ell-ec-stop": ell_ec_stop}
        opts = macro_setup(kw, CHAIN_MODEL, ranges=ranges)
    start, stop = ranges["--ell-ec-start"], ranges["--ell-ec-stop"]
    if start == stop:
        raise UserError("--ell-ec-start and --ell-ec-stop must differ")
    values = [start * (stop / start) ** (k / (points - 1)) for k in range(points - 1)] + [stop]
    with user_errors(), tqdm(total=points, desc="macro chain", bar_format=_BAR, file=sys.stderr,
                             leave=False) as bar:

        def on_point(res: Any) -> None:
            bar.set_postfix({"ell_ec": f"{res.ell_ec:.3g}", "theta_L": f"{res.theta_L_deg:.5g}"},
                            refresh=False)
            bar.update(1)

        result = api.chain(ell_ec_values=values, on_point=on_point, until_lost=until_lost, **opts)
    with user_errors():
        ds = result.to_xarray()
        write_outputs(ds, out, plot, plot_macro_chain)
    click.echo(f"  {'ell_ec':>12} {'ell_ec / r':>12} {'theta_L [deg]':>14}")
    for p in result.points:
        click.echo(f"  {p.ell_ec:>12.5g} {p.ell_ec_over_r:>12.5g} {p.theta_L_deg:>14.7g}")
    if result.lost_at is not None:
        click.echo(f"  no equilibrium at ell_ec = {result.lost_at:.5g}: {result.lost_reason}")
