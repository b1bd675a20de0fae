"""fig:transition: theta_L against the softness ell_ec / r, both models, three asymmetries.

For each gamma_SV^1 / gamma_SL^1 in RATIOS and lam_inf in (1, 1.2): one mesoscopic branch in
ell_ec (pseudo-arclength, 1e-3 .. 1e2) and one neo-Hookean chain (warm-started equilibria at
log-spaced ell_ec). The checks are claims.md items 1 (rigid limit = Young at lam_inf), 3
(prestretch), 4 (both models agree at the ends) and 5 (transition widths).

Quick mode keeps the physics of the ends: the NH chain starts at ell_ec = 1e-2, not 1e-3,
because a stiff point needs contact-line elements of ell_ec / ell_resolution (docs/macro.md,
"Levels for stiff substrates") and 1e-3 would need 17 levels; 5 base levels with
ell_resolution = 50 give d ~ 1e-4 there (about 0.1 deg), so the rigid end is within 0.5 deg of
Young. 5 levels alone (ell_resolution = 0) put the stiff end tens of degrees off. The meso
branch keeps at least 30 points (15 lost the ratio-1/3, lam_inf = 1.2 branch at ell_ec ~ 60 in
a remesh).

The soft limit depends on the substrate size once ell_ec exceeds it: the NH substrate is 8R
wide, the meso domain of the branch grows with ell_ec. Each panel therefore also gets a "pair"
case (softwet.compare.soft_limit_pair): the NH drop at the softest ell_ec and the meso
drop on the NH's domain at the same ell_ec / r. Items 3 and 4 in the soft limit are checked on
that common substrate; the plotted (unbounded-meso) differences are reported beside them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from softwet.reproduce.base import RATIOS, THETA_Y0, Figure, ratio_tag, surface_kwargs

NAME = "fig4"
LAMS = (1.0, 1.2)
ELL_START, ELL_STOP = 1e-3, 1e2
#: the NH chain: 11 log-spaced points (the paper's range), or the quick ones (both ends present)
NH_FULL = [float(v) for v in np.geomspace(ELL_START, ELL_STOP, 11)]
NH_QUICK = [1e-2, 1e-1, 1.0, 10.0, 100.0]
#: rigid-limit tolerance on theta_L - theta_Y(lam_inf) (deg): claims.md item 1, and the quick NH
RIGID_TOL, RIGID_TOL_NH_QUICK = 0.1, 0.5
#: NH - meso at the ends (deg): claims.md item 4 (rigid 0.1, soft 0.5); quick: 0.5 and 1
AGREE_TOL = {False: (0.1, 0.5), True: (0.5, 1.0)}
#: levels of the soft-limit pairs: at ell_ec = 100 theta_L changes by < 2e-5 deg, lam_SL and
#: lam_SV by < 1e-6 and the ridge height by < 1e-6 R from level 9 to 13 (measured for ratio
#: 1/3 and 3 at lam_inf = 1.2), while levels 10-13 would take three quarters of the time (the
#: indicator refines the whole deforming surface there: 230k dofs at level 13)
PAIR_LEVELS = 9
#: "the prestretch-induced difference vanishes in the soft limit" (claims.md item 3), in deg
PRESTRETCH_SOFT_SMALL = 0.25
MODEL_STYLE = {"nh": {"color": "k", "ls": "none", "marker": "o", "ms": 4.5},
               "meso": {"color": "C3", "lw": 1.4}}


def tag(ratio: float, lam_inf: float) -> str:
    """'r0.333_lam1.2': one panel's curve."""
    return f"{ratio_tag(ratio)}_lam{lam_inf:g}"


def case_name(ratio: float, lam_inf: float, model: str, quick: bool) -> str:
    """Quick cases get their own names, so quick and full runs can share a directory."""
    return f"{NAME}_{tag(ratio, lam_inf)}_{model}" + ("_quick" if quick else "")


