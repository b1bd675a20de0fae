"""Figures of neo-Hookean (macroscopic) results: the deformed substrate near the contact line with
the surface profiles (cf. fig:tangential top row and fig:deformations), and theta_L along a
stiffness chain (cf. fig:transition).

Both take the Datasets of ``MacroEquilibrium.to_xarray()`` / ``MacroChain.to_xarray()``, also
when read back from NetCDF, so a figure can be redrawn without solving again.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from softwet.plots.meso import LIQUID, save_figure

MACRO = "C0"  # the paper draws the macroscopic (neo-Hookean) model in blue
SUBSTRATE = "0.9"


def _contact_point(ds: xr.Dataset) -> tuple[float, float]:
    """Current position of the reference contact point (X, Y) = (1, 0) in the deformed grid."""
    X, Y = ds["grid_X"].values, ds["grid_Y"].values
    top = np.abs(Y) < 1e-12
    if not top.any():  # no sample on the surface: fall back to the highest samples
        top = Y >= Y.max() - 1e-12
    i = np.unravel_index(np.argmin(np.where(top, np.abs(X - 1.0), np.inf)), X.shape)
    return float(ds["grid_x"].values[i]), float(ds["grid_y"].values[i])


def _surface_line(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The deformed grid line Y = 0 (the substrate surface) as reference X, current x and y."""
    Y = ds["grid_Y"].values
    k = int(np.argmax(np.all(np.abs(Y) < 1e-12, axis=1)))
    if not np.all(np.abs(Y[k]) < 1e-12):
        k = int(np.argmax(Y.max(axis=1)))
    X = ds["grid_X"].values[k]
    order = np.argsort(X)
    return X[order], ds["grid_x"].values[k][order], ds["grid_y"].values[k][order]


def _draw_grid(ax: Any, ds: xr.Dataset) -> None:
    """Deformed reference grid (thin black lines), wetted side shaded, LV interface at theta_L."""
    theta = math.radians(float(ds["theta_L_deg"]))
    gx, gy = ds["grid_x"].values, ds["grid_y"].values
    xc, yc = _contact_point(ds)
    X_s, x_s, y_s = _surface_line(ds)
    # the LV interface leaves the contact point inward (towards the drop centre), at theta_L
    x_end = float(gx.min())
    length = (xc - x_end) / max(math.cos(theta), 0.2)
    lv = np.array([[xc, yc], [xc - length * math.cos(theta), yc + length * math.sin(theta)]])
    wet = X_s <= 1.0
    if wet.sum() >= 2:
        poly = np.vstack([np.column_stack([x_s[wet], y_s[wet]])[::-1], lv[1:],
                          [[x_s[wet][0], lv[1, 1]]]])
        ax.fill(poly[:, 0], poly[:, 1], color=LIQUID, alpha=0.2, lw=0)
    for x_line, y_line in zip(gx, gy, strict=True):
        ax.plot(x_line, y_line, color="k", lw=0.4)
    ax.plot(lv[:, 0], lv[:, 1], color=LIQUID, lw=1.5, label="liquid-vapour")
    ax.plot([xc], [yc], "o", color="C3", ms=4, zorder=5, label="contact point")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel=r"$x/R$", ylabel=r"$y/R$")
    ax.set_title(rf"(a) $\theta_L = {math.degrees(theta):.2f}^\circ$, "
                 rf"$\ell_{{\rm ec}}/r = {float(ds['ell_ec_over_r']):.3g}$",
                 fontsize=10, loc="left")
    ax.legend(frameon=False, fontsize=8, loc="lower left")


