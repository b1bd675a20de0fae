"""The soft limit depends on the substrate size: both models on the same finite substrate.

For ell_ec >> W the neo-Hookean substrate of width W (sides held at the prestretch) is balanced
by its surface alone, with its total length fixed, so theta_L depends on W; the mesoscopic
domain of the default mesh grows with ell_ec (L >= 15 ell_ec) and is effectively unbounded.
This runs, for each width, the NH drop at ell_ec (units of R) and the meso drop on the NH's
domain (L / r = lam_inf W / 2 / r_NH, the same softness ell_ec / r), plus the meso drop on its
default domain, and prints theta_L and the one-sided stretches (docs/results.md, claims.md
items 3 and 4).

Run: python examples/soft_limit_domain.py
"""

from __future__ import annotations

from softwet import meso
from softwet.compare import soft_limit_pair


def main(widths: tuple[float, ...] = (8.0, 16.0, 32.0, 64.0), ratio: float = 3.0,
         lam_infs: tuple[float, ...] = (1.0, 1.2), ell_ec: float = 100.0, levels: int = 8,
         theta_Y0: float = 21.06, gamma_SL: float = 1 / 3) -> list[dict]:
    """One row per (lam_inf, width): NH, meso on the NH's domain, and meso unbounded
    (gamma_SL^0 = gamma_SL^1 = gamma_SL, gamma_SV^1 = ratio gamma_SL)."""
    rows = []
    for lam in lam_infs:
        kw = {"theta_Y0": theta_Y0, "gamma_SL0": gamma_SL, "gamma_SL1": gamma_SL,
              "gamma_SV1": ratio * gamma_SL, "lam_inf": lam}
        for width in widths:
            ds = soft_limit_pair(ell_ec=ell_ec, width=width, levels=levels, **kw)
            row = {"lam_inf": lam, "W": width, **{k: float(v) for k, v in ds.data_vars.items()}}
            rows.append(row)
        free = meso.equilibrium(ell_ec=row["nh_ell_ec_over_r"] * row["meso_r"], **kw)
        rows.append({"lam_inf": lam, "W": float("inf"), "meso_L_over_r": float(free.x.max() / free.r),
                     **{f"meso_{k}": getattr(free, k) for k in ("theta_L_deg", "lam_SL", "lam_SV")}})
    print(f"gamma_SV1 / gamma_SL1 = {ratio:g}, NH ell_ec = {ell_ec:g} R, {levels} levels")
    print(f"{'lam':>4} {'W/R':>5} {'L/r':>7} {'NH th':>7} {'GD th':>7} {'NH-GD':>6}  "
          f"{'NH lam_SL':>9} {'GD lam_SL':>9} {'NH lam_SV':>9} {'GD lam_SV':>9}")
    for r in rows:
        nh = r.get("nh_theta_L_deg", float("nan"))
        print(f"{r['lam_inf']:4.2g} {r['W']:5g} {r['meso_L_over_r']:7.3g} {nh:7.3f} "
              f"{r['meso_theta_L_deg']:7.3f} {nh - r['meso_theta_L_deg']:6.2f}  "
              f"{r.get('nh_lam_SL', float('nan')):9.4f} {r['meso_lam_SL']:9.4f} "
              f"{r.get('nh_lam_SV', float('nan')):9.4f} {r['meso_lam_SV']:9.4f}")
    return rows


if __name__ == "__main__":
    main()
