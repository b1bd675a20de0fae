"""A glycerol drop on a 3 kPa gel, in physical units (docs/units.md).

The inputs are measured numbers with units; ``softwet.units.convert`` turns them, once, into
the neo-Hookean model's dimensionless groups (ell_ec = gamma_LV / (G R), the surface energies
over gamma_LV, ...), the model runs in those, and ``softwet.io.with_si`` adds the SI values of
every length, tension, pressure and energy of the result. Both geometries: the plane ridge (a
two-dimensional drop, energies per unit length) and the round drop (around an axis).

    python examples/units.py            # the 13 refinement levels of docs/units.md
"""

from __future__ import annotations

from typing import Any

import softwet
import softwet.io
import softwet.macro

#: the physical case of docs/units.md
GLYCEROL_ON_GEL: dict[str, Any] = {
    "gamma_LV": "63 mN/m",        # glycerol
    "shear_modulus": "3 kPa",     # a soft gel
    "radius": "50 um",            # contact-line half-width R
    "gamma_SL0": "21 mN/m",
    "gamma_SL1": "21 mN/m",       # Shuttleworth coefficients (gamma_SV^1 = 3 gamma_SL^1, fig4)
    "gamma_SV1": "63 mN/m",
    "theta_Y0": "60 deg",
    "lam_inf": 1.2,               # a stretch has no units
}


def main(levels: int = 13, ell_resolution: float = 500.0,
         geometries: tuple[str, ...] = ("plane", "axisymmetric"), **inputs: Any
         ) -> list[dict[str, Any]]:
    """One neo-Hookean equilibrium per geometry; returns and prints one row each: the
    dimensionless and the SI values of the liquid angle, the ridge height, the half-width, the
    Laplace pressure and the energy, with the conversion's text. ``levels`` and
    ``ell_resolution`` (RefineOptions: 0 runs exactly ``levels``) set the mesh; ``inputs``
    replace entries of GLYCEROL_ON_GEL."""
    case = {**GLYCEROL_ON_GEL, **inputs}
    refine = softwet.macro.RefineOptions(levels=levels, ell_resolution=ell_resolution)
    rows = []
    for geometry in geometries:
        conv = softwet.units.convert("macro", geometry, **case)
        res = softwet.macro.equilibrium(refine_opts=refine, **conv.params)
        ds = softwet.io.with_si(res.to_xarray(), conv.scales(), conv.attrs())
        row = {"geometry": geometry, "ell_ec": conv.params["ell_ec"],
               "theta_Y_inf_deg": float(ds["theta_Y_inf_deg"]),
               "theta_L_deg": float(ds["theta_L_deg"]), "explanation": conv.explain()}
        for name in ("ridge_height", "r", "pressure", "energy"):
            row[name] = float(ds[name])
            row[f"{name}_si"] = (float(ds[f"{name}_si"]), ds[f"{name}_si"].attrs["units"])
        rows.append(row)
        print(conv.explain())
        print(f"{geometry}: theta_L = {row['theta_L_deg']:.4f} deg (rigid limit "
              f"{row['theta_Y_inf_deg']:.4f} deg)")
        for name in ("ridge_height", "r", "pressure", "energy"):
            si, units = row[f"{name}_si"]
            print(f"  {name:<13} {row[name]:<12.6g} -> {si:.6g} {units}")
        print()
    return rows


if __name__ == "__main__":
    main()
