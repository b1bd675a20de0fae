"""Command line: ``softwet meso equilibrium|branch|evolve``, ``softwet macro equilibrium|chain``,
``softwet plot kymograph|dissipation``, ``softwet run`` and ``softwet reproduce``.

Every command taking physical options accepts an optional TOML file (softwet.io.config) whose
keys are defaults for its options; options given on the command line win. User errors print
``Error: ...`` and exit with 2 (bad parameter or configuration) or 3 (no convergence).
"""

from __future__ import annotations

import json
import math
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click
from click.core import ParameterSource

from softwet import __version__
from softwet.errors import ConvergenceError, ParameterError
from softwet.meso.integrate import StepOptions
from softwet.meso.mesh import MeshOptions
from softwet.meso.params import MesoParams
from softwet.meso.solver import SolverOptions


class UserError(click.ClickException):
    """A bad parameter, option or configuration file."""

    exit_code = 2


class NoConvergence(click.ClickException):
    exit_code = 3


_P, _M, _S, _ST = MesoParams(), MeshOptions(), SolverOptions(), StepOptions()
# option -> (keyword of equilibrium(), default, help)
PHYSICAL: dict[str, tuple[str, Any, str]] = {
    "theta_y0": ("theta_Y0", _P.surface.theta_Y0, "Young's angle theta_Y^0 at lam = 1 [deg]"),
    "gamma_lv": ("gamma_LV", _P.surface.gamma_LV, "liquid-vapour tension gamma_LV"),
    "gamma_sl0": ("gamma_SL0", _P.surface.gamma_SL0, "solid-liquid energy gamma_SL^0"),
    "gamma_sl1": ("gamma_SL1", _P.surface.gamma_SL1, "Shuttleworth coefficient gamma_SL^1"),
    "gamma_sv1": ("gamma_SV1", _P.surface.gamma_SV1, "Shuttleworth coefficient gamma_SV^1"),
    "lam_inf": ("lam_inf", _P.surface.lam_inf, "prestretch of the substrate lam_inf"),
    "ell_ec": ("ell_ec", _P.ell_ec, "elastocapillary length sqrt(gamma_LV/kappa) [drop units]"),
    "h_a": ("h_a", _P.h_a, "adsorption-layer (precursor) height h_a [drop units]"),
    "volume": ("volume", _P.volume, "liquid area int (h - h_a) dx [default: the cap of "
               "half-width 1 at theta_Y^0]"),
}
MESH = {"mesh_dx_cl": ("dx_cl", _M.dx_cl, "spacing at the contact line [h_a]"),
        "mesh_growth": ("growth", _M.growth, "growth of the spacing with distance"),
        "mesh_window": ("window", _M.window, "half-width of the fine window [h_a]"),
        "mesh_l_ell": ("L_ell", _M.L_ell, "domain half-length beyond the drop [ell_ec]")}
SOLVER = {"tol": ("tol", _S.tol, "Newton tolerance on the scaled residual"),
          "max_iter": ("max_iter", _S.max_iter, "Newton iterations per solve")}
#: printed by the human-readable summary
TABLE = (("theta_L_deg", "liquid angle theta_L [deg]"),
         ("theta_Y_inf_deg", "Young's angle at lam_inf [deg]"), ("r", "half-width r"),
         ("ell_ec_over_r", "softness ell_ec / r"), ("ridge_height", "ridge height"),
         ("xi_integral", "int xi dx"), ("volume", "liquid volume"), ("energy", "energy"),
         ("pressure", "Laplace pressure"), ("converged", "converged"),
         ("admissible", "admissible"))


def _option(name: str, default: Any, help: str) -> Callable:
    kind = int if isinstance(default, int) else float
    shown = "" if default is None else f"  [default: {default:g}]"
    return click.option("--" + name.replace("_", "-"), name, type=kind, default=default,
                        help=help + shown)


def _load_config(ctx: click.Context, param: click.Parameter, value: Path | None) -> Path | None:
    """Eager callback: the TOML file's keys become defaults of the command's options."""
    if value is not None:
        from softwet.io.config import load_config

        allowed = [p.name for p in ctx.command.params if p.name and p is not param]
        with user_errors():
            ctx.default_map = {**(ctx.default_map or {}), **load_config(value, allowed)}
    return value


