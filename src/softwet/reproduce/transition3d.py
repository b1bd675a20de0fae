"""Study transition-3d (issue 13): fig:transition for round drops beside the plane ridge.

theta_L against the softness ell_ec / r for the three asymmetries gamma_SV^1 / gamma_SL^1 in
RATIOS and lam_inf in (1, 1.2), both models in both geometries: the plane cases are fig4's
(the same names and work, so a run that shares the output directory with ``softwet reproduce``
computes them once); the axisymmetric ones are the same chain and branch with
``geometry="axisymmetric"`` (an equibiaxial prestretch: area stretch J = lam_inf^2, Young's
angle theta_Y(J), docs/macro.md and docs/meso.md, "Axisymmetric drops").

A round drop's equilibrium can end before the soft limit: with gamma_SV^1 = 3 gamma_SL^1 and
lam_inf = 1.2, Upsilon_SV - Upsilon_SL reaches gamma_LV at the tip and theta_L falls to zero
(the neo-Hookean chain runs ``until_lost`` and stops there, ``lost_at``; the meso branch stops
at the edge of its admissible states, ``stopped``). The checks record where.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from softwet.reproduce import fig4
from softwet.reproduce.base import RATIOS, THETA_Y0, Figure, surface_kwargs

NAME = "transition-3d"
GEOMETRIES = ("plane", "axisymmetric")
LAMS = fig4.LAMS
MODELS = ("nh", "meso")
STYLE = {"plane": {"color": "k"}, "axisymmetric": {"color": "C0"}}


def case_name(geometry: str, ratio: float, lam_inf: float, model: str, quick: bool) -> str:
    """The plane cases are fig4's; the axisymmetric ones are named after this study."""
    if geometry == "plane":
        return fig4.case_name(ratio, lam_inf, model, quick)
    return (f"transition3d_{fig4.tag(ratio, lam_inf)}_axi_{model}"
            + ("_quick" if quick else ""))


def cases(quick: bool) -> list[Any]:
    """fig4's plane chain and branch per panel, and the same around an axis."""
    from softwet.sweep import Case

    plane = {c.name: c for c in fig4.cases(quick)}
    out = []
    for ratio in RATIOS:
        for lam in LAMS:
            for model in MODELS:
                base = plane[fig4.case_name(ratio, lam, model, quick)]
                out.append(base)
                kw = {**base.kwargs, "geometry": "axisymmetric"}
                if model == "nh":
                    kw["until_lost"] = True
                out.append(Case(case_name("axisymmetric", ratio, lam, model, quick), base.task, kw))
    return out


def young(ratio: float, lam_inf: float, geometry: str) -> float:
    """Young's angle at the prestretch's area stretch (lam_inf, or lam_inf^2 around an axis)."""
    from softwet.physics import SurfaceEnergies
    from softwet.physics import geometry as geom

    J_inf = geom(geometry).prestretch(lam_inf)[0]
    return float(SurfaceEnergies(**surface_kwargs(ratio, lam_inf, THETA_Y0)).theta_Y(J_inf))


def _end(ds: xr.Dataset) -> float:
    """The ell_ec where a curve stopped before its requested end (NaN: it did not): the
    chain's first softness without an equilibrium, or the branch's last point."""
    if "lost_at" in ds.attrs:
        return float(ds.attrs["lost_at"])
    if ds.attrs.get("stopped"):
        return float(ds["ell_ec"].values[-1])
    return float("nan")


def _checks(curves: dict[tuple, tuple], runs: dict[tuple, xr.Dataset], quick: bool
            ) -> dict[str, Any]:
    c: dict[str, Any] = {}
    for (geometry, ratio, lam, model), (x, th) in curves.items():
        t = f"{geometry}_{fig4.tag(ratio, lam)}_{model}"
        ty = young(ratio, lam, geometry)
        tol = fig4.RIGID_TOL_NH_QUICK if quick and model == "nh" else fig4.RIGID_TOL
        early = bool(np.isfinite(_end(runs[(geometry, ratio, lam, model)])))
        # the middle of the fall from Young's to the soft-limit angle (NaN if the curve ended
        # before the soft limit: it has no soft-limit angle)
        mid = float("nan") if early else fig4.crossing(x, th, (ty + th[-1]) / 2)
        c |= {f"{t}_theta_Y": ty, f"{t}_rigid_error": th[0] - ty,
              f"{t}_rigid_ok": bool(abs(th[0] - ty) < tol),
              f"{t}_ell_over_r_soft": x[-1], f"{t}_theta_soft": th[-1],
              f"{t}_ended_early": early, f"{t}_mid_log_ell_over_r": mid}
    for ratio in RATIOS:
        for lam in LAMS:
            for model in MODELS:
                (xp, tp) = curves[("plane", ratio, lam, model)]
                (xa, ta) = curves[("axisymmetric", ratio, lam, model)]
                t = f"{fig4.tag(ratio, lam)}_{model}"
                # the geometries at the softest softness both reach
                soft = min(xp[-1], xa[-1])
                c[f"{t}_axi_minus_plane_at_soft"] = fig4.at(xa, ta, soft) - fig4.at(xp, tp, soft)
                c[f"{t}_axi_minus_plane_soft_ell_over_r"] = soft
    c["all_rigid_ok"] = all(v for k, v in c.items() if k.endswith("_rigid_ok"))
    return c


