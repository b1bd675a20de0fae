"""The file of a run and its checkpoints (softwet.meso.evolution).

Output file: NetCDF classic 64-bit offset (NETCDF3_64BIT_OFFSET), which a kill cannot corrupt
(no HDF5 metadata): it is created at the start with an unlimited ``time`` dimension and the
parameters as attributes, and every snapshot is written by opening it in append mode and closing
it again, so that it can be read while the run goes on and after a kill. At the end (also after a
failure) the file is rewritten atomically with the step history and the final attributes.
Variables: the fields FIELDS on (time, x), the scalars SCALARS on time (names and units of
softwet.vocabulary) and the step history STEPS on ``step``.

Checkpoints: an .npz written atomically with the integrator's state (t, y, dt, bdf2's history
and ``jacobian_y``, the state its kept factorisation was computed at, the counters by name), the
index of the next snapshot, the scalar rows of the recorded snapshots, the step history and
the run's configuration (without an output file also the snapshot fields). ``load_checkpoint``
refuses a configuration that differs, naming what differs.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np
import xarray as xr

from softwet import vocabulary
from softwet.errors import ParameterError
from softwet.io.files import atomic_write
from softwet.io.netcdf import netcdf_attrs, read_netcdf, write_netcdf
from softwet.meso.diagnostics import snapshot_scalars
from softwet.meso.dynamics import MesoDynamics
from softwet.meso.integrate import (
    BDF2State,
    IDAState,
    IntegrationError,
    State,
    StepOptions,
    integrator_name,
)

FIELDS = {"h": "film height", "xi": "vertical substrate displacement",
          "u": "horizontal substrate displacement"}
#: the scalars of a snapshot (softwet.vocabulary)
SCALARS = {k: vocabulary.QUANTITIES[k].long_name for k in (
    "energy", "energy_total", "volume", "D_h", "D_xi", "D_u", "xi_integral", "theta_L_deg", "r",
    "n_drops", "mean_drop_size", "mean_drop_volume", "dt", "steps")}
INTEGER = ("n_drops", "steps")
STEPS = {"step_time": "time", "step_energy": "free energy minus that of the flat state",
         "step_dt": "step size", "step_dissipation": "D_h + D_xi + D_u"}
NC_FORMAT = "NETCDF3_64BIT_OFFSET"
LENGTH = {"units": "1", "dimension": "length"}
STEP = StepOptions()
#: run settings that checkpoints written before they existed do not hold, at their old values
OLDER_DEFAULTS = {"full_domain": False, "geometry": "plane", "potential": "vdw",
                  "mesh_film_share": None}


class EvolveError(IntegrationError):
    """The time integration stopped; the message says where the data and checkpoint are."""

    def __init__(self, message: str, dataset: xr.Dataset | None = None) -> None:
        self.history: list[float] = []
        self.dataset = dataset  # the run so far
        RuntimeError.__init__(self, message)


def create_nc(path: Path, x: np.ndarray, attrs: dict[str, Any],
               records: list[tuple[float, dict[str, np.ndarray], dict[str, float]]]) -> None:
    """A fresh incremental file (atomically), holding ``records`` already."""
    def write(tmp: Path) -> None:
        with netCDF4.Dataset(tmp, "w", format=NC_FORMAT) as nc:
            nc.setncatts(attrs)
            nc.createDimension("time", None)
            nc.createDimension("x", x.size)
            nc.createVariable("x", "f8", ("x",))[:] = x
            nc["x"].setncatts({"long_name": "position (nodes)", **LENGTH})
            nc.createVariable("time", "f8", ("time",)).long_name = "time"
            for k, v in FIELDS.items():
                nc.createVariable(k, "f8", ("time", "x")).setncatts({"long_name": v, **LENGTH})
            for k in SCALARS:
                nc.createVariable(k, "i4" if k in INTEGER else "f8", ("time",)).setncatts(
                    vocabulary.attrs(k))
        for i, rec in enumerate(records):
            append_nc(tmp, i, *rec)

    atomic_write(path, write)


def append_nc(path: Path, i: int, t: float, fields: dict[str, np.ndarray],
               scalars: dict[str, float]) -> None:
    with netCDF4.Dataset(path, "a") as nc:
        for k in FIELDS:
            nc[k][i, :] = fields[k]
        for k in SCALARS:
            nc[k][i] = scalars[k]
        nc["time"][i] = t  # last: the record counts once all its variables are in


def read_records(path: Path, k: int, x: np.ndarray | None = None,
                 rows: np.ndarray | None = None) -> list[tuple[float, dict[str, np.ndarray],
                                                               dict[str, float]]]:
    """The first ``k`` snapshots of a run's file. With the run's nodes ``x`` and the
    checkpoint's scalar ``rows`` the file is validated against them first: a file of another
    run, a damaged or truncated one is refused (ParameterError), never read as zeros."""
    def refuse(why: str) -> ParameterError:
        return ParameterError("out", os.fspath(path), "the output file of the run in the "
                              "checkpoint", why + "; restore the file, or start the run anew "
                              "(--overwrite)")
    try:
        with netCDF4.Dataset(path, "r") as nc:
            nc.set_auto_mask(False)
            if getattr(nc, "kind", None) != "meso_evolve" or any(
                    v not in nc.variables for v in ("time", "x", *FIELDS, *SCALARS)):
                raise refuse("it is not a run of softwet meso evolve")
            if nc.dimensions["time"].size < k:
                raise refuse(f"it holds {nc.dimensions['time'].size} snapshots, the checkpoint "
                             f"{k}")
            if x is not None and (nc["x"].size != x.size or not np.array_equal(nc["x"][:], x)):
                raise refuse(f"its mesh has {nc['x'].size} nodes, the run's {x.size}")
            recs = [(float(nc["time"][i]), {f: np.asarray(nc[f][i, :]) for f in FIELDS},
                     {s: nc[s][i].item() for s in SCALARS}) for i in range(k)]
    except (OSError, RuntimeError, KeyError, IndexError, ValueError) as err:
        raise refuse(f"it cannot be read ({type(err).__name__}: {err})") from None
    if rows is not None:
        for i, (t, fields, sc) in enumerate(recs):
            stored = [t, *(sc[s] for s in SCALARS)]
            same = np.array_equal(np.asarray(stored, float), rows[i], equal_nan=True)
            if not same or not all(np.all(np.isfinite(f)) for f in fields.values()):
                raise refuse(f"snapshot {i} (t = {t:g}) differs from the checkpoint's "
                             f"(t = {rows[i][0]:g})")
    return recs


def run_dataset(x: np.ndarray, records: list, steps: list[tuple[float, ...]],
             attrs: dict[str, Any]) -> xr.Dataset:
    t = np.array([r[0] for r in records], dtype=float)
    data: dict[str, Any] = {
        k: (("time", "x"), np.array([r[1][k] for r in records]).reshape(t.size, x.size),
            {"long_name": v, **LENGTH}) for k, v in FIELDS.items()}
    for k in SCALARS:
        vals = np.array([r[2][k] for r in records], dtype=float)
        data[k] = ("time", vals.astype(np.int32) if k in INTEGER else vals, vocabulary.attrs(k))
    S = np.array(steps, dtype=float).reshape(-1, len(STEPS))
    data |= {k: ("step", S[:, i], {"long_name": v}) for i, (k, v) in enumerate(STEPS.items())}
    coords = {"time": ("time", t, {"long_name": "time"}),
              "x": ("x", x, {"long_name": "position (nodes)", **LENGTH})}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_final(path: Path, ds: xr.Dataset) -> None:
    write_netcdf(ds, path, format=NC_FORMAT)


def save_checkpoint(path: Path, st: State, seconds: float, next_index: int,
                     records: list, steps: list, config: dict[str, Any], status: str,
                     stopped: str, with_fields: bool) -> None:
    records = records[:next_index]
    rows = np.array([[r[0], *(r[2][k] for k in SCALARS)] for r in records], dtype=float)
    jac = getattr(st, "jacobian_y", None)  # bdf2 refactorises its kept matrix from this state
    arrays: dict[str, Any] = {
        "integrator": np.array(integrator_name(st)), "t": st.t, "y": st.y, "dt": st.dt,
        "hist_t": np.array([h[0] for h in st.history], dtype=float),
        "hist_y": np.array([h[1] for h in st.history], dtype=float).reshape(-1, st.y.size),
        "jacobian_y": np.array([] if jac is None else jac, dtype=float),
        "counters": np.array(json.dumps({**st.stats(), "seconds": seconds})),
        "next_index": next_index, "rows": rows,
        "steps": np.array(steps, dtype=float).reshape(-1, len(STEPS)),
        "config": np.array(json.dumps(config, sort_keys=True)), "status": np.array(status),
        "stopped": np.array(stopped)}
    if with_fields:
        for k in FIELDS:
            arrays["field_" + k] = np.array([r[1][k] for r in records])

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)

    atomic_write(path, write)


CHECKPOINT_KEYS = ("integrator", "t", "y", "dt", "hist_t", "hist_y", "counters", "next_index",
                   "rows", "steps", "config", "status", "stopped")


def load_checkpoint(path: Path, config: dict[str, Any]) -> dict[str, Any]:
    """The checkpoint's contents and integrator state; refuses a file that is not a checkpoint
    of this softwet, is damaged, or belongs to a run with another configuration."""
    if not path.exists():
        raise ParameterError("resume", os.fspath(path), "an existing checkpoint file")
    try:
        with np.load(path, allow_pickle=False) as z:
            ck = {k: z[k] for k in z.files}
        missing = [k for k in CHECKPOINT_KEYS if k not in ck and k != "integrator"]
        if missing:
            raise KeyError(", ".join(missing))
        old = json.loads(str(ck["config"]))
        counters = json.loads(str(ck["counters"]))
    except Exception as err:  # noqa: BLE001 - any damage: BadZipFile, ValueError, KeyError, ...
        raise ParameterError("checkpoint", os.fspath(path), "a checkpoint written by softwet "
                             "meso evolve", f"it cannot be read: {type(err).__name__}: {err}"
                             ) from None
    new = json.loads(json.dumps(config, sort_keys=True))
    # settings that older checkpoints do not record take their default of that version
    old = {**OLDER_DEFAULTS, **old}
    diff = [k for k in sorted(old.keys() | new.keys()) if old.get(k) != new.get(k)]
    if diff:
        def show(v: Any) -> Any:
            return "[...]" if isinstance(v, list) else v

        value = tuple(show(new.get(k)) for k in diff)
        raise ParameterError(", ".join(diff), value[0] if len(value) == 1 else value,
                             ", ".join(f"{k} = {show(old.get(k))!r}" for k in diff)
                             + f" as in the checkpoint {os.fspath(path)}",
                             "resume with the parameters of the interrupted run")
    counters = {k: v for k, v in counters.items() if k not in ("t", "dt")}
    history = [(float(t), y.copy()) for t, y in zip(ck["hist_t"], ck["hist_y"], strict=True)]
    ck["integrator"] = str(ck.get("integrator", "bdf2"))  # older checkpoints: BDF2 only
    cls = IDAState if ck["integrator"] == "ida" else BDF2State
    ck["state"] = cls(float(ck["t"]), ck["y"].copy(), float(ck["dt"]), history, **counters)
    if cls is BDF2State and ck.get("jacobian_y", np.empty(0)).size:
        ck["state"].jacobian_y = ck["jacobian_y"].copy()
    return ck


def rows_to_records(ck: dict[str, Any], fields: list[dict[str, np.ndarray]]) -> list:
    out = []
    for row, f in zip(ck["rows"], fields, strict=True):
        sc = {k: (int(v) if k in INTEGER else float(v)) for k, v in zip(SCALARS, row[1:],
                                                                         strict=True)}
        out.append((float(row[0]), f, sc))
    return out


@dataclass
class RunStore:
    """Bookkeeping of one run: snapshots, step history, file and checkpoint."""

    system: MesoDynamics
    flat: float
    out: Path | None
    checkpoint: Path | None
    config: dict[str, Any]
    attrs: dict[str, Any]
    records: list = field(default_factory=list)  # (t, fields, scalars); fields only without out
    steps: list = field(default_factory=list)  # (t, energy, dt, dissipation)
    callback: Callable | None = None
    energy_slack: float = STEP.energy_slack

    def snapshot(self, st: State) -> None:
        y = st.y
        f = self.system.fields(y)
        fields = {k: f[k] for k in FIELDS}
        sc = snapshot_scalars(self.system, y, self.flat) | {"dt": st.dt, "steps": st.steps}
        i = len(self.records)
        if self.out is not None:
            append_nc(self.out, i, st.t, fields, sc)
        self.records.append((st.t, fields if self.out is None else {}, sc))
        if self.callback is not None:
            self.callback(st.t, f, sc)

    def step_values(self, t: float, y: np.ndarray, dt: float) -> tuple[float, ...]:
        d = self.system.dissipation(y)
        return (t, self.system.free_energy(y) - self.flat, dt, d["D_h"] + d["D_xi"] + d["D_u"])

    def step_row(self, t: float, y: np.ndarray, dt: float) -> tuple[float, ...]:
        row = self.step_values(t, y, dt)
        self.steps.append(row)
        return row

    def energy_increases(self) -> int:
        """Steps that raised F by more than energy_slack max(|F|, 1) (bdf2 rejects them)."""
        e = np.array([r[1] for r in self.steps], dtype=float)
        if e.size < 2:
            return 0
        tol = self.energy_slack * np.maximum(np.abs(e[:-1] + self.flat), 1.0)
        return int(np.count_nonzero(np.diff(e) > tol))

    def save(self, st: State, seconds: float, next_index: int, status: str,
             stopped: str = "", n_steps: int | None = None) -> None:
        """Checkpoint ``st`` (the state after ``n_steps`` step rows, default all)."""
        if self.checkpoint is not None:
            steps = self.steps if n_steps is None else self.steps[:n_steps]
            save_checkpoint(self.checkpoint, st, seconds, next_index, self.records, steps,
                             self.config, status, stopped, self.out is None)

    def finish(self, stats: dict[str, Any], status: str, stopped: str = "") -> xr.Dataset:
        attrs = {**self.attrs, **netcdf_attrs(stats, "stats_"), "status": status,
                 "stopped": stopped, "energy_increases": self.energy_increases()}
        if self.out is None:
            return run_dataset(self.system.x, self.records, self.steps, attrs)
        recs = read_records(self.out, len(self.records))
        write_final(self.out, run_dataset(self.system.x, recs, self.steps, attrs))
        return read_netcdf(self.out)

    def failed(self, st: State, next_index: int, err: Exception,
               n_steps: int | None = None) -> EvolveError:
        """Checkpoint and write the run so far after a failure; the error to raise."""
        msg = str(err).split("; residual history")[0]
        self.save(st, st.seconds, next_index, "failed", msg, n_steps)
        ds = self.finish(st.stats(), "failed", f"integration error: {msg}")
        where = ", ".join(f"{n} {p}" for n, p in (("data so far in", self.out),
                                                   ("checkpoint", self.checkpoint))
                          if p is not None)
        return EvolveError(f"time integration failed: {msg}" + (f"; {where}" if where else "")
                           + " (it may be resumed, e.g. with other tolerances)", ds)
