"""The figure of a fit: each data set against the fitted model, with its normalised residuals.

Drawn from a FitResult alone (also one read back with softwet.fit.load), in the style of
softwet.plots (a plain matplotlib Figure, no pyplot state).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from softwet.plots.macro import MACRO
from softwet.plots.meso import LIQUID, MESO, save_figure

if TYPE_CHECKING:
    from softwet.fit.core import FitResult


def _young_curve(res: FitResult, lam: np.ndarray) -> np.ndarray | None:
    """theta_Y(lam_inf) (eq:Young, the rigid limit) at the estimates, for the mesoscopic model."""
    if res.model != "meso":
        return None
    from softwet.meso import MesoParams

    p = MesoParams().with_(**{**res.known, **dict(zip(res.names, res.estimate, strict=True))})
    try:
        return np.array([p.with_(lam_inf=float(v)).theta_Y_inf_deg for v in lam])
    except ValueError:  # a prestretch outside the partial-wetting range: no curve
        return None


def plot_fit(res: FitResult, path: str | os.PathLike[str] | None = None) -> Figure:
    """Data (error bars: sigma) against the fitted model (top) and residuals / sigma (bottom),
    one column per data set; the title gives the estimates with their standard errors."""
    n = len(res.data)
    fig = Figure(figsize=(4.2 * n, 4.6), layout="constrained")
    axes = fig.subplots(2, n, squeeze=False, height_ratios=[2.2, 1.0], sharex="col")
    color = MESO if res.model == "meso" else MACRO
    for j, d in enumerate(res.data):
        top, bot = axes[0, j], axes[1, j]
        cols = d["columns"]
        pred, sig = np.asarray(d["predictions"]), np.asarray(d["sigma"])
        if d["kind"] == "angles":
            x = np.asarray(cols["lam_inf"])
            y = np.asarray(cols["theta_L"])
            o = np.argsort(x)
            top.errorbar(x, y, sig, fmt="o", color="k", ms=4, label="data")
            top.plot(x[o], pred[o], "-", color=color, label=f"fit ({res.model})")
            lam = np.linspace(x.min(), x.max(), 50)
            young = _young_curve(res, lam)
            if young is not None:
                top.plot(lam, young, ":", color="0.4", label=r"$\theta_Y(\lambda_\infty)$")
            top.set_ylabel(r"$\theta_L$ [deg]")
            bot.set_xlabel(r"$\lambda_\infty$")
        else:
            x = np.asarray(cols["x"])
            y = np.asarray(cols["xi"])
            m = x.size
            top.errorbar(x, y, sig[:m], fmt="o", color="k", ms=3, label="data")
            curve = res.model_curves.get(d["name"])
            if curve:
                xc = np.asarray(curve["x"])
                if np.all(x < 0):
                    xc = -xc
                top.plot(xc, curve["xi"], "-", color=color, label=f"fit ({res.model})")
            else:
                top.plot(x, pred[:m], "-", color=color, label="fit")
            top.set_ylabel(r"$\xi$ [drop units]")
            bot.set_xlabel(r"$x$ [drop units]")
            y = np.concatenate([y, np.asarray(cols["u"])]) if "u" in cols else y
            x = np.concatenate([x, x]) if "u" in cols else x
            top.set_title(rf"profile at $\lambda_\infty = {d['lam_inf'][0]:g}$", fontsize=10,
                          loc="left")
        r = (pred - y) / sig
        bot.axhline(0, color="0.6", lw=0.8)
        bot.plot(x, r, "o", color=LIQUID, ms=3)
        bot.set_ylabel(r"residual / $\sigma$")
        top.legend(frameon=False, fontsize=8)
    est = ", ".join(f"{k} = {e:.4g} ± {s:.2g}" for k, e, s in
                    zip(res.names, res.estimate, res.stderr, strict=True))
    fig.suptitle(rf"{est};  $\chi^2$ = {res.chi2:.3g} ({res.dof} dof)", fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig


