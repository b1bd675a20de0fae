"""The TOML configuration of ``softwet fit CONFIG.toml`` (docs/fitting.md, "Configuration").

Top-level keys ``model`` ("meso" or "macro"), ``out`` (JSON result), ``plot`` (figure),
``profile_ci`` (bool), ``levels`` (neo-Hookean refinement levels), ``max_nfev``; tables
``[known]`` (parameters of the model, as the keywords of softwet.meso.equilibrium or
softwet.macro.equilibrium, in drop units), ``[unknowns]`` (``name = {lo, hi, start}``) and
``[[data]]`` (``kind``, ``file``, optional ``lam_inf``, ``sigma``, ``radius``); where the
neo-Hookean equilibria run: ``workers``, ``scheduler`` (a Dask address), ``scheduler_security``
(its Dask TLS configuration file) and ``sweep_dir`` (where they are kept, so that the fit
resumes). File names are relative to the configuration file.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from softwet.errors import ParameterError

#: the top-level keys and their types
KEYS = {"model": str, "out": str, "plot": str, "profile_ci": bool, "levels": int,
        "max_nfev": int, "known": dict, "unknowns": dict, "data": list, "workers": int,
        "scheduler": str, "scheduler_security": str, "sweep_dir": str}
#: the keys that name files, relative to the configuration file, and their keyword of fit
PATHS = {"out": "out", "plot": "plot", "sweep_dir": "sweep_dir",
         "scheduler_security": "security"}


def fit_config(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The keyword arguments of softwet.fit.fit from a TOML file (module docstring)."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError("config", os.fspath(path), "a readable TOML file", str(err)) from None
    except tomllib.TOMLDecodeError as err:
        raise ParameterError("config", os.fspath(path), "a valid TOML file", str(err)) from None
    for k, v in raw.items():
        if k not in KEYS:
            raise ParameterError(f"config key {k!r}", v, "one of " + ", ".join(KEYS))
        if not isinstance(v, KEYS[k]) or (KEYS[k] is int and isinstance(v, bool)):
            raise ParameterError(f"config key {k!r}", v, f"a {KEYS[k].__name__}")
    for k in ("unknowns", "data"):
        if not raw.get(k):
            raise ParameterError(f"config [{k}]", None, "at least one entry")
    data = []
    for i, d in enumerate(raw["data"]):
        if not isinstance(d, dict) or "file" not in d:
            raise ParameterError(f"config [[data]] {i + 1}", d, "a table with a 'file'")
        data.append({**d, "file": path.parent / d["file"]})
    out = {k: v for k, v in raw.items() if k not in ("data", *PATHS)}
    for k, kw in PATHS.items():
        if k in raw:
            out[kw] = path.parent / raw[k]
    out["data"] = data
    return out
