"""The soft limit on a finite substrate (examples/soft_limit_domain.py, docs/results.md).

claims.md items 3 and 4: on the same substrate the two models agree, and both angles fall as
the substrate widens; the unbounded GD drop lies well below the 8R one for gamma_SV^1 = 3
gamma_SL^1 at lam_inf = 1.2.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

EXAMPLE = Path(__file__).parents[2] / "examples" / "soft_limit_domain.py"


def test_models_agree_on_a_common_substrate_and_depend_on_its_width() -> None:
    spec = importlib.util.spec_from_file_location("soft_limit_domain", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = mod.main(widths=(8.0, 16.0), lam_infs=(1.2,), levels=4)
    w8, w16, free = rows
    for row in (w8, w16):
        assert abs(row["nh_theta_L_deg"] - row["meso_theta_L_deg"]) < 0.3
        assert abs(row["nh_lam_SL"] - row["meso_lam_in"]) < 0.01
        assert abs(row["nh_lam_SV"] - row["meso_lam_out"]) < 0.01
        # the meso domain is the NH's: L / r = lam_inf (W / 2) / r_NH
        assert abs(row["meso_L_over_r"] / (1.2 * row["W"] / 2 / row["nh_r"]) - 1) < 0.02
    for model in ("nh", "meso"):
        assert w16[f"{model}_theta_L_deg"] < w8[f"{model}_theta_L_deg"] - 0.15
    # the dry side relaxes to lam_inf only on an unbounded substrate
    assert free["meso_theta_L_deg"] < w8["meso_theta_L_deg"] - 0.5
    assert abs(free["meso_lam_out"] - 1.2) < 0.005 < 1.2 - w8["meso_lam_out"]
