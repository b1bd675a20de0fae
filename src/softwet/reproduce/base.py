"""The figure pipeline's contract: a figure is a list of sweep cases plus a maker.

Each figure module defines ``FIGURE = Figure(name, cases, make)``:
- ``cases(quick) -> list[Case]``: the units of work (softwet.sweep.Case), named uniquely across
  all figures (prefix them with the figure name unless a case is shared on purpose: equal names
  must then mean equal task and kwargs, and the case runs once);
- ``make(results, out_dir, quick) -> dict``: reads the finished cases (``results.load(name)``),
  writes ``out_dir/<name>.png``, ``.pdf`` and ``<name>.nc`` (the figure's data) and returns the
  checks the tests and docs/results.md use: a flat dict of numbers and booleans.

Parameters follow claims.md ("Parameters of the main figures"); the choices where the paper is
silent are the documented defaults (gamma_SL^0 = gamma_LV / 3, h_a = 5e-4 (meso), volume = the
reference cap), see docs/results.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: gamma_SV^1 / gamma_SL^1 of fig:transition, fig:tangential, fig:deformations
RATIOS = (1 / 3, 1.0, 3.0)
#: theta_Y^0 of fig:transition onwards, and of fig:sinking (deg)
THETA_Y0 = 21.06
THETA_Y0_SINKING = 48.19
#: gamma_SL^0 = gamma_SL^1 (the paper's gamma_SL^1 = gamma_SL^0; the value is our choice)
GAMMA_SL = 1.0 / 3.0
#: liquid angle at which fig:tangential / fig:deformations compare the models (deg)
THETA_COMPARE = 16.0


def ratio_tag(ratio: float) -> str:
    """File-safe tag of an asymmetry: 0.333 -> 'r0.333', 3 -> 'r3'."""
    return f"r{ratio:.3g}"


def surface_kwargs(ratio: float, lam_inf: float, theta_Y0: float = THETA_Y0) -> dict[str, float]:
    """Keyword overrides of SurfaceEnergies for one case (both models take them)."""
    return {"theta_Y0": theta_Y0, "gamma_SL0": GAMMA_SL, "gamma_SL1": GAMMA_SL,
            "gamma_SV1": ratio * GAMMA_SL, "lam_inf": lam_inf}


@dataclass(frozen=True)
class Figure:
    name: str
    cases: Callable[[bool], list[Any]]
    make: Callable[[Any, Path, bool], dict[str, Any]]
