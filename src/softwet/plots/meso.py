"""Figures of mesoscopic results: drop profiles (cf. fig:tangential) and theta_L branches
(cf. fig:transition). Figures are plain ``matplotlib.figure.Figure`` objects rendered with Agg,
so nothing here touches pyplot's global state or the interactive backend.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

if TYPE_CHECKING:
    from softwet.meso.equilibria import MesoEquilibrium

MESO = "C3"  # the paper draws the mesoscopic model in red
LIQUID = "C0"
LABELS = {"ell_ec": r"$\ell_{\rm ec}/r$", "lam_inf": r"$\lambda_\infty$",
          "gamma_SV1": r"$\gamma^1_{SV}/\gamma_{LV}$", "volume": "liquid volume"}
BRANCH_PARAMS = ("ell_ec", "lam_inf", "gamma_SV1", "volume")


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> None:
    """Save to ``path`` (format from its suffix); a ``.pdf`` also gets a PNG next to it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    if path.suffix.lower() == ".pdf":
        fig.savefig(path.with_suffix(".png"), dpi=dpi)


def _profiles(obj: MesoEquilibrium | xr.Dataset) -> dict[str, Any]:
    if isinstance(obj, xr.Dataset):
        a = obj.attrs
        return {"x": obj["x"].values, "h": obj["h"].values, "xi": obj["xi"].values,
                "r": float(obj["r"]), "theta_L": float(obj["theta_L_deg"]),
                "ell_ec": float(a["ell_ec"]), "h_a": float(a["h_a"])}
    return {"x": obj.x, "h": obj.h, "xi": obj.xi, "r": obj.r, "theta_L": obj.theta_L_deg,
            "ell_ec": obj.params.ell_ec, "h_a": obj.params.h_a}


def _draw_drop(ax: Any, x: np.ndarray, surf: np.ndarray, xi: np.ndarray, h: np.ndarray,
               wet: np.ndarray, xlim: tuple[float, float]) -> None:
    """Substrate (grey, below xi), liquid (blue, between xi and h + xi) and both interfaces."""
    sel = (x >= xlim[0]) & (x <= xlim[1])
    lo, hi = min(xi[sel].min(), surf[sel].min()), max(xi[sel].max(), surf[sel].max())
    pad = 0.08 * (hi - lo) + 1e-12
    ylim = (lo - 2 * pad, hi + pad)
    ax.fill_between(x, ylim[0], xi, color="0.85", lw=0)
    ax.fill_between(x, xi, surf, where=wet, color=LIQUID, alpha=0.2, lw=0)
    ax.plot(x, surf, color=LIQUID, lw=1.2, label=r"$h+\xi$")
    ax.plot(x, xi, color=MESO, lw=1.2, label=r"$\xi$")
    ax.set(xlim=xlim, ylim=ylim, xlabel=r"$x/r$")


def plot_equilibrium(res: MesoEquilibrium | xr.Dataset,
                     path: str | os.PathLike[str] | None = None) -> Figure:
    """Profiles h + xi and xi of the whole drop (a) and near its right contact line (b).

    ``res`` is a MesoEquilibrium or its Dataset (``res.to_xarray()`` or a file read back).
    Lengths are scaled by the drop's half-width r; the drop is centred at x = 0.
    """
    p = _profiles(res)
    r = p["r"]
    x, xi, h = p["x"] / r, p["xi"] / r, p["h"] / r
    surf, wet = xi + h, h > 2 * p["h_a"] / r
    ell, h_a = p["ell_ec"] / r, p["h_a"] / r
    fig = Figure(figsize=(9.0, 3.4), layout="constrained")
    ax_a, ax_b = fig.subplots(1, 2, width_ratios=[1.6, 1.0])
    L = min(float(x.max()), max(1.5, 1.0 + 4.0 * ell))
    _draw_drop(ax_a, x, surf, xi, h, wet, (-L, L))
    ax_a.set_ylabel(r"$y/r$")
    ax_a.set_title(rf"(a) $\theta_L = {p['theta_L']:.2f}^\circ$, "
                   rf"$\ell_{{\rm ec}}/r = {ell:.3g}$", fontsize=10, loc="left")
    w = min(max(4.0 * ell, 60.0 * h_a), 0.5)  # zoom: the ridge (~ell_ec) or the core (~h_a)
    _draw_drop(ax_b, x, surf, xi, h, wet, (1.0 - w, 1.0 + w))
    ax_b.set_title("(b) right contact line", fontsize=10, loc="left")
    ax_b.legend(frameon=False, fontsize=9, loc="upper right")
    y0, y1 = ax_b.get_ylim()
    ax_a.add_patch(Rectangle((1.0 - w, y0), 2 * w, y1 - y0, fill=False, ec="0.4", lw=0.7,
                             ls=":"))
    if path is not None:
        save_figure(fig, path)
    return fig


def branch_param(ds: xr.Dataset) -> str:
    """The continuation parameter of a branch Dataset (attribute ``param`` or its variable)."""
    name = ds.attrs.get("param") or ds.attrs.get("continuation_param")
    if name in BRANCH_PARAMS:
        return str(name)
    # volume is always a variable, so it is the parameter only if none of the others is
    return next((n for n in BRANCH_PARAMS[:-1] if n in ds.data_vars), "volume")


def _young_angles(ds: xr.Dataset, param: str) -> np.ndarray | None:
    """Young's angle at the prestretch per point (variable or attribute), if recorded."""
    if "theta_Y_inf_deg" in ds.data_vars:
        return np.broadcast_to(ds["theta_Y_inf_deg"].values, ds["theta_L_deg"].shape)
    if "theta_Y_inf_deg" in ds.attrs:
        return np.full(ds["theta_L_deg"].shape, float(ds.attrs["theta_Y_inf_deg"]))
    return None


def plot_branch(ds: xr.Dataset, path: str | os.PathLike[str] | None = None, *,
                param: str | None = None) -> Figure:
    """theta_L along a branch (cf. fig:transition), with Young's angle at lam_inf dashed.

    Against ell_ec / r on a log axis for an ell_ec branch, otherwise against the parameter.
    """
    param = param or branch_param(ds)
    var = "ell_ec_over_r" if param == "ell_ec" else param
    order = np.argsort(ds[var].values)
    x, theta = ds[var].values[order], ds["theta_L_deg"].values[order]
    fig = Figure(figsize=(4.8, 3.6), layout="constrained")
    ax = fig.subplots()
    ax.plot(x, theta, color=MESO, lw=1.5, marker=".", ms=3, label=r"$\theta_L$")
    young = _young_angles(ds, param)
    if young is not None:
        young = young[order]
        if np.ptp(young) < 1e-9:
            ax.axhline(young[0], color="k", ls="--", lw=0.9, label=r"$\theta_Y(\lambda_\infty)$")
        else:
            ax.plot(x, young, color="k", ls="--", lw=0.9, label=r"$\theta_Y(\lambda_\infty)$")
    if param == "ell_ec":
        ax.set_xscale("log")
    ax.set(xlabel=LABELS[param], ylabel=r"$\theta_L$ [deg]")
    ax.legend(frameon=False, fontsize=9)
    if path is not None:
        save_figure(fig, path)
    return fig
