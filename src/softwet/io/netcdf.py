"""NetCDF output of mesoscopic results (xarray, engine netcdf4)."""

from __future__ import annotations

import os
import uuid
from dataclasses import asdict
from numbers import Number
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

import softwet

if TYPE_CHECKING:
    from softwet.meso.equilibrium import MesoEquilibrium

_NODE = {"h": "film height", "xi": "vertical substrate displacement",
         "u": "horizontal substrate displacement"}
_ELEMENT = {"lam": "surface stretch", "mu": "surface-chemical potential",
            "Upsilon": "mesoscopic surface tension"}


def netcdf_attrs(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Attributes netCDF can store: bools as int, None dropped, numpy scalars as Python."""
    out: dict[str, Any] = {}
    for k, v in values.items():
        if v is None:
            continue
        if isinstance(v, bool | np.bool_):
            v = int(v)
        elif isinstance(v, np.generic):
            v = v.item()
        out[prefix + k] = v
    return out


def equilibrium_dataset(res: MesoEquilibrium) -> xr.Dataset:
    """An equilibrium as a Dataset: node fields on ``x``, element fields on ``x_mid``, scalars."""
    data: dict[str, Any] = {k: ("x", getattr(res, k), {"long_name": v}) for k, v in _NODE.items()}
    data |= {k: ("x_mid", getattr(res, k), {"long_name": v}) for k, v in _ELEMENT.items()}
    summary = res.summary()
    data |= {k: ((), v) for k, v in summary.items()
             if isinstance(v, Number | np.bool_)}
    attrs = netcdf_attrs(res.params.flat())
    attrs |= netcdf_attrs(summary["stats"], "stats_")
    attrs |= netcdf_attrs(asdict(res.mesh), "mesh_")
    attrs |= {"symmetric": int(res.symmetric), "softwet_version": softwet.__version__,
              "kind": "meso_equilibrium"}
    if res.warnings:
        attrs["warnings"] = "; ".join(res.warnings)
    coords = {"x": ("x", res.x, {"long_name": "position (nodes)"}),
              "x_mid": ("x_mid", res.x_mid, {"long_name": "position (element midpoints)"})}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` atomically: to a temporary file in the same directory, then os.replace."""
    path = Path(path)
    # a fresh name (not mkstemp) so that the file gets the usual umask permissions
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_netcdf(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a whole file into memory and close it."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()
