"""Both models on one setup: comparisons that need the neo-Hookean and the mesoscopic model.

``soft_limit_pair`` solves both in the soft limit on the same finite substrate (claims.md items
3 and 4; docs/results.md, "The soft limit depends on the substrate size").
"""

from __future__ import annotations

import time
from typing import Any

import xarray as xr

from softwet.errors import ParameterError

#: the meso soft-limit drop on the NH's substrate: its domain does not grow with ell_ec
#: (MeshOptions.domain_length = max(L_min r, r + L_ell ell_ec); L_ell must be > 0)
_NO_ELL_GROWTH = 1e-9
#: first guess of the meso r at ell_ec / r >> 1 (drop half-widths; 0.81 .. 0.87 measured)
_MESO_R_SOFT = 0.85


def soft_limit_pair(ell_ec: float = 100.0, width: float = 8.0, levels: int = 8,
                    **surface_kw: Any) -> xr.Dataset:
    """Both models in the soft limit on the same substrate size (claims.md items 3 and 4).

    The NH substrate is ``width`` R wide with its sides held at the prestretch. For ell_ec >> width
    the surface alone balances and its total length is fixed, so theta_L depends on the width
    (docs/results.md, "The soft limit depends on the substrate size"). The meso drop is therefore
    solved on the NH's domain, half-length L / r = lam_inf (width / 2) / r_NH, whose ends hold
    u = u'_inf x like the NH sides, at the NH softness ell_ec / r_NH.
    """
    from softwet import macro, meso

    if surface_kw.get("geometry", "plane") != "plane":
        raise ParameterError("geometry", surface_kw["geometry"], "plane",
                             "soft_limit_pair matches the meso domain to the plane NH substrate")
    t0 = time.perf_counter()
    nh = macro.equilibrium(macro.MacroParams(width=width, ell_ec=ell_ec).with_(**surface_kw),
                           macro.RefineOptions(levels=levels, ell_resolution=0.0)).summary()
    lam_inf = float(surface_kw.get("lam_inf", 1.0))
    L_over_r, ell_over_r = lam_inf * width / 2 / nh["r"], ell_ec / nh["r"]
    mesh = meso.MeshOptions(L_min=L_over_r, L_ell=_NO_ELL_GROWTH)
    r = meso.equilibrium(ell_ec=ell_over_r * _MESO_R_SOFT, mesh=mesh, **surface_kw).r
    meso_res = meso.equilibrium(ell_ec=ell_over_r * r, mesh=mesh, **surface_kw)
    meso = meso_res.summary()
    keys = ("theta_L_deg", "r", "ell_ec_over_r", "lam_SL", "lam_SV")
    data = {f"{model}_{k}": float(res[k]) for model, res in (("nh", nh), ("meso", meso))
            for k in keys}
    data["meso_L_over_r"] = float(meso_res.x.max() / meso_res.r)  # the domain solved on
    ds = xr.Dataset({k: ((), v) for k, v in data.items()})
    ds.attrs.update(width=float(width), ell_ec=float(ell_ec), levels=int(levels),
                    seconds=time.perf_counter() - t0, **{k: float(v) for k, v in surface_kw.items()})
    return ds
