"""fig:dynamics: spreading drops of the mesoscopic gradient dynamics (eq:graddyn1 .. eq:graddyn3).

A cap at 1.5 theta_Y(lam_inf) spreads on the prestretched substrate (ell_ec = 0.05, lam_inf =
1.2, h_a = 2e-3, examples/spreading.py) for the three asymmetries. Panels (a)-(c): space-time
plots of h, xi and u - (lam_inf - 1) X for gamma_SV^1 > gamma_SL^1, lengths in units of the
final r; (d): D_u(t) for the three ratios. Checks (claims.md item 12): int D_u dt per ratio and
its ordering (largest for gamma_SV^1 = 3 gamma_SL^1, smallest for the symmetric case), the end
angle against the equilibrium solver (within 0.01 deg in full runs; quick runs stop at t = 100,
before the end state, and only report it) and the conservation of the liquid volume.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.colors import Normalize
from matplotlib.figure import Figure as MplFigure

from softwet.meso.diagnostics import dissipated
from softwet.reproduce.base import RATIOS, Figure, ratio_tag
from softwet.reproduce.fig6 import nc_tag

TASK = "softwet.reproduce.tasks:meso_spreading"
#: the end state must match the equilibrium to this (deg) in full runs
THETA_END_TOL = 0.01
#: the kymographs show the strongly asymmetric case gamma_SV^1 > gamma_SL^1
KYMO_RATIO = 3.0
N_GRID = 600


def case_name(ratio: float) -> str:
    """The run of one ratio (only fig7 uses it)."""
    return f"fig7-spread-{ratio_tag(ratio)}"


def cases(quick: bool) -> list[Any]:
    """One spreading run per ratio (quick: t_end = 100 instead of 1e4)."""
    from softwet.sweep import Case

    return [Case(case_name(r), TASK, {"ratio": r, "quick": quick}) for r in RATIOS]


def u_rel(ds: xr.Dataset) -> np.ndarray:
    """u - (lam_inf - 1) X with X = x - u, as in softwet.plots.plot_kymograph."""
    lam = float(ds.attrs["lam_inf"])
    x, u = ds["x"].values, ds["u"].values
    return u - (lam - 1.0) * (x - u)


def final_radius(ds: xr.Dataset) -> float:
    r = ds["r"].values
    r = r[np.isfinite(r)]
    return float(r[-1]) if r.size else 1.0


def _log_edges(t: np.ndarray) -> np.ndarray:
    mid = np.sqrt(t[1:] * t[:-1])
    return np.concatenate([[t[0] ** 2 / mid[0]], mid, [t[-1] ** 2 / mid[-1]]])


def plot_dynamics(runs: dict[float, xr.Dataset], path: Path | None = None) -> MplFigure:
    """Kymographs (a)-(c) of the KYMO_RATIO run and D_u(t) of all runs (d)."""
    ds = runs[KYMO_RATIO]
    keep = ds["time"].values > 0
    t = ds["time"].values[keep]
    x = ds["x"].values
    r = final_radius(ds)
    grid = np.linspace(max(x[0], -1.5 * r), min(x[-1], 1.5 * r), N_GRID)
    fields = [(ds["h"].values[keep], r"$h/r$", "viridis", False),
              (ds["xi"].values[keep], r"$\xi/r$", "RdBu_r", True),
              (u_rel(ds)[keep], r"$[u-(\lambda_\infty-1)X]/r$", "PuOr_r", True)]
    fig = MplFigure(figsize=(13.0, 3.4), layout="constrained")
    axes = fig.subplots(1, 4, width_ratios=[1, 1, 1, 1.1])
    xe = np.linspace(grid[0], grid[-1], N_GRID + 1) / r
    for ax, (v, label, cmap, signed), tag in zip(axes[:3], fields, "abc", strict=True):
        z = np.array([np.interp(grid, x, row) for row in v]) / r
        m = float(np.abs(z).max()) or 1.0
        norm = Normalize(-m, m) if signed else Normalize(float(z.min()), float(z.max()))
        im = ax.pcolormesh(xe, _log_edges(t), z, cmap=cmap, norm=norm, rasterized=True)
        fig.colorbar(im, ax=ax, label=label)
        ax.set(yscale="log", xlabel=r"$x/r$")
        ax.set_title(f"({tag})", fontsize=10, loc="left")
    axes[0].set_ylabel(r"$t$")
    ax = axes[3]
    for i, (ratio, run) in enumerate(runs.items()):
        tt, d = run["time"].values, run["D_u"].values
        ok = (tt > 0) & (d > 0)
        label = {1 / 3: "1/3", 1.0: "1", 3.0: "3"}.get(ratio, f"{ratio:g}")
        ax.plot(tt[ok], d[ok], color=f"C{i}", lw=1.4,
                label=rf"$\gamma^1_{{SV}}/\gamma^1_{{SL}} = {label}$")
    ax.set(xscale="log", yscale="log", xlabel=r"$t$", ylabel=r"$\mathcal{D}_u$")
    ax.set_title("(d)", fontsize=10, loc="left")
    ax.legend(frameon=False, fontsize=8)
    if path is not None:
        from softwet.plots.meso import save_figure

        save_figure(fig, path)
    return fig


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """fig:dynamics: figure, the runs' time series and ratio-3 fields (NetCDF), the checks."""
    from softwet.io.netcdf import netcdf_attrs, write_netcdf

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = {ratio: results.load(case_name(ratio)) for ratio in RATIOS}
    checks: dict[str, Any] = {}
    data: dict[str, Any] = {}
    integral = {}
    for ratio, ds in runs.items():
        tag, nt = ratio_tag(ratio), nc_tag(ratio)
        t, D = ds["time"].values, ds["D_u"].values
        integral[ratio] = dissipated(ds)
        V = ds["volume"].values
        th_end, th_eq = float(ds["theta_L_deg"].values[-1]), float(ds.attrs["theta_L_eq"])
        checks |= {f"int_D_u_{tag}": integral[ratio], f"max_D_u_{tag}": float(D.max()),
                   f"theta_L_end_{tag}": th_end, f"theta_L_eq_{tag}": th_eq,
                   f"theta_L_end_minus_eq_{tag}": th_end - th_eq,
                   f"volume_rel_change_{tag}": float(np.abs(V - V[0]).max() / V[0]),
                   f"ell_ec_over_r_{tag}": float(ds.attrs["ell_ec"]) / final_radius(ds),
                   f"t_end_{tag}": float(t[-1])}
        for k in ("D_u", "D_h", "D_xi", "theta_L_deg", "r", "volume", "energy"):
            data[f"{k}_{nt}"] = (f"time_{nt}", ds[k].values)
        data[f"time_{nt}"] = (f"time_{nt}", t)
    lo, sym, hi = (integral[r] for r in RATIOS)
    checks["D_u_largest_for_gamma_SV1_gt_gamma_SL1"] = hi > max(lo, sym)
    checks["D_u_smallest_for_symmetric"] = sym < min(lo, hi)
    if not quick:
        checks["theta_L_end_at_equilibrium"] = all(
            abs(checks[f"theta_L_end_minus_eq_{ratio_tag(r)}"]) < THETA_END_TOL for r in RATIOS)
    kymo = runs[KYMO_RATIO]
    nt = nc_tag(KYMO_RATIO)
    for k, v in (("h", kymo["h"].values), ("xi", kymo["xi"].values), ("u_rel", u_rel(kymo))):
        data[f"kymo_{k}"] = ((f"time_{nt}", "x"), v)
    data["x"] = ("x", kymo["x"].values)
    plot_dynamics(runs, out_dir / "fig7.pdf")  # the PDF and a PNG
    attrs = netcdf_attrs({"kymograph_ratio": KYMO_RATIO, "quick": quick,
                          **{k: kymo.attrs[k] for k in ("ell_ec", "lam_inf", "h_a")}, **checks})
    write_netcdf(xr.Dataset(data, attrs=attrs), out_dir / "fig7.nc")
    return checks


FIGURE = Figure("fig7", cases, make)
