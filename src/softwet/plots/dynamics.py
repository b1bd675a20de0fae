"""Figures of time-dependent runs (softwet.meso.evolution): space-time plots of the fields
(fig:dynamics (a)-(c)) and the dissipation against time (fig:dynamics (d))."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from softwet.errors import ParameterError
from softwet.plots.meso import save_figure

DISSIPATIONS = {"D_u": (r"$\mathcal{D}_u$", "-"), "D_h": (r"$\mathcal{D}_h$", "--"),
                "D_xi": (r"$\mathcal{D}_\xi$", ":")}
#: attributes that tell runs apart in default legend labels
LABEL_KEYS = ("gamma_SV1", "gamma_SL1", "lam_inf", "ell_ec", "theta_Y0", "eta", "zeta",
              "initial", "initial_angle", "film_height", "volume", "h_a")
N_GRID = 800  # fields are drawn on this many uniform points


def _final_radius(ds: xr.Dataset) -> float:
    r = ds["r"].values[np.isfinite(ds["r"].values)] if "r" in ds else np.empty(0)
    return float(r[-1]) if r.size else math.nan


def _log_edges(t: np.ndarray) -> np.ndarray:
    """Cell edges of positive, increasing times on a log axis (geometric midpoints)."""
    if t.size == 1:
        return np.array([t[0] / 2, t[0] * 2])
    mid = np.sqrt(t[1:] * t[:-1])
    return np.concatenate([[t[0] ** 2 / mid[0]], mid, [t[-1] ** 2 / mid[-1]]])


def plot_kymograph(ds: xr.Dataset, path: str | os.PathLike[str] | None = None) -> Figure:
    """Space-time plots of h (a), xi (b) and u - (lam_inf - 1) X with X = x - u (c).

    The last term removes the prestretch u'_inf x = (lam_inf - 1) X in Lagrangian terms. Time is
    on a log axis (t = 0 left out); lengths are in units of the final drop half-width r when the
    run ends with one drop (shown on ``|x| < 1.5 r``), otherwise as they are.
    """
    keep = ds["time"].values > 0
    if not keep.any():
        raise ParameterError("run", "no snapshot at t > 0", "a run with output times > 0")
    t = ds["time"].values[keep]
    x = ds["x"].values
    lam = float(ds.attrs.get("lam_inf", 1.0))
    r = _final_radius(ds)
    scale = r if math.isfinite(r) and r > 0 else 1.0
    lo, hi = (max(x[0], -1.5 * r), min(x[-1], 1.5 * r)) if scale == r else (x[0], x[-1])
    grid = np.linspace(lo, hi, N_GRID)
    h, xi, u = (ds[k].values[keep] for k in ("h", "xi", "u"))
    panels = [(h, r"$h$", "viridis", False), (xi, r"$\xi$", "RdBu_r", True),
              (u - (lam - 1) * (x - u), r"$u-(\lambda_\infty-1)X$", "PuOr_r", True)]
    fig = Figure(figsize=(13.0, 3.6), layout="constrained")
    fig.get_layout_engine().set(wspace=0.08)
    axes = fig.subplots(1, 3, sharey=True)
    xe = np.linspace(lo, hi, N_GRID + 1) / scale
    te = _log_edges(t)
    unit = "/r" if scale == r else ""
    for ax, (v, label, cmap, signed), tag in zip(axes, panels, "abc", strict=True):
        z = np.array([np.interp(grid, x, row) for row in v]) / scale
        m = float(np.abs(z).max()) or 1.0
        norm = Normalize(-m, m) if signed else Normalize(float(z.min()), float(z.max()))
        im = ax.pcolormesh(xe, te, z, cmap=cmap, norm=norm, rasterized=True)
        fig.colorbar(im, ax=ax, label=label + (f"${unit}$" if unit else ""))
        ax.set_yscale("log")
        ax.set_xlabel(rf"$x{unit}$")
        ax.set_title(f"({tag}) {label}", fontsize=10, loc="left")
    axes[0].set_ylabel(r"$t$")
    if path is not None:
        save_figure(fig, path)
    return fig


def _labels(datasets: Sequence[xr.Dataset]) -> list[str]:
    """The attributes in which the runs differ, or 'run i'."""
    keys = [k for k in LABEL_KEYS
            if len({str(ds.attrs.get(k)) for ds in datasets}) > 1]
    if not keys:
        return [f"run {i + 1}" for i in range(len(datasets))]

    def fmt(v: object) -> str:
        return f"{v:.4g}" if isinstance(v, float | np.floating) else str(v)

    return [", ".join(f"{k} = {fmt(ds.attrs.get(k))}" for k in keys) for ds in datasets]


def plot_dissipation(datasets: Sequence[xr.Dataset], labels: Sequence[str] | None = None,
                     path: str | os.PathLike[str] | None = None,
                     which: Sequence[str] = ("D_u",)) -> Figure:
    """Dissipations (default D_u, fig:dynamics (d)) against time on log-log axes.

    One colour per run, one line style per dissipation; non-positive values are left out.
    Default labels name the parameters in which the runs differ.
    """
    bad = [w for w in which if w not in DISSIPATIONS]
    if bad or not which:
        raise ParameterError("which", ",".join(bad) or "(none)",
                             f"some of {', '.join(DISSIPATIONS)}")
    labels = list(labels) if labels is not None else _labels(datasets)
    if len(labels) != len(datasets):
        raise ParameterError("labels", len(labels), f"{len(datasets)} labels, one per run")
    fig = Figure(figsize=(5.2, 3.8), layout="constrained")
    ax = fig.subplots()
    for i, (ds, label) in enumerate(zip(datasets, labels, strict=True)):
        t = ds["time"].values
        for w in which:
            sym, ls = DISSIPATIONS[w]
            d = ds[w].values
            ok = (t > 0) & (d > 0) & np.isfinite(d)
            name = label if len(which) == 1 else f"{sym}, {label}"
            ax.plot(t[ok], d[ok], color=f"C{i}", ls=ls, lw=1.4, label=name)
    ax.set(xscale="log", yscale="log", xlabel=r"$t$",
           ylabel=DISSIPATIONS[which[0]][0] if len(which) == 1 else "dissipation")
    ax.legend(frameon=False, fontsize=8)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_coarsening(ds: xr.Dataset, path: str | os.PathLike[str] | None = None) -> Figure:
    """Number of drops and mean drop size against time (dewetting and coarsening of a film)."""
    t, n, size = ds["time"].values, ds["n_drops"].values, ds["mean_drop_size"].values
    ok = (t > 0) & (n > 0)
    fig = Figure(figsize=(8.0, 3.2), layout="constrained")
    a, b = fig.subplots(1, 2)
    a.plot(t[ok], n[ok], "o-", ms=3)
    a.set(xscale="log", yscale="log", xlabel=r"$t$", ylabel="number of drops")
    b.plot(t[ok], size[ok], "o-", ms=3, color="C1")
    b.set(xscale="log", yscale="log", xlabel=r"$t$", ylabel="mean drop size")
    if path is not None:
        save_figure(fig, path)
    return fig
