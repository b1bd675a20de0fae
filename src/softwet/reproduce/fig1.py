"""fig:sinking: drops at theta_L ~ 42, 32, 22 deg on ever softer substrates, both models.

theta_Y^0 = 48.19 deg, gamma_SV^1 = gamma_SL^1 = gamma_SL^0, lam_inf = 1 (claims.md table and
item 13). Each drop is an equilibrium at the ell_ec where theta_L hits the target, found by
root finding in log ell_ec (softwet.reproduce.tasks: macro_at_angle / meso_at_angle). The
brackets and first guesses were measured: NH theta_L = 42, 32, 22 deg near ell_ec = 0.3, 2, 25
R; meso near 0.22, 0.66, 2.8 r.

The meso drops use the default h_a = 5e-4. Their fronts are steep (|h'| = 2 to 3.5), and the
contact-line spacing follows the slope (softwet.meso.mesh); halving all spacings moves theta_L by
< 1e-3 deg over ell_ec = 0.05 .. 30 (docs/meso.md).

Checks: the angles reached, and the sinking. The ridge height above the far field (xi at the
tip) is not monotone: it peaks near ell_ec / r ~ 1 and falls in the soft limit, in both models,
because the substrate under the whole drop subsides. The monotone measure of "the drop sinks
into the substrate" is the depth of the drop's base below its ridge tips, xi_tip - xi(0).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from softwet.reproduce.base import THETA_Y0_SINKING, Figure, surface_kwargs

NAME = "fig1"
TARGETS = (42.0, 32.0, 22.0)
#: (ell_lo, ell_hi, first guess) per target: NH in units of R, meso in units of r
NH_BRACKETS = {42.0: (0.05, 2.0, 0.3), 32.0: (0.5, 10.0, 2.0), 22.0: (5.0, 100.0, 25.0)}
MESO_BRACKETS = {42.0: (0.1, 0.5, 0.22), 32.0: (0.3, 2.0, 0.66), 22.0: (1.0, 6.0, 2.8)}
#: |theta_L - target| allowed (deg): the root finder's tolerance is below it
ANGLE_TOL = {False: 0.1, True: 1.0}
SEARCH_TOL = {False: {"nh": 0.05, "meso": 0.05}, True: {"nh": 0.2, "meso": 0.2}}


def case_name(model: str, target: float, quick: bool) -> str:
    return f"{NAME}_{model}_theta{target:g}" + ("_quick" if quick else "")


def cases(quick: bool) -> list[Any]:
    """Three NH and three meso drops, selected by their liquid angle (fig:sinking)."""
    from softwet.sweep import Case

    kw = surface_kwargs(1.0, 1.0, THETA_Y0_SINKING)
    nh_levels = {"levels": 5, "ell_resolution": 0.0} if quick else {"levels": 13,
                                                                    "ell_resolution": 500.0}
    out = []
    for target in TARGETS:
        lo, hi, start = NH_BRACKETS[target]
        out.append(Case(case_name("nh", target, quick), "softwet.reproduce.tasks:macro_at_angle",
                        {"theta": target, "ell_lo": lo, "ell_hi": hi, "ell_start": start,
                         "tol_deg": SEARCH_TOL[quick]["nh"], **nh_levels, **kw}))
        lo, hi, start = MESO_BRACKETS[target]
        out.append(Case(case_name("meso", target, quick), "softwet.reproduce.tasks:meso_at_angle",
                        {"theta": target, "ell_lo": lo, "ell_hi": hi, "ell_start": start,
                         "tol_deg": SEARCH_TOL[quick]["meso"], **kw}))
    return out


def nh_profile(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Deformed NH surface (x, y = xi) over the whole drop, the half domain mirrored."""
    x, xi = np.asarray(ds["x"].values, float), np.asarray(ds["xi"].values, float)
    if not int(ds.attrs.get("full_domain", 0)):
        x, xi = np.concatenate([-x[::-1], x]), np.concatenate([xi[::-1], xi])
    order = np.argsort(x, kind="stable")
    return x[order], xi[order]


