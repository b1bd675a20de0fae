"""Study substrates (issue 14): the liquid angle and the ridge on real substrates.

theta_L and the ridge height against the softness ell_ec / r of the neo-Hookean plane drop for
three Poisson ratios nu (1/2: incompressible, the paper's model; 0.3; 0), three depths of the
bonded layer (8 R, the paper's; 1 R; 0.1 R) and four Bond numbers (0, 0.1, 1, 10), one at a time,
everything else as fig4's panel gamma_SV^1 = 3 gamma_SL^1, lam_inf = 1.2 (whose chain is the
study's reference case: the same name and work, computed once with ``softwet reproduce``).
Each chain runs ``until_lost`` (a variant that loses its equilibrium before the soft limit stops
there and records where). The models: docs/macro.md, "Compressible substrates", "Thin layers",
"Gravity"; the discussion: docs/studies.md.

Checks that theory fixes: every curve starts at Young's angle theta_Y(lam_inf) in the rigid
limit (the liquid angle is local: neither the substrate's bulk nor gravity changes it there).
Under gravity the drop presses on the substrate with ~ rho g h, so the substrate is rigid for the
drop only where ell_ec max(1, Bo) << r: the check applies where the chain starts there
(RIGID_SOFTNESS). The other quantities are recorded, not checked: the ridge of a thinner layer
is lower where the deformation is small but not in the soft limit, where the incompressible
layer carries the drop's pressure without sinking (docs/studies.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from softwet.reproduce import fig4
from softwet.reproduce.base import Figure

NAME = "substrates"
#: fig4's panel the study varies (gamma_SV^1 / gamma_SL^1, lam_inf)
RATIO, LAM = 3.0, 1.2
#: the varied parameter: its values, the reference value first (fig4's chain)
VARIANTS: dict[str, tuple[float, ...]] = {"poisson": (0.5, 0.3, 0.0), "depth": (8.0, 1.0, 0.1),
                                          "bond": (0.0, 0.1, 1.0, 10.0)}
LABELS = {"poisson": r"$\nu$", "depth": r"depth$/R$", "bond": "Bo"}
#: softnesses at which theta_L and the ridge are drawn against Bo (points of both chains)
BOND_SOFTNESS = (1e-2, 1e-1, 1.0)
#: the rigid-limit check applies where the chain's first ell_ec max(1, Bo) is at most this
RIGID_SOFTNESS = 1.1e-2


def case_name(param: str, value: float, quick: bool) -> str:
    """The reference values share fig4's chain; the others are named after this study."""
    if value == VARIANTS[param][0]:
        return fig4.case_name(RATIO, LAM, "nh", quick)
    return f"{NAME}_{param}{value:g}" + ("_quick" if quick else "")


def cases(quick: bool) -> list[Any]:
    """fig4's chain, and the same chain with one substrate or drop parameter changed."""
    from softwet.sweep import Case

    base = {c.name: c for c in fig4.cases(quick)}[fig4.case_name(RATIO, LAM, "nh", quick)]
    out = [base]
    for param, values in VARIANTS.items():
        for value in values[1:]:
            out.append(Case(case_name(param, value, quick), base.task,
                            {**base.kwargs, param: value, "until_lost": True}))
    return out


def _curves(results: Any, quick: bool) -> dict[tuple[str, float], xr.Dataset]:
    return {(p, v): results.load(case_name(p, v, quick)) for p, vs in VARIANTS.items() for v in vs}


def _sorted(ds: xr.Dataset, var: str) -> tuple[np.ndarray, np.ndarray]:
    """(ell_ec / r, var) sorted by softness."""
    x = np.asarray(ds["ell_ec_over_r"].values, float)
    y = np.asarray(ds[var].values, float)
    order = np.argsort(x)
    return x[order], y[order]


def _at_ell(ds: xr.Dataset, var: str, ell_ec: float) -> float:
    """var at the chain point whose ell_ec is ``ell_ec`` (NaN if the chain stopped before)."""
    ell = np.asarray(ds["ell_ec"].values, float)
    k = np.flatnonzero(np.isclose(ell, ell_ec, rtol=1e-6))
    return float(ds[var].values[k[0]]) if k.size else float("nan")


def _checks(runs: dict[tuple[str, float], xr.Dataset], quick: bool) -> dict[str, Any]:
    theta_Y = fig4.young(RATIO, LAM)
    tol = fig4.RIGID_TOL_NH_QUICK if quick else fig4.RIGID_TOL
    c: dict[str, Any] = {"theta_Y": theta_Y}
    for (param, value), ds in runs.items():
        x, th = _sorted(ds, "theta_L_deg")
        t = f"{param}{value:g}"
        c |= {f"{t}_rigid_error": th[0] - theta_Y, f"{t}_ell_over_r_soft": x[-1],
              f"{t}_theta_soft": th[-1], f"{t}_ridge_soft": _sorted(ds, "ridge_height")[1][-1],
              f"{t}_lost_at": float(ds.attrs.get("lost_at", np.nan))}
        bond = value if param == "bond" else 0.0
        if float(ds["ell_ec"].values.min()) * max(1.0, bond) <= RIGID_SOFTNESS:
            c[f"{t}_rigid_ok"] = bool(abs(th[0] - theta_Y) < tol)
    c["all_rigid_ok"] = all(v for k, v in c.items() if k.endswith("_rigid_ok"))
    return c


