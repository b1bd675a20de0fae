"""``softwet meso equilibrium|branch|evolve``: the mesoscopic (Winkler) model."""

from __future__ import annotations

import math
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
    fmt,
    output_options,
    parameter_options,
    print_table,
    user_errors,
    write_outputs,
    wrote,
)
from softwet.cli.options import OptionGroup
from softwet.cli.units import (
    UNITS,
    NumberOrQuantity,
    conversion,
    convert_options,
    explain_option,
)
from softwet.meso.integrate import StepOptions
from softwet.meso.mesh import MeshOptions
from softwet.meso.options import NEWTON, InitialCondition, Kinetics, RunOptions
from softwet.meso.params import CONTINUATION, MesoParams
from softwet.physics import SurfaceEnergies
from softwet.solvers import NewtonOptions

SURFACE = OptionGroup(SurfaceEnergies, table="surface")
MODEL = OptionGroup(MesoParams)
MESH = OptionGroup(MeshOptions, prefix="mesh", table="mesh")
SOLVER = OptionGroup(NewtonOptions, table="solver", defaults=NEWTON)
KINETICS = OptionGroup(Kinetics)
INITIAL = OptionGroup(InitialCondition)
STEP = OptionGroup(StepOptions, table="step")
_BAR = "{desc}: {percentage:3.0f}%|{bar}| {elapsed}{postfix}"


def model_setup(kw: dict[str, Any], solver: bool = True, varied: str | None = None,
                ranges: dict[str, Any] | None = None) -> dict[str, Any]:
    """Pop the model options from ``kw``: the params, mesh [and solver] keywords (inputs with
    units converted first; ``varied``: the parameter a branch sets, ``ranges`` its start and
    stop, converted in place)."""
    convert_options(kw, "meso", SURFACE, MODEL, varied=varied, ranges=ranges)
    out = {"params": MODEL.collect(kw, surface=SURFACE.collect(kw)), "mesh": MESH.collect(kw)}
    if solver:
        out["solver"] = SOLVER.collect(kw)
    return out


@click.group()
def meso() -> None:
    """The mesoscopic (Winkler, gradient-dynamics) model."""


def print_summary(summary: dict[str, Any]) -> None:
    print_table(summary, SUMMARY + (("xi_integral", "int xi dA"),))
    st = summary["stats"]
    click.echo(f"  {'Newton iterations / time [s]':<32} {st['iterations']} / {st['seconds']:.2f}")


@meso.command("equilibrium", cls=Command)
@parameter_options(SURFACE, MODEL, MESH, SOLVER, UNITS["meso"])
@explain_option
@output_options
@click.option("--json", "as_json", is_flag=True, help="print the results as one JSON object")
def equilibrium_cmd(out: Path | None, plot: Path | None, as_json: bool, **kw: Any) -> None:
    """Equilibrium drop at fixed volume.

    CONFIG is an optional TOML file whose keys (option names, e.g. ell-ec = 0.3, or grouped in
    [surface], [mesh], [solver] tables) are defaults for the options.
    """
    from softwet.meso import equilibria
    from softwet.plots import plot_equilibrium

    check_outputs(out=out, plot=plot)
    with user_errors():
        res = equilibria.equilibrium(**model_setup(kw))
        summary = res.summary()
        write_outputs(res.to_xarray(), out, plot, plot_equilibrium)
    if as_json:
        echo_json(summary)
    else:
        print_summary(summary)


@meso.command("branch", cls=Command)
@click.option("--param", type=click.Choice([k.replace("_", "-").lower() for k in CONTINUATION],
                                           case_sensitive=False), required=True,
              callback=lambda ctx, p, v: v.replace("_", "-") if v else v,
              help="the continuation parameter (softwet.meso.params.CONTINUATION)")
@click.option("--start", type=NumberOrQuantity(), required=True,
              help="first value of the parameter: a number, or with units ('5 um'; ell-ec also "
              "as a Winkler stiffness '1 kPa/um', bond as a density '1260 kg/m^3')")
@click.option("--stop", type=NumberOrQuantity(), required=True,
              help="last value of the parameter (as --start)")
@click.option("--points", type=click.IntRange(min=0), default=0, show_default=True,
              help="at least this many points between start and stop")
@click.option("--max-step", type=click.FloatRange(min=0, min_open=True), default=None,
              help="largest step per point (in log ell_ec for ell-ec)")
@parameter_options(SURFACE, MODEL, MESH, SOLVER, UNITS["meso"])
@explain_option
@output_options
def branch_cmd(param: str, start: Any, stop: Any, points: int, max_step: float | None,
               out: Path | None, plot: Path | None, **kw: Any) -> None:
    """Follow equilibria in one parameter from START to STOP (pseudo-arclength).

    CONFIG is an optional TOML file of option defaults, as for `softwet meso equilibrium`.
    The progress bar is drawn on stderr.
    """
    from tqdm import tqdm

    from softwet.meso.continuation import branch
    from softwet.plots import plot_branch

    name = {k.replace("_", "-").lower(): k for k in CONTINUATION}[param.lower()]
    check_outputs(out=out, plot=plot)
    with user_errors():
        ranges = {"--start": start, "--stop": stop}
        setup = model_setup(kw, varied=name, ranges=ranges)
    with user_errors(), tqdm(total=1000, desc=f"branch in {name}", bar_format=_BAR,
                             file=sys.stderr, leave=False) as bar:

        def progress(fraction: float, info: dict[str, Any]) -> None:
            bar.update(max(round(1000 * fraction) - bar.n, 0))
            bar.set_postfix({k: f"{info[k]:.4g}" for k in (name, "theta_L_deg") if k in info})

        ds = branch(param=name, start=ranges["--start"], stop=ranges["--stop"],
                    max_step=max_step, min_points=points, progress=progress, **setup)
    with user_errors():
        write_outputs(ds, out, plot, plot_branch)
    theta = ds["theta_L_deg"].values
    click.echo(f"  {'points':<32} {ds.sizes['point']}")
    click.echo(f"  {name + ' range':<32} {float(ds[name].min()):.6g} .. "
               f"{float(ds[name].max()):.6g}")
    click.echo(f"  {'theta_L [deg] first / last':<32} {theta[0]:.6g} / {theta[-1]:.6g}")
    if ds.attrs.get("stopped"):
        click.echo(f"Warning: the branch stopped early: {ds.attrs['stopped']}", err=True)


