"""fig:tangential: the substrate near the contact line at theta_L ~ 16 deg, lam_inf = 1.2.

Top row (a-c): the neo-Hookean reference grid (straight lines in the reference state) deformed,
with the liquid-vapour interface drawn from the contact point at theta_L; grey lines are the same
grid under the prestretch alone. Bottom row (d-f): the mesoscopic interfaces xi and h + xi and
the undeformed reference; ticks mark material points (X = x - u) and where the prestretch alone
would put them, so their offset is u - (lam_inf - 1) X. The cases are fig6's (shared); checks:
theta_L reached in both models, ell_ec / r of each, and the sign of the horizontal displacement
at the contact line per ratio (claims.md item 7).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure as MplFigure

from softwet.reproduce.base import RATIOS, THETA_COMPARE, Figure, ratio_tag
from softwet.reproduce.fig6 import (
    MESO_COLOUR,
    MESO_TOL,
    NH_COLOUR,
    NH_TOL,
    case_names,
    comparison_cases,
    contact,
    nc_tag,
    sign_checks,
)

LAM_INF = 1.2
LIQUID = "C0"
#: half-width (units of r) of the meso window around the contact line, like the NH grid's
HALF = 0.3
N_TICKS = 13


def cases(quick: bool) -> list[Any]:
    """fig6's cases (the same names, tasks and kwargs, so they run once)."""
    return comparison_cases(LAM_INF, quick)


def _contact_point(ds: xr.Dataset) -> tuple[float, float]:
    """Current position of the reference contact point (X, Y) = (R, 0) on the deformed grid."""
    X, Y = ds["grid_X"].values, ds["grid_Y"].values
    d = np.where(np.abs(Y) < 1e-12, np.abs(X - 1.0), np.inf)
    i = np.unravel_index(np.argmin(d), X.shape)
    return float(ds["grid_x"].values[i]), float(ds["grid_y"].values[i])


