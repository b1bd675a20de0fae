"""Measured data: liquid angles against prestretch, and surface profiles (docs/fitting.md).

Two kinds of data set, each as CSV or NetCDF:

* **angles**: ``lam_inf`` (the prestretch, dimensionless), ``theta_L`` (the liquid angle
  against the horizontal, eq:mueq's theta_L) and optionally ``sigma`` (its standard deviation);
* **profile**: ``x`` (the Eulerian position, from the drop's centre), ``xi`` (the vertical
  displacement of the substrate surface) and optionally ``u`` (the horizontal one) and
  ``sigma_xi``; the prestretch at which it was measured is the metadata ``lam_inf``.

A CSV file has ``#`` comment lines, of which ``# key = value`` lines are metadata, then one
header line of column names with their units in brackets (``theta_L [deg]``, ``x [um]``; the
suffix ``_deg`` is short for ``[deg]``: ``theta_L_deg``), then numbers. Lengths without units
are in units of the drop (R, its reference half-width, as in the models); lengths with units
need R (``ProfileData.in_drop_units(R)``). A NetCDF file holds the same columns as variables on
one dimension, the units in their ``units`` attributes, the metadata as global attributes.

Every error names the file, the line (CSV) and the column: ParameterError for a missing or
unknown column or a unit that does not parse or has the wrong dimension, ValueError for a
cell that is not a number.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from softwet.errors import ParameterError

#: the columns of each kind: {name: (required, physical dimension)}; "angle", "length" or "1"
COLUMNS: dict[str, dict[str, tuple[bool, str]]] = {
    "angles": {"lam_inf": (True, "1"), "theta_L": (True, "angle"), "sigma": (False, "angle")},
    "profile": {"x": (True, "length"), "xi": (True, "length"), "u": (False, "length"),
                "sigma_xi": (False, "length")},
}
#: the unit a column has when its header gives none: angles in degrees (theta_L_deg is the
#: vocabulary's name), lengths in drop units
DEFAULT_UNITS = {"1": "1", "angle": "deg", "length": "1"}


def _registry() -> Any:
    """The package's one unit registry (softwet.units.registry, pint loaded on first use)."""
    from softwet.units import registry

    return registry()


def parse_unit(text: str, dimension: str, where: str) -> Any:
    """The pint unit of ``text``, checked against ``dimension`` ("1", "angle" or "length";
    "1" also stands for the drop's length unit of a length column)."""
    import pint

    ureg = _registry()
    text = text.strip() or "1"
    try:
        unit = ureg.Unit("dimensionless" if text == "1" else text)
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, ValueError,
            AttributeError, TypeError, AssertionError) as err:
        raise ParameterError(f"unit of {where}", text, "a unit pint understands (e.g. deg, rad, "
                             "um, mm, m, or 1 for drop units)", str(err)) from None
    dim = unit.dimensionality
    ok = {"1": dim == ureg.dimensionless.dimensionality,
          "angle": dim == ureg.dimensionless.dimensionality and text != "1",
          "length": dim in (ureg.meter.dimensionality, ureg.dimensionless.dimensionality)}
    if not ok[dimension] or (dimension == "length" and dim != ureg.meter.dimensionality
                             and text != "1"):
        allowed = {"1": "a dimensionless unit (1)", "angle": "an angle unit (deg, rad)",
                   "length": "a length unit (um, mm, m) or 1 (drop units)"}[dimension]
        raise ParameterError(f"unit of {where}", text, allowed)
    return unit


