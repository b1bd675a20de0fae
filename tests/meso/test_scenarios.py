"""Slow validations of the dynamics scenarios (run with: python -m pytest -m slow)."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).parents[2] / "examples" / "spreading.py"


def _example():
    spec = importlib.util.spec_from_file_location("spreading_example", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_spreading_ends_at_equilibrium_and_orders_D_u(tmp_path):
    rows = {r["ratio"]: r for r in _example().main(str(tmp_path))}
    for r in rows.values():
        # issue 3: the end state equals the equilibrium solver's result
        assert abs(r["theta_L_end"] - r["theta_L_eq"]) < 0.05
        assert abs(r["r_end"] / r["r_eq"] - 1) < 1e-3
    # claims.md item 12: D_u is largest for the strongly asymmetric case (and least when symmetric)
    assert rows[3.0]["int_D_u"] > rows[1 / 3]["int_D_u"] > rows[1.0]["int_D_u"]
    assert (tmp_path / "kymograph.png").exists() and (tmp_path / "dissipation.png").exists()
