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


def test_units_glycerol_on_gel_is_converted_once() -> None:
    """examples/units.py (docs/units.md) on the start mesh: ell_ec = gamma_LV / (G R) =
    0.063 / (3e3 * 50e-6) = 0.42, the rigid limit theta_Y(J_inf) from Young's law with the
    energies over gamma_LV (eq:Young: cos theta_Y0 + (gamma_SV^1 - gamma_SL^1) g(J) / gamma_LV,
    J = lam_inf in the plane, lam_inf^2 around an axis), SI values = dimensionless times R^n."""
    import math

    rows = load("units").main(levels=0, ell_resolution=0)
    R = 50e-6
    for row in rows:
        assert row["ell_ec"] == pytest.approx(0.063 / (3e3 * R), rel=1e-15)
        J = 1.2 if row["geometry"] == "plane" else 1.2**2
        cos = math.cos(math.radians(60)) + (1 - 1 / 3) * (J - 1 - math.log(J))
        assert row["theta_Y_inf_deg"] == pytest.approx(math.degrees(math.acos(cos)), abs=1e-9)
        assert row["ridge_height_si"] == (pytest.approx(row["ridge_height"] * R, rel=1e-14), "m")
        energy = (0.063 * R, "J/m") if row["geometry"] == "plane" else (0.063 * R**2, "J")
        assert row["energy_si"] == (pytest.approx(row["energy"] * energy[0], rel=1e-14),
                                    energy[1])


def test_fit_shuttleworth_recovers_the_coefficient(tmp_path: Path) -> None:
    """examples/fit_shuttleworth.py (docs/fitting.md) at a reduced size: three angles in the
    rigid limit (ell_ec = 1e-3), gamma_SV1 fitted from the CSV file: within 3 standard errors of
    the truth 0.6, and the standard error that of eq:Young linearised, sigma / sqrt(sum
    (g(lam) / sin theta_L)^2) (rad), g = lam - 1 - log lam."""
    import math

    res = load("fit_shuttleworth").main(out_dir=str(tmp_path), ell_ec=1e-3, n_profile=0,
                                        lam_inf=(1.0, 1.25, 1.5), unknowns=("gamma_SV1",),
                                        profile_ci=False)
    est, se = res.estimate[0], res.stderr[0]
    assert abs(est - 0.6) < 3 * se
    cols = res.data[0]["columns"]
    s = sum((lam - 1 - math.log(lam)) ** 2 / math.sin(math.radians(th)) ** 2
            for lam, th in zip(cols["lam_inf"], cols["theta_L"], strict=True))
    assert se == pytest.approx(math.radians(0.1) / math.sqrt(s), rel=0.02)
    assert (tmp_path / "fit.png").stat().st_size > 10_000
