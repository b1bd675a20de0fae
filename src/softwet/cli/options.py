"""Command-line options generated from the parameter dataclasses (softwet.parameters).

An ``OptionGroup`` turns the spec'd fields of one dataclass into click options (name, help,
default, type and range come from the field's Spec) and builds the dataclass back from the
parsed values, so an option is never listed by hand. Values are converted by ``SpecType``, which
accepts strings from the command line and values of the right type from a TOML file (a bool
where a number is expected, or 3.7 where an integer is, is refused by name, as on the command
line). Each group names its TOML table (``[surface]``, ``[mesh]``, ``[solver]``, ...).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields, replace
from typing import Any

import click

from softwet.errors import ParameterError
from softwet.parameters import Spec, specs
from softwet.units import DIMENSIONS, looks_physical, parse


class SpecType(click.ParamType):
    """Converts an option's value and checks it against its Spec."""

    def __init__(self, spec: Spec, field: str, units: bool = False) -> None:
        self.spec, self.field = spec, field
        self.units = units  # a quantity with units is accepted (softwet.units, checked later)
        self.name = spec.kind.__name__ if spec.choices is None else "|".join(spec.choices)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        spec = self.spec
        if self.units and looks_physical(value):  # '3 kPa': converted by cli.units
            try:
                return parse(self.field, value)
            except ParameterError as err:
                self.fail(str(err), param, ctx)
        if isinstance(value, str):
            try:
                if spec.kind is list:
                    value = [float(v) for v in value.replace(" ", "").split(",") if v]
                elif spec.kind is int:
                    value = int(value)
                elif spec.kind is float:
                    value = float(value)
            except ValueError:
                self.fail(f"{value!r} is not {spec.allowed(self.field)}", param, ctx)
        try:
            return spec.validate(self.field, value)
        except ParameterError as err:
            self.fail(str(err), param, ctx)


def _show(value: Any) -> str:
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:g}"
    return str(value)


@dataclass(frozen=True)
class OptionGroup:
    """The options of one parameter dataclass.

    ``prefix`` goes before the option names (``mesh`` -> ``--mesh-dx-cl``); ``table`` is the
    TOML table that may hold them; ``defaults`` an instance whose values are the defaults (the
    class's own defaults if None); ``only`` / ``exclude`` select fields; ``units``: the fields
    with a physical dimension (softwet.units.DIMENSIONS) also take a quantity with units (a
    command that converts them with softwet.cli.units).
    """

    cls: type
    prefix: str = ""
    table: str | None = None
    defaults: Any = None
    only: tuple[str, ...] | None = None
    exclude: tuple[str, ...] = ()
    units: bool = True

    def fields(self) -> dict[str, Spec]:
        """{field: spec} of the offered fields."""
        return {k: s for k, s in specs(self.cls).items()
                if s.cli and k not in self.exclude and (self.only is None or k in self.only)}

    def dest(self, name: str) -> str:
        """The click parameter name of a field (lower case, with the prefix)."""
        return (f"{self.prefix}_" if self.prefix else "") + name.lower()

    def default(self, name: str) -> Any:
        if self.defaults is not None:
            return getattr(self.defaults, name)
        return next(f.default for f in fields(self.cls) if f.name == name)

    def options(self) -> list[Callable]:
        out = []
        for name, spec in self.fields().items():
            dest = self.dest(name)
            flag = "--" + dest.replace("_", "-")
            default = self.default(name)
            shown = f"  [default: {_show(default)}]" if default is not None else ""
            if spec.kind is bool:
                neg = "--" + (spec.negative or f"no-{flag[2:]}")
                pair = bool(spec.negative) or default is not False
                decls = [f"{flag}/{neg}"] if pair else [flag]
                out.append(click.option(*decls, dest, default=default, is_flag=True,
                                        help=spec.help + (shown if pair else "")))
            elif spec.choices is not None:
                out.append(click.option(flag, dest, type=click.Choice(spec.choices),
                                        default=default, help=spec.help + shown))
            else:
                units = self.units and name in DIMENSIONS and spec.kind is float
                out.append(click.option(flag, dest, type=SpecType(spec, name, units),
                                        default=default, help=spec.help + shown
                                        + (" (or with units)" if units else "")))
        return out

    def collect(self, kw: dict[str, Any], base: Any = None, **extra: Any) -> Any:
        """Pop this group's values from the parsed ``kw`` and build the dataclass (from
        ``base`` or the defaults, with ``extra`` fields)."""
        values = {name: kw.pop(self.dest(name)) for name in self.fields()}
        start = base if base is not None else (self.defaults if self.defaults is not None
                                               else None)
        if start is not None:
            return replace(start, **values, **extra)
        return self.cls(**values, **extra)

    def table_names(self) -> tuple[str, tuple[str, ...]]:
        """(prefix of the parameter names, parameter names) for the TOML table."""
        return (f"{self.prefix}_" if self.prefix else ""), tuple(self.dest(n) for n in self.fields())


def apply(f: Callable, options: Iterable[Callable]) -> Callable:
    """Decorate ``f`` with ``options`` (first listed first in --help)."""
    for o in reversed(list(options)):
        f = o(f)
    return f


def tables(groups: Iterable[OptionGroup]) -> dict[str, tuple[str, tuple[str, ...]]]:
    """The TOML tables of ``groups``: {table: (prefix, parameter names)}."""
    out: dict[str, tuple[str, tuple[str, ...]]] = {}
    for g in groups:
        if g.table is not None:
            prefix, names = g.table_names()
            old = out.get(g.table, (prefix, ()))
            out[g.table] = (prefix, old[1] + names)
    return out