def _draw(runs: dict[tuple[str, float], xr.Dataset], path: Path) -> None:
    """Two rows (theta_L, ridge height) of four panels: against ell_ec / r for each nu, depth
    and Bo, and against Bo at the softnesses BOND_SOFTNESS; dotted: Young's angle."""
    from matplotlib.figure import Figure as MplFigure

    from softwet.plots.meso import save_figure

    fig = MplFigure(figsize=(13.0, 6.0), layout="constrained")
    axes = fig.subplots(2, 4, sharey="row")
    theta_Y = fig4.young(RATIO, LAM)
    for j, (param, values) in enumerate(VARIANTS.items()):
        for k, value in enumerate(values):
            ds = runs[(param, value)]
            for i, var in enumerate(("theta_L_deg", "ridge_height")):
                x, y = _sorted(ds, var)
                axes[i, j].plot(x, y, color=f"C{k}", marker="o", ms=3.5, mfc="none", lw=1.2,
                                label=f"{LABELS[param]} = {value:g}")
        axes[0, j].set_title(f"({'abc'[j]}) {LABELS[param]}", fontsize=10, loc="left")
        axes[0, j].legend(frameon=False, fontsize=7, loc="lower left")
    bonds = [b for b in VARIANTS["bond"] if b > 0]
    for k, ell in enumerate(BOND_SOFTNESS):
        for i, var in enumerate(("theta_L_deg", "ridge_height")):
            y = [_at_ell(runs[("bond", b)], var, ell) for b in bonds]
            axes[i, 3].plot(bonds, y, color=f"C{k}", marker="s", ms=4, mfc="none",
                            label=rf"$\ell_{{\rm ec}} = {ell:g}$")
            axes[i, 3].axhline(_at_ell(runs[("bond", 0.0)], var, ell), color=f"C{k}", ls="--",
                               lw=0.8)
    axes[0, 3].set_title("(d) against Bo (dashed: Bo = 0)", fontsize=10, loc="left")
    axes[0, 3].legend(frameon=False, fontsize=7, loc="lower left")
    for ax in axes.flat:
        ax.set_xscale("log")
    for j in range(3):
        axes[0, j].axhline(theta_Y, color="k", ls=":", lw=0.9)
        axes[1, j].set(xlabel=r"$\ell_{\rm ec}/r$")
    for ax in axes[1]:   # a heavy drop sinks its ridge below the undeformed surface
        ax.set_yscale("symlog", linthresh=1e-3)
    axes[1, 3].set(xlabel="Bo")
    axes[0, 0].set_ylabel(r"$\theta_L$ [deg]")
    axes[1, 0].set_ylabel("ridge height [R]")
    save_figure(fig, path.with_suffix(".pdf"))


def _dataset(runs: dict[tuple[str, float], xr.Dataset], quick: bool) -> xr.Dataset:
    """Per varied parameter, its curves on (value, point), NaN-padded."""
    data: dict[str, Any] = {}
    coords: dict[str, Any] = {}
    for param, values in VARIANTS.items():
        coords[param] = list(values)
        n = max(runs[(param, v)].sizes["point"] for v in values)
        for var in ("ell_ec", "ell_ec_over_r", "theta_L_deg", "ridge_height"):
            a = np.full((len(values), n), np.nan)
            for k, v in enumerate(values):
                y = np.asarray(runs[(param, v)][var].values, float)
                a[k, : y.size] = y
            data[f"{param}_{var}"] = ((param, f"{param}_point"), a)
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(study=NAME, quick=int(quick), ratio=RATIO, lam_inf=LAM,
                    theta_Y_inf_deg=fig4.young(RATIO, LAM),
                    meaning="neo-Hookean chains of fig4's panel ratio 3, lam_inf 1.2 with one of "
                    "poisson, depth [R], bond changed (NaN pads the shorter curves)")
    return ds


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """substrates.png/.pdf/.nc and its checks."""
    from softwet.io.netcdf import write_netcdf

    out_dir = Path(out_dir)
    runs = _curves(results, quick)
    checks = _checks(runs, quick)
    _draw(runs, out_dir / f"{NAME}.pdf")
    write_netcdf(_dataset(runs, quick), out_dir / f"{NAME}.nc")
    return checks


FIGURE = Figure(NAME, cases, make)