def _surface(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The deformed grid line Y = 0 (the substrate surface): reference X, current x, y."""
    Y = ds["grid_Y"].values
    k = int(np.argmax(np.all(np.abs(Y) < 1e-12, axis=1)))
    return ds["grid_X"].values[k], ds["grid_x"].values[k], ds["grid_y"].values[k]


def draw_nh(ax: Any, ds: xr.Dataset) -> None:
    """Deformed grid (black), prestretch-only grid (grey), liquid at theta_L (blue), in units of r."""
    r, lam = float(ds["r"]), float(ds.attrs["lam_inf"])
    theta = math.radians(float(ds["theta_L_deg"]))
    X, Y = ds["grid_X"].values, ds["grid_Y"].values
    for xl, yl in zip(lam * X / r, Y / lam / r, strict=True):
        ax.plot(xl, yl, color="0.75", lw=0.5)
    for xl, yl in zip(ds["grid_x"].values / r, ds["grid_y"].values / r, strict=True):
        ax.plot(xl, yl, color=NH_COLOUR, lw=0.5)
    xc, yc = (v / r for v in _contact_point(ds))
    Xs, xs, ys = _surface(ds)
    x_left = float(ds["grid_x"].values.min()) / r
    length = (xc - x_left) / math.cos(theta)
    lv = np.array([[xc, yc], [xc - length * math.cos(theta), yc + length * math.sin(theta)]])
    wet = Xs <= 1.0
    poly = np.vstack([np.column_stack([xs[wet] / r, ys[wet] / r]), lv[1:]])
    ax.fill(poly[:, 0], poly[:, 1], color=LIQUID, alpha=0.2, lw=0)
    ax.plot(lv[:, 0], lv[:, 1], color=LIQUID, lw=1.5)
    ax.plot([xc], [yc], "o", color="C1", ms=4, zorder=5)
    ax.set_aspect("equal", adjustable="datalim")


def meso_window(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """Meso fields within HALF r of the contact line, lengths / r."""
    r = float(ds["r"])
    x = ds["x"].values
    sel = np.abs(x / r - 1.0) <= HALF
    return {"x": x[sel] / r, "xi": ds["xi"].values[sel] / r, "h": ds["h"].values[sel] / r,
            "u_rel": ds["u_rel"].values[sel] / r}


def draw_meso(ax: Any, ds: xr.Dataset) -> None:
    """xi (red), h + xi (blue), the reference y = 0 and material-point ticks, in units of r."""
    r, lam = float(ds["r"]), float(ds.attrs["lam_inf"])
    x, xi, h, u = (ds[k].values for k in ("x", "xi", "h", "u"))
    w = meso_window(ds)
    ax.axhline(0.0, color="0.6", lw=0.8, ls="--")
    ax.fill_between(w["x"], w["xi"], w["xi"] + w["h"], where=w["h"] > 2 * float(ds.attrs["h_a"]) / r,
                    color=LIQUID, alpha=0.2, lw=0)
    ax.plot(w["x"], w["xi"] + w["h"], color=LIQUID, lw=1.2, label=r"$h+\xi$")
    ax.plot(w["x"], w["xi"], color=MESO_COLOUR, lw=1.2, label=r"$\xi$")
    # material points: X = x - u is monotone; the prestretch alone puts X at lam_inf X
    X_of_x = x - u
    p = np.linspace(1.0 - 0.9 * HALF, 1.0 + 0.9 * HALF, N_TICKS) * r
    xk = np.interp(p / lam, X_of_x, x)
    tick = 0.02
    for pk, xk_, yk in zip(p / r, xk / r, np.interp(xk, x, xi) / r, strict=True):
        ax.plot([pk, pk], [0.0, -tick], color="0.6", lw=0.8)
        ax.plot([xk_, xk_], [yk, yk - tick], color=MESO_COLOUR, lw=0.8)
    top = float((w["xi"] + w["h"]).max())
    ax.set(xlim=(1.0 - HALF, 1.0 + HALF), ylim=(float(w["xi"].min()) - 2 * tick, top + tick))
    ax.set_aspect("equal", adjustable="box")


def plot_tangential(results: Any, path: Path | None = None) -> MplFigure:
    """2 x 3 panels: NH grids (a-c), meso interfaces (d-f); columns the three ratios."""
    fig = MplFigure(figsize=(12.0, 5.8), layout="constrained")
    axes = fig.subplots(2, 3, height_ratios=[1.7, 1.0])
    for j, ratio in enumerate(RATIOS):
        nh_name, meso_name = case_names(ratio, LAM_INF)
        nh, meso = results.load(nh_name), results.load(meso_name)
        draw_nh(axes[0, j], nh)
        draw_meso(axes[1, j], meso)
        label = {0: r"\frac{1}{3}\,", 1: "", 2: r"3\,"}[j]
        axes[0, j].set_title(
            rf"({'abc'[j]}) $\gamma^1_{{SV}} = {label}\gamma^1_{{SL}}$, neo-Hookean, "
            rf"$\theta_L = {float(nh['theta_L_deg']):.2f}^\circ$, "
            rf"$\ell_{{\rm ec}}/r = {float(nh['ell_ec_over_r']):.3g}$", fontsize=9, loc="left")
        axes[1, j].set_title(
            rf"({'def'[j]}) mesoscopic, $\theta_L = {float(meso['theta_L_deg']):.2f}^\circ$, "
            rf"$\ell_{{\rm ec}}/r = {float(meso['ell_ec_over_r']):.3g}$", fontsize=9, loc="left")
        for ax in axes[:, j]:
            ax.set_xlabel(r"$x/r$")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$y/r$")
    axes[1, 0].legend(frameon=False, fontsize=8, loc="upper right")
    fig.suptitle(rf"$\lambda_\infty = {LAM_INF:g}$, $\theta_L \approx {THETA_COMPARE:g}^\circ$",
                 fontsize=10)
    if path is not None:
        from softwet.plots.meso import save_figure

        save_figure(fig, path)
    return fig


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """fig:tangential: figure, the plotted lines (NetCDF) and the checks."""
    from softwet.io.netcdf import netcdf_attrs, write_netcdf

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    checks: dict[str, Any] = {}
    data: dict[str, Any] = {}
    u_cl: dict[str, dict[float, float]] = {"nh": {}, "meso": {}}
    for ratio in RATIOS:
        tag, t = ratio_tag(ratio), nc_tag(ratio)
        nh_name, meso_name = case_names(ratio, LAM_INF)
        nh, meso = results.load(nh_name), results.load(meso_name)
        for model, v, tol in (("nh", contact(nh), NH_TOL), ("meso", contact(meso), MESO_TOL)):
            checks |= {f"{model}_theta_L_{tag}": v["theta_L"],
                       f"{model}_theta_reached_{tag}": abs(v["theta_L"] - THETA_COMPARE) < tol,
                       f"{model}_ell_ec_over_r_{tag}": v["ell_ec_over_r"],
                       f"{model}_u_rel_cl_over_r_{tag}": v["u_cl"]}
            u_cl[model][ratio] = v["u_cl"]
        r = float(nh["r"])
        for k in ("grid_x", "grid_y"):
            data[f"nh_{k}_{t}"] = ((f"grid_line_{t}", f"grid_sample_{t}"), nh[k].values / r)
        for k, v in meso_window(meso).items():
            data[f"meso_{k}_{t}"] = (f"meso_node_{t}", v)
    for model in ("nh", "meso"):
        checks |= sign_checks(model, u_cl[model])
    plot_tangential(results, out_dir / "fig5.pdf")  # the PDF and a PNG
    attrs = netcdf_attrs({"lam_inf": LAM_INF, "theta_compare": THETA_COMPARE,
                          "lengths": "units of r (each model's own)", **checks})
    write_netcdf(xr.Dataset(data, attrs=attrs), out_dir / "fig5.nc")
    return checks


FIGURE = Figure("fig5", cases, make)
