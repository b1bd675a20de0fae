"""Physical units on the command line (softwet.units): the options of ``softwet meso ...`` and
``softwet macro ...`` that exist only with units (--radius, --shear-modulus,
--winkler-stiffness, --density, --gravity; TOML table [units]), ``--explain-units``, and the
conversion of every given option with units to the model's dimensionless groups, done once,
before the parameter dataclasses are built (``convert_options``).

The conversion is kept in the click context (``conversion()``), so that the outputs get their SI
variables (``common.write_outputs``), the JSON its ``si`` object and the summary its SI column.
"""

from __future__ import annotations

from typing import Any

import click
from click.core import ParameterSource

from softwet.cli.options import OptionGroup
from softwet.errors import ParameterError
from softwet.units import DIMENSIONS, Conversion, PhysicalInputs

UNITS = {"meso": OptionGroup(PhysicalInputs, table="units"),
         "macro": OptionGroup(PhysicalInputs, table="units", exclude=("winkler_stiffness",))}
EXPLAIN = click.option("--explain-units", "explain_units", is_flag=True,
                       help="print how the inputs with units become the dimensionless groups "
                       "(and the SI scales of the results), then stop")
_KEY = "softwet_units"
#: options that are not unit-capable but that a physical input may contradict
_CONFLICTS = ("bond",)


def explain_option(f: Any) -> Any:
    return EXPLAIN(f)


def _given(ctx: click.Context, dest: str) -> bool:
    """Whether the user set an option (command line, TOML file or environment)."""
    source = ctx.get_parameter_source(dest)
    return source is not None and source is not ParameterSource.DEFAULT


def convert_options(kw: dict[str, Any], model: str, *groups: OptionGroup,
                    varied: str | None = None, ranges: dict[str, Any] | None = None
                    ) -> Conversion | None:
    """Pop the physical-only options and --explain-units from ``kw`` and replace every given
    option of ``groups`` that has units by its dimensionless value (softwet.units.convert);
    print the mapping and stop with --explain-units. ``varied``: a parameter the command sets
    itself (a branch's), which no input may fix; ``ranges``: its start and stop values by option
    name ({"--start": "1 kPa", ...}), replaced in place by their dimensionless values
    (softwet.units.convert_value, with the other inputs' scales). Returns the conversion (None
    when no input has units; ``kw`` is then unchanged)."""
    from softwet.units import convert, convert_value

    ctx = click.get_current_context()
    explain = kw.pop("explain_units", False)
    physical = {k: v for k, v in vars(UNITS[model].collect(kw)).items() if v is not None}
    dests = {name: (g, g.dest(name)) for g in groups for name in g.fields()}
    given = {name: kw[dest] for name, (g, dest) in dests.items()
             if (name in DIMENSIONS or name in _CONFLICTS) and _given(ctx, dest)}
    geometry = kw.get("geometry", "plane")
    for opt, raw in (ranges or {}).items():
        try:
            ranges[opt] = convert_value(model, geometry, varied, raw, **given, **physical)
        except ParameterError as err:  # named by the option, with the reason
            raise ParameterError(opt, raw, err.allowed, err.why) from None
    conv = convert(model, geometry, **given, **physical)
    if not conv.physical:
        if explain:
            click.echo(conv.explain())
            ctx.exit(0)
        return None
    def _raw(name: str) -> Any:
        value = given.get(name, physical.get(name))
        return str(value) if value is not None and not isinstance(value, str | float) else value

    for name, value in conv.params.items():
        if name not in dests or name == varied:
            if name in given:
                continue
            row = next(r for r in conv.rows if r.name == name)
            raise ParameterError(row.source, _raw(row.source), f"no input that fixes {name} "
                                 "in this command", f"{row.inputs} gives {name} = {value:.6g}, "
                                 "which the command sets itself (its start and stop values)")
        g, dest = dests[name]
        spec = g.fields()[name]
        try:
            kw[dest] = spec.validate(name, value)
        except ParameterError as err:  # named by the input that gave the value
            row = next(r for r in conv.rows if r.name == name)
            raise ParameterError(row.source, _raw(row.source), f"an input that gives "
                                 f"{err.allowed}",
                                 f"{row.inputs} gives {name} = {value:.6g}") from None
    if explain:
        click.echo(conv.explain())
        ctx.exit(0)
    ctx.meta[_KEY] = conv
    return conv


class NumberOrQuantity(click.ParamType):
    """A plain number or a quantity with units ('3 kPa'), checked by softwet.units later (when
    the scales it needs are known)."""

    name = "NUMBER|QUANTITY"

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        from softwet.units import looks_physical

        if isinstance(value, int | float) or looks_physical(value):
            return value
        return float(value)


def conversion() -> Conversion | None:
    """The conversion of the running command's inputs (None without units)."""
    ctx = click.get_current_context(silent=True)
    return None if ctx is None else ctx.meta.get(_KEY)


def si_values(summary: dict[str, Any]) -> dict[str, list[Any]]:
    """{name: [SI value, units]} of the summary's scalars of a physical dimension."""
    from softwet.vocabulary import QUANTITIES

    conv = conversion()
    if conv is None:
        return {}
    scales = conv.scales()
    out = {}
    for k, v in summary.items():
        q = QUANTITIES.get(k)
        if q is not None and q.dimension in scales and isinstance(v, int | float) \
                and not isinstance(v, bool):
            factor, units = scales[q.dimension]
            out[k] = [v * factor, units]
    return out
