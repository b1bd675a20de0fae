"""TOML configuration files: defaults for the command-line options.

Keys are option names with ``-`` or ``_`` (``theta-y0`` = ``theta_y0`` = ``theta_Y0``). Tables
group them: ``[surface]`` (gamma_lv, ..., lam_inf), ``[mesh]`` (dx_cl, growth, window, l_ell,
stored as mesh_dx_cl, ...) and ``[solver]`` (tol, max_iter); everything may also be top-level::

    ell-ec = 0.3
    [surface]
    theta-y0 = 21.06
    lam-inf = 1.2
    [mesh]
    dx-cl = 0.25
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Iterable
from typing import Any

from softwet.errors import ParameterError

SURFACE = ("gamma_lv", "gamma_sl0", "gamma_sl1", "gamma_sv1", "theta_y0", "lam_inf")
MODEL = ("ell_ec", "h_a", "volume", "long_wave", "full_domain")
MESH = ("mesh_dx_cl", "mesh_growth", "mesh_window", "mesh_l_ell")
SOLVER = ("tol", "max_iter")
OUTPUT = ("out", "plot", "json")
BRANCH = ("param", "start", "stop", "points", "max_step")
#: every option name a config file may set (a command may allow fewer)
OPTIONS = SURFACE + MODEL + MESH + SOLVER + OUTPUT + BRANCH

_TABLES = {"surface": ("", SURFACE), "mesh": ("mesh_", MESH), "solver": ("", SOLVER)}


def _key(key: str) -> str:
    return key.strip().lower().replace("-", "_")


def flatten(raw: dict[str, Any], allowed: Iterable[str] = OPTIONS) -> dict[str, Any]:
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
            if k not in _TABLES:
                raise ParameterError(f"config table [{key}]", value,
                                     "tables " + ", ".join(f"[{t}]" for t in _TABLES))
            prefix, names = _TABLES[k]
            ok = tuple(n for n in names if n in allowed)
            for sub, v in value.items():
                s = _key(sub)
                put(s if s.startswith(prefix) else prefix + s, v, f"{key}.{sub}", ok)
        else:
            put(k, value, key, allowed)
    return out


def load_config(path: str | os.PathLike[str], allowed: Iterable[str] = OPTIONS) -> dict[str, Any]:
    """Read a TOML file into {option name: value} (see the module docstring)."""
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError("config", os.fspath(path), "a valid TOML file", str(err)) from err
    return flatten(raw, allowed)
