"""Parameters with a single home: each dataclass field carries its help, range and type.

A parameter dataclass declares its fields with :func:`param`; :func:`check` validates an
instance against those specs (type, finiteness, range, choices) and raises a ParameterError that
names the parameter and its allowed range. The command line (softwet.cli.options) and the TOML
configuration (softwet.io.config) read the same specs, so a parameter's name, help, default and
range are written once, here in its dataclass.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
from numbers import Integral, Real
from typing import Any

from softwet.errors import ParameterError


@dataclass(frozen=True)
class Spec:
    """What a parameter may be: type, range and the help shown by ``--help``."""

    help: str
    kind: type = float          # float, int, bool, str or list (of floats)
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False       # lo excluded
    hi_open: bool = False       # hi excluded
    optional: bool = False      # None is allowed (the library then chooses)
    choices: tuple[str, ...] | None = None
    why: str = ""               # appended to the error message
    cli: bool = True            # offered as a command-line option
    negative: str | None = None  # name of the off switch of a bool option (default no-NAME)
    finite: bool = True         # inf is not allowed (NaN never is)

    def allowed(self, name: str = "x") -> str:
        """The allowed values in words, e.g. '0 < theta_Y0 < 180' or 'an integer >= 1'."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind is bool:
            return "true or false"
        if self.kind is str:
            return "a string"
        if self.kind is list:
            return "a list of finite numbers"
        noun = "an integer" if self.kind is int else "a finite number" if self.finite else "a number"
        name = name.rsplit(".", 1)[-1]
        lo = "" if self.lo is None else f"{self.lo:g} {'<' if self.lo_open else '<='} "
        hi = "" if self.hi is None else f" {'<' if self.hi_open else '<='} {self.hi:g}"
        if self.lo is not None and self.hi is not None:
            return f"{noun} {lo}{name}{hi}"
        if self.lo is not None:
            return f"{noun} {'>' if self.lo_open else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"{noun} {'<' if self.hi_open else '<='} {self.hi:g}"
        return noun

    def validate(self, name: str, value: Any) -> Any:
        """``value`` if it is allowed (ints widened to float for float parameters), else raise."""
        if value is None:
            if self.optional:
                return None
            raise ParameterError(name, value, self.allowed(name), self.why)
        bad = ParameterError(name, value, self.allowed(name), self.why)
        if self.kind is bool:
            if not isinstance(value, bool):
                raise bad
            return value
        if self.kind is str:
            if not isinstance(value, str) or (self.choices is not None and value not in self.choices):
                raise bad
            return value
        if self.kind is list:
            if not isinstance(value, list | tuple) or not all(
                    isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)
                    for v in value):
                raise bad
            return [float(v) for v in value]
        if isinstance(value, bool) or not isinstance(value, Real):
            raise bad
        if self.kind is int:
            if not isinstance(value, Integral):
                raise bad
            value = int(value)
        else:
            value = float(value)
            if math.isnan(value) or (self.finite and math.isinf(value)):
                raise bad
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            raise bad
        if self.hi is not None and (value > self.hi or (self.hi_open and value == self.hi)):
            raise bad
        return value


def param(default: Any, help: str, **spec: Any) -> Any:
    """A dataclass field with its Spec (see the module docstring)."""
    if default is None:
        spec.setdefault("optional", True)
    if "kind" not in spec and default is not None and not isinstance(default, float):
        spec["kind"] = type(default)
    return field(default=default, metadata={"spec": Spec(help, **spec)})


def specs(cls: Any) -> dict[str, Spec]:
    """The specs of a parameter dataclass (class or instance), in field order."""
    return {f.name: f.metadata["spec"] for f in fields(cls) if "spec" in f.metadata}


def check(obj: Any, prefix: str = "") -> None:
    """Validate every spec'd field of a frozen dataclass instance (ints become floats in place).

    ``prefix`` (e.g. 'mesh.') is put before the field names in the errors.
    """
    for name, spec in specs(obj).items():
        value = spec.validate(prefix + name, getattr(obj, name))
        if value is not getattr(obj, name):
            object.__setattr__(obj, name, value)


def defaults(cls: Any) -> dict[str, Any]:
    """{field: default} of a dataclass class."""
    out = {}
    for f in fields(cls):
        if f.default is not MISSING:
            out[f.name] = f.default
        elif f.default_factory is not MISSING:
            out[f.name] = f.default_factory()
    return out


def as_dict(obj: Any) -> dict[str, Any]:
    """The spec'd fields of an instance as a flat dict (nested dataclasses are not expanded)."""
    if not is_dataclass(obj):
        raise TypeError(f"{obj!r} is not a dataclass instance")
    return {name: getattr(obj, name) for name in specs(obj)}
