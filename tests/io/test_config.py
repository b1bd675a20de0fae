"""TOML configuration files."""

from __future__ import annotations

import pytest

from softwet.cli.meso import equilibrium_cmd
from softwet.errors import ParameterError
from softwet.io import config

#: the options and tables of `softwet meso equilibrium`
OPTIONS = [p.name for p in equilibrium_cmd.params if p.name]


def load_config(path, allowed=OPTIONS):
    return config.load_config(path, allowed, equilibrium_cmd.tables)

TOML = """
ell-ec = 0.3
theta_y0 = 30.0
full-domain = true
[surface]
lam-inf = 1.2
gamma_SV1 = 1.0
[mesh]
dx-cl = 0.2
mesh_growth = 0.04
[solver]
max-iter = 60
"""


def write(tmp_path, text: str):
    path = tmp_path / "c.toml"
    path.write_text(text)
    return path


def test_flat_names(tmp_path) -> None:
    cfg = load_config(write(tmp_path, TOML))
    assert cfg == {"ell_ec": 0.3, "theta_y0": 30.0, "full_domain": True, "lam_inf": 1.2,
                   "gamma_sv1": 1.0, "mesh_dx_cl": 0.2, "mesh_growth": 0.04, "max_iter": 60}


@pytest.mark.parametrize("text, key", [("elll_ec = 1", "elll_ec"), ("[mesh]\nell_ec = 1", "ell_ec"),
                                       ("[grid]\ndx = 1", "grid"), ("[solver]\ndx_cl = 1", "dx_cl")])
def test_unknown_key(tmp_path, text: str, key: str) -> None:
    with pytest.raises(ParameterError, match=key) as err:
        load_config(write(tmp_path, text))
    assert "expected" in str(err.value)


def test_allowed_subset_and_duplicates(tmp_path) -> None:
    with pytest.raises(ParameterError, match="one of ell_ec, h_a"):
        load_config(write(tmp_path, "tol = 1e-8"), allowed=["ell_ec", "h_a"])
    with pytest.raises(ParameterError, match="once"):
        load_config(write(tmp_path, "ell-ec = 1\nell_ec = 2"))


def test_invalid_toml(tmp_path) -> None:
    with pytest.raises(ParameterError, match="TOML"):
        load_config(write(tmp_path, "ell_ec = "))