def cases(quick: bool) -> list[Any]:
    """A meso branch and an NH chain per asymmetry and prestretch (fig:transition)."""
    from softwet.sweep import Case

    out = []
    for ratio in RATIOS:
        for lam in LAMS:
            kw = surface_kwargs(ratio, lam, THETA_Y0)
            out.append(Case(case_name(ratio, lam, "nh", quick), "softwet.reproduce.tasks:macro_chain",
                            {"ell_ec_values": NH_QUICK if quick else NH_FULL,
                             "levels": 5 if quick else 13,
                             "ell_resolution": 50.0 if quick else 500.0, **kw}))
            out.append(Case(case_name(ratio, lam, "meso", quick), "softwet.sweep.tasks:meso_branch",
                            {"param": "ell_ec", "start": ELL_START, "stop": ELL_STOP,
                             "min_points": 30 if quick else 60, **kw}))
            out.append(Case(case_name(ratio, lam, "pair", quick),
                            "softwet.compare:soft_limit_pair",
                            {"ell_ec": ELL_STOP, "levels": 5 if quick else PAIR_LEVELS, **kw}))
    return out


def young(ratio: float, lam_inf: float) -> float:
    """theta_Y(lam_inf) (deg) by eq:Young with eq:rheology (claims.md item 1): the rigid limit of
    fig:transition, drawn dotted."""
    from softwet.physics import SurfaceEnergies

    return float(SurfaceEnergies(**surface_kwargs(ratio, lam_inf, THETA_Y0)).theta_Y(lam_inf))


