"""Spreading drops on a prestretched soft substrate (fig:dynamics, claims.md item 12).

Solves the mesoscopic gradient dynamics (eq:graddyn1 .. eq:graddyn3) for a circular cap steeper
than equilibrium on an undeformed substrate prestretched to lam_inf, for the three Shuttleworth
asymmetries gamma_SV^1 / gamma_SL^1 = 1/3, 1, 3, and compares each end state with the equilibrium
solver. Writes the runs (NetCDF), the kymographs of the asymmetric case gamma_SV^1 > gamma_SL^1
(fig:dynamics (a)-(c)) and D_u(t) for the three cases on one plot (fig:dynamics (d)).

Run: python examples/spreading.py [out_dir]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from softwet import meso
from softwet.plots import plot_dissipation, plot_kymograph


def main(out_dir: str = "out/spreading", ell_ec: float = 0.05, lam_inf: float = 1.2,
         h_a: float = 2e-3, t_end: float = 1e4, t_first: float = 1e-7, per_decade: int = 6,
         ratios: tuple[float, ...] = (1 / 3, 1.0, 3.0)) -> list[dict]:
    """Run the spreading cases; return one row per case (end state against equilibrium).

    Snapshots are log-spaced from ``t_first`` (``per_decade`` a decade): D_u relaxes from its
    initial value on t ~ 1e-4, so the integral of D_u needs early snapshots.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    times = np.geomspace(t_first, t_end, round(per_decade * np.log10(t_end / t_first)) + 1)
    runs, rows = [], []
    for ratio in ratios:
        p = meso.MesoParams(ell_ec=ell_ec, h_a=h_a).with_(lam_inf=lam_inf, gamma_SV1=ratio / 3)
        ds = meso.evolve(p, initial="cap", t_end=t_end, times=times,
                         out=out / f"spreading-{ratio:.3g}.nc")
        eq = meso.equilibrium(p)
        rows.append({"ratio": ratio, "theta_L_end": float(ds["theta_L_deg"].values[-1]),
                     "theta_L_eq": eq.theta_L_deg, "r_end": float(ds["r"].values[-1]),
                     "r_eq": eq.r, "int_D_u": meso.dissipated(ds),
                     "max_D_u": float(ds["D_u"].values.max()),
                     "volume_change": float(np.ptp(ds["volume"].values) / ds["volume"].values[0]),
                     "steps": int(ds.attrs.get("stats_steps", -1))})
        runs.append(ds)
    plot_kymograph(runs[-1], out / "kymograph.png")
    plot_dissipation(runs, [f"$\\gamma_{{SV}}^1/\\gamma_{{SL}}^1 = {r:.3g}$" for r in ratios],
                     out / "dissipation.png")
    return rows


if __name__ == "__main__":
    for row in main(*sys.argv[1:2]):
        print(" ".join(f"{k}={v:.6g}" for k, v in row.items()))
