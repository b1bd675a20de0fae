"""What every command shares: errors, the CONFIG argument, the parameter option groups, outputs.

User errors print ``Error: ...`` and exit with 2 (bad parameter or configuration) or 3 (no
convergence); library warnings print ``Warning: ...``. Only light modules are imported here, so
``softwet --help`` does not wait for the solvers.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from softwet.cli.options import OptionGroup, apply, tables
from softwet.errors import ConvergenceError, ParameterError
from softwet.io.files import dumps
from softwet.units import looks_physical


class UserError(click.ClickException):
    """A bad parameter, option or configuration file."""

    exit_code = 2


class NoConvergence(click.ClickException):
    exit_code = 3


class Interrupted(click.ClickException):
    """Ctrl-C or SIGTERM: what was computed so far is kept (checkpoints, sweep results)."""

    exit_code = 130


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn library errors into click errors (no traceback) and warnings into ``Warning:``."""
    caught: list[warnings.WarningMessage] = []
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
    except KeyboardInterrupt as err:
        why = str(err) or "interrupt"
        raise Interrupted(f"interrupted ({why}); what was finished is kept: run the same "
                          "command with --resume to go on") from None
    finally:
        for msg in dict.fromkeys(str(w.message) for w in caught):
            click.echo(f"Warning: {msg}", err=True)


def _option_hint(name: str) -> str:
    """' [option --name]' if the parameter named by a ParameterError is an option here."""
    ctx = click.get_current_context(silent=True)
    options = {p.name: p for p in ctx.command.params if isinstance(p, click.Option)} if ctx else {}
    key = name.lower().replace("solver.", "").replace(".", "_")
    if key not in options:
        return ""
    return f" [option {options[key].opts[0]}]"


def _load_config(ctx: click.Context, param: click.Parameter, value: Path | None) -> Path | None:
    """Eager callback: the TOML file's keys become defaults of the command's options."""
    if value is not None:
        from softwet.io.config import load_config

        ctx.meta["softwet_config"] = value
        params = {p.name: p for p in ctx.command.params if p.name and p is not param}
        with user_errors():
            config = load_config(value, list(params), getattr(ctx.command, "tables", {}))
        for name, v in config.items():  # TOML has numbers and booleans: a string is not one
            kind = getattr(params[name].type, "spec", None)
            # a quantity with units ('3 kPa', softwet.units) is a string; '0.3' is not one
            units = getattr(params[name].type, "units", False) and looks_physical(v)
            if kind is not None and isinstance(v, str) and kind.kind is not str and not units:
                raise UserError(f"{value}: {name} = {v!r} is a string; expected "
                                f"{kind.allowed(name)}")
        ctx.default_map = {**(ctx.default_map or {}), **config}
    return value


CONFIG = click.argument("config", required=False, is_eager=True, callback=_load_config,
                        expose_value=False,
                        type=click.Path(exists=True, dir_okay=False, path_type=Path))


def parameter_options(*groups: OptionGroup) -> Callable[[Callable], Callable]:
    """The CONFIG argument and the options of ``groups``; the command learns their tables."""
    def decorate(f: Callable) -> Callable:
        f = apply(f, [CONFIG] + [o for g in groups for o in g.options()])
        f.__softwet_tables__ = tables(groups)  # read by ``command`` below
        return f
    return decorate


class Command(click.Command):
    """A click command that knows the TOML tables of its parameter groups."""

    def __init__(self, *args: Any, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self.tables = getattr(self.callback, "__softwet_tables__", {})


#: the file kinds an output option may write, by option
SUFFIXES = {"out": (".nc", ".nc4", ".cdf"), "checkpoint": (".npz",), "vtk": (".vtu",),
            "plot": (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff",
                     ".webp")}


def check_outputs(**paths: Path | None) -> None:
    """Refuse, before anything is computed, output paths that cannot be written: a suffix of
    another kind, a directory that cannot be made or written, a directory in the file's place,
    two outputs on one file, or an output on the configuration file just read."""
    ctx = click.get_current_context(silent=True)
    config = ctx.meta.get("softwet_config") if ctx is not None else None
    seen: dict[Path, str] = {}
    for name, path in paths.items():
        if path is None:
            continue
        opt = "--" + name.replace("_", "-")
        allowed = SUFFIXES.get(name)
        if allowed and path.suffix.lower() not in allowed:
            raise UserError(f"{opt} {path}: expected a file ending in {', '.join(allowed)}")
        where = path.resolve()
        if config is not None and where == Path(config).resolve():
            raise UserError(f"{opt} {path} is the configuration file read by this command")
        if where in seen:
            raise UserError(f"{opt} and {seen[where]} name the same file {path}")
        seen[where] = opt
        if path.is_dir():
            raise UserError(f"{opt} {path} is a directory, not a file")
        _check_writable(path.parent, opt)


def _check_writable(folder: Path, opt: str) -> None:
    import tempfile

    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".softwet-probe-"):
            pass
    except OSError as err:
        raise UserError(f"{opt}: cannot write in {folder}: {err.strerror or err}") from None


