"""Time evolution of the mesoscopic model (eq:graddyn1 .. eq:graddyn3, fig:dynamics).

``evolve()`` integrates ``MesoDynamics`` from an initial condition and records snapshots at
output times (``times``, or ``snapshots`` log-spaced times from 1e-6 t_end to t_end, plus t = 0):

* on (time, x): the fields h, xi, u (the mesh is fixed);
* on time: ``energy`` (the excess over the flat state h = h_a, xi = 0, u = u'_inf x on the same
  mesh; ``energy_total`` is F itself), ``volume`` (sum w (h - h_a)), the dissipations ``D_h``,
  ``D_xi``, ``D_u`` (dF/dt = -(D_h + D_xi + D_u)), ``xi_integral`` (int xi dx, which relaxes as
  exp(-kappa t / zeta), sec:mesomodel-summ), ``theta_L_deg`` and ``r`` (softwet.analysis
  .contact_angle; NaN unless there is exactly one drop), the drop statistics ``n_drops``,
  ``mean_drop_size``, ``mean_drop_volume`` and the integrator's ``dt`` and ``steps``.
  A *drop* is a maximal connected set of nodes with h > H_PIN h_a = 2 h_a (the contact-line
  marker of the equilibrium solver), cyclically on periodic domains; a wet set covering the whole
  domain is a film, not a drop. ``mean_drop_size`` is the mean width (sum of nodal weights) and
  ``mean_drop_volume`` the mean of int (h - h_a) dx over the drops;
* on ``step`` (every accepted step, IDA's internal ones included, and the initial state as
  step 0): ``step_time``, ``step_energy`` (excess), ``step_dt`` and ``step_dissipation`` =
  D_h + D_xi + D_u, to check the decay of F and the balance dF/dt = -D.

Integrators (``integrator``): 'bdf2' (the default) is our adaptive BDF2 (softwet.meso.integrate),
the paper's scheme, which also rejects any step that would raise F; 'ida' is SUNDIALS IDA,
variable-order BDF (orders 1-5) through softwet.meso.ida, the cross-check, which can only count
energy increases (``attrs['energy_increases']``: steps raising F by more than
``step.energy_slack`` max(|F|, 1); 0 on the spreading runs of the tests). Both get the same
system, Jacobian and ``step.rtol``, ``step.atol``, and leave the pressures out of the error test;
IDA also takes ``step.dt_max`` (as its max_step), the other step options are bdf2's.
Measured by benchmarks/bench_dynamics.py (spreading drop to t = 100, 2 cores, two runs; wall
times vary by ~20%): alone, IDA is 1.5-2.3x faster than bdf2 at the same rtol and a similar
error at 801 nodes (error at t = 100 / max h: rtol 1e-4 0.49-0.62 s, 1.1e-5 against 0.90-0.91 s,
8.0e-6; rtol 1e-6 0.64-0.71 s, 2.3e-6 against 1.37-1.45 s, 2.8e-6; 2-4x at 201 nodes), as it
takes higher orders and reuses Jacobians (56-62 for 300-400 steps; bdf2 one per step). In
evolve() it is restarted at every output time (below), each restart costing ~4 Jacobians and a
few steps. On the default cap (1257 nodes, t_end = 100) IDA is 1.3-1.8x faster with 1 output
time (rtol 1e-4: 0.94-1.06 s against 1.21-1.36 s; rtol 1e-6: 1.12-1.41 s against 2.03-2.38 s,
at smaller errors), 1.2-1.5x faster with 10 at rtol 1e-6 (1.50-1.70 s against 2.07-2.19 s, max
error over the snapshots 5e-6 against 1.7e-5; at rtol 1e-4 as fast but 4x less accurate), and
1.5-1.9x slower with 50, the CLI default (rtol 1e-4: 3.02-3.20 s against 1.61-1.66 s; rtol
1e-6: 3.54-3.56 s against 2.35-2.37 s; similar errors). Runs record many snapshots, so bdf2 is
the default (faster there, and energy-safe); ``integrator='ida'`` is faster with few outputs.

IDA runs go from output time to output time: IDA is started afresh at each from the state there,
made consistent (softwet.meso.ida.consistent_state: p = dF/dh / w exactly; the fields are kept)
with y' from initial_derivative, its first step the last full step before. The run is thus a
deterministic function of the states at the output times, and those are what IDA's checkpoints
hold. bdf2 runs are one step sequence, deterministic given the BDF2State (t, y, dt, history).

Output file (``out``): NetCDF classic 64-bit offset (NETCDF3_64BIT_OFFSET), which a kill cannot
corrupt (no HDF5 metadata): it is created at the start with an unlimited ``time`` dimension and
the parameters as attributes, and every snapshot is written by opening it in append mode and
closing it again, so that it can be read while the run goes on and after a kill. At the end (also
after a failure) the file is rewritten atomically (temporary file, then os.replace) with the step
history and the final attributes (solver statistics ``stats_*``: for IDA steps,
residual_evaluations, jacobian_evaluations, restarts and seconds, for bdf2 steps, rejected,
rejected_energy, newton_iterations, jacobians, linear_solves and seconds; ``energy_increases``,
``status``, ``stopped``).

Checkpoints (``checkpoint``, default ``out + '.ckpt.npz'``; none without either): at most every
``checkpoint_every`` wall-clock seconds (bdf2: checked after each accepted step; IDA: at the
first output time after the interval), after a failure or an interrupt (IDA: of the last output
time, dropping the steps since), and at the end, an .npz is written atomically with the
integrator's state (``integrator``; t, y, dt, bdf2's history, the counters by name), the index
of the next snapshot, the scalar rows of the recorded snapshots, the step history and the run's
configuration (parameters, kinetics, initial condition, mesh, output times; without ``out``
also the snapshot fields). ``resume=True`` checks the configuration (an error names what
differs), truncates the output file to the recorded snapshots and goes on: the state and history
are restored exactly and the step sequence is deterministic, so the result is that of an
uninterrupted run (bitwise, tests/meso/test_resume.py). Step options and the integrator are not
part of the configuration: a failed run may be resumed with other tolerances, or with the other
integrator (which then takes over t, y and dt, its counters starting from 0).

``until_steady=TOL`` stops when |dF/dt| / max(|F_excess|, gamma_LV h_a) < TOL (a rate, in units
of 1 / time) between consecutive accepted steps, after at least MIN_STEADY_STEPS steps; the last
snapshot is then taken at the stopping time and ``attrs['stopped']`` says why.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import time
import uuid
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np
import xarray as xr

import softwet
from softwet.analysis.contact_angle import liquid_angle
from softwet.errors import ConvergenceError, ParameterError
from softwet.io.netcdf import netcdf_attrs, read_netcdf
from softwet.meso.dynamics import Kinetics, MesoDynamics
from softwet.meso.energy import nodal_weights
from softwet.meso.integrate import BDF2State, IntegrationError, StepOptions, bdf2
from softwet.meso.mesh import MeshOptions, graded_mesh
from softwet.meso.params import MesoParams, cap_half_width
from softwet.meso.problem import H_PIN
from softwet.physics.wetting import amplitude as wetting_amplitude

INITIAL = ("cap", "film", "substrate")
INTEGRATORS = ("bdf2", "ida")
FIELDS = {"h": "film height", "xi": "vertical substrate displacement",
          "u": "horizontal substrate displacement"}
SCALARS = {"energy": "free energy minus that of the flat state", "energy_total": "free energy F",
           "volume": "liquid volume sum w (h - h_a)", "D_h": "dissipation in the liquid",
           "D_xi": "dissipation of xi", "D_u": "dissipation of u (fig:dynamics (d))",
           "xi_integral": "int xi dx", "theta_L_deg": "liquid angle [deg] (one drop only)",
           "r": "drop half-width (one drop only)", "n_drops": "number of drops (h > 2 h_a)",
           "mean_drop_size": "mean drop width", "mean_drop_volume": "mean drop volume",
           "dt": "integrator step size", "steps": "accepted steps"}
INTEGER = ("n_drops", "steps")
STEPS = {"step_time": "time", "step_energy": "free energy minus that of the flat state",
         "step_dt": "step size", "step_dissipation": "D_h + D_xi + D_u"}
NC_FORMAT = "NETCDF3_64BIT_OFFSET"
MIN_STEADY_STEPS = 5
CAP_MARGIN = 40.0  # h_a beyond the contact line's travel covered by the fine mesh window
SUBSTRATE_BUMP = (0.01, 0.3)  # amplitude and width (standard deviation) of the xi bump

KINETICS, STEP, MESH = Kinetics(), StepOptions(), MeshOptions()  # defaults (frozen)

Initial = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]


class EvolveError(IntegrationError):
    """The time integration stopped; the message says where the data and checkpoint are."""

    def __init__(self, message: str, dataset: xr.Dataset | None = None) -> None:
        self.history: list[float] = []
        self.dataset = dataset  # the run so far
        RuntimeError.__init__(self, message)


# -- initial conditions ---------------------------------------------------------------------------
def _periodic(x: np.ndarray, periodic: bool) -> tuple[np.ndarray, float | None]:
    """Nodes on [x0, x1]; periodic: drop the last node, period x1 - x0."""
    return (x[:-1], float(x[-1] - x[0])) if periodic else (x, None)


def default_angle(params: MesoParams) -> float:
    """1.5 theta_Y(lam_inf): a spreading drop."""
    return 1.5 * params.theta_Y_inf


def cap(params: MesoParams, initial_angle: float | None = None, mesh: MeshOptions = MESH,
        periodic: bool = False) -> Initial:
    """Circular cap of volume ``params.volume_value`` at ``initial_angle`` (deg) on the flat
    prestretched substrate, its edge smoothed over ~h_a as in MesoProblem.cap_state.

    The fine mesh window covers the contact line's travel from the initial half-width to the one
    at Young's angle theta_Y(lam_inf), plus CAP_MARGIN h_a. The cap radius is adjusted so that
    the discrete volume is exact.
    """
    th_deg = default_angle(params) if initial_angle is None else initial_angle
    if not 0 < th_deg < 90:
        raise ParameterError("initial_angle", th_deg, "0 < initial_angle < 90 degrees")
    th, h_a, V = math.radians(th_deg), params.h_a, params.volume_value
    r0 = cap_half_width(V, th)
    rY = cap_half_width(V, math.radians(params.theta_Y_inf))
    half = abs(rY - r0) / 2 + CAP_MARGIN * h_a
    opts = replace(mesh, window=max(mesh.window, half / h_a))
    x, _ = graded_mesh((r0 + rY) / 2, h_a, params.ell_ec, opts, full=True,
                       L=mesh.domain_length(max(r0, rY), params.ell_ec))
    x, period = _periodic(x, periodic)
    w = nodal_weights(x if period is None else np.append(x, x[0] + period))
    if period is not None:  # node 0 is also the end of the period
        w = np.append(w[0] + w[-1], w[1:-1])
    s = h_a / math.log(2.0)  # h = H_PIN h_a where the cap meets the base

    def profile(r: float) -> np.ndarray:
        Rc = r / math.sin(th)
        c = np.sqrt(np.maximum(Rc**2 - x**2, 0.0)) - Rc * math.cos(th)
        return h_a + (H_PIN - 1) * s * np.logaddexp(0.0, c / s)

    r = r0
    for _ in range(30):  # volume ~ r^2
        v = float(np.dot(w, profile(r) - h_a))
        if abs(v / V - 1) < 1e-14:
            break
        r *= math.sqrt(V / v)
    du = params.surface.du_inf
    return x, profile(r), np.zeros_like(x), du * x, period


def d2f_dh2(params: MesoParams, h: float) -> float:
    """d2f/dh2 of eq:fhlambda at the prestretch: (10 s^2 - 20 s^5) / h^2 times the amplitude,
    s = h_a / h; negative (spinodal) for h > 2^(1/3) h_a."""
    S = params.surface
    s = params.h_a / h
    A = wetting_amplitude(S.lam_inf, S.gamma_LV, S.cos_theta_Y0, S.dgamma1)
    return float((10 * s**2 - 20 * s**5) / h**2 * A)


def spinodal_wavelength(params: MesoParams, h0: float) -> float:
    """Fastest-growing wavelength 2 pi sqrt(2 gamma_LV / -f''(h0)) of a flat film on a rigid
    substrate (thin-film linear stability of eq:graddyn1)."""
    fpp = d2f_dh2(params, h0)
    if fpp >= 0:
        raise ParameterError("film_height", h0 / params.h_a,
                             f"> 2^(1/3) = {2 ** (1 / 3):.4f} (in h_a; spinodal, d2f/dh2 < 0)")
    return 2 * math.pi * math.sqrt(2 * params.surface.gamma_LV / -fpp)


def film(params: MesoParams, film_height: float = 3.0, amplitude: float = 1e-3, seed: int = 0,
         length: float | None = None, dx: float = 0.5, periodic: bool = True) -> Initial:
    """Flat film of mean height ``film_height`` h_a with a random perturbation.

    The perturbation is a sum of Fourier modes of the domain with wavenumbers up to twice the
    marginal one, sqrt(-f''/gamma_LV), normal random coefficients (``seed``) and RMS
    ``amplitude * film_height * h_a``. Uniform mesh of spacing ``dx`` h_a on [0, length]; the
    default length is 100 spinodal wavelengths (about 100 drops form).
    """
    h_a = params.h_a
    h0 = film_height * h_a
    lam_s = spinodal_wavelength(params, h0)
    L = 100 * lam_s if length is None else length
    if not (math.isfinite(L) and L > 0):
        raise ParameterError("length", L, "a finite value > 0")
    if not (math.isfinite(dx) and dx > 0):
        raise ParameterError("film_dx", dx, "a finite value > 0")
    if not (math.isfinite(amplitude) and 0 <= amplitude < 0.5):
        raise ParameterError("amplitude", amplitude, "0 <= amplitude < 0.5")
    n = max(int(math.ceil(L / (dx * h_a))), 8)
    x, period = _periodic(np.linspace(0.0, L, n + 1), periodic)
    k_c = math.sqrt(-d2f_dh2(params, h0) / params.surface.gamma_LV)
    J = min(max(int(2 * k_c * L / (2 * math.pi)), 1), n // 2 - 1)
    a, b = np.random.default_rng(seed).standard_normal((2, J))
    c = np.zeros(n // 2 + 1, complex)
    c[1: J + 1] = a - 1j * b
    pert = np.fft.irfft(c, n)  # sum of a_j cos(k_j x) + b_j sin(k_j x), k_j = 2 pi j / L
    if not periodic:
        pert = np.append(pert, pert[0])
    rms = float(np.sqrt(np.mean(pert**2)))
    h = h0 + (amplitude * h0 / rms) * pert if rms > 0 else np.full_like(x, h0)
    return x, h, np.zeros_like(x), params.surface.du_inf * x, period


def substrate(params: MesoParams, mesh: MeshOptions = MESH,
              periodic: bool = False) -> Initial:
    """No drop (h = h_a) on a substrate with a Gaussian bump xi = 0.01 exp(-x^2 / (2 0.3^2)).

    Its integral relaxes as exp(-kappa t / zeta) (sec:mesomodel-summ). Uniform mesh on
    [-L, L], L = mesh.domain_length(1, ell_ec), spacing min(0.3, ell_ec) / 10 (at least
    mesh.dx_cl h_a).
    """
    amp, width = SUBSTRATE_BUMP
    L = mesh.domain_length(1.0, params.ell_ec)
    dx = max(min(width, params.ell_ec) / 10, mesh.dx_cl * params.h_a)
    n = int(math.ceil(2 * L / dx))
    x, period = _periodic(np.linspace(-L, L, n + 1), periodic)
    xi = amp * np.exp(-(x**2) / (2 * width**2))
    return x, np.full_like(x, params.h_a), xi, params.surface.du_inf * x, period


def initial_condition(params: MesoParams, initial: str = "cap", *,
                      initial_angle: float | None = None, film_height: float | None = None,
                      amplitude: float = 1e-3, seed: int = 0, periodic: bool | None = None,
                      length: float | None = None, film_dx: float = 0.5,
                      mesh: MeshOptions = MESH) -> tuple[Initial, dict[str, Any]]:
    """The initial state and the settings that define it (defaults resolved)."""
    if initial not in INITIAL:
        raise ParameterError("initial", initial, f"one of {', '.join(INITIAL)}")
    periodic = (initial == "film") if periodic is None else bool(periodic)
    meshs = {f"mesh_{k}": v for k, v in asdict(mesh).items()}
    if initial == "cap":
        angle = default_angle(params) if initial_angle is None else float(initial_angle)
        settings: dict[str, Any] = {"initial_angle": angle, **meshs}
        ic = cap(params, angle, mesh, periodic)
    elif initial == "film":
        hf = 3.0 if film_height is None else float(film_height)
        L = 100 * spinodal_wavelength(params, hf * params.h_a) if length is None else length
        settings = {"film_height": hf, "amplitude": amplitude, "seed": seed, "length": L,
                    "film_dx": film_dx}
        ic = film(params, hf, amplitude, seed, L, film_dx, periodic)
    else:
        settings = dict(meshs)
        ic = substrate(params, mesh, periodic)
    return ic, {"initial": initial, "periodic": periodic, **settings}


def output_times(t_end: float | None, snapshots: int = 50,
                 times: Any = None) -> np.ndarray:
    """The positive output times (t = 0 is recorded as well)."""
    if times is not None:
        out = np.unique(np.asarray(times, dtype=float).ravel())
        if out.size == 0 or not np.all(np.isfinite(out)) or out[0] <= 0:
            raise ParameterError("times", list(out), "finite output times > 0")
        if t_end is not None:
            if out[-1] > t_end:
                raise ParameterError("times", float(out[-1]), f"times <= t_end = {t_end:g}")
            out = np.unique(np.append(out, t_end))
        return out
    if t_end is None or not (math.isfinite(t_end) and t_end > 0):
        raise ParameterError("t_end", t_end, "a finite end time > 0 (or output times)")
    if int(snapshots) < 1:
        raise ParameterError("snapshots", snapshots, "at least 1")
    return np.geomspace(t_end * 1e-6, t_end, int(snapshots)) if snapshots > 1 else np.array([t_end])


# -- diagnostics ----------------------------------------------------------------------------------
def drops(h: np.ndarray, w: np.ndarray, h_a: float, periodic: bool) -> tuple[int, float, float]:
    """Number of drops (connected sets with h > H_PIN h_a), mean width and mean volume."""
    wet = h > H_PIN * h_a
    if wet.all() or not wet.any():
        return 0, math.nan, math.nan
    prev = np.roll(wet, 1) if periodic else np.concatenate([[False], wet[:-1]])
    n = int(np.sum(wet & ~prev))
    return n, float(w[wet].sum() / n), float(np.dot(w[wet], h[wet] - h_a) / n)


def _single_drop_angle(x: np.ndarray, h: np.ndarray, xi: np.ndarray, params: MesoParams,
                       period: float | None) -> tuple[float, float]:
    """theta_L and r of the one drop (a periodic domain is rolled so the drop is inside)."""
    if period is not None:
        wet = h > H_PIN * params.h_a
        start = int(np.flatnonzero(~wet & np.roll(wet, 1))[0])  # first dry node after the drop
        mid = (start + int((~wet).sum()) // 2) % x.size
        idx = (mid + np.arange(x.size)) % x.size
        x, h, xi = x[idx] + period * (idx < mid), h[idx], xi[idx]
    try:
        a = liquid_angle(x, h, xi, params.h_a, params.long_wave)
    except (ValueError, np.linalg.LinAlgError):
        return math.nan, math.nan
    return a["theta_L_deg"], a["r"]


def snapshot_scalars(system: MesoDynamics, y: np.ndarray, flat: float) -> dict[str, float]:
    """The scalar diagnostics of one state (all but dt and steps)."""
    p = system.params
    f = system.fields(y)
    F = system.free_energy(y)
    n, size, vol = drops(f["h"], system.w, p.h_a, system.periodic)
    theta, r = (_single_drop_angle(system.x, f["h"], f["xi"], p,
                                   system.period if system.periodic else None)
                if n == 1 else (math.nan, math.nan))
    return {"energy": F - flat, "energy_total": F, "volume": system.volume(y),
            **system.dissipation(y), "xi_integral": system.xi_integral(y), "theta_L_deg": theta,
            "r": r, "n_drops": n, "mean_drop_size": size, "mean_drop_volume": vol}


# -- files ----------------------------------------------------------------------------------------
def _tmp(path: Path) -> Path:
    return path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    tmp = _tmp(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _create_nc(path: Path, x: np.ndarray, attrs: dict[str, Any],
               records: list[tuple[float, dict[str, np.ndarray], dict[str, float]]]) -> None:
    """A fresh incremental file (atomically), holding ``records`` already."""
    def write(tmp: Path) -> None:
        with netCDF4.Dataset(tmp, "w", format=NC_FORMAT) as nc:
            nc.setncatts(attrs)
            nc.createDimension("time", None)
            nc.createDimension("x", x.size)
            nc.createVariable("x", "f8", ("x",))[:] = x
            nc["x"].long_name = "position (nodes)"
            nc.createVariable("time", "f8", ("time",)).long_name = "time"
            for k, v in FIELDS.items():
                nc.createVariable(k, "f8", ("time", "x")).long_name = v
            for k, v in SCALARS.items():
                nc.createVariable(k, "i4" if k in INTEGER else "f8", ("time",)).long_name = v
        for i, rec in enumerate(records):
            _append_nc(tmp, i, *rec)

    _atomic(path, write)


def _append_nc(path: Path, i: int, t: float, fields: dict[str, np.ndarray],
               scalars: dict[str, float]) -> None:
    with netCDF4.Dataset(path, "a") as nc:
        for k in FIELDS:
            nc[k][i, :] = fields[k]
        for k in SCALARS:
            nc[k][i] = scalars[k]
        nc["time"][i] = t  # last: the record counts once all its variables are in


def _read_records(path: Path, k: int) -> list[tuple[float, dict[str, np.ndarray],
                                                    dict[str, float]]]:
    with netCDF4.Dataset(path, "r") as nc:
        if nc.dimensions["time"].size < k:
            raise ParameterError("resume", os.fspath(path),
                                 f"an output file with >= {k} snapshots (the checkpoint's)")
        nc.set_auto_mask(False)
        return [(float(nc["time"][i]), {f: np.asarray(nc[f][i, :]) for f in FIELDS},
                 {s: nc[s][i].item() for s in SCALARS}) for i in range(k)]


def _dataset(x: np.ndarray, records: list, steps: list[tuple[float, ...]],
             attrs: dict[str, Any]) -> xr.Dataset:
    t = np.array([r[0] for r in records], dtype=float)
    data: dict[str, Any] = {
        k: (("time", "x"), np.array([r[1][k] for r in records]).reshape(t.size, x.size),
            {"long_name": v}) for k, v in FIELDS.items()}
    for k, v in SCALARS.items():
        vals = np.array([r[2][k] for r in records], dtype=float)
        data[k] = ("time", vals.astype(np.int32) if k in INTEGER else vals, {"long_name": v})
    S = np.array(steps, dtype=float).reshape(-1, len(STEPS))
    data |= {k: ("step", S[:, i], {"long_name": v}) for i, (k, v) in enumerate(STEPS.items())}
    coords = {"time": ("time", t, {"long_name": "time"}),
              "x": ("x", x, {"long_name": "position (nodes)"})}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _write_final(path: Path, ds: xr.Dataset) -> None:
    _atomic(path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4", format=NC_FORMAT))


# -- integrator states ----------------------------------------------------------------------------
@dataclass
class IDAState:
    """An IDA run at an output time (or where it stopped): IDA is restarted from (t, y) there,
    so this is all it needs to go on (checkpointed as it is)."""

    t: float
    y: np.ndarray
    dt: float = 0.0  # the last full internal step: the restart's first step (0: IDA's choice)
    history: list[tuple[float, np.ndarray]] = field(default_factory=list)  # none: a restart
    steps: int = 0
    residual_evaluations: int = 0
    jacobian_evaluations: int = 0
    restarts: int = 0
    seconds: float = 0.0

    def stats(self) -> dict[str, Any]:
        return {k: v for k, v in asdict(self).items() if k not in ("y", "history")}


State = BDF2State | IDAState


def _integrator(st: State) -> str:
    return "ida" if isinstance(st, IDAState) else "bdf2"


def _ida_module() -> Any:
    try:
        return importlib.import_module("softwet.meso.ida")
    except ImportError as err:
        raise ParameterError("integrator", "ida", "'bdf2'", f"softwet.meso.ida: {err}") from err


# -- checkpoints ----------------------------------------------------------------------------------
def _save_checkpoint(path: Path, st: State, seconds: float, next_index: int,
                     records: list, steps: list, config: dict[str, Any], status: str,
                     stopped: str, with_fields: bool) -> None:
    records = records[:next_index]
    rows = np.array([[r[0], *(r[2][k] for k in SCALARS)] for r in records], dtype=float)
    arrays: dict[str, Any] = {
        "integrator": np.array(_integrator(st)), "t": st.t, "y": st.y, "dt": st.dt,
        "hist_t": np.array([h[0] for h in st.history], dtype=float),
        "hist_y": np.array([h[1] for h in st.history], dtype=float).reshape(-1, st.y.size),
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
            f.flush()
            os.fsync(f.fileno())

    _atomic(path, write)


def _load_checkpoint(path: Path, config: dict[str, Any]) -> dict[str, Any]:
    if not path.exists():
        raise ParameterError("resume", os.fspath(path), "an existing checkpoint file")
    with np.load(path, allow_pickle=False) as z:
        ck = {k: z[k] for k in z.files}
    old, new = json.loads(str(ck["config"])), json.loads(json.dumps(config, sort_keys=True))
    diff = [k for k in sorted(old.keys() | new.keys()) if old.get(k) != new.get(k)]
    if diff:
        def show(v: Any) -> Any:
            return "[...]" if isinstance(v, list) else v

        value = tuple(show(new.get(k)) for k in diff)
        raise ParameterError(", ".join(diff), value[0] if len(value) == 1 else value,
                             ", ".join(f"{k} = {show(old.get(k))!r}" for k in diff)
                             + f" as in the checkpoint {os.fspath(path)}",
                             "resume with the parameters of the interrupted run")
    counters = {k: v for k, v in json.loads(str(ck["counters"])).items() if k not in ("t", "dt")}
    history = [(float(t), y.copy()) for t, y in zip(ck["hist_t"], ck["hist_y"], strict=True)]
    ck["integrator"] = str(ck.get("integrator", "bdf2"))  # older checkpoints: BDF2 only
    cls = IDAState if ck["integrator"] == "ida" else BDF2State
    ck["state"] = cls(float(ck["t"]), ck["y"].copy(), float(ck["dt"]), history, **counters)
    return ck


def _rows_to_records(ck: dict[str, Any], fields: list[dict[str, np.ndarray]]) -> list:
    out = []
    for row, f in zip(ck["rows"], fields, strict=True):
        sc = {k: (int(v) if k in INTEGER else float(v)) for k, v in zip(SCALARS, row[1:],
                                                                         strict=True)}
        out.append((float(row[0]), f, sc))
    return out


# -- the run --------------------------------------------------------------------------------------
@dataclass
class _Run:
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
            _append_nc(self.out, i, st.t, fields, sc)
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
            _save_checkpoint(self.checkpoint, st, seconds, next_index, self.records, steps,
                             self.config, status, stopped, self.out is None)

    def finish(self, stats: dict[str, Any], status: str, stopped: str = "") -> xr.Dataset:
        attrs = {**self.attrs, **netcdf_attrs(stats, "stats_"), "status": status,
                 "stopped": stopped, "energy_increases": self.energy_increases()}
        if self.out is None:
            return _dataset(self.system.x, self.records, self.steps, attrs)
        recs = _read_records(self.out, len(self.records))
        _write_final(self.out, _dataset(self.system.x, recs, self.steps, attrs))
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


def _steady(until_steady: float | None, steps: int, row: tuple[float, ...],
            prev: tuple[float, ...], scale: float) -> bool:
    """|dF/dt| / max(|F|, scale) < until_steady between two step rows (after enough steps)."""
    if until_steady is None or steps < MIN_STEADY_STEPS:
        return False
    return abs(row[1] - prev[1]) / (row[0] - prev[0]) / max(abs(row[1]), scale) < until_steady


def evolve(params: MesoParams | None = None, *, kinetics: Kinetics = KINETICS,
           initial: str = "cap", initial_angle: float | None = None,
           film_height: float | None = None, amplitude: float = 1e-3, seed: int = 0,
           periodic: bool | None = None, length: float | None = None, film_dx: float = 0.5,
           t_end: float | None = None, snapshots: int = 50, times: Any = None,
           out: str | os.PathLike[str] | None = None,
           checkpoint: str | os.PathLike[str] | None = None, checkpoint_every: float = 60.0,
           resume: bool = False, until_steady: float | None = None, integrator: str = "bdf2",
           step: StepOptions = STEP, mesh: MeshOptions = MESH,
           callback: Callable[[float, dict, dict], Any] | None = None,
           progress: Callable[[float, float, float], Any] | None = None,
           **changes: Any) -> xr.Dataset:
    """Integrate the gradient dynamics from an initial condition (see the module docstring).

    ``initial``: 'cap' (``initial_angle`` in deg, default 1.5 theta_Y(lam_inf); below Young's
    angle the drop recedes), 'film' (``film_height`` in units of h_a, default 3, relative
    perturbation ``amplitude``, ``seed``, ``length``, spacing ``film_dx`` h_a; periodic by
    default) or 'substrate'. Parameters as a MesoParams and/or keyword changes
    (``ell_ec=0.05, gamma_SV1=1.0``). ``integrator``: 'bdf2' (our BDF2, the default) or
    'ida' (SUNDIALS IDA). ``callback(t, fields, scalars)`` is called at each snapshot,
    ``progress(t, dt, energy)`` after each accepted (internal) step. Raises EvolveError (an
    IntegrationError) after writing the data so far and a checkpoint when the integration
    fails (IDA gives up, or the BDF2 step size falls below ``step.dt_min``).
    """
    params = (params or MesoParams()).with_(**changes)
    if integrator not in INTEGRATORS:
        raise ParameterError("integrator", integrator, f"one of {', '.join(INTEGRATORS)}")
    if until_steady is not None and not (math.isfinite(until_steady) and until_steady > 0):
        raise ParameterError("until_steady", until_steady, "a finite tolerance > 0")
    if not checkpoint_every > 0:
        raise ParameterError("checkpoint_every", checkpoint_every, "> 0 seconds")
    ida = _ida_module() if integrator == "ida" else None
    ts = output_times(t_end, snapshots, times)
    (x, h, xi, u, period), settings = initial_condition(
        params, initial, initial_angle=initial_angle, film_height=film_height,
        amplitude=amplitude, seed=seed, periodic=periodic, length=length, film_dx=film_dx,
        mesh=mesh)
    system = MesoDynamics(params, x, kinetics, period)
    y0 = system.state(h, xi, u)
    flat = system.free_energy(system.state(np.full_like(x, params.h_a), 0 * x,
                                           params.surface.du_inf * x))
    config = {**params.flat(), "eta": kinetics.eta, "zeta": kinetics.zeta, **settings,
              "times": [float(t) for t in ts]}
    out = Path(out) if out is not None else None
    if checkpoint is None and out is not None:
        checkpoint = out.with_name(out.name + ".ckpt.npz")
    ckpt = Path(checkpoint) if checkpoint is not None else None
    attrs = netcdf_attrs({**config, "times": None, "t_end": float(ts[-1]),
                          "period": period, "until_steady": until_steady})
    attrs |= netcdf_attrs(asdict(step), "step_")
    attrs |= {"kind": "meso_evolve", "integrator": integrator,
              "theta_Y_inf_deg": params.theta_Y_inf, "energy_flat": flat, "n_nodes": x.size,
              "softwet_version": softwet.__version__}
    run = _Run(system, flat, out, ckpt, config, attrs, callback=callback,
               energy_slack=step.energy_slack)
    for p in (out, ckpt):
        if p is not None:
            p.parent.mkdir(parents=True, exist_ok=True)

    st: State
    if resume:
        if ckpt is None:
            raise ParameterError("resume", None, "a checkpoint (or out) path")
        ck = _load_checkpoint(ckpt, config)
        st, k0 = ck["state"], int(ck["next_index"])
        if st.y.size != y0.size:
            raise ParameterError("resume", os.fspath(ckpt), f"a state of {y0.size} unknowns")
        if ida is not None and not isinstance(st, IDAState):  # a bdf2 run goes on with IDA
            st = IDAState(st.t, ida.consistent_state(system, st.y), st.dt)
        elif ida is None and not isinstance(st, BDF2State):  # an IDA run goes on with bdf2
            st = BDF2State(st.t, st.y, st.dt if st.dt > 0 else step.dt0)
        if isinstance(st, BDF2State):
            st.dt = max(st.dt, step.dt_min)
        if out is not None:
            if not out.exists():
                raise ParameterError("resume", os.fspath(out), "the run's existing output file")
            recs = _read_records(out, k0)
            run.records = [(t, {}, sc) for t, _, sc in _rows_to_records(ck, [{}] * k0)]
            _create_nc(out, x, {**attrs, "status": "running"}, recs)
        else:
            fl = [{f: ck["field_" + f][i] for f in FIELDS} for i in range(k0)]
            run.records = _rows_to_records(ck, fl)
        run.steps = [tuple(r) for r in ck["steps"].tolist()]
        if str(ck["status"]) in ("finished", "steady"):  # nothing left to do
            return run.finish(st.stats(), str(ck["status"]), str(ck["stopped"]))
    else:
        st = IDAState(0.0, y0) if ida is not None else BDF2State(0.0, y0, step.dt0)
        k0 = 1
        if out is not None:
            _create_nc(out, x, {**attrs, "status": "running"}, [])
        run.snapshot(st)
        run.step_row(0.0, y0, 0.0)

    all_t = np.concatenate([[0.0], ts])
    if ida is not None:
        assert isinstance(st, IDAState)
        st, k, steady = _run_ida(ida, run, st, k0, all_t, step, progress, until_steady,
                                 checkpoint_every)
    else:
        assert isinstance(st, BDF2State)
        st, k, steady = _run_bdf2(run, st, k0, all_t, step, progress, until_steady,
                                  checkpoint_every)
    status = "steady" if steady else "finished"
    stopped = (f"steady state: |dF/dt| / max(|F|, gamma_LV h_a) < {until_steady:g} at "
               f"t = {st.t:.6g}") if steady else ""
    run.save(st, st.seconds, k, status, stopped)
    return run.finish(st.stats(), status, stopped)


def _run_bdf2(run: _Run, st: BDF2State, k: int, all_t: np.ndarray, step: StepOptions,
              progress: Callable | None, until_steady: float | None,
              checkpoint_every: float) -> tuple[BDF2State, int, bool]:
    """BDF2 over the output times all_t[k:]: one step sequence, checkpoints at any step."""
    system = run.system
    mask = np.ones(system.N, bool)
    mask[system.algebraic] = False
    scale = system.params.surface.gamma_LV * system.params.h_a
    last_save, clock, steady = time.monotonic(), time.perf_counter(), False
    base_seconds = st.seconds

    def seconds() -> float:
        return base_seconds + time.perf_counter() - clock

    def on_step(s: BDF2State) -> bool:
        nonlocal last_save, steady
        prev = run.steps[-1]
        row = run.step_row(s.t, s.y, s.t - s.history[-1][0])
        if progress is not None:
            progress(s.t, row[2], row[1])
        if time.monotonic() - last_save >= checkpoint_every:
            run.save(s, seconds(), k, "running")
            last_save = time.monotonic()
        steady = _steady(until_steady, s.steps, row, prev, scale)
        return steady

    try:
        while k < all_t.size:
            st = bdf2(system, st, float(all_t[k]), step, mask, energy=system.free_energy,
                      on_step=on_step)
            base_seconds, clock = st.seconds, time.perf_counter()
            run.snapshot(st)
            k += 1
            if steady:
                break
            if time.monotonic() - last_save >= checkpoint_every:
                run.save(st, st.seconds, k, "running")
                last_save = time.monotonic()
    except IntegrationError as err:
        raise run.failed(st, k, err) from err
    except KeyboardInterrupt:
        run.save(st, seconds(), k, "interrupted")
        raise
    return st, k, steady


def _run_ida(ida: Any, run: _Run, st: IDAState, k: int, all_t: np.ndarray, step: StepOptions,
             progress: Callable | None, until_steady: float | None,
             checkpoint_every: float) -> tuple[IDAState, int, bool]:
    """IDA from output time to output time, restarted at each from the state there (made
    consistent), so that the run is deterministic at that granularity: checkpoints (of that
    state) only at output times, and a resumed run is the uninterrupted one."""
    system = run.system
    scale = system.params.surface.gamma_LV * system.params.h_a
    max_step = step.dt_max if math.isfinite(step.dt_max) else 0.0
    last_save, steady = time.monotonic(), False
    n_steps = len(run.steps)  # step rows up to st.t
    done = 0  # internal steps of the current segment

    def on_step(t: float, y: np.ndarray) -> bool:
        nonlocal steady, done
        done += 1
        prev = run.steps[-1]
        row = run.step_row(t, y, t - prev[0])
        if progress is not None:
            progress(t, row[2], row[1])
        steady = _steady(until_steady, st.steps + done, row, prev, scale)
        return steady

    try:
        while k < all_t.size:
            t_next, done = float(all_t[k]), 0
            clock = time.perf_counter()
            res = ida.ida_integrate(system, st.y, [st.t, t_next], rtol=step.rtol,
                                    atol=step.atol, max_step=max_step,
                                    first_step=min(st.dt, t_next - st.t) if st.dt > 0 else 0.0,
                                    on_step=on_step)
            y = ida.consistent_state(system, res.y_final)
            run.steps[-1] = run.step_values(res.t_final, y, run.steps[-1][2])
            s = res.stats
            st = IDAState(res.t_final, y, res.dt_last, [], st.steps + s["steps"],
                          st.residual_evaluations + s["residual_evaluations"],
                          st.jacobian_evaluations + s["jacobian_evaluations"], st.restarts + 1,
                          st.seconds + time.perf_counter() - clock)
            run.snapshot(st)
            k, n_steps = k + 1, len(run.steps)
            if steady:
                break
            if time.monotonic() - last_save >= checkpoint_every:
                run.save(st, st.seconds, k, "running")
                last_save = time.monotonic()
    except ConvergenceError as err:  # from the last output time: the steps since are dropped
        raise run.failed(st, k, err, n_steps) from err
    except KeyboardInterrupt:
        run.save(st, st.seconds, k, "interrupted", n_steps=n_steps)
        raise
    return st, k, steady
