"""Diagnostics of the mesoscopic dynamics: drops in a state, the scalars of a snapshot, and the
energy dissipated over a run.

A *drop* is a maximal connected set of nodes with h > H_PIN h_a = 2 h_a (the contact-line
marker of the equilibrium solver), cyclically on periodic domains; a wet set covering the whole
domain is a film, not a drop.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from softwet.analysis.contact_angle import liquid_angle
from softwet.meso.dynamics import MesoDynamics
from softwet.meso.params import H_PIN, MesoParams


def drops(h: np.ndarray, w: np.ndarray, h_a: float, periodic: bool) -> tuple[int, float, float]:
    """Number of drops (connected sets with h > H_PIN h_a), mean width and mean volume."""
    wet = h > H_PIN * h_a
    if wet.all() or not wet.any():
        return 0, math.nan, math.nan
    prev = np.roll(wet, 1) if periodic else np.concatenate([[False], wet[:-1]])
    n = int(np.sum(wet & ~prev))
    return n, float(w[wet].sum() / n), float(np.dot(w[wet], h[wet] - h_a) / n)


def single_drop_angle(x: np.ndarray, h: np.ndarray, xi: np.ndarray, params: MesoParams,
                       period: float | None) -> tuple[float, float]:
    """theta_L and r of the one drop (a periodic domain is rolled so the drop is inside; a
    radial one, r in [0, L], is mirrored to the section through the axis)."""
    if not params.geom.mirrored:
        x, h, xi = (np.concatenate([-x[:0:-1], x]), np.concatenate([h[:0:-1], h]),
                    np.concatenate([xi[:0:-1], xi]))
    if period is not None:
        wet = h > H_PIN * params.h_a
        start = int(np.flatnonzero(~wet & np.roll(wet, 1))[0])  # first dry node after the drop
        mid = (start + int((~wet).sum()) // 2) % x.size
        idx = (mid + np.arange(x.size)) % x.size
        x, h, xi = x[idx] + period * (idx < mid), h[idx], xi[idx]
    try:
        a = liquid_angle(x, h, xi, params.h_a, params.long_wave, bond=params.bond,
                         geometry=params.geometry)
    except (ValueError, np.linalg.LinAlgError):
        return math.nan, math.nan
    return a["theta_L_deg"], a["r"]


def snapshot_scalars(system: MesoDynamics, y: np.ndarray, flat: float) -> dict[str, float]:
    """The scalar diagnostics of one state (all but dt and steps)."""
    p = system.params
    f = system.fields(y)
    F = system.free_energy(y)
    n, size, vol = drops(f["h"], system.w, p.h_a, system.periodic)
    theta, r = (single_drop_angle(system.x, f["h"], f["xi"], p,
                                   system.period if system.periodic else None)
                if n == 1 else (math.nan, math.nan))
    return {"energy": F - flat, "energy_total": F, "volume": system.volume(y),
            **system.dissipation(y), "xi_integral": system.xi_integral(y), "theta_L_deg": theta,
            "r": r, "n_drops": n, "mean_drop_size": size, "mean_drop_volume": vol}


def dissipated(ds: xr.Dataset, key: str = "D_u") -> float:
    """int D dt over a run: trapezoid in ln t of D t over the log-spaced snapshots, plus [0, t_1].

    The plain trapezoid in t on log-spaced samples overweights each interval's larger end; in
    ln t the integrand D t is smooth over the whole run (fig:dynamics (d), claims.md item 12).
    """
    t, D = ds["time"].values, ds[key].values
    k = t > 0
    return float(np.trapezoid(D[k] * t[k], np.log(t[k])) + t[k][0] * (D[0] + D[k][0]) / 2)
