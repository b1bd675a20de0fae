"""fig:deformations_lambda0: fig:deformations without prestretch (lam_inf = 1).

The same cases and panels as fig6 at lam_inf = 1, theta_L ~ 16 deg found again by root finding
in ell_ec. claims.md item 9: the Shuttleworth effect is much weaker, since g(lam) is minimal at
lam = 1, so the horizontal displacements and the stretch variations (``*_max_u_rel_over_r_*``,
``*_max_dlam_*``) are much smaller than fig6's, with no qualitative change between the asymmetries.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from softwet.reproduce.base import Figure
from softwet.reproduce.fig6 import comparison_cases, make_deformations

LAM_INF = 1.0


def cases(quick: bool) -> list[Any]:
    """The theta_L ~ 16 deg cases of both models at lam_inf = 1."""
    return comparison_cases(LAM_INF, quick)


def make(results: Any, out_dir: Path, quick: bool) -> dict[str, Any]:
    """fig:deformations_lambda0; the checks have fig6's keys, for a direct comparison."""
    return make_deformations("fig8", LAM_INF, results, out_dir)


FIGURE = Figure("fig8", cases, make)
