"""Dewetting of a flat film and coarsening of the drops on a soft prestretched substrate.

A film of 3 h_a (linearly unstable: d2f/dh2 < 0) with a small random perturbation on a periodic
domain of ``wavelengths`` spinodal wavelengths (100 by default: about 100 drop sizes, 20k nodes)
breaks up into drops that then coarsen; the run records the number of drops and their mean size
(width) against time. The default run is long (docs/dynamics.md, docs/benchmarks.md).

Run: python examples/dewetting.py [out_dir]
"""

from __future__ import annotations

import sys
from pathlib import Path

import xarray as xr

from softwet import meso
from softwet.plots import plot_coarsening


def main(out_dir: str = "out/dewetting", wavelengths: float = 100.0, t_end: float = 1e6,
         ell_ec: float = 0.05, lam_inf: float = 1.2, h_a: float = 0.01, snapshots: int = 60,
         resume: bool = False) -> xr.Dataset:
    """Run (or resume) the film; returns the run and writes coarsening.png."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = meso.MesoParams(ell_ec=ell_ec, h_a=h_a).with_(lam_inf=lam_inf)
    length = wavelengths * meso.spinodal_wavelength(p, 3 * h_a)
    ds = meso.evolve(p, initial="film", length=length, t_end=t_end, snapshots=snapshots,
                     out=out / "film.nc", checkpoint_every=60.0, resume=resume)
    plot_coarsening(ds, out / "coarsening.png")
    return ds


if __name__ == "__main__":
    run = main(*sys.argv[1:2])
    for t, n, s in zip(run.time.values, run.n_drops.values, run.mean_drop_size.values,
                       strict=True):
        print(f"t = {t:10.4g}  drops = {int(n):4d}  mean size = {s:.4g}")