def _column(header: str, kind: str, where: str) -> tuple[str, str]:
    """(name, unit text) of a header cell: ``name [unit]``, ``name_deg`` or ``name``."""
    cell = header.strip()
    unit = ""
    if "[" in cell:
        if not cell.endswith("]"):
            raise ParameterError(f"column header {cell!r} of {where}", cell,
                                 "name or name [unit]")
        cell, unit = cell[:-1].split("[", 1)
        cell, unit = cell.strip(), unit.strip()
    elif cell.endswith("_deg"):
        cell, unit = cell[: -len("_deg")], "deg"
    if cell == "sigma_deg" or (kind == "angles" and cell == "sigma_theta_L"):
        cell = "sigma"
    if cell not in COLUMNS[kind]:
        raise ParameterError(f"column {header.strip()!r} of {where}", header.strip(),
                             f"one of {', '.join(COLUMNS[kind])} (the {kind} format, "
                             "docs/fitting.md)")
    return cell, unit or DEFAULT_UNITS[COLUMNS[kind][cell][1]]


@dataclass(frozen=True)
class AngleData:
    """Liquid angles theta_L (deg) at the prestretches lam_inf, with their standard deviations
    sigma_deg (None: not given; the fit then estimates one common sigma from the residuals)."""

    lam_inf: np.ndarray
    theta_L_deg: np.ndarray
    sigma_deg: np.ndarray | None = None
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    kind = "angles"

    def __post_init__(self) -> None:
        _check_lengths(self, ("lam_inf", "theta_L_deg", "sigma_deg"))
        if np.any(self.lam_inf <= 0.5):
            raise ParameterError(f"lam_inf of {self.source or 'the angles'}",
                                 float(self.lam_inf.min()), "> 0.5",
                                 "lam*gamma(lam) is convex only for lam > 1/2")
        if np.any((self.theta_L_deg <= 0) | (self.theta_L_deg >= 180)):
            raise ParameterError(f"theta_L of {self.source or 'the angles'}",
                                 float(self.theta_L_deg.min()), "in (0, 180) deg")
        _check_sigma(self.sigma_deg, "sigma", self.source)

    def as_columns(self) -> dict[str, tuple[np.ndarray, str]]:
        out = {"lam_inf": (self.lam_inf, "1"), "theta_L": (self.theta_L_deg, "deg")}
        if self.sigma_deg is not None:
            out["sigma"] = (self.sigma_deg, "deg")
        return out


@dataclass(frozen=True)
class ProfileData:
    """A surface profile xi(x) (and u(x)) of the substrate at the prestretch ``meta['lam_inf']``,
    in the units ``units`` (drop units "1" or a pint length)."""

    x: np.ndarray
    xi: np.ndarray
    u: np.ndarray | None = None
    sigma_xi: np.ndarray | None = None
    units: str = "1"
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    kind = "profile"

    def __post_init__(self) -> None:
        _check_lengths(self, ("x", "xi", "u", "sigma_xi"))
        _check_sigma(self.sigma_xi, "sigma_xi", self.source)
        parse_unit(self.units, "length", f"the profile {self.source}")

    @property
    def lam_inf(self) -> float | None:
        v = self.meta.get("lam_inf")
        return None if v is None else float(v)

    def in_drop_units(self, R: Any = None) -> ProfileData:
        """The profile with lengths in units of the drop (x / R); ``R`` a pint quantity or a
        string such as "50 um" (needed only when the profile has physical units)."""
        if self.units.strip() in ("", "1"):
            return self
        if R is None:
            raise ParameterError("radius", None, "the drop's reference half-width R as a length "
                                 "(e.g. '50 um')", f"the profile {self.source} is in "
                                 f"{self.units}; lengths in the models are in units of R")
        ureg = _registry()
        R = ureg.Quantity(R) if isinstance(R, str) else R
        if not hasattr(R, "to") or R.dimensionality != ureg.meter.dimensionality:
            raise ParameterError("radius", str(R), "a length (e.g. '50 um')")
        scale = float((ureg.Quantity(1.0, self.units) / R).to("dimensionless").magnitude)

        def sc(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a * scale

        return ProfileData(sc(self.x), sc(self.xi), sc(self.u), sc(self.sigma_xi), "1",
                           self.source, self.meta)

    def as_columns(self) -> dict[str, tuple[np.ndarray, str]]:
        out = {"x": (self.x, self.units), "xi": (self.xi, self.units)}
        for k in ("u", "sigma_xi"):
            if getattr(self, k) is not None:
                out[k] = (getattr(self, k), self.units)
        return out


def _check_lengths(obj: Any, names: tuple[str, ...]) -> None:
    n = None
    for k in names:
        v = getattr(obj, k)
        if v is None:
            continue
        a = np.asarray(v, dtype=float)
        object.__setattr__(obj, k, a)
        if a.ndim != 1 or (n is not None and a.size != n):
            raise ParameterError(f"{k} of {obj.source or 'the data'}", a.shape,
                                 "one column as long as the others")
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"{k} of {obj.source or 'the data'}", "nan/inf", "finite numbers")
        n = a.size
    if not n:
        raise ParameterError(f"data {obj.source!r}", 0, "at least one row")


