"""The semi-discrete gradient dynamics and the BDF2 integrator (claims.md items 10-12)."""

import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from softwet.errors import ParameterError
from softwet.meso.dynamics import Kinetics, MesoDynamics, PeriodicLU
from softwet.meso.integrate import BDF2State, IntegrationError, StepOptions, bdf2
from softwet.meso.params import MesoParams

P = MesoParams(ell_ec=0.3, h_a=0.01).with_(lam_inf=1.2, gamma_SV1=1.0)


def _system(periodic: bool, n: int = 25, kin: Kinetics | None = None, p: MesoParams = P):
    kin = kin or Kinetics(2.0, 3.0)
    rng = np.random.default_rng(0)
    if periodic:
        x = np.sort(rng.uniform(-1, 1, n))
        return MesoDynamics(p, x, kin, period=2.5), rng
    x = np.sort(rng.uniform(-1, 1, n))
    return MesoDynamics(p, x, kin), rng


def _fields(d):
    x = d.x
    h = 0.02 + 0.1 * np.exp(-4 * x**2)
    return h, 0.01 * np.cos(x), d.du * x + (0 if d.periodic else 0.01 * np.sin(2 * x) * (1 - x**2))


def _diff(d):
    m = np.ones(d.N, bool)
    m[d.algebraic] = False
    return m


@pytest.mark.parametrize("periodic,long_wave,bond",
                         [(False, False, 0.0), (True, False, 0.0), (False, True, 0.0),
                          (False, False, 4.0)])
def test_jacobian_matches_finite_differences(periodic, long_wave, bond):
    """bond > 0: the hydrostatic Hessian's h row enters the pressure rows."""
    d, rng = _system(periodic, p=P.with_(long_wave=long_wave, bond=bond))
    y = d.state(*_fields(d)) + 1e-3 * rng.standard_normal(d.N)
    y[d.dirichlet] = 0.0
    yp = 0.1 * rng.standard_normal(d.N)
    cj, e = 7.0, 1e-7
    J = d.jacobian(y, cj).toarray()
    fd = np.empty_like(J)
    for k in range(d.N):
        dy = np.zeros(d.N)
        dy[k] = e
        fd[:, k] = (d.residual(y + dy, yp + cj * dy) - d.residual(y - dy, yp - cj * dy)) / (2 * e)
    assert np.abs(J - fd).max() < 1e-6 * np.abs(J).max()


@pytest.mark.parametrize("periodic", [False, True])
def test_energy_rate_is_minus_dissipation_and_mass_is_conserved(periodic):
    # dF/dt = -(D_h + D_xi + D_u) along the semi-discrete flow (fig:dynamics (d))
    d, _ = _system(periodic)
    y = d.state(*_fields(d))
    R = d.split(d.residual(y, np.zeros(d.N)))
    yp = np.zeros((d.n, 4))
    yp[:, :3] = -R[:, :3] / d.w[:, None]
    if not periodic:
        yp[[0, -1], 2] = 0.0
    yp = yp.ravel()
    G = d._nodal(d.energy.gradient(d.energy_state(y), d.par))  # exact dF/d(h, xi, u)
    rate = float(np.sum(G * d.split(yp)[:, :3]))
    D = sum(d.dissipation(y).values())
    assert rate == pytest.approx(-D, rel=1e-12)
    assert abs(np.dot(d.w, d.split(yp)[:, 0])) < 1e-14


def _run(d, y, t_end, **kw):
    st = BDF2State(0.0, y, kw.pop("dt0", 1e-5))
    steps = [(0.0, d.free_energy(y), d.volume(y))]
    bdf2(d, st, t_end, StepOptions(**kw), _diff(d), energy=d.free_energy,
         on_step=lambda s: steps.append((s.t, d.free_energy(s.y), d.volume(s.y))) and None)
    return st, np.array(steps)


@pytest.mark.parametrize("periodic, t_end", [(False, 50.0), (True, 20.0)])
def test_bdf2_conserves_volume_and_decreases_energy(periodic, t_end):
    d, _ = _system(periodic, 60, Kinetics(1.0, 1.0))
    st, hist = _run(d, d.state(*_fields(d)), t_end, rtol=1e-4, atol=1e-8)
    assert st.steps > 10
    assert np.all(np.diff(hist[:, 1]) <= 1e-12 * abs(hist[0, 1]))
    assert np.abs(hist[:, 2] / hist[0, 2] - 1).max() < 1e-12


