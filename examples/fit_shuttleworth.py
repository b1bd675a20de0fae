"""Fit the Shuttleworth coefficients gamma_SV^1, gamma_SL^1 to liquid angles and a ridge profile.

A synthetic experiment (docs/fitting.md, "Worked example"): theta_L at five prestretches in
[1, 1.5] and the substrate's ridge profile at lam_inf = 1.5, computed with the mesoscopic model
at a known truth and given Gaussian noise (0.1 deg, 1 % of the ridge height), written as the
documented CSV files (x in micrometres for a drop of R = 50 um), then fitted from those files as
``softwet fit fit.toml`` would: estimates, standard errors, correlation, 95 % profile-likelihood
intervals, the figure fit.png and the result fit.json (reloaded with softwet.fit.load).

Run: python examples/fit_shuttleworth.py [out_dir]
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import softwet
from softwet.io import data as io_data


def main(out_dir: str = "out/fit", geometry: str = "plane", ell_ec: float = 0.1,
         theta_Y0: float = 45.0, gamma_SV1: float = 0.6, gamma_SL1: float = 0.3,
         lam_inf: tuple[float, ...] = (1.0, 1.125, 1.25, 1.375, 1.5), n_profile: int = 41,
         unknowns: tuple[str, ...] = ("gamma_SV1", "gamma_SL1"), profile_ci: bool = True,
         seed: int = 1, radius_um: float = 50.0) -> softwet.fit.FitResult:
    """Make the data files, fit ``unknowns`` (the others at the truth), return the result."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    truth = {"theta_Y0": theta_Y0, "ell_ec": ell_ec, "gamma_SV1": gamma_SV1,
             "gamma_SL1": gamma_SL1, "geometry": geometry}
    angles, profile = softwet.fit.synthetic(truth, lam_inf=lam_inf, profile_lam=max(lam_inf),
                                            seed=seed, n_profile=max(n_profile, 2))
    io_data.write_csv(angles, out / "angles.csv")
    data: list[dict] = [{"kind": "angles", "file": out / "angles.csv"}]
    if n_profile:  # the profile in micrometres, as a profilometer would give it
        um = replace(profile, x=profile.x * radius_um, xi=profile.xi * radius_um,
                     sigma_xi=profile.sigma_xi * radius_um, units="um")
        io_data.write_csv(um, out / "profile.csv")
        data.append({"kind": "profile", "file": out / "profile.csv",
                     "radius": f"{radius_um} um"})
    known = {k: v for k, v in truth.items() if k not in unknowns}
    _write_config(out / "fit.toml", known, unknowns, data)  # the same fit: softwet fit fit.toml
    res = softwet.fit(data, {k: (0.0, 1.5, 0.45) for k in unknowns}, known=known,
                      profile_ci=profile_ci, out=out / "fit.json", plot=out / "fit.png")
    assert res.names == list(unknowns)
    return softwet.fit.load(out / "fit.json")  # what was written: the inputs and the fit


def _write_config(path: Path, known: dict, unknowns: tuple[str, ...], data: list[dict]) -> None:
    """The TOML of `softwet fit` for this fit (docs/fitting.md, Configuration)."""
    def val(v: object) -> str:
        return f'"{v}"' if isinstance(v, str) else repr(v)

    lines = ['model = "meso"', 'out = "fit.json"', 'plot = "fit.png"', "", "[known]"]
    lines += [f"{k} = {val(v)}" for k, v in known.items()]
    lines += ["", "[unknowns]"] + [f"{k} = {{lo = 0.0, hi = 1.5, start = 0.45}}" for k in unknowns]
    for d in data:
        lines += ["", "[[data]]", f'kind = "{d["kind"]}"', f'file = "{Path(d["file"]).name}"']
        lines += [f'radius = "{d["radius"]}"'] if "radius" in d else []
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    r = main(*sys.argv[1:2])
    for name, p in r.summary()["params"].items():
        print(f"{name} = {p['estimate']:.4f} +- {p['stderr']:.4f}, 95 % interval "
              f"[{p['ci95'][0]:.4f}, {p['ci95'][1]:.4f}]")
    print(f"correlation {r.corr[0][-1]:+.4f}, chi2 = {r.chi2:.2f} ({r.dof} dof)")