def _mirrored(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """Profiles ordered along X; a half domain is mirrored (xi, lam even; u_rel odd) to X < 0."""
    X = ds["X"].values
    p = {"X": X, "x": ds["x"].values, "xi": ds["xi"].values, "u_rel": ds["u_rel"].values,
         "lam": ds["lam"].values}
    if not int(ds.attrs.get("full_domain", 0)):
        sign = {"X": -1.0, "x": -1.0, "xi": 1.0, "u_rel": -1.0, "lam": 1.0}
        p = {k: np.concatenate([sign[k] * v[::-1], v]) for k, v in p.items()}
    order = np.argsort(p["X"], kind="stable")
    return {k: v[order] for k, v in p.items()}


def _break_at_contact(X: np.ndarray, *fields: np.ndarray) -> list[np.ndarray]:
    """Insert NaN between the two one-sided samples at |X| = 1, where lam jumps."""
    side = np.abs(X) < 1.0
    cut = np.flatnonzero(side[1:] != side[:-1]) + 1
    return [np.insert(np.asarray(f, dtype=float), cut, np.nan) for f in fields]


def plot_macro_equilibrium(ds: xr.Dataset, path: str | os.PathLike[str] | None = None) -> Figure:
    """Deformed grid at the contact line (a) and xi, u_rel, lam against x / r (b)-(d).

    ``ds`` is ``MacroEquilibrium.to_xarray()`` or that Dataset read back from NetCDF. Lengths in
    the profiles are scaled by the current contact-line position r; a half-domain result is
    mirrored to x < 0 so the whole drop is shown.
    """
    r, lam_inf = float(ds["r"]), float(ds.attrs["lam_inf"])
    p = _mirrored(ds)
    x, xi, u_rel, lam = _break_at_contact(p["X"], p["x"] / r, p["xi"] / r, p["u_rel"] / r,
                                          p["lam"])
    fig = Figure(figsize=(10.0, 5.2), layout="constrained")
    gs = fig.add_gridspec(3, 2, width_ratios=[1.0, 1.25])
    _draw_grid(fig.add_subplot(gs[:, 0]), ds)
    axes = [fig.add_subplot(gs[0, 1])]
    axes += [fig.add_subplot(gs[k, 1], sharex=axes[0]) for k in (1, 2)]
    rows = ((xi, r"$\xi/r$", "(b)"), (u_rel, r"$u_{\rm rel}/r$", "(c)"),
            (lam, r"$\lambda$", "(d)"))
    for ax, (y, label, tag) in zip(axes, rows, strict=True):
        # lam jumps at the nodes (one-sided samples): dots show the samples, the line is broken
        # at the contact line where the jump is physical
        ax.plot(x, y, color=MACRO, lw=1.0 if y is lam else 1.2,
                marker="." if y is lam else None, ms=2.5)
        ax.set_ylabel(label)
        ax.text(0.01, 0.95, tag, transform=ax.transAxes, va="top", fontsize=10)
        for sgn in (-1.0, 1.0):
            ax.axvline(sgn * float(np.interp(1.0, p["X"], p["x"])) / r, color="0.6", lw=0.6,
                       ls=":")
    axes[2].axhline(lam_inf, color="k", ls=":", lw=0.9, label=r"$\lambda_\infty$")
    axes[2].legend(frameon=False, fontsize=8, loc="upper right")
    for ax in axes[:2]:
        ax.tick_params(labelbottom=False)
    axes[2].set_xlabel(r"$x/r$")
    if path is not None:
        save_figure(fig, path)
    return fig


def young_angle_inf(ds: xr.Dataset) -> float:
    """Young's angle (deg) at lam_inf: the recorded variable (softwet.vocabulary)."""
    return float(np.ravel(ds["theta_Y_inf_deg"].values)[0])


def plot_macro_chain(ds: xr.Dataset, path: str | os.PathLike[str] | None = None) -> Figure:
    """theta_L against ell_ec / r along a stiffness chain, with Young's angle at lam_inf dashed.

    The rigid limit (ell_ec -> 0) must approach theta_Y(lam_inf) (claims.md item 1); theta_Y^0
    (at lam = 1) is drawn too when a prestretch makes it differ.
    """
    order = np.argsort(ds["ell_ec_over_r"].values)
    x, theta = ds["ell_ec_over_r"].values[order], ds["theta_L_deg"].values[order]
    fig = Figure(figsize=(4.8, 3.6), layout="constrained")
    ax = fig.subplots()
    ax.plot(x, theta, color=MACRO, ls="none", marker="o", ms=4, mfc="none",
            label=r"$\theta_L$ (neo-Hookean)")
    young = young_angle_inf(ds)
    ax.axhline(young, color="k", ls="--", lw=0.9,
               label=rf"$\theta_Y(\lambda_\infty) = {young:.2f}^\circ$")
    theta0 = ds.attrs.get("theta_Y0")
    if theta0 is not None and abs(float(theta0) - young) > 1e-6:
        ax.axhline(float(theta0), color="0.5", ls="--", lw=0.9,
                   label=rf"$\theta_Y^0 = {float(theta0):.2f}^\circ$")
    ax.set_xscale("log")
    ax.set(xlabel=r"$\ell_{\rm ec}/r$", ylabel=r"$\theta_L$ [deg]")
    ax.legend(frameon=False, fontsize=9)
    if path is not None:
        save_figure(fig, path)
    return fig