def test_substrate_integral_decays_exponentially():
    # claims.md item 10: d/dt int xi dx = -(kappa / zeta) int xi dx (scenario 4)
    p = MesoParams(ell_ec=0.5, h_a=0.01)
    x = np.linspace(-4, 4, 61)
    zeta = 2.0
    d = MesoDynamics(p, x, Kinetics(1.0, zeta))
    y = d.state(np.full_like(x, p.h_a), 0.01 * np.exp(-(x / 0.3) ** 2), d.du * x)
    xi0 = d.xi_integral(y)
    rate = p.kappa / zeta
    st = BDF2State(0.0, y, 1e-6)
    t_end = 2 / rate
    bdf2(d, st, t_end, StepOptions(rtol=1e-10, atol=1e-14), _diff(d), energy=d.free_energy)
    assert d.xi_integral(st.y) == pytest.approx(xi0 * math.exp(-rate * t_end), rel=1e-6)


def test_bdf2_is_second_order():
    d, _ = _system(False, 40, Kinetics(1.0, 1.0))
    y0 = d.state(*_fields(d))
    t_end = 0.02

    def fixed(dt):
        st = BDF2State(0.0, y0.copy(), dt)
        bdf2(d, st, t_end, StepOptions(rtol=0.9, atol=1e3, dt0=dt, dt_max=dt), _diff(d))
        return st.y

    ref = fixed(t_end / 1024)
    errs = [np.abs(fixed(t_end / n) - ref)[_diff(d)].max() for n in (16, 32, 64)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 1.8), orders


def test_bad_input_and_failure_are_reported():
    with pytest.raises(ParameterError, match="zeta"):
        Kinetics(zeta=0.0)
    with pytest.raises(ParameterError, match="rtol"):
        StepOptions(rtol=2.0)
    d, _ = _system(False)
    st = BDF2State(0.0, d.state(*_fields(d)), 1e-3)
    with pytest.raises(IntegrationError, match="dt_min"):
        bdf2(d, st, 1.0, StepOptions(dt0=1e-3, dt_min=1e-3, max_newton=1, newton_tol=1e-30),
             _diff(d))
    assert st.t == 0.0 and st.rejected >= 1  # nothing accepted, nothing lost


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("cj", [1e-2, 1.0, 1e4])
def test_banded_factorisation_solves_like_sparse_lu(periodic, cj):
    # the banded LU (open) and the banded LU bordered by node 0 (periodic) against SuperLU of
    # the sparse Jacobian (itself checked against finite differences above)
    d, rng = _system(periodic, 60)
    y = d.state(*_fields(d)) + 1e-3 * rng.standard_normal(d.N)
    y[d.dirichlet] = 0.0
    r = rng.standard_normal(d.N)
    J = d.jacobian(y, cj).tocsc()
    ref = spla.splu(J).solve(r)
    x = d.linearize(y, cj).solve(r)
    # backward stable (normwise); forward as close as the conditioning allows (cond(J) grows
    # like 1 / cj: 1e12 at cj = 1e-2, where both solvers differ by ~5e-10)
    assert np.abs(J @ x - r).max() <= 1e-14 * abs(J).sum(axis=1).max() * np.abs(x).max()
    tol = 1e-10 if cj >= 1 else 1e-8
    assert np.abs(x - ref).max() <= tol * np.abs(ref).max()


def test_periodic_border_columns_stay_normal_numbers():
    # A11^-1 A12 decays away from the chain's ends; without the guard it passes through the
    # subnormal range (slow arithmetic) on a long chain at a large cj
    p = MesoParams(ell_ec=0.05, h_a=0.01).with_(lam_inf=1.2)
    x = np.linspace(0.0, 20.0, 4000, endpoint=False)
    d = MesoDynamics(p, x, Kinetics(), period=20.0)
    y = d.state(np.full_like(x, 0.03) + 1e-3 * np.cos(x), 0 * x, d.du * x)
    lin = d.linearize(y, 1e4)
    assert len(lin.blocks) == 1  # the whole chain: its end segments would meet
    X = np.abs(lin.blocks[0][1])
    assert np.all(X >= np.finfo(float).tiny)
    assert np.max(X) > 1e-3  # and the guard is far below the columns' size


@pytest.mark.parametrize("cj,segments", [(1e4, 2), (1e-2, 1)])
def test_periodic_border_columns_on_end_segments_solve_like_the_whole_chain(monkeypatch, cj,
                                                                            segments):
    # X = A11^-1 A12 from the chain's two end segments where it has decayed there to round-off
    # (at a large cj within a few nodes), from the whole chain where it has not (a small cj)
    p = MesoParams(ell_ec=0.05, h_a=0.01).with_(lam_inf=1.2)
    x = np.linspace(0.0, 20.0, 4000, endpoint=False)
    d = MesoDynamics(p, x, Kinetics(), period=20.0)
    y = d.state(np.full_like(x, 0.03) + 1e-3 * np.cos(x), 0 * x, d.du * x)
    r = np.random.default_rng(3).standard_normal(d.N)
    whole = d.linearize(y, cj)
    assert len(whole.blocks) == 1
    monkeypatch.setattr(PeriodicLU, "END_NODES", 16)
    ends = d.linearize(y, cj)
    assert len(ends.blocks) == segments
    if segments == 2:
        assert ends.blocks[0][0].stop < 4 * 4000 // 2  # much shorter than the chain
    J = d.jacobian(y, cj).tocsc()
    x_ends, x_whole = ends.solve(r), whole.solve(r)
    assert np.abs(J @ x_ends - r).max() <= 1e-14 * abs(J).sum(axis=1).max() * np.abs(x_ends).max()
    assert np.abs(x_ends - x_whole).max() <= 1e-12 * np.abs(x_whole).max()