def _apply(f: Callable, opts: list[Callable]) -> Callable:
    for o in reversed(opts):
        f = o(f)
    return f


def _physical(full_domain: bool) -> list[Callable]:
    opts = [click.argument("config", required=False, is_eager=True, callback=_load_config,
                           expose_value=False,
                           type=click.Path(exists=True, dir_okay=False, path_type=Path))]
    opts += [_option(k, d, h) for k, (_, d, h) in PHYSICAL.items()]
    opts += [click.option("--long-wave/--full-curvature", default=_P.long_wave, show_default=True,
                          help="long-wave (small-slope) energy or full curvature")]
    if full_domain:
        opts += [click.option("--full-domain", is_flag=True, help="solve on the whole domain "
                              "(default: half domain, mirror symmetry)")]
    return opts + [_option(k, d, h) for k, (_, d, h) in MESH.items()]


def model_options(f: Callable) -> Callable:
    """CONFIG argument plus the physical, mesh and solver options."""
    return _apply(f, _physical(True) + [_option(k, d, h) for k, (_, d, h) in SOLVER.items()])


def physical_options(f: Callable) -> Callable:
    """CONFIG argument plus the physical and mesh options (no equilibrium solver options)."""
    return _apply(f, _physical(False))


def output_options(f: Callable) -> Callable:
    path = click.Path(dir_okay=False, path_type=Path)
    f = click.option("--plot", type=path, help="write a figure (PNG; a .pdf also gets a PNG)")(f)
    return click.option("--out", type=path, help="write the result as NetCDF")(f)


def physical_setup(kw: dict[str, Any]) -> dict[str, Any]:
    """Pop the physical and mesh options from ``kw``: the params and mesh keywords."""
    params = MesoParams().with_(**{lib: kw.pop(k) for k, (lib, _, _) in PHYSICAL.items()},
                                long_wave=kw.pop("long_wave"))
    return {"params": params,
            "mesh": MeshOptions(**{lib: kw.pop(k) for k, (lib, _, _) in MESH.items()})}


def setup(kw: dict[str, Any]) -> dict[str, Any]:
    """Pop the model options from ``kw``: keywords for equilibrium() and branch()."""
    return {**physical_setup(kw), "symmetric": not kw.pop("full_domain"),
            "solver": SolverOptions(**{lib: kw.pop(k) for k, (lib, _, _) in SOLVER.items()})}


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn library errors into click errors (no traceback) and warnings into ``Warning:``."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            yield
    except ParameterError as err:
        raise UserError(str(err) + _option_hint(err.name)) from None
    except ConvergenceError as err:
        raise NoConvergence(str(err)) from None
    except OSError as err:
        raise UserError(str(err)) from None
    finally:
        for msg in dict.fromkeys(str(w.message) for w in caught):
            click.echo(f"Warning: {msg}", err=True)


def _option_hint(name: str) -> str:
    """' [--option]' if the parameter named by a ParameterError is an option of this command."""
    ctx = click.get_current_context(silent=True)
    key = name.lower().replace("solver.", "").replace(".", "_")
    options = {p.name for p in ctx.command.params if isinstance(p, click.Option)} if ctx else set()
    if key not in options:
        return ""
    return f" [option --{key.replace('_', '-')}]"


def _jsonable(v: Any) -> Any:
    """Non-finite floats as null (strict JSON)."""
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def print_summary(summary: dict[str, Any]) -> None:
    for key, label in TABLE:
        v = summary[key]
        click.echo(f"  {label:<32} {v if isinstance(v, bool) else format(v, '.6g')}")
    st = summary["stats"]
    click.echo(f"  {'Newton iterations / time [s]':<32} {st['iterations']} / {st['seconds']:.2f}")


def write_outputs(ds: Any, out: Path | None, plot: Path | None, plotter: Callable) -> None:
    if out is not None:
        from softwet.io.netcdf import write_netcdf

        out.parent.mkdir(parents=True, exist_ok=True)
        write_netcdf(ds, out)
        click.echo(f"wrote {out}", err=True)
    if plot is not None:
        plotter(ds, plot)
        click.echo(f"wrote {plot}", err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="softwet")
