"""Every result as an xarray Dataset by one rule, and the one NetCDF writer and reader.

The rule (CF conventions):

* scalar results are variables, 0-d for one state (``result_dataset``) or on the dimension
  ``point`` for a sequence of states (``sequence_dataset``: branches and chains), with the
  ``long_name``, ``units`` and ``dimension`` of softwet.vocabulary;
* parameters are attributes, bools as 0/1, None left out; solver statistics are attributes
  prefixed ``stats_``; ``kind`` says what the file holds (meso_equilibrium, macro_equilibrium,
  meso_branch, macro_chain, meso_evolve) and ``model`` which model made it;
* profiles are variables on named coordinates (``x``, ``x_mid``, ``X``, ``time``, ...);
* where the inputs had units (softwet.units), ``with_si`` adds ``NAME_si`` in SI units beside
  every variable of a physical dimension (length, tension, pressure, energy, volume).

``write_netcdf`` writes atomically (softwet.io.files); ``read_netcdf`` reads a whole file into
memory, closes it and translates the names of files written before softwet.vocabulary.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from numbers import Number
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from softwet import vocabulary
from softwet.io.files import atomic_write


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


def _is_scalar(v: Any) -> bool:
    return isinstance(v, Number | np.bool_ | np.number) and not isinstance(v, complex)


def scalar_variables(scalars: dict[str, Any], dims: tuple[str, ...] = ()) -> dict[str, Any]:
    """Variables of the scalar results (numbers only) with their vocabulary attributes."""
    out = {}
    for k, v in scalars.items():
        arr = np.asarray(v)
        if dims or _is_scalar(v):
            out[k] = xr.Variable(dims, arr, vocabulary.attrs(k))
    return out


def result_dataset(kind: str, model: str, scalars: dict[str, Any], params: dict[str, Any], *,
                   data: dict[str, Any] | None = None, coords: dict[str, Any] | None = None,
                   stats: dict[str, Any] | None = None,
                   attrs: dict[str, Any] | None = None) -> xr.Dataset:
    """One state: scalars as 0-d variables, parameters as attributes, ``data`` on ``coords``."""
    import softwet

    variables = {**(data or {}), **scalar_variables(scalars)}
    a = netcdf_attrs(params)
    a |= netcdf_attrs(stats or {}, "stats_")
    a |= netcdf_attrs(attrs or {})
    a |= {"kind": kind, "model": model, "softwet_version": softwet.__version__}
    return xr.Dataset(variables, coords=coords or {}, attrs=a)


def sequence_dataset(kind: str, model: str, rows: list[dict[str, Any]], params: dict[str, Any],
                     *, param: str, data: dict[str, Any] | None = None,
                     coords: dict[str, Any] | None = None,
                     attrs: dict[str, Any] | None = None) -> xr.Dataset:
    """Many states along ``param``: each scalar on dimension ``point`` (the rows' keys)."""
    import softwet

    keys = [k for k in rows[0] if _is_scalar(rows[0][k])] if rows else []
    scal = {k: np.array([row[k] for row in rows]) for k in keys}
    variables = {**(data or {}), **scalar_variables(scal, ("point",))}
    a = netcdf_attrs(params)
    a |= netcdf_attrs(attrs or {})
    a |= {"kind": kind, "model": model, "param": param, "softwet_version": softwet.__version__}
    return xr.Dataset(variables, coords={"point": np.arange(len(rows)), **(coords or {})}, attrs=a)


def with_si(ds: xr.Dataset, scales: Mapping[str, tuple[float, str]],
            attrs: Mapping[str, Any] | None = None) -> xr.Dataset:
    """``ds`` with a variable ``NAME_si`` beside every variable or coordinate whose
    ``dimension`` (softwet.vocabulary) has a scale: its value times the scale, with the scale's
    CF ``units``. ``scales``: {dimension: (SI value of the model's unit, units)}, e.g. from
    ``softwet.units.Conversion.scales()`` (length -> R, energy -> gamma_LV R, ...); ``attrs`` are
    added to the Dataset's attributes. The dimensionless variables stay as they are."""
    out = ds.copy()
    for name, var in {**ds.coords, **ds.data_vars}.items():
        dim = var.attrs.get("dimension")
        if dim in scales and not str(name).endswith("_si"):
            factor, units = scales[dim]
            si = dict(var.attrs, units=units,
                      long_name=f"{var.attrs.get('long_name', name)} (SI)")
            si.pop("dimension", None)  # the dimension belongs to the dimensionless variable
            out[f"{name}_si"] = xr.Variable(var.dims, np.asarray(var.values) * factor, si)
    out.attrs.update(netcdf_attrs(dict(attrs or {})))
    return out


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str], **kw: Any) -> Path:
    """Write ``ds`` atomically (engine netcdf4; ``kw`` go to Dataset.to_netcdf)."""
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4", **kw))


def upgrade(ds: xr.Dataset) -> xr.Dataset:
    """A Dataset of an older softwet with the names of softwet.vocabulary.

    Meso files named the contact values lam_in, mu_out, ...; neo-Hookean files kept their
    scalars in attributes. Both are translated; a current file is returned as it is.
    """
    renames = {old: new for old, (new, convert) in vocabulary.LEGACY.items()
               if old in ds.data_vars and new not in ds.data_vars and convert is None}
    if renames:
        ds = ds.rename(renames)
    for old, (new, convert) in vocabulary.LEGACY.items():
        if old in ds.data_vars and new not in ds.data_vars and convert is not None:
            ds[new] = xr.Variable(ds[old].dims, convert(ds[old].values), vocabulary.attrs(new))
            ds = ds.drop_vars(old)
    if ds.attrs.get("model") == "neo-Hookean" and "theta_L_deg" not in ds.data_vars:
        a = vocabulary.upgrade(ds.attrs)
        moved = {k: a[k] for k in vocabulary.QUANTITIES if k in a}
        ds = ds.assign(scalar_variables(moved))
        ds.attrs = {k: v for k, v in ds.attrs.items()
                    if k not in moved and vocabulary.LEGACY.get(k, ("",))[0] not in moved}
        ds.attrs.update(model="macro", kind=ds.attrs.get("kind", "macro_equilibrium"))
    return ds


def read_netcdf(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a whole file into memory, close it, and translate legacy names (``upgrade``)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return upgrade(ds.load())
