"""Pseudo-arclength branches agree with direct equilibria and handle every parameter."""

import numpy as np
import pytest

from softwet.errors import ParameterError
from softwet.meso.continuation import branch
from softwet.meso.equilibria import equilibrium


def test_ell_ec_branch_matches_direct_solves():
    ds = branch(param="ell_ec", start=1e-2, stop=3.0, min_points=20, lam_inf=1.2, gamma_SV1=1.0)
    assert ds.attrs["stopped"] == "" and ds.sizes["point"] >= 20
    assert ds.ell_ec.values[-1] == pytest.approx(3.0, rel=1e-12)
    # monotone Young -> Neumann transition along the branch
    assert np.all(np.diff(ds.theta_L_deg.values) < 1e-6)
    direct = equilibrium(ell_ec=3.0, lam_inf=1.2, gamma_SV1=1.0)
    assert abs(ds.theta_L_deg.values[-1] - direct.theta_L_deg) < 1e-3
    assert np.all(np.abs(ds.xi_integral.values) < 1e-9)
    assert ds.h.dims == ("profile", "x_profile")


@pytest.mark.parametrize("param,start,stop", [("lam_inf", 1.0, 1.2), ("gamma_SV1", 1 / 3, 1.0),
                                              ("volume", 0.25, 0.5)])
def test_other_parameters(param, start, stop):
    ds = branch(param=param, start=start, stop=stop, min_points=5, ell_ec=0.3)
    assert ds.attrs["stopped"] == ""
    assert ds[param].values[-1] == pytest.approx(stop, rel=1e-12)
    direct = equilibrium(ell_ec=0.3, **{param: stop})
    assert abs(ds.theta_L_deg.values[-1] - direct.theta_L_deg) < 1e-3
    assert ds.volume.values[-1] == pytest.approx(direct.params.volume_value, rel=1e-10)


def test_bad_parameter_name():
    with pytest.raises(ParameterError, match="param"):
        branch(param="kappa", start=1.0, stop=2.0)


class _Parabola:
    """Toy family G_i(z, t) = z_i^2 + t - 1 (diagonal Jacobian): a fold at t = 1, z = 0."""

    def __init__(self, t: float) -> None:
        self.t = t

    def residual_jacobian(self, z):
        from softwet.meso.solver import Bordered

        n = z.size
        J = Bordered(2 * z[None, :], (0, 0), np.zeros((n, 0)), np.zeros((0, n)), np.zeros((0, 0)))
        return z**2 + self.t - 1, J

    def dresidual(self, z, name):
        return np.ones_like(z)

    def scale(self, z):
        return np.ones_like(z)

    def admissible(self, z):
        return bool(np.all(np.isfinite(z)))


def test_follow_detects_fold_and_turns_back():
    from softwet.meso.continuation import ContinuationOptions, follow
    from softwet.solvers import NewtonOptions

    seen = []
    stats = follow(_Parabola, np.ones(3), 0.0, 2.0, "t", NewtonOptions(tol=1e-12),
                   ContinuationOptions(ds0=0.05, ds_max=0.1),
                   on_point=lambda pr, z, t: seen.append((t, z[0])))
    # the branch z = +sqrt(1 - t) turns at t = 1 onto z = -sqrt(1 - t) and leaves [0, 2] at t < 0
    assert len(stats.folds) == 1 and abs(stats.folds[0] - 1) < 0.02
    assert "after a fold" in stats.stopped
    t_end, z_end = seen[-1]
    assert t_end < 0 and z_end < -1
    for t, z in seen:
        assert abs(z * z + t - 1) < 1e-10


def test_a_steep_drop_follows_the_whole_softness_range():
    """claims the issue's item 16: theta_Y^0 = 85 deg (well posed with gamma_SL^0 = gamma_LV)
    from ell_ec = 1e-3 to 1e2 without a stop, from Young's angle down."""
    ds = branch(param="ell_ec", start=1e-3, stop=100.0, min_points=20, theta_Y0=85.0,
                gamma_SL0=1.0)
    assert ds.attrs["stopped"] == "" and ds.sizes["point"] >= 20
    theta = ds["theta_L_deg"].values
    assert abs(theta[0] - 85.0) < 0.1 and theta[-1] < 60.0
    assert np.all(np.diff(theta) < 1e-6)


def test_a_branch_ends_where_the_states_become_inadmissible():
    """gamma_SV^1 growing at lam_inf = 1.3: the wet side, stretched beyond lam_inf, becomes
    completely wet (|cos theta_Y(lam)| >= 1) near gamma_SV^1 = 1.2, and the branch stops there
    by name instead of running into meaningless states: the refused point is the step after the
    last one returned (at most max_step = 1.7 / 9 further)."""
    import re

    from softwet.physics import SurfaceEnergies

    ds = branch(param="gamma_SV1", start=0.3, stop=2.0, lam_inf=1.3, min_points=10)
    assert "edge of the admissible states" in ds.attrs["stopped"]
    g_last = ds["gamma_SV1"].values[-1]
    g_refused = float(re.search(r"gamma_SV1 = ([0-9.]+)", ds.attrs["stopped"]).group(1))
    assert 0.9 < g_last < g_refused <= g_last + 1.7 / 9 + 1e-3 < 1.3
    for g1, lam in zip(ds["gamma_SV1"].values, ds["lam_max"].values, strict=True):
        s = SurfaceEnergies(gamma_SV1=g1, lam_inf=1.3)
        assert abs(s.cos_theta_Y(lam)) < 1  # every point returned is admissible