def sink_depth(x: np.ndarray, xi: np.ndarray, ridge: float) -> float:
    """Ridge tip height minus the substrate height under the drop's centre (fig:sinking)."""
    return float(ridge - xi[np.argmin(np.abs(x))])


def _summary(model: str, ds: xr.Dataset) -> dict[str, float]:
    if model == "nh":
        x, xi = nh_profile(ds)
    else:
        x, xi = np.asarray(ds["x"].values, float), np.asarray(ds["xi"].values, float)
    s = {k: float(ds[k]) for k in ("theta_L_deg", "r", "ell_ec_over_r", "ridge_height")}
    s["ell_ec"] = float(ds.attrs["ell_ec"])
    s["sink_depth"] = sink_depth(x, xi, s["ridge_height"])
    return s


def _cap(r: float, y0: float, theta_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """The drop's circular cap through (+-r, y0) at angle theta_L (fig:sinking top row: the NH
    result holds the contact point and theta_L, the cap is the Laplace arc through them)."""
    th = math.radians(theta_deg)
    rho = r / math.sin(th)
    phi = np.linspace(-th, th, 201)
    return rho * np.sin(phi), y0 + rho * (np.cos(phi) - math.cos(th))


def _draw_nh(ax: Any, ds: xr.Dataset, s: dict[str, float]) -> None:
    """Top row: deformed reference grids at both contact lines, the surface and the cap."""
    from softwet.plots.meso import LIQUID

    r = s["r"]
    x, xi = nh_profile(ds)
    cx, cy = _cap(r, s["ridge_height"], s["theta_L_deg"])
    ax.fill_between(cx / r, np.interp(cx, x, xi) / r, cy / r, color=LIQUID, alpha=0.2, lw=0)
    ax.plot(cx / r, cy / r, color=LIQUID, lw=1.2)
    gx, gy = np.asarray(ds["grid_x"].values), np.asarray(ds["grid_y"].values)
    for sign in (1.0, -1.0):
        for lx, ly in zip(gx, gy, strict=True):
            ax.plot(sign * lx / r, ly / r, color="k", lw=0.35)
    sel = np.abs(x) <= 2.2 * r
    ax.plot(x[sel] / r, xi[sel] / r, color="k", lw=1.1)


def _draw_meso(ax: Any, ds: xr.Dataset, s: dict[str, float]) -> None:
    """Bottom row: substrate xi (red) and liquid surface h + xi (blue), as fig:sinking (d-f)."""
    from softwet.plots.meso import LIQUID, MESO

    r = s["r"]
    x, h, xi = (np.asarray(ds[k].values, float) for k in ("x", "h", "xi"))
    sel = np.abs(x) <= 2.2 * r
    x, h, xi = x[sel] / r, h[sel] / r, xi[sel] / r
    wet = h > 2 * float(ds.attrs["h_a"]) / r
    ax.fill_between(x, xi, xi + h, where=wet, color=LIQUID, alpha=0.2, lw=0)
    ax.plot(x, xi + h, color=LIQUID, lw=1.2)
    ax.plot(x, xi, color=MESO, lw=1.2)


def _draw(runs: dict[str, dict[float, xr.Dataset]], summ: dict[str, dict[float, dict]],
          path: Path) -> None:
    """2 x 3 panels: NH (a-c) above meso (d-f), stiff to soft from left to right."""
    from matplotlib.figure import Figure as MplFigure

    from softwet.plots.meso import save_figure

    fig = MplFigure(figsize=(11.0, 3.9), layout="constrained")
    axes = fig.subplots(2, len(TARGETS), sharex=True, sharey=True)
    for row, (model, draw) in enumerate((("nh", _draw_nh), ("meso", _draw_meso))):
        for col, target in enumerate(TARGETS):
            ax, s = axes[row, col], summ[model][target]
            draw(ax, runs[model][target], s)
            ax.set_title(f"({'abcdef'[3 * row + col]}) {'NH' if model == 'nh' else 'GD'}: "
                         rf"$\theta_L = {s['theta_L_deg']:.2f}^\circ$, "
                         rf"$\ell_{{\rm ec}}/r = {s['ell_ec_over_r']:.3g}$", fontsize=9, loc="left")
            ax.set_aspect("equal")
    for ax in axes[-1]:
        ax.set_xlabel(r"$x/r$")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$y/r$")
    axes[0, 0].set(xlim=(-2.0, 2.0), ylim=(-0.75, 0.65))
    save_figure(fig, path.with_suffix(".pdf"))


def _dataset(summ: dict[str, dict[float, dict]], runs: dict[str, dict[float, xr.Dataset]],
             quick: bool) -> xr.Dataset:
    """Scalars per drop and the surface profiles (NaN-padded: the meshes differ)."""
    data: dict[str, Any] = {}
    for model in ("nh", "meso"):
        for key in next(iter(summ[model].values())):
            data[f"{model}_{key}"] = ("drop", [summ[model][t][key] for t in TARGETS])
        profiles = []
        for t in TARGETS:
            ds = runs[model][t]
            x, xi = nh_profile(ds) if model == "nh" else (ds["x"].values, ds["xi"].values)
            surf = xi if model == "nh" else xi + ds["h"].values
            profiles.append((np.asarray(x, float), np.asarray(xi, float), np.asarray(surf, float)))
        n = max(p[0].size for p in profiles)
        for k, name in enumerate(("x", "xi", "surface")):
            a = np.full((len(TARGETS), n), np.nan)
            for i, p in enumerate(profiles):
                a[i, : p[k].size] = p[k]
            data[f"{model}_{name}"] = (("drop", f"{model}_node"), a)
    for k in ("grid_x", "grid_y", "grid_X", "grid_Y"):
        data[f"nh_{k}"] = (("drop", "grid_line", "grid_sample"),
                           np.array([runs["nh"][t][k].values for t in TARGETS]))
    ds = xr.Dataset(data, coords={"drop": list(TARGETS)})
    ds.attrs.update(figure="fig:sinking", quick=int(quick), theta_Y0=THETA_Y0_SINKING,
                    meso_h_a=float(runs["meso"][TARGETS[0]].attrs["h_a"]),
                    drop="target liquid angle [deg]",
                    surface="NH: the deformed substrate surface; meso: h + xi (liquid surface)")
    return ds


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """fig1.png/.pdf/.nc and the checks of claims.md item 13."""
    from softwet.io.netcdf import write_netcdf

    out_dir = Path(out_dir)
    runs = {m: {t: results.load(case_name(m, t, quick)) for t in TARGETS} for m in ("nh", "meso")}
    summ = {m: {t: _summary(m, ds) for t, ds in v.items()} for m, v in runs.items()}
    tol = ANGLE_TOL[quick]
    checks: dict[str, Any] = {"angle_tol_deg": tol}
    for model, by_target in summ.items():
        for t, s in by_target.items():
            checks |= {f"{model}_theta{t:g}": s["theta_L_deg"],
                       f"{model}_theta{t:g}_ell_over_r": s["ell_ec_over_r"],
                       f"{model}_theta{t:g}_ridge_height": s["ridge_height"],
                       f"{model}_theta{t:g}_sink_depth": s["sink_depth"]}
        theta = [by_target[t]["theta_L_deg"] for t in TARGETS]
        ell = [by_target[t]["ell_ec_over_r"] for t in TARGETS]
        ridge = [by_target[t]["ridge_height"] for t in TARGETS]
        depth = [by_target[t]["sink_depth"] for t in TARGETS]
        checks |= {f"{model}_angles_reached": all(abs(a - t) < tol for a, t in
                                                  zip(theta, TARGETS, strict=True)),
                   f"{model}_softens": bool(np.all(np.diff(ell) > 0)),
                   f"{model}_sinks": bool(np.all(np.diff(depth) > 0)),
                   f"{model}_ridge_grows_42_to_32": bool(ridge[1] > ridge[0]),
                   f"{model}_ridge_monotone": bool(np.all(np.diff(ridge) > 0))}
    _draw(runs, summ, out_dir / f"{NAME}.pdf")
    write_netcdf(_dataset(summ, runs, quick), out_dir / f"{NAME}.nc")
    return checks


FIGURE = Figure(NAME, cases, make)
