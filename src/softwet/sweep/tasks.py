"""Ready-made sweep tasks: ``Case(name, "softwet.sweep.tasks:<function>", kwargs)``.

Each returns an xarray Dataset. Heavy modules are imported inside the functions so that
importing this module (in the parent, or to unpickle a case) stays cheap.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from typing import Any

import xarray as xr


def meso_equilibrium(**kw: Any) -> xr.Dataset:
    """One mesoscopic equilibrium; kw are parameter changes (ell_ec, lam_inf, gamma_SV1, ...)."""
    from softwet.meso.equilibria import equilibrium

    return equilibrium(**kw).to_xarray()


def meso_branch(param: str = "ell_ec", start: float | None = None, stop: float | None = None,
                min_points: int = 0, **kw: Any) -> xr.Dataset:
    """A whole continuation branch in ``param``: one case, so it is never cut into cold starts."""
    from softwet.meso.continuation import branch

    return branch(param=param, start=start, stop=stop, min_points=min_points, **kw)


def macro_chain(ell_ec_values: Sequence[float] | None = None, levels: int | None = None,
                **kw: Any) -> xr.Dataset:
    """A warm-started neo-Hookean chain over ``ell_ec_values`` (one case, one warm start)."""
    from softwet.macro import RefineOptions, chain

    opts = RefineOptions(levels=levels) if levels is not None else None
    values = list(ell_ec_values) if ell_ec_values is not None else None
    return chain(ell_ec_values=values, refine_opts=opts, **kw).to_xarray()


def macro_equilibrium(levels: int | None = None, ell_resolution: float | None = None,
                      **kw: Any) -> xr.Dataset:
    """One neo-Hookean equilibrium; ``levels`` of adaptive refinement (and RefineOptions'
    ``ell_resolution``, 0: no extra levels for ell_ec), kw parameter changes."""
    from softwet.macro import RefineOptions, equilibrium

    ro = {k: v for k, v in (("levels", levels), ("ell_resolution", ell_resolution))
          if v is not None}
    return equilibrium(refine_opts=RefineOptions(**ro) if ro else None, **kw).to_xarray()


def meso_evolve(**kw: Any) -> xr.Dataset:
    """A dynamics run (softwet.meso.evolution.evolve keyword arguments)."""
    from softwet.meso.evolution import evolve

    return evolve(**kw)


def sleep_task(seconds: float = 0.5, value: float = 1.0, fail: bool = False) -> xr.Dataset:
    """Sleep, then return ``value``: for tests and demos of the engine (pid and times in attrs)."""
    started = time.time()
    time.sleep(seconds)
    if fail:
        raise RuntimeError("requested failure")
    return xr.Dataset({"value": ((), float(value))},
                      attrs={"pid": os.getpid(), "started": started, "finished": time.time()})