def engine_options(workers: int | None) -> list[Callable]:
    """The sweep engine's options (softwet.sweep.run_sweep): local ``--workers`` (default
    ``workers``; None: the command's own default) or a Dask ``--scheduler`` with its TLS."""
    shown = "" if workers is None else f" [default: {workers}]"
    return [
        click.option("--workers", type=click.IntRange(min=1), default=workers,
                     help=f"local worker processes (1: in this process){shown}"),
        click.option("--scheduler-security", type=click.Path(exists=True, dir_okay=False),
                     default=None, help="Dask configuration file (YAML) with the TLS settings of "
                     "the scheduler (distributed.comm.tls.ca-file, client.cert, client.key, ...)"),
        click.option("--scheduler", type=str, default=None,
                     help="address tcp://host:port of a trusted Dask scheduler (it exchanges "
                     "pickles) instead of local workers (the output must be shared with the "
                     "workers)"),
    ]


def output_options(f: Callable) -> Callable:
    path = click.Path(dir_okay=False, path_type=Path)
    f = click.option("--plot", type=path, help="write a figure (PNG; a .pdf also gets a PNG)")(f)
    return click.option("--out", type=path, help="write the result as NetCDF")(f)


def write_outputs(ds: Any, out: Path | None, plot: Path | None, plotter: Callable) -> None:
    """Write the result and its figure; each file is checked to be there afterwards."""
    from softwet.cli.units import conversion

    conv = conversion()
    if conv is not None:  # inputs with units: NAME_si beside the dimensionless variables
        from softwet.io.netcdf import with_si

        ds = with_si(ds, conv.scales(), conv.attrs())
    if out is not None:
        from softwet.io.netcdf import write_netcdf

        out.parent.mkdir(parents=True, exist_ok=True)
        write_netcdf(ds, out)
        wrote(out)
    if plot is not None:
        plotter(ds, plot)
        wrote(plot)


def wrote(path: Path | str) -> None:
    """Report a written file, after checking that it is there (a write that silently did not
    happen is an error)."""
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        raise UserError(f"{path} was not written")
    click.echo(f"wrote {path}", err=True)


def echo_json(obj: Any) -> None:
    """Strict JSON on stdout (numpy numbers as numbers, NaN as null); a summary of inputs
    with units gets ``si``: {name: [SI value, units]}."""
    from softwet.cli.units import si_values

    si = si_values(obj) if isinstance(obj, dict) else {}
    click.echo(dumps({**obj, "si": si} if si else obj))


def fmt(v: Any) -> str:
    return str(v) if isinstance(v, bool | int | str) else format(v, ".6g")


def print_table(summary: dict[str, Any], rows: tuple[tuple[str, str], ...], width: int = 32) -> None:
    """``label value`` lines of the keys in ``rows`` that the summary has."""
    from softwet.cli.units import si_values

    si = si_values(summary)  # inputs with units: the SI value beside the dimensionless one
    for key, label in rows:
        if key in summary:
            extra = f"   ({si[key][0]:.6g} {si[key][1]})" if key in si else ""
            click.echo(f"  {label:<{width}} {fmt(summary[key])}{extra}")


#: printed by the human-readable summaries of both models (softwet.vocabulary names)
SUMMARY = (("theta_L_deg", "liquid angle theta_L [deg]"),
           ("theta_Y_inf_deg", "Young's angle at lam_inf [deg]"), ("r", "half-width r"),
           ("ell_ec_over_r", "softness ell_ec / r"), ("ridge_height", "ridge height"),
           ("lam_SL", "stretch lam_SL (wet side)"), ("lam_SV", "stretch lam_SV (dry side)"),
           ("mu_SL", "mu_SL"), ("mu_SV", "mu_SV"),
           ("neumann_residual", "Neumann residual / gamma_LV"), ("volume", "liquid volume"),
           ("energy", "energy"), ("pressure", "Laplace pressure"),
           ("converged", "converged"), ("admissible", "admissible"))