def _draw(curves: dict[tuple, tuple], path: Path) -> None:
    """Two rows (lam_inf 1, 1.2) of three panels (the asymmetries) as fig:transition: NH
    symbols, meso lines; black plane, blue axisymmetric; dotted: Young's angle of each."""
    from matplotlib.figure import Figure as MplFigure

    from softwet.plots.meso import save_figure

    fig = MplFigure(figsize=(11.0, 6.4), layout="constrained")
    axes = fig.subplots(len(LAMS), len(RATIOS), sharex=True, sharey=True)
    for i, lam in enumerate(LAMS):
        for j, ratio in enumerate(RATIOS):
            ax = axes[i, j]
            for geometry in GEOMETRIES:
                col = STYLE[geometry]
                xm, tm = curves[(geometry, ratio, lam, "meso")]
                ax.plot(xm, tm, **col, lw=1.4, label=f"GD, {geometry}")
                xn, tn = curves[(geometry, ratio, lam, "nh")]
                ax.plot(xn, tn, **col, ls="none", marker="o" if geometry == "plane" else "s",
                        ms=4.5, mfc="none", label=f"NH, {geometry}")
                ax.axhline(young(ratio, lam, geometry), **col, ls=":", lw=0.9)
            ax.set_xscale("log")
            ax.set_title(f"({'abcdef'[3 * i + j]}) ratio {ratio:.3g}, "
                         rf"$\lambda_\infty = {lam:g}$", fontsize=10, loc="left")
            if i == len(LAMS) - 1:
                ax.set(xlabel=r"$\ell_{\rm ec}/r$")
        axes[i, 0].set_ylabel(r"$\theta_L$ [deg]")
    axes[0, 0].legend(frameon=False, fontsize=7, loc="lower left")
    save_figure(fig, path.with_suffix(".pdf"))


def _dataset(runs: dict[tuple, xr.Dataset], quick: bool) -> xr.Dataset:
    """All curves on (geometry, ratio, lam_inf, point) per model, NaN-padded."""
    data: dict[str, Any] = {}
    shape = (len(GEOMETRIES), len(RATIOS), len(LAMS))
    for model in MODELS:
        n = max(ds.sizes["point"] for k, ds in runs.items() if k[3] == model)
        for var in ("ell_ec", "ell_ec_over_r", "theta_L_deg", "ridge_height"):
            a = np.full((*shape, n), np.nan)
            for (g, r, lam, m), ds in runs.items():
                if m == model:
                    v = np.asarray(ds[var].values, float)
                    a[GEOMETRIES.index(g), RATIOS.index(r), LAMS.index(lam), : v.size] = v
            data[f"{model}_{var}"] = (("geometry", "ratio", "lam_inf", f"{model}_point"), a)
        data[f"{model}_ended_at"] = (("geometry", "ratio", "lam_inf"), np.array(
            [[[_end(runs[(g, r, lam, model)]) for lam in LAMS] for r in RATIOS]
             for g in GEOMETRIES]))
    data["theta_Y"] = (("geometry", "ratio", "lam_inf"), np.array(
        [[[young(r, lam, g) for lam in LAMS] for r in RATIOS] for g in GEOMETRIES]))
    ds = xr.Dataset(data, coords={"geometry": list(GEOMETRIES), "ratio": list(RATIOS),
                                  "lam_inf": list(LAMS)})
    ds.attrs.update(study=NAME, quick=int(quick), theta_Y0=THETA_Y0,
                    ratio_meaning="gamma_SV1 / gamma_SL1",
                    models="nh: neo-Hookean chain, meso: gradient-dynamics branch (NaN pads the "
                    "shorter curves); *_ended_at: the softness where a curve stopped early "
                    "(NaN: it reached its end)")
    return ds


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """transition-3d.png/.pdf/.nc and its checks."""
    from softwet.io.netcdf import write_netcdf

    out_dir = Path(out_dir)
    runs = {(g, r, lam, m): results.load(case_name(g, r, lam, m, quick))
            for g in GEOMETRIES for r in RATIOS for lam in LAMS for m in MODELS}
    curves = {k: fig4.curve(ds) for k, ds in runs.items()}
    checks = _checks(curves, runs, quick)
    _draw(curves, out_dir / f"{NAME}.pdf")
    write_netcdf(_dataset(runs, quick), out_dir / f"{NAME}.nc")
    return checks


FIGURE = Figure(NAME, cases, make)