def _check_sigma(sigma: np.ndarray | None, name: str, source: str) -> None:
    if sigma is not None and np.any(sigma <= 0):
        raise ParameterError(f"{name} of {source or 'the data'}", float(sigma.min()), "> 0")


def _metadata(line: str) -> tuple[str, Any] | None:
    body = line.lstrip("#").strip()
    if "=" not in body:
        return None
    key, value = (s.strip() for s in body.split("=", 1))
    try:
        return key, float(value)
    except ValueError:
        return key, value


def read_csv(path: str | os.PathLike[str], kind: str) -> AngleData | ProfileData:
    """A data set of ``kind`` ("angles" or "profile") from a CSV file (module docstring)."""
    if kind not in COLUMNS:
        raise ParameterError("kind", kind, " or ".join(COLUMNS))
    path = Path(path)
    meta: dict[str, Any] = {}
    header: list[tuple[str, str]] | None = None
    rows: list[list[float]] = []
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError("data file", os.fspath(path), "a readable UTF-8 CSV file",
                             str(err)) from None
    for lineno, cells in enumerate(csv.reader(text.splitlines()), start=1):
        if not cells or not "".join(cells).strip():
            continue
        if cells[0].lstrip().startswith("#"):
            kv = _metadata(",".join(cells))
            if kv:
                meta[kv[0]] = kv[1]
            continue
        where = f"{path.name} line {lineno}"
        if header is None:
            header = [_column(c, kind, where) for c in cells]
            names = [h[0] for h in header]
            for name, (required, _) in COLUMNS[kind].items():
                if required and name not in names:
                    raise ParameterError(f"columns of {where}", ",".join(cells),
                                         f"a column {name!r} (the {kind} format: "
                                         f"{', '.join(COLUMNS[kind])})")
            dup = {n for n in names if names.count(n) > 1}
            if dup:
                raise ParameterError(f"columns of {where}", ",".join(cells),
                                     f"each column once ({', '.join(sorted(dup))} repeated)")
            continue
        if len(cells) != len(header):
            raise ValueError(f"{where}: {len(cells)} cells, expected {len(header)} "
                             f"({', '.join(h[0] for h in header)})")
        row = []
        for (name, _), cell in zip(header, cells, strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise ValueError(f"{where}, column {name!r}: {cell.strip()!r} is not a "
                                 "number") from None
            if not math.isfinite(v):
                raise ValueError(f"{where}, column {name!r}: {cell.strip()!r} is not finite")
            row.append(v)
        rows.append(row)
    if header is None:
        raise ParameterError("data file", path.name, f"a header line ({', '.join(COLUMNS[kind])})")
    if not rows:
        raise ParameterError("data file", path.name, "at least one row of numbers")
    table = np.array(rows)
    columns = {name: (table[:, j], unit) for j, (name, unit) in enumerate(header)}
    return _build(kind, columns, meta, path.name)


def _build(kind: str, columns: dict[str, tuple[np.ndarray, str]], meta: dict[str, Any],
           source: str) -> AngleData | ProfileData:
    """The data set from its columns (values, unit text), units checked and converted."""
    ureg = _registry()
    if kind == "angles":
        out = {}
        for name, (values, unit) in columns.items():
            dim = COLUMNS[kind][name][1]
            u = parse_unit(unit, dim, f"column {name!r} of {source}")
            out[name] = (values * ureg.Quantity(1.0, u).to("deg" if dim == "angle" else
                                                            "dimensionless").magnitude)
        return AngleData(out["lam_inf"], out["theta_L"], out.get("sigma"), source, meta)
    units = {n: u.strip() or "1" for n, (_, u) in columns.items()}
    for n, u in units.items():
        parse_unit(u, "length", f"column {n!r} of {source}")
    if len({u == "1" for u in units.values()}) > 1:
        raise ParameterError(f"units of {source}", sorted(set(units.values())),
                             "all lengths in drop units (1) or all with length units")
    unit = units["x"]  # one unit for the profile: that of x
    cols = {n: v if units[n] == unit else v * ureg.Quantity(1.0, units[n]).to(unit).magnitude
            for n, (v, _) in columns.items()}
    return ProfileData(cols["x"], cols["xi"], cols.get("u"), cols.get("sigma_xi"), unit,
                       source, meta)


def read_netcdf_data(path: str | os.PathLike[str], kind: str) -> AngleData | ProfileData:
    """A data set from a NetCDF file: the columns as variables with ``units`` attributes (the
    unit of theta_L_deg is deg), the metadata as global attributes."""
    import xarray as xr

    if kind not in COLUMNS:
        raise ParameterError("kind", kind, " or ".join(COLUMNS))
    path = Path(path)
    try:
        ds = xr.open_dataset(path)
    except (OSError, ValueError) as err:
        raise ParameterError("data file", os.fspath(path), "a NetCDF file", str(err)) from None
    with ds:
        columns = {}
        for var in ds.variables:
            name, unit = _column(str(var), kind, path.name)
            given = ds[var].attrs.get("units")
            columns[name] = (np.asarray(ds[var].values, dtype=float).ravel(),
                             str(given) if given is not None else unit)
        meta = {k: (v.item() if hasattr(v, "item") else v) for k, v in ds.attrs.items()}
    for name, (required, _) in COLUMNS[kind].items():
        if required and name not in columns:
            raise ParameterError(f"variables of {path.name}", sorted(columns),
                                 f"a variable {name!r} (the {kind} format)")
    return _build(kind, columns, meta, path.name)


def read_data(path: str | os.PathLike[str], kind: str) -> AngleData | ProfileData:
    """A data set from CSV (``.csv``, ``.txt``) or NetCDF (``.nc``), by suffix."""
    suffix = Path(path).suffix.lower()
    if suffix == ".nc":
        return read_netcdf_data(path, kind)
    if suffix in (".csv", ".txt", ".dat"):
        return read_csv(path, kind)
    raise ParameterError("data file", os.fspath(path), "a .csv or .nc file")


def write_csv(data: AngleData | ProfileData, path: str | os.PathLike[str]) -> Path:
    """``data`` as a CSV file in the format ``read_csv`` reads (metadata as ``# k = v``)."""
    from softwet.io.files import atomic_write

    cols = data.as_columns()
    lines = [f"# softwet {data.kind} data (docs/fitting.md)"]
    lines += [f"# {k} = {v}" for k, v in data.meta.items()]
    lines.append(",".join(f"{k} [{u}]" for k, (_, u) in cols.items()))
    table = np.column_stack([v for v, _ in cols.values()])
    lines += [",".join(repr(float(v)) for v in row) for row in table]
    text = "\n".join(lines) + "\n"
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def write_netcdf_data(data: AngleData | ProfileData, path: str | os.PathLike[str]) -> Path:
    """``data`` as a NetCDF file in the format ``read_netcdf_data`` reads."""
    import xarray as xr

    from softwet.io.netcdf import write_netcdf

    dim = "point" if data.kind == "angles" else "node"
    ds = xr.Dataset({k: (dim, v, {"units": u}) for k, (v, u) in data.as_columns().items()},
                    attrs={"kind": data.kind, **data.meta})
    return write_netcdf(ds, path)