def main() -> None:
    """softwet: liquid drops on soft solids with a stretch-dependent surface energy."""


@main.group()
def meso() -> None:
    """The mesoscopic (Winkler, gradient-dynamics) model."""


@meso.command("equilibrium")
@model_options
@output_options
@click.option("--json", is_flag=True, help="print the results as one JSON object")
def equilibrium_cmd(out: Path | None, plot: Path | None, **kw: Any) -> None:
    """Equilibrium drop at fixed volume.

    CONFIG is an optional TOML file whose keys (option names, e.g. ell-ec = 0.3, or grouped in
    [surface], [mesh], [solver] tables) are defaults for the options.
    """
    from softwet.meso.equilibria import equilibrium
    from softwet.plots import plot_equilibrium

    as_json = kw.pop("json")
    with user_errors():
        res = equilibrium(**setup(kw))
        summary = res.summary()
        write_outputs(res.to_xarray(), out, plot, plot_equilibrium)
    if as_json:
        click.echo(json.dumps(_jsonable(summary), default=float))
    else:
        print_summary(summary)


class _ParamChoice(click.Choice):
    """Choice that also accepts underscores (ell_ec for ell-ec, e.g. from a config file)."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        return super().convert(str(value).replace("_", "-"), param, ctx)


@meso.command("branch")
@click.option("--param", type=_ParamChoice(["ell-ec", "lam-inf", "gamma-sv1", "volume"],
                                           case_sensitive=False), required=True,
              help="the continuation parameter")
@click.option("--start", type=float, required=True, help="first value of the parameter")
@click.option("--stop", type=float, required=True, help="last value of the parameter")
@click.option("--points", type=click.IntRange(min=0), default=0, show_default=True,
              help="at least this many points between start and stop")
@click.option("--max-step", type=click.FloatRange(min=0, min_open=True), default=None,
              help="largest step per point (in log ell_ec for ell-ec)")
@model_options
@output_options
def branch_cmd(param: str, start: float, stop: float, points: int, max_step: float | None,
               out: Path | None, plot: Path | None, **kw: Any) -> None:
    """Follow equilibria in one parameter from START to STOP (pseudo-arclength).

    CONFIG is an optional TOML file of option defaults, as for `softwet meso equilibrium`.
    The progress bar is drawn on stderr.
    """
    from tqdm import tqdm

    from softwet.meso.continuation import branch
    from softwet.plots import plot_branch

    name = {"ell-ec": "ell_ec", "lam-inf": "lam_inf", "gamma-sv1": "gamma_SV1"}.get(param, param)
    fmt = "{desc}: {percentage:3.0f}%|{bar}| {elapsed}{postfix}"
    with user_errors(), tqdm(total=1000, desc=f"branch in {name}", bar_format=fmt,
                             file=sys.stderr, leave=False) as bar:

        def progress(fraction: float, info: dict[str, Any]) -> None:
            bar.update(max(round(1000 * fraction) - bar.n, 0))
            bar.set_postfix({k: f"{info[k]:.4g}" for k in (name, "theta_L_deg") if k in info})

        ds = branch(param=name, start=start, stop=stop, max_step=max_step, min_points=points,
                    progress=progress, **setup(kw))
    with user_errors():
        write_outputs(ds, out, plot, plot_branch)
    theta = ds["theta_L_deg"].values
    click.echo(f"  {'points':<32} {ds.sizes['point']}")
    click.echo(f"  {name + ' range':<32} {float(ds[name].min()):.6g} .. "
               f"{float(ds[name].max()):.6g}")
    click.echo(f"  {'theta_L [deg] first / last':<32} {theta[0]:.6g} / {theta[-1]:.6g}")
    if ds.attrs.get("stopped"):
        click.echo(f"Warning: the branch stopped early: {ds.attrs['stopped']}", err=True)


@main.command()
@click.option("--out-dir", type=click.Path(file_okay=False, path_type=Path), default=Path("."),
              show_default=True, help="where softwet-result.nc and softwet-result.png go")
def run(out_dir: Path) -> None:
    """The main job on a small default case: one equilibrium at ell_ec = 0.1.

    Writes softwet-result.nc and softwet-result.png to OUT_DIR and prints the summary.
    """
    from softwet.meso.equilibria import equilibrium
    from softwet.plots import plot_equilibrium

    with user_errors():
        out_dir.mkdir(parents=True, exist_ok=True)
        res = equilibrium(ell_ec=0.1)
        write_outputs(res.to_xarray(), out_dir / "softwet-result.nc",
                      out_dir / "softwet-result.png", plot_equilibrium)
    print_summary(res.summary())


class _FloatList(click.ParamType):
    """Comma-separated floats (or a list, from a config file)."""

    name = "t1,t2,..."

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, list | tuple):
            items = list(value)
        else:
            items = [v for v in str(value).replace(" ", "").split(",") if v]
        try:
            return [float(v) for v in items]
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a comma-separated list of numbers", param, ctx)


_POSITIVE = click.FloatRange(min=0, min_open=True)


@meso.command("evolve")
@physical_options
@click.option("--eta", type=_POSITIVE, default=1.0, show_default=True,
              help="liquid viscosity eta: mobility h^3 / (3 eta) (eq:graddyn1)")
@click.option("--zeta", type=_POSITIVE, default=1.0, show_default=True,
              help="substrate friction zeta (eq:graddyn2, eq:graddyn3)")
@click.option("--initial", type=click.Choice(["cap", "film", "substrate"]), default="cap",
              show_default=True, help="initial condition: circular cap, perturbed flat film, "
              "or no drop and a bump in xi")
@click.option("--initial-angle", type=float, default=None,
              help="angle of the initial cap [deg; default 1.5 theta_Y(lam_inf); below "
              "theta_Y(lam_inf) the drop recedes]")
@click.option("--film-height", type=float, default=None,
              help="mean height of the film [h_a; default 3]")
@click.option("--amplitude", type=float, default=1e-3, show_default=True,
              help="relative RMS amplitude of the film's random perturbation")
@click.option("--seed", type=int, default=0, show_default=True, help="seed of the perturbation")
@click.option("--periodic/--no-periodic", default=None,
              help="periodic domain [default: only for films]")
@click.option("--length", type=_POSITIVE, default=None,
              help="length of the film's domain [default: 100 spinodal wavelengths]")
@click.option("--film-dx", type=_POSITIVE, default=0.5, show_default=True,
              help="mesh spacing of the film [h_a]")
@click.option("--t-end", type=_POSITIVE, default=None,
              help="end time (required unless --times is given)")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="NetCDF file, written while the run goes on")
@click.option("--snapshots", type=click.IntRange(min=1), default=50, show_default=True,
              help="number of log-spaced output times (besides t = 0)")
@click.option("--times", type=_FloatList(), default=None,
              help="output times instead of --snapshots, e.g. 0.1,1,10")
@click.option("--checkpoint", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="checkpoint file [default: OUT.ckpt.npz]")
@click.option("--checkpoint-every", type=_POSITIVE, default=60.0, show_default=True,
              help="wall-clock seconds between checkpoints")
@click.option("--resume", is_flag=True, help="continue from the checkpoint")
@click.option("--until-steady", type=_POSITIVE, default=None,
              help="stop when |dF/dt| / max(|F|, gamma_LV h_a) < TOL [1/time]")
@click.option("--integrator", type=click.Choice(["bdf2", "ida"]), default="bdf2",
              show_default=True, help="time stepper: our adaptive BDF2 (rejects steps that "
              "would raise the energy; faster with many output times) or SUNDIALS IDA "
              "(variable order, restarted at each output time; faster with few)")
@click.option("--rtol", type=float, default=_ST.rtol, show_default=True,
              help="relative tolerance of the time stepper")
@click.option("--atol", type=float, default=_ST.atol, show_default=True,
              help="absolute tolerance of the time stepper")
def evolve_cmd(out: Path, t_end: float | None, snapshots: int, times: list[float] | None,
               rtol: float, atol: float, **kw: Any) -> None:
    """Time evolution of the gradient dynamics (eq:graddyn1 .. eq:graddyn3).

    CONFIG is an optional TOML file of option defaults, as for `softwet meso equilibrium`.
    Snapshots go to OUT as they are computed; a checkpoint is written every
    --checkpoint-every seconds, and --resume continues from it after a kill. The progress bar
    (simulated time on a log scale) is drawn on stderr.
    """
    from tqdm import tqdm

    from softwet.meso.dynamics import Kinetics
    from softwet.meso.evolution import evolve, output_times

    ctx = click.get_current_context()
    if times is not None and ctx.get_parameter_source("snapshots") is ParameterSource.COMMANDLINE:
        raise UserError("give either --snapshots or --times, not both")
    fmt = "{desc}: {percentage:3.0f}%|{bar}| {elapsed}{postfix}"
    with user_errors():
        model = physical_setup(kw)
        kinetics = Kinetics(kw.pop("eta"), kw.pop("zeta"))
        step = StepOptions(rtol=rtol, atol=atol)
        ts = output_times(t_end, snapshots, times)
    t_lo, t_hi = float(ts[0]), float(ts[-1])
    span = math.log(t_hi / t_lo) if t_hi > t_lo else 1.0
    with user_errors(), tqdm(total=1000, desc="evolve", bar_format=fmt, file=sys.stderr,
                             leave=False) as bar:

        def progress(t: float, dt: float, energy: float) -> None:
            frac = min(max(math.log(max(t, t_lo) / t_lo) / span, 0.0), 1.0) if t > 0 else 0.0
            bar.update(max(round(1000 * frac) - bar.n, 0))
            bar.set_postfix_str(f"t={t:.3g} dt={dt:.2g} F={energy:.6g}", refresh=False)

        ds = evolve(kinetics=kinetics, t_end=t_end, snapshots=snapshots, times=times, out=out,
                    step=step, progress=progress, **model, **kw)
    click.echo(f"wrote {out}", err=True)
    last = ds.isel(time=-1)
    a = ds.attrs
    rows = [("final time", float(last["time"])), ("steps / rejected",
             f"{a.get('stats_steps', '?')} / {a.get('stats_rejected', '?')}"),
            ("energy (excess over flat)", float(last["energy"])),
            ("liquid angle theta_L [deg]", float(last["theta_L_deg"])),
            ("drops", int(last["n_drops"])), ("volume", float(last["volume"])),
            ("time [s]", float(a.get("stats_seconds", math.nan)))]
    for label, v in rows:
        click.echo(f"  {label:<32} {v if isinstance(v, str | int) else format(v, '.6g')}")
    if a.get("stopped"):
        click.echo(f"  {'stopped':<32} {a['stopped']}")


# -- macro: the neo-Hookean model -----------------------------------------------------------------
MACRO_SURFACE = ("theta_y0", "gamma_lv", "gamma_sl0", "gamma_sl1", "gamma_sv1", "lam_inf")
# option (= field name) -> (dataclass in softwet.macro.params holding its default, type, help)
MACRO_ELL = {"ell_ec": ("MacroParams", float, "elastocapillary length gamma_LV / G [R]")}
MACRO_GEOMETRY = {
    "width": ("MacroParams", float, "width of the reference substrate [R]; the contact lines "
              "sit at X = +-R"),
    "depth": ("MacroParams", float, "depth of the reference substrate [R]"),
}
MACRO_REFINE = {
    "levels": ("RefineOptions", int, "adaptive refinement levels after the start mesh (each "
               "halves the smallest elements)"),
    "fraction": ("RefineOptions", float, "refine the elements whose indicator exceeds FRACTION "
                 "times the largest"),
    "ell_resolution": ("RefineOptions", float, "add levels (up to --max-levels) until the "
                       "contact-line elements are ell_ec / ELL_RESOLUTION (0: exactly --levels)"),
    "max_levels": ("RefineOptions", int, "most levels the ell_ec resolution may add"),
}
MACRO_NEWTON = {"tol": ("NewtonOptions", float, "Newton tolerance on the residual"),
                "max_iter": ("NewtonOptions", int, "Newton iterations per solve")}


def _library_default(cls: str, name: str) -> Callable[[], Any]:
    """The default of a softwet.macro.params field, read when needed: that import loads ngsolve,
    which the other commands (and `softwet --help`) should not wait for."""

    def default() -> Any:
        from softwet.macro import params

        return getattr(getattr(params, cls)(), name)

    return default


class _LibraryDefaultOption(click.Option):
    """An option with a lazy library default that --help shows as a value, not '(dynamic)'."""

    def get_default(self, ctx: click.Context, call: bool = True) -> Any:
        return super().get_default(ctx, call=True)


def _macro_option(name: str, cls: str, kind: type, help: str) -> Callable:
    return click.option("--" + name.replace("_", "-"), name, cls=_LibraryDefaultOption, type=kind,
                        default=_library_default(cls, name), show_default=True, help=help)


#: printed by the human-readable macro summary
MACRO_TABLE = (("theta_L_deg", "liquid angle theta_L [deg]"),
               ("theta_Y_inf", "Young's angle at lam_inf [deg]"),
               ("r", "contact line r [R]"), ("ell_ec_over_r", "softness ell_ec / r"),
               ("ridge_height", "ridge height [R]"), ("lam_SL", "stretch lam_SL (wet side)"),
               ("lam_SV", "stretch lam_SV (dry side)"), ("mu_SL", "mu_SL"), ("mu_SV", "mu_SV"),
               ("neumann_residual", "Neumann residual / gamma_LV"),
               ("substrate_area_change", "relative substrate area change"))
_BAR = "{desc}: {n_fmt}/{total_fmt}|{bar}| {elapsed}{postfix}"


def macro_options(with_ell_ec: bool) -> Callable[[Callable], Callable]:
    """CONFIG argument plus the surface, geometry, refinement and Newton options of `macro`."""
    config = click.argument("config", required=False, is_eager=True, callback=_load_config,
                            expose_value=False,
                            type=click.Path(exists=True, dir_okay=False, path_type=Path))
    opts = [config] + [_option(k, PHYSICAL[k][1], PHYSICAL[k][2]) for k in MACRO_SURFACE]
    if with_ell_ec:
        opts += [_macro_option(k, *v) for k, v in MACRO_ELL.items()]
    opts += [_macro_option(k, *v) for k, v in MACRO_GEOMETRY.items()]
    opts += [click.option("--full-domain", is_flag=True, help="solve on the whole substrate "
                          "(default: half domain, mirror symmetry)"),
             _option("prescribed_angle", None, "fix the liquid angle [deg] instead of "
                     "mu_SV = mu_SL (eq:mueq); needed with constant surface energies")]
    opts += [_macro_option(k, *v) for k, v in MACRO_REFINE.items()]
    opts += [_option("min_element", None, "element size [R] the levels must reach (too few "
                     "levels is an error)")]
    opts += [_macro_option(k, *v) for k, v in MACRO_NEWTON.items()]
    return lambda f: _apply(f, opts)


def macro_setup(kw: dict[str, Any]) -> dict[str, Any]:
    """Pop the macro options from ``kw``: params, refine_opts and newton_opts keywords."""
    from softwet.macro import MacroParams, NewtonOptions, RefineOptions

    changes = {PHYSICAL[k][0]: kw.pop(k) for k in MACRO_SURFACE}
    changes |= {k: kw.pop(k) for k in {**MACRO_ELL, **MACRO_GEOMETRY} if k in kw}
    params = MacroParams().with_(**changes, full_domain=kw.pop("full_domain"),
                                 prescribed_angle=kw.pop("prescribed_angle"))
    refine = RefineOptions(**{k: kw.pop(k) for k in MACRO_REFINE}, min_element=kw.pop("min_element"))
    return {"params": params, "refine_opts": refine,
            "newton_opts": NewtonOptions(**{k: kw.pop(k) for k in MACRO_NEWTON})}


def _strict_json(v: Any) -> Any:
    """JSON-ready copy: numpy scalars as Python numbers, non-finite floats as null, in lists too."""
    import numpy as np

    if isinstance(v, dict):
        return {str(k): _strict_json(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_strict_json(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    return _jsonable(v)


def _fmt(v: Any) -> str:
    return str(v) if isinstance(v, bool | int | str) else format(v, ".6g")


def print_macro_summary(summary: dict[str, Any]) -> None:
    """The scalar results, then one row per refinement level (to judge mesh convergence)."""
    for key, label in MACRO_TABLE:
        click.echo(f"  {label:<34} {_fmt(summary[key])}")
    click.echo(f"  {'elements / dofs':<34} {summary['elements']} / {summary['dofs']}")
    click.echo(f"  {'time [s]':<34} {summary['seconds']:.2f}")
    click.echo("")
    click.echo(f"  {'level':>5} {'elements':>9} {'dofs':>8} {'h_min':>10} {'Newton':>6} "
               f"{'time [s]':>8} {'theta_L':>11} {'ridge':>11}")
    for st in summary["level_stats"]:
        click.echo(f"  {st['level']:>5} {st['elements']:>9} {st['dofs']:>8} {st['h_min']:>10.3g} "
                   f"{st['newton_iterations']:>6} {st['seconds']:>8.2f} "
                   f"{st['theta_L_deg']:>11.7g} {st['ridge_height']:>11.5g}")


@main.group()
def macro() -> None:
    """The macroscopic neo-Hookean model: finite-strain substrate, adaptive finite elements."""


@macro.command("equilibrium")
@macro_options(with_ell_ec=True)
@output_options
@click.option("--vtk", type=click.Path(dir_okay=False, path_type=Path),
              help="write the deformed mesh and fields for ParaView (.vtu)")
@click.option("--json", is_flag=True, help="print the results as one JSON object")
def macro_equilibrium_cmd(out: Path | None, plot: Path | None, vtk: Path | None,
                          **kw: Any) -> None:
    """Neo-Hookean equilibrium of a drop of half-width R = 1, refined towards the contact line.

    CONFIG is an optional TOML file whose keys (option names, e.g. ell-ec = 0.3 or levels = 8,
    or grouped in [surface] and [solver] tables) are defaults for the options. The progress bar
    over the refinement levels is drawn on stderr.
    """
    from tqdm import tqdm

    from softwet.macro import equilibrium
    from softwet.plots.macro import plot_macro_equilibrium

    as_json = kw.pop("json")
    with user_errors():
        opts = macro_setup(kw)
    total = opts["refine_opts"].levels + 1
    with user_errors(), tqdm(total=total, desc="macro equilibrium", bar_format=_BAR,
                             file=sys.stderr, leave=False) as bar:

        def on_level(st: Any) -> None:
            bar.set_postfix({"theta_L": f"{st.theta_L_deg:.5g}", "elements": st.elements},
                            refresh=False)
            bar.update(1)

        res = equilibrium(on_level=on_level, **opts)
    with user_errors():
        summary = res.summary()
        write_outputs(res.to_xarray(), out, plot, plot_macro_equilibrium)
        if vtk is not None:
            vtk.parent.mkdir(parents=True, exist_ok=True)
            click.echo(f"wrote {res.write_vtk(str(vtk))}", err=True)
    if as_json:
        click.echo(json.dumps(_strict_json(summary), allow_nan=False))
    else:
        print_macro_summary(summary)


@macro.command("chain")
@click.option("--ell-ec-start", type=_POSITIVE, default=1e-3, show_default=True,
              help="first elastocapillary length gamma_LV / G [R]")
@click.option("--ell-ec-stop", type=_POSITIVE, default=1e2, show_default=True,
              help="last elastocapillary length [R]")
@click.option("--points", type=click.IntRange(min=2), default=11, show_default=True,
              help="number of log-spaced values from start to stop")
@macro_options(with_ell_ec=False)
@output_options
def macro_chain_cmd(ell_ec_start: float, ell_ec_stop: float, points: int, out: Path | None,
                    plot: Path | None, **kw: Any) -> None:
    """Follow the stiffness: equilibria at log-spaced ell_ec, each started from the previous one.

    The refinement levels are run at the first value only; the later points reuse its mesh.
    CONFIG is an optional TOML file of option defaults, as for `softwet macro equilibrium`. The
    progress bar over the points is drawn on stderr.
    """
    from tqdm import tqdm

    from softwet.macro import chain
    from softwet.plots.macro import plot_macro_chain

    if ell_ec_start == ell_ec_stop:
        raise UserError("--ell-ec-start and --ell-ec-stop must differ")
    ratio = ell_ec_stop / ell_ec_start
    values = [ell_ec_start * ratio ** (k / (points - 1)) for k in range(points - 1)] + [ell_ec_stop]
    with user_errors():
        opts = macro_setup(kw)
    with user_errors(), tqdm(total=points, desc="macro chain", bar_format=_BAR, file=sys.stderr,
                             leave=False) as bar:

        def on_point(res: Any) -> None:
            bar.set_postfix({"ell_ec": f"{res.ell_ec:.3g}", "theta_L": f"{res.theta_L_deg:.5g}"},
                            refresh=False)
            bar.update(1)

        result = chain(ell_ec_values=values, on_point=on_point, **opts)
    with user_errors():
        ds = result.to_xarray()
        write_outputs(ds, out, plot, plot_macro_chain)
    click.echo(f"  {'ell_ec':>12} {'ell_ec / r':>12} {'theta_L [deg]':>14}")
    for p in result.points:
        click.echo(f"  {p.ell_ec:>12.5g} {p.ell_ec_over_r:>12.5g} {p.theta_L_deg:>14.7g}")


@main.group()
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


# -- reproduce: the paper's figures ---------------------------------------------------------------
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
            shown = ("yes" if v else "NO") if isinstance(v, bool) else _fmt(v) if v is not None else "-"
            click.echo(f"  {key:<44} {shown}")
    click.echo("")
    click.echo(f"  {'figure':<8} {'status':<7} {'cases':>5} {'cases [s]':>10} {'NH [s]':>9} "
               f"{'meso [s]':>9} {'make [s]':>9}")
    for name, e in results.items():
        t = e["timing"]
        click.echo(f"  {name:<8} {e['status']:<7} {e['cases']:>5} {t['seconds']:>10.1f} "
                   f"{t['nh_seconds']:>9.1f} {t['meso_seconds']:>9.1f} "
                   f"{t.get('make_seconds', 0.0):>9.1f}")


@main.command("reproduce")
@click.argument("figures", nargs=-1, required=True,
                type=click.Choice([*_figure_names(), "all"], case_sensitive=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=Path("reproduce"), show_default=True,
              help="output directory: <figure>.png/.pdf/.nc, checks.json and the sweep/ cases")
@click.option("--quick", is_flag=True, help="coarse settings (minutes, not the paper's accuracy)")
@click.option("--workers", type=click.IntRange(min=1), default=2, show_default=True,
              help="local worker processes (1: in this process)")
@click.option("--scheduler", type=str, default=None,
              help="Dask scheduler address tcp://host:port instead of local workers (OUT must be "
              "shared with the workers)")
@click.option("--resume", is_flag=True, help="keep the finished cases in OUT/sweep, run the rest")
def reproduce_cmd(figures: tuple[str, ...], out_dir: Path, quick: bool, workers: int,
                  scheduler: str | None, resume: bool) -> None:
    """Compute and draw the paper's figures (FIGURES: fig1 fig4 ... or all), one sweep for all.

    Writes OUT/<figure>.png, .pdf and .nc (the figure's data) and OUT/checks.json (the checks
    against claims.md and the time per figure and model), then prints them. A failed case does
    not stop the others: the figures it belongs to are reported and the exit status is 3.
    The progress bar over the cases is drawn on stderr.
    """
    from softwet.reproduce.runner import FIGURE_NAMES, ReproduceError, reproduce

    names = [n.lower() for n in figures]
    chosen = list(FIGURE_NAMES) if "all" in names else list(dict.fromkeys(names))
    failed: ReproduceError | None = None
    with user_errors():
        try:
            results = reproduce(chosen, out_dir, quick=quick, workers=workers, scheduler=scheduler,
                                resume=resume, progress=True)
        except ReproduceError as err:
            failed, results = err, err.results
    print_reproduce_summary(results)
    click.echo(f"wrote {out_dir / 'checks.json'}", err=True)
    if failed is not None:
        raise FigureFailed(str(failed))

if __name__ == "__main__":
    main()
