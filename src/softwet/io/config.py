"""TOML configuration files: defaults for the command-line options.

Keys are option names with ``-`` or ``_`` (``theta-y0`` = ``theta_y0`` = ``theta_Y0``). Tables
group them (each command says which: ``[surface]``, ``[mesh]``, ``[solver]``, ...; a table's
keys may carry their prefix or not: ``[mesh] dx-cl`` = ``mesh-dx-cl``); everything may also be
top-level::

    ell-ec = 0.3
    [surface]
    theta-y0 = 21.06
    lam-inf = 1.2
    [mesh]
    dx-cl = 0.25

The values are checked by the command's options like command-line values (softwet.cli.options).
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Iterable, Mapping
from typing import Any

from softwet.errors import ParameterError

#: {table: (prefix of its option names, its option names)}
Tables = Mapping[str, tuple[str, tuple[str, ...]]]


def _key(key: str) -> str:
    return key.strip().lower().replace("-", "_")


def flatten(raw: dict[str, Any], allowed: Iterable[str], tables: Tables) -> dict[str, Any]:
    """A parsed TOML document as {option name: value}; unknown keys raise ParameterError."""
    allowed = tuple(allowed)
    out: dict[str, Any] = {}

    def put(name: str, value: Any, where: str, ok: tuple[str, ...]) -> None:
        if name not in ok:
            raise ParameterError(f"config key {where!r}", value,
                                 "one of " + ", ".join(sorted(ok)) if ok else "no keys here")
        if name in out:
            raise ParameterError(f"config key {where!r}", value, "each option set only once")
        out[name] = value

    for key, value in raw.items():
        k = _key(key)
        if isinstance(value, dict):
            if k not in tables:
                raise ParameterError(f"config table [{key}]", value,
                                     "tables " + ", ".join(f"[{t}]" for t in tables))
            prefix, names = tables[k]
            ok = tuple(n for n in names if n in allowed)
            for sub, v in value.items():
                s = _key(sub)
                put(s if s.startswith(prefix) else prefix + s, v, f"{key}.{sub}", ok)
        else:
            put(k, value, key, allowed)
    return out


def load_config(path: str | os.PathLike[str], allowed: Iterable[str],
                tables: Tables | None = None) -> dict[str, Any]:
    """Read a TOML file into {option name: value} (see the module docstring)."""
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError("config", os.fspath(path), "a valid TOML file", str(err)) from err
    except UnicodeDecodeError as err:
        raise ParameterError("config", os.fspath(path), "a TOML (UTF-8 text) file",
                             str(err)) from err
    return flatten(raw, allowed, tables or {})