def curve(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """(ell_ec / r, theta_L) of a branch or chain, sorted by softness (eq:elasto_capillary_length)."""
    x, th = np.asarray(ds["ell_ec_over_r"].values, float), np.asarray(ds["theta_L_deg"].values, float)
    order = np.argsort(x)
    return x[order], th[order]


def at(x: np.ndarray, th: np.ndarray, x0: float) -> float:
    """theta_L at softness x0, linear in log(ell_ec / r); NaN outside the curve."""
    lx = np.log10(x)
    if not lx[0] <= np.log10(x0) <= lx[-1]:
        return float("nan")
    return float(np.interp(np.log10(x0), lx, th))


def crossing(x: np.ndarray, th: np.ndarray, level: float) -> float:
    """log10(ell_ec / r) where theta_L first falls below ``level`` (NaN if it never does)."""
    lx = np.log10(x)
    below = np.flatnonzero(th < level)
    if below.size == 0 or below[0] == 0:
        return float("nan")
    i = below[0]
    return float(lx[i - 1] + (level - th[i - 1]) * (lx[i] - lx[i - 1]) / (th[i] - th[i - 1]))


def width_decades(x: np.ndarray, th: np.ndarray, theta_Y: float) -> float:
    """Decades of ell_ec / r between 10% and 90% of the fall from theta_Y to the softest theta_L.

    claims.md item 5: about one decade for the meso model, two to three for NH. The fall is
    measured from Young's angle, so a chain that starts less stiff is measured alike.
    """
    drop = theta_Y - th[-1]
    return crossing(x, th, theta_Y - 0.9 * drop) - crossing(x, th, theta_Y - 0.1 * drop)


def _curve_checks(ratio: float, lam: float, curves: dict[str, tuple], quick: bool) -> dict[str, Any]:
    t, ty = tag(ratio, lam), young(ratio, lam)
    c: dict[str, Any] = {f"{t}_theta_Y": ty}
    for model, (x, th) in curves.items():
        tol = RIGID_TOL_NH_QUICK if quick and model == "nh" else RIGID_TOL
        c |= {f"{t}_{model}_ell_over_r_stiff": x[0], f"{t}_{model}_theta_stiff": th[0],
              f"{t}_{model}_ell_over_r_soft": x[-1], f"{t}_{model}_theta_soft": th[-1],
              f"{t}_{model}_rigid_error": th[0] - ty,
              f"{t}_{model}_rigid_ok": bool(abs(th[0] - ty) < tol),
              f"{t}_{model}_width_decades": width_decades(x, th, ty)}
    (xn, tn), (xm, tm) = curves["nh"], curves["meso"]
    # the models compared at the same softness: the stiffest and softest one both curves reach
    stiff, soft_x = max(xn[0], xm[0]), min(xn[-1], xm[-1])
    rigid = at(xn, tn, stiff) - at(xm, tm, stiff)
    soft = at(xn, tn, soft_x) - at(xm, tm, soft_x)
    c |= {f"{t}_compare_ell_over_r_stiff": stiff, f"{t}_compare_ell_over_r_soft": soft_x}
    tol_rigid, tol_soft = AGREE_TOL[quick]
    c |= {f"{t}_rigid_diff": rigid, f"{t}_soft_diff": soft,
          f"{t}_rigid_agree": bool(abs(rigid) < tol_rigid),
          f"{t}_nh_wider": bool(c[f"{t}_nh_width_decades"] > c[f"{t}_meso_width_decades"])}
    return c


def _pair_checks(ratio: float, lam: float, pair: xr.Dataset, quick: bool) -> dict[str, Any]:
    """claims.md item 4, soft limit: both models on the NH's substrate (soft_limit_pair)."""
    t = tag(ratio, lam)
    v = {k: float(pair[k].values) for k in pair.data_vars}
    diff = v["nh_theta_L_deg"] - v["meso_theta_L_deg"]
    return {f"{t}_pair_ell_over_r": v["nh_ell_ec_over_r"], f"{t}_pair_L_over_r": v["meso_L_over_r"],
            f"{t}_pair_nh_theta": v["nh_theta_L_deg"], f"{t}_pair_meso_theta": v["meso_theta_L_deg"],
            f"{t}_pair_lam_in_diff": v["nh_lam_SL"] - v["meso_lam_SL"],
            f"{t}_pair_lam_out_diff": v["nh_lam_SV"] - v["meso_lam_SV"],
            f"{t}_soft_matched_diff": diff,
            f"{t}_soft_agree": bool(abs(diff) < AGREE_TOL[quick][1])}


def _prestretch_checks(ratio: float, curves: dict[float, dict[str, tuple]],
                       pairs: dict[float, xr.Dataset]) -> dict[str, Any]:
    """claims.md item 3: theta(lam 1.2) - theta(lam 1) along the common softness range; the
    soft-limit statement on the common (NH) substrate, the unbounded-meso value beside it."""
    r = ratio_tag(ratio)
    c: dict[str, Any] = {}
    for model in ("meso", "nh"):
        (x1, t1), (x2, t2) = curves[1.0][model], curves[1.2][model]
        lo, hi = max(x1[0], x2[0]), min(x1[-1], x2[-1])
        common = np.unique(np.concatenate([[lo, hi], x1, x2]))
        common = common[(common >= lo) & (common <= hi)]  # both ends: stiffest, softest shared
        diff = np.array([at(x2, t2, v) for v in common]) - np.array([at(x1, t1, v) for v in common])
        c |= {f"{r}_{model}_prestretch_min_diff": float(diff.min()),
              f"{r}_{model}_prestretch_rigid_diff": float(diff[0]),
              f"{r}_{model}_prestretch_soft_diff": float(diff[-1])}
        if ratio < 1:
            c[f"{r}_{model}_prestretch_raises"] = bool(diff.min() > 0)
        if ratio > 1:
            key = f"{model}_theta_L_deg"
            matched = float(pairs[1.2][key].values) - float(pairs[1.0][key].values)
            c[f"{r}_{model}_prestretch_soft_matched_diff"] = matched
            c[f"{r}_{model}_prestretch_soft_small"] = bool(abs(matched) < PRESTRETCH_SOFT_SMALL)
    return c


def _draw(curves: dict[tuple[float, float], dict[str, tuple]],
          pairs: dict[tuple[float, float], xr.Dataset], path: Path) -> None:
    """Three panels as fig:transition: NH black symbols, meso red lines, open/dashed lam 1.2;
    red triangles: the meso soft limit on the NH's substrate (soft_limit_pair)."""
    from matplotlib.figure import Figure as MplFigure

    from softwet.plots.meso import save_figure

    fig = MplFigure(figsize=(11.0, 3.6), layout="constrained")
    axes = fig.subplots(1, len(RATIOS), sharey=True)
    labels = (r"$\gamma^1_{SV} < \gamma^1_{SL}$", r"$\gamma^1_{SV} = \gamma^1_{SL}$",
              r"$\gamma^1_{SV} > \gamma^1_{SL}$")
    for k, (ax, ratio) in enumerate(zip(axes, RATIOS, strict=True)):
        for lam in LAMS:
            prestretched = lam != 1.0
            xm, tm = curves[(ratio, lam)]["meso"]
            ax.plot(xm, tm, **MODEL_STYLE["meso"], ls="--" if prestretched else "-",
                    label=rf"GD, $\lambda_\infty = {lam:g}$")
            xn, tn = curves[(ratio, lam)]["nh"]
            ax.plot(xn, tn, **MODEL_STYLE["nh"], mfc="none" if prestretched else "k",
                    label=rf"NH, $\lambda_\infty = {lam:g}$")
            pair = pairs[(ratio, lam)]
            ax.plot(float(pair["meso_ell_ec_over_r"]), float(pair["meso_theta_L_deg"]), ls="none",
                    marker="^", ms=5, color="C3", mfc="none" if prestretched else "C3",
                    label=rf"GD on the NH substrate, $\lambda_\infty = {lam:g}$")
            ax.axhline(young(ratio, lam), color="0.4", ls=":", lw=0.9)
        ax.set_xscale("log")
        ax.set(xlabel=r"$\ell_{\rm ec}/r$")
        ax.set_title(f"({'abc'[k]}) {labels[k]}, ratio {ratio:.3g}", fontsize=10, loc="left")
    axes[0].set_ylabel(r"$\theta_L$ [deg]")
    axes[0].legend(frameon=False, fontsize=7, loc="lower left")
    save_figure(fig, path.with_suffix(".pdf"))


def _dataset(runs: dict[tuple[float, float], dict[str, xr.Dataset]],
             pairs: dict[tuple[float, float], xr.Dataset], quick: bool) -> xr.Dataset:
    """All curves on (ratio, lam_inf, point) per model, NaN-padded (branches differ in length)."""
    data: dict[str, Any] = {}
    for model in ("nh", "meso"):
        n = max(r[model].sizes["point"] for r in runs.values())
        for var in ("ell_ec", "ell_ec_over_r", "theta_L_deg", "ridge_height"):
            a = np.full((len(RATIOS), len(LAMS), n), np.nan)
            for i, ratio in enumerate(RATIOS):
                for j, lam in enumerate(LAMS):
                    v = np.asarray(runs[(ratio, lam)][model][var].values, float)
                    a[i, j, : v.size] = v
            data[f"{model}_{var}"] = (("ratio", "lam_inf", f"{model}_point"), a)
    for var in next(iter(pairs.values())).data_vars:
        data[f"pair_{var}"] = (("ratio", "lam_inf"), np.array(
            [[float(pairs[(r, lam)][var].values) for lam in LAMS] for r in RATIOS]))
    data["theta_Y"] = (("ratio", "lam_inf"),
                       np.array([[young(r, lam) for lam in LAMS] for r in RATIOS]))
    ds = xr.Dataset(data, coords={"ratio": list(RATIOS), "lam_inf": list(LAMS)})
    ds.attrs.update(figure="fig:transition", quick=int(quick), theta_Y0=THETA_Y0,
                    ratio_meaning="gamma_SV1 / gamma_SL1", models="nh: neo-Hookean chain, meso: "
                    "gradient-dynamics branch (NaN pads the shorter curves); pair_*: both models "
                    "in the soft limit on the NH substrate (softwet.compare.soft_limit_pair)")
    return ds


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """fig4.png/.pdf/.nc and the checks of claims.md items 1, 3, 4, 5."""
    from softwet.io.netcdf import write_netcdf

    out_dir = Path(out_dir)
    runs = {(r, lam): {m: results.load(case_name(r, lam, m, quick)) for m in ("nh", "meso")}
            for r in RATIOS for lam in LAMS}
    pairs = {k: results.load(case_name(*k, "pair", quick)) for k in runs}
    curves = {k: {m: curve(ds) for m, ds in v.items()} for k, v in runs.items()}
    checks: dict[str, Any] = {}
    for (ratio, lam), cv in curves.items():
        checks |= _curve_checks(ratio, lam, cv, quick) | _pair_checks(ratio, lam, pairs[(ratio, lam)],
                                                                      quick)
    for ratio in (RATIOS[0], RATIOS[-1]):
        checks |= _prestretch_checks(ratio, {lam: curves[(ratio, lam)] for lam in LAMS},
                                     {lam: pairs[(ratio, lam)] for lam in LAMS})
    for key in ("rigid_ok", "rigid_agree", "soft_agree", "nh_wider"):
        checks[f"all_{key}"] = all(v for k, v in checks.items() if k.endswith(key) and "_lam" in k)
    _draw(curves, pairs, out_dir / f"{NAME}.pdf")
    write_netcdf(_dataset(runs, pairs, quick), out_dir / f"{NAME}.nc")
    return checks


FIGURE = Figure(NAME, cases, make)
