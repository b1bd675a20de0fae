"""fig:deformations: xi, u - (lam_inf - 1) X and lam along the surface at theta_L ~ 16 deg.

Both models at lam_inf = 1.2 and the three asymmetries, each at the softness where theta_L =
THETA_COMPARE (root finding in ell_ec, tasks.macro_at_angle / tasks.meso_at_angle). The cases
are shared with fig:tangential (fig5) under the names ``cmp-<model>-<ratio>-lam<lam_inf>``;
fig:deformations_lambda0 (fig8) uses the same machinery at lam_inf = 1. Checks: claims.md items
7 and 8 (signs of the horizontal displacement, stretch jump and its side, ridge heights, mu
continuity), and the sizes that item 9 compares between lam_inf = 1.2 and 1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure as MplFigure

from softwet.reproduce.base import RATIOS, THETA_COMPARE, Figure, ratio_tag, surface_kwargs

TASKS = "softwet.reproduce.tasks"
#: softness brackets of the theta_L search (measured: NH theta_L 18.3 / 16.0 / 13.4 deg at
#: ell_ec = 0.32 / 1 / 3.2; meso 20.5 .. 10.4 deg over ell_ec = 0.1 .. 3 for all six cases)
NH_BRACKET = (0.1, 10.0)
MESO_BRACKET = (0.1, 3.0)
NH_TOL, MESO_TOL = 0.05, 0.01
#: a symmetric case's horizontal displacement counts as "small" below this fraction of the
#: smaller asymmetric one (claims.md item 7)
SMALL = 0.3
#: the NH stretch is continuous (symmetric case) below this jump (claims.md item 8)
NO_JUMP = 1e-6
#: x / r range of the profile panels (the ridge decays over ell_ec ~ r)
X_MAX = 3.0
NH_COLOUR, MESO_COLOUR = "k", "C3"


def case_names(ratio: float, lam_inf: float) -> tuple[str, str]:
    """Names of the shared (NH, meso) cases at theta_L = THETA_COMPARE."""
    tag = f"{ratio_tag(ratio)}-lam{lam_inf:g}"
    return f"cmp-nh-{tag}", f"cmp-meso-{tag}"


def comparison_cases(lam_inf: float, quick: bool) -> list[Any]:
    """NH and meso equilibria at theta_L = THETA_COMPARE for each ratio (quick: a coarse NH mesh)."""
    from softwet.sweep import Case

    levels, ell_res = (5, 0.0) if quick else (13, 500.0)
    out = []
    for ratio in RATIOS:
        nh, meso = case_names(ratio, lam_inf)
        s = surface_kwargs(ratio, lam_inf)
        out.append(Case(nh, f"{TASKS}:macro_at_angle",
                        {"theta": THETA_COMPARE, "ell_lo": NH_BRACKET[0], "ell_hi": NH_BRACKET[1],
                         "levels": levels, "ell_resolution": ell_res, "tol_deg": NH_TOL, **s}))
        out.append(Case(meso, f"{TASKS}:meso_at_angle",
                        {"theta": THETA_COMPARE, "ell_lo": MESO_BRACKET[0],
                         "ell_hi": MESO_BRACKET[1], "tol_deg": MESO_TOL, **s}))
    return out


def nc_tag(ratio: float) -> str:
    """Ratio tag usable inside NetCDF variable names ('r0p333')."""
    return ratio_tag(ratio).replace(".", "p")


# -- profiles and contact values of both models, in the same variables --------------------------
def nh_lam(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """NH stretch against the current x: segment midpoints plus the exact one-sided contact values.

    The profiles hold three samples per surface segment (two one-sided ones at its nodes); a
    one-sided sample is located in whichever element contains the point, and at the contact node
    that can be a bulk element touching it (measured: lam = 0.876 there against lam_SL = 1.0217,
    lam_SV = 1.0073, 13 levels, lam_inf = 1, ratio 3). Midpoints are unambiguous, and lam_SL,
    lam_SV come from the one-sided tangents that eq:mueq uses. NaN separates the two sides.
    """
    X, x, lam = ds["X"].values, ds["x"].values, ds["lam"].values
    Xm, xm, lm = X[1::3], x[1::3], lam[1::3]
    x_cl = float(np.interp(1.0, X, x))
    k = int(np.searchsorted(Xm, 1.0))
    xs = np.concatenate([xm[:k], [x_cl, np.nan, x_cl], xm[k:]])
    ls = np.concatenate([lm[:k], [float(ds["lam_SL"]), np.nan, float(ds["lam_SV"])], lm[k:]])
    return xs, ls


def profiles(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """Surface profiles of either model on x >= 0, lengths / r: x, xi, u_rel and the stretch lam
    on its own positions x_lam (NH: nh_lam; meso: the element midpoints).

    The NH profiles live on the reference X (``x`` a variable), the meso ones on the nodes x.
    """
    r = float(ds["r"])
    if ds.attrs["model"] == "macro":
        x_lam, lam = nh_lam(ds)
        return {"x": ds["x"].values / r, "xi": ds["xi"].values / r,
                "u_rel": ds["u_rel"].values / r, "x_lam": x_lam / r, "lam": lam}
    x = ds["x"].values
    keep, keep_m = x >= 0, ds["x_mid"].values >= 0
    return {"x": x[keep] / r, "xi": ds["xi"].values[keep] / r,
            "u_rel": ds["u_rel"].values[keep] / r, "x_lam": ds["x_mid"].values[keep_m] / r,
            "lam": ds["lam"].values[keep_m]}


def subsample(x: np.ndarray, n: int = 45, x_max: float = X_MAX) -> np.ndarray:
    """Indices of the nodes nearest to n uniform points on [0, x_max] (the mesh is graded)."""
    target = np.linspace(0.0, x_max, n)
    return np.unique(np.clip(np.searchsorted(x, target), 0, x.size - 1))


# -- checks -------------------------------------------------------------------------------------
def contact(ds: xr.Dataset) -> dict[str, float]:
    """The values at the contact line that the checks use, for either model: theta_L,
    ell_ec / r, u_cl / r, ridge / r, one-sided lam and the mu jump, and the largest |u_rel| / r
    and |lam - lam_inf| along the surface (softwet.vocabulary names)."""
    r = float(ds["r"])
    lam_inf = float(ds.attrs["lam_inf"])
    lam = nh_lam(ds)[1] if ds.attrs["model"] == "macro" else ds["lam"].values
    return {"theta_L": float(ds["theta_L_deg"]), "ell_ec_over_r": float(ds["ell_ec_over_r"]),
            "u_cl": float(ds["u_cl"]) / r, "ridge": float(ds["ridge_height"]) / r,
            "lam_SL": float(ds["lam_SL"]), "lam_SV": float(ds["lam_SV"]),
            "mu_jump": abs(float(ds["mu_SL"]) - float(ds["mu_SV"])),
            "max_u_rel": float(np.abs(ds["u_rel"].values).max()) / r,
            "max_dlam": float(np.nanmax(np.abs(lam - lam_inf)))}


def sign_checks(prefix: str, u_cl: dict[float, float]) -> dict[str, bool]:
    """claims.md item 7: inward for ratio < 1, outward for ratio > 1, small when symmetric."""
    lo, sym, hi = (u_cl[r] for r in RATIOS)
    t_lo, t_sym, t_hi = (ratio_tag(r) for r in RATIOS)
    return {f"{prefix}_u_inward_{t_lo}": lo < 0, f"{prefix}_u_outward_{t_hi}": hi > 0,
            f"{prefix}_u_small_{t_sym}": abs(sym) < SMALL * min(abs(lo), abs(hi))}


def deformation_checks(results: Any, lam_inf: float) -> dict[str, Any]:
    """The flat check dict of fig6 / fig8: per ratio and model, then the claims' booleans.

    With prestretch the signs of u_rel at the contact line are claims.md item 7's; at lam_inf = 1
    the check is item 9's "no qualitative change" (one sign for all three ratios).
    """
    checks: dict[str, Any] = {}
    u_cl: dict[str, dict[float, float]] = {"nh": {}, "meso": {}}
    for ratio in RATIOS:
        tag = ratio_tag(ratio)
        nh_name, meso_name = case_names(ratio, lam_inf)
        vals = {"nh": contact(results.load(nh_name)), "meso": contact(results.load(meso_name))}
        for model, v in vals.items():
            tol = NH_TOL if model == "nh" else MESO_TOL
            jump = abs(v["lam_SL"] - v["lam_SV"])
            checks |= {f"{model}_theta_L_{tag}": v["theta_L"],
                       f"{model}_theta_reached_{tag}": abs(v["theta_L"] - THETA_COMPARE) < tol,
                       f"{model}_ell_ec_over_r_{tag}": v["ell_ec_over_r"],
                       f"{model}_u_rel_cl_over_r_{tag}": v["u_cl"],
                       f"{model}_ridge_over_r_{tag}": v["ridge"],
                       f"{model}_lam_SL_{tag}": v["lam_SL"], f"{model}_lam_SV_{tag}": v["lam_SV"],
                       f"{model}_lam_jump_{tag}": jump, f"{model}_mu_jump_{tag}": v["mu_jump"],
                       f"{model}_max_u_rel_over_r_{tag}": v["max_u_rel"],
                       f"{model}_max_dlam_{tag}": v["max_dlam"]}
            if ratio != 1.0:
                # claims.md item 8: the larger stretch on the side with the smaller gamma^1
                larger_sv = v["lam_SV"] > v["lam_SL"]
                checks[f"{model}_larger_lam_on_smaller_gamma1_{tag}"] = larger_sv == (ratio < 1)
            u_cl[model][ratio] = v["u_cl"]
        checks[f"nh_lam_continuous_{tag}" if ratio == 1.0 else f"nh_lam_jumps_{tag}"] = (
            (checks[f"nh_lam_jump_{tag}"] < NO_JUMP) == (ratio == 1.0))
        checks[f"nh_mu_continuous_{tag}"] = checks[f"nh_mu_jump_{tag}"] < 1e-8
        ridge_nh, ridge_meso = checks[f"nh_ridge_over_r_{tag}"], checks[f"meso_ridge_over_r_{tag}"]
        checks[f"ridge_meso_over_nh_{tag}"] = ridge_meso / ridge_nh
        checks[f"meso_ridge_higher_{tag}"] = ridge_meso > ridge_nh
    for model in ("nh", "meso"):
        if lam_inf > 1.0:
            checks |= sign_checks(model, u_cl[model])
        else:
            # claims.md item 9: without prestretch no qualitative change between the asymmetries
            signs = {np.sign(v) for v in u_cl[model].values()}
            checks[f"{model}_u_same_sign_all_ratios"] = len(signs) == 1
    return checks


# -- figure -------------------------------------------------------------------------------------
def plot_deformations(results: Any, lam_inf: float, path: Path | None = None) -> MplFigure:
    """3 x 3 panels (rows xi/r, u_rel/r, lam; columns the ratios): NH black lines, meso red."""
    fig = MplFigure(figsize=(11.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 3, sharex=True, sharey="row")
    rows = (("xi", r"$\xi/r$"), ("u_rel", r"$[u-(\lambda_\infty-1)X]/r$"), ("lam", r"$\lambda$"))
    for j, ratio in enumerate(RATIOS):
        nh_name, meso_name = case_names(ratio, lam_inf)
        nh, meso = profiles(results.load(nh_name)), profiles(results.load(meso_name))
        for i, (key, label) in enumerate(rows):
            ax = axes[i, j]
            ax.plot(nh["x_lam"] if key == "lam" else nh["x"], nh[key], color=NH_COLOUR, lw=1.2,
                    label="neo-Hookean" if i == j == 0 else None)
            xm = meso["x_lam"] if key == "lam" else meso["x"]
            ym = meso[key]
            sel = subsample(xm)
            ax.plot(xm, ym, color=MESO_COLOUR, lw=0.5, alpha=0.6)
            ax.plot(xm[sel], ym[sel], "o", color=MESO_COLOUR, ms=3, mfc="none", mew=0.8,
                    label="mesoscopic" if i == j == 0 else None)
            ax.axvline(1.0, color="0.6", lw=0.6, ls=":")
            if key == "lam":
                ax.axhline(lam_inf, color="0.5", lw=0.6, ls="--")
            if key == "u_rel":
                ax.axhline(0.0, color="0.5", lw=0.6, ls="--")
            if j == 0:
                ax.set_ylabel(label)
            ax.text(0.02, 0.95, f"({'abcdefghi'[3 * i + j]})", transform=ax.transAxes,
                    va="top", fontsize=10)
        axes[0, j].set_title(rf"$\gamma^1_{{SV}} = {_ratio_label(ratio)}\,\gamma^1_{{SL}}$",
                             fontsize=10)
        axes[2, j].set_xlabel(r"$x/r$")
    axes[0, 0].set_xlim(0.0, X_MAX)
    axes[0, 0].legend(frameon=False, fontsize=8, loc="center right")
    fig.suptitle(rf"$\lambda_\infty = {lam_inf:g}$, $\theta_L \approx {THETA_COMPARE:g}^\circ$",
                 fontsize=10)
    if path is not None:
        from softwet.plots.meso import save_figure

        save_figure(fig, path)
    return fig


def _ratio_label(ratio: float) -> str:
    """gamma_SV^1 / gamma_SL^1 as the panel titles write it."""
    return {1 / 3: "1/3", 1.0: "", 3.0: "3"}.get(ratio, f"{ratio:g}")


def profiles_dataset(results: Any, lam_inf: float, checks: dict[str, Any]) -> xr.Dataset:
    """The plotted profiles of both models (one dimension per model and ratio) and the checks."""
    from softwet.io.netcdf import netcdf_attrs

    data: dict[str, Any] = {}
    for ratio in RATIOS:
        t = nc_tag(ratio)
        nh_name, meso_name = case_names(ratio, lam_inf)
        nh, meso = profiles(results.load(nh_name)), profiles(results.load(meso_name))
        for k in ("x", "xi", "u_rel"):
            data[f"nh_{k}_{t}"] = (f"nh_X_{t}", nh[k])
        data[f"nh_x_lam_{t}"] = (f"nh_lam_sample_{t}", nh["x_lam"])
        data[f"nh_lam_{t}"] = (f"nh_lam_sample_{t}", nh["lam"])
        for k in ("x", "xi", "u_rel"):
            data[f"meso_{k}_{t}"] = (f"meso_node_{t}", meso[k])
        data[f"meso_x_mid_{t}"] = (f"meso_element_{t}", meso["x_lam"])
        data[f"meso_lam_{t}"] = (f"meso_element_{t}", meso["lam"])
    attrs = netcdf_attrs({"lam_inf": lam_inf, "theta_compare": THETA_COMPARE,
                          "lengths": "x, xi, u_rel in units of r (each model's own)", **checks})
    return xr.Dataset(data, attrs=attrs)


def make_deformations(name: str, lam_inf: float, results: Any, out_dir: Path) -> dict[str, Any]:
    """Figure, data and checks of fig6 (lam_inf = 1.2) or fig8 (lam_inf = 1)."""
    from softwet.io.netcdf import write_netcdf

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    checks = deformation_checks(results, lam_inf)
    plot_deformations(results, lam_inf, out_dir / f"{name}.pdf")  # the PDF and a PNG
    write_netcdf(profiles_dataset(results, lam_inf, checks), out_dir / f"{name}.nc")
    return checks


LAM_INF = 1.2


def cases(quick: bool) -> list[Any]:
    """The shared theta_L ~ 16 deg cases at lam_inf = 1.2 (also fig5's)."""
    return comparison_cases(LAM_INF, quick)


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """fig:deformations at lam_inf = 1.2."""
    return make_deformations("fig6", LAM_INF, results, out_dir)


FIGURE = Figure("fig6", cases, make)