def test_residual_after_linearize_and_kept_energy_are_those_of_the_state():
    # the system keeps the gradient of its last linearisation and the last energy: they must
    # be used only for that very state
    d, rng = _system(True, 40)
    y = d.state(*_fields(d))
    yp = 0.1 * rng.standard_normal(d.N)
    fresh = MesoDynamics(d.params, d.x, d.kinetics, d.period)
    d.linearize(y, 3.0)
    np.testing.assert_allclose(d.residual(y, yp), fresh.residual(y, yp), rtol=1e-12,
                               atol=1e-13 * np.abs(fresh.residual(y, yp)).max())
    y2 = y.copy()
    y2[0] += 1e-3
    d.linearize(y, 3.0)
    assert np.array_equal(d.residual(y2, yp), fresh.residual(y2, yp))
    assert d.free_energy(y) == fresh.free_energy(y)
    assert d.free_energy(y2) == fresh.free_energy(y2) != fresh.free_energy(y)


@pytest.mark.parametrize("periodic", [False, True])
def test_kept_factorisation_agrees_with_a_new_one_every_step_and_keeps_the_volume(periodic):
    # the factorisation kept across steps (IDA's rule on cj) changes the Newton iterates only
    # within the Newton tolerance: the runs agree to the integrator's tolerance, the volume stays
    # exact and the energy decreases
    d, _ = _system(periodic, 60, Kinetics(1.0, 1.0))
    y0 = d.state(*_fields(d))
    kept, hk = _run(d, y0.copy(), 20.0, rtol=1e-5, atol=1e-9)
    new, hn = _run(d, y0.copy(), 20.0, rtol=1e-5, atol=1e-9, reuse_dcj=0.0)
    assert kept.jacobians < 0.7 * kept.steps and new.jacobians >= new.steps
    assert kept.newton_failures <= kept.steps
    h = (kept.y - new.y)[_diff(d)]
    assert np.abs(h).max() < 1e-4 * np.abs(new.y[_diff(d)]).max()  # 2e-6 measured
    for hist in (hk, hn):
        assert np.all(np.diff(hist[:, 1]) <= 1e-12 * abs(hist[0, 1]))
        assert np.abs(hist[:, 2] / hist[0, 2] - 1).max() < 1e-12


def test_resumed_state_refactorises_the_kept_matrix_bitwise():
    # a checkpoint holds where the kept factorisation was computed (not the factorisation):
    # a resumed state rebuilds it and takes the same steps
    d, _ = _system(True, 60, Kinetics(1.0, 1.0))
    opts = StepOptions(rtol=1e-4, atol=1e-8)
    st = BDF2State(0.0, d.state(*_fields(d)), 1e-5)
    bdf2(d, st, 2.0, opts, _diff(d), energy=d.free_energy)
    assert st.jacobian_y is not None and st.lin is not None
    copy = BDF2State(st.t, st.y.copy(), st.dt, [(t, v.copy()) for t, v in st.history],
                     **{k: v for k, v in st.stats().items() if k not in ("t", "dt")})
    copy.jacobian_y = st.jacobian_y.copy()
    assert copy.lin is None
    bdf2(d, st, 20.0, opts, _diff(d), energy=d.free_energy)
    bdf2(d, copy, 20.0, opts, _diff(d), energy=d.free_energy)
    assert np.array_equal(st.y, copy.y) and st.steps == copy.steps
    assert copy.jacobians == st.jacobians  # the rebuilt matrix is not counted again


def test_newton_stops_on_the_error_left_in_the_iterate():
    # the test on rate / (1 - rate) |d| (IDA's) instead of |d| < 1e-3: about two iterations
    # per new factorisation, and the solution within the tolerance of a tight Newton solve
    d, _ = _system(False, 60, Kinetics(1.0, 1.0))
    y0 = d.state(*_fields(d))
    loose, _ = _run(d, y0.copy(), 20.0, rtol=1e-5, atol=1e-9, reuse_dcj=0.0)
    tight, _ = _run(d, y0.copy(), 20.0, rtol=1e-5, atol=1e-9, reuse_dcj=0.0, newton_tol=1e-6,
                    max_newton=20)
    assert loose.newton_iterations <= 2.5 * (loose.steps + loose.rejected)
    assert tight.newton_iterations > loose.newton_iterations
    m = _diff(d)
    assert np.abs(loose.y - tight.y)[m].max() < 1e-5 * np.abs(tight.y[m]).max()
