"""Every example runs, at a reduced size, and gives the number theory fixes (as scikit-fem's
tests/test_examples.py): each example is a ``main()`` with keyword parameters that imports only
the public API."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).parents[1] / "examples"
#: what an example may import: the public API (docs/architecture.md)
PUBLIC = {"softwet", "softwet.meso", "softwet.macro", "softwet.plots", "softwet.compare",
          "softwet.physics", "softwet.analysis", "softwet.io", "softwet.sweep"}


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.stem)
def test_examples_import_only_the_public_api(path: Path) -> None:
    tree = ast.parse(path.read_text())
    names = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    names += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    ours = [n for n in names if n and n.split(".")[0] == "softwet"]
    assert ours and set(ours) <= PUBLIC, ours
    assert callable(load(path.stem).main)


def test_spreading_conserves_the_liquid(tmp_path: Path) -> None:
    rows = load("spreading").main(out_dir=str(tmp_path), t_end=1.0, ratios=(3.0,), h_a=5e-3)
    assert rows[0]["volume_change"] < 1e-12  # eq:graddyn1 is conservative
    assert (tmp_path / "kymograph.png").stat().st_size > 1000


def test_dewetting_breaks_up_and_coarsens(tmp_path: Path) -> None:
    ds = load("dewetting").main(out_dir=str(tmp_path), wavelengths=4, t_end=3e4, snapshots=10)
    n = ds["n_drops"].values
    # about one drop per spinodal wavelength, then coarsening to fewer
    assert 3 <= n.max() <= 5 and 0 < n[-1] < n.max()
    V = ds["volume"].values
    assert np.ptp(V) / V[0] < 1e-12


def test_soft_limit_models_agree_on_a_common_substrate_and_depend_on_its_width() -> None:
    """claims.md items 3 and 4: on the same substrate the two models agree, and both angles fall
    as the substrate widens; the unbounded GD drop lies well below the 8R one for gamma_SV^1 =
    3 gamma_SL^1 at lam_inf = 1.2 (docs/results.md)."""
    rows = load("soft_limit_domain").main(widths=(8.0, 16.0), lam_infs=(1.2,), levels=4)
    w8, w16, free = rows
    for row in (w8, w16):
        assert abs(row["nh_theta_L_deg"] - row["meso_theta_L_deg"]) < 0.3
        assert abs(row["nh_lam_SL"] - row["meso_lam_SL"]) < 0.01
        assert abs(row["nh_lam_SV"] - row["meso_lam_SV"]) < 0.01
        # the meso domain is the NH's: L / r = lam_inf (W / 2) / r_NH
        assert abs(row["meso_L_over_r"] / (1.2 * row["W"] / 2 / row["nh_r"]) - 1) < 0.02
    for model in ("nh", "meso"):
        assert w16[f"{model}_theta_L_deg"] < w8[f"{model}_theta_L_deg"] - 0.15
    # the dry side relaxes to lam_inf only on an unbounded substrate
    assert free["meso_theta_L_deg"] < w8["meso_theta_L_deg"] - 0.5
    assert abs(free["meso_lam_SV"] - 1.2) < 0.005 < 1.2 - w8["meso_lam_SV"]