RUN = OptionGroup(RunOptions)
EVOLVE_MODEL = OptionGroup(MesoParams, exclude=("full_domain",))  # a run is on the whole domain


@meso.command("evolve", cls=Command)
@parameter_options(SURFACE, EVOLVE_MODEL, MESH, KINETICS, INITIAL, RUN, STEP, UNITS["meso"])
@explain_option
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="NetCDF file, written while the run goes on")
@click.option("--checkpoint", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="checkpoint file [default: OUT.ckpt.npz]")
@click.option("--resume", is_flag=True, help="continue from the checkpoint")
@click.option("--overwrite", is_flag=True, help="replace an existing run at OUT (and its "
              "checkpoint) instead of refusing")
def evolve_cmd(out: Path, checkpoint: Path | None, resume: bool, overwrite: bool,
               **kw: Any) -> None:
    """Time evolution of the gradient dynamics (eq:graddyn1 .. eq:graddyn3).

    CONFIG is an optional TOML file of option defaults, as for `softwet meso equilibrium`.
    Snapshots go to OUT as they are computed; a checkpoint is written every
    --checkpoint-every seconds, and --resume continues from it after a kill. The progress bar
    (simulated time on a log scale) is drawn on stderr.
    """
    from click.core import ParameterSource
    from tqdm import tqdm

    from softwet.meso.evolution import evolve, output_times

    ctx = click.get_current_context()
    if kw["times"] is not None and ctx.get_parameter_source("snapshots") is ParameterSource.COMMANDLINE:
        raise UserError("give either --snapshots or --times, not both")
    if resume and overwrite:
        raise UserError("give either --resume or --overwrite, not both")
    check_outputs(out=out, checkpoint=checkpoint)
    with user_errors():
        convert_options(kw, "meso", SURFACE, EVOLVE_MODEL)
        surface = SURFACE.collect(kw)
        params = EVOLVE_MODEL.collect(kw, surface=surface)
        mesh = MESH.collect(kw)
        kinetics = KINETICS.collect(kw)
        initial = INITIAL.collect(kw)
        run = RUN.collect(kw)
        step = STEP.collect(kw)
        ts = output_times(run.t_end, run.snapshots, run.times)
    t_lo, t_hi = float(ts[0]), float(ts[-1])
    span = math.log(t_hi / t_lo) if t_hi > t_lo else 1.0
    with user_errors(), tqdm(total=1000, desc="evolve", bar_format=_BAR, file=sys.stderr,
                             leave=False) as bar:

        def progress(t: float, dt: float, energy: float) -> None:
            frac = min(max(math.log(max(t, t_lo) / t_lo) / span, 0.0), 1.0) if t > 0 else 0.0
            bar.update(max(round(1000 * frac) - bar.n, 0))
            bar.set_postfix_str(f"t={t:.3g} dt={dt:.2g} F={energy:.6g}", refresh=False)

        ds = evolve(params=params, kinetics=kinetics, **vars_of(initial), **vars_of(run), out=out,
                    checkpoint=checkpoint, resume=resume, overwrite=overwrite, step=step, mesh=mesh,
                    progress=progress)
    conv = conversion()
    if conv is not None:  # inputs with units: NAME_si beside the run's variables, as
        from softwet.io.netcdf import with_si, write_netcdf  # write_outputs gives the others
        from softwet.meso.runfile import NC_FORMAT

        ds = with_si(ds, conv.scales(), conv.attrs())
        write_netcdf(ds, out, format=NC_FORMAT)
    wrote(out)
    last = ds.isel(time=-1)
    a = ds.attrs
    rows = [("final time", float(last["time"])), ("steps / rejected",
             f"{a.get('stats_steps', '?')} / {a.get('stats_rejected', '?')}"),
            ("energy (excess over flat)", float(last["energy"])),
            ("liquid angle theta_L [deg]", float(last["theta_L_deg"])),
            ("drops", int(last["n_drops"])), ("volume", float(last["volume"])),
            ("time [s]", float(a.get("stats_seconds", math.nan)))]
    for label, v in rows:
        click.echo(f"  {label:<32} {fmt(v)}")
    if a.get("stopped"):
        click.echo(f"  {'stopped':<32} {a['stopped']}")


def vars_of(obj: Any) -> dict[str, Any]:
    """The fields of a dataclass instance as keywords."""
    from dataclasses import fields

    return {f.name: getattr(obj, f.name) for f in fields(obj)}
