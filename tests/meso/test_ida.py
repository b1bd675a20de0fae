"""SUNDIALS IDA on the gradient dynamics, against our BDF2 (softwet.meso.ida): stepping with a
callback, restarts, consistent states and the OpenMP team size."""

import math

import numpy as np
import pytest

from softwet.errors import ConvergenceError, ParameterError
from softwet.meso.dynamics import Kinetics, MesoDynamics
from softwet.meso.ida import (
    _bundled_openmp,
    consistent_state,
    ida_integrate,
    initial_derivative,
    limit_openmp_threads,
)
from softwet.meso.integrate import BDF2State, StepOptions, bdf2
from softwet.meso.params import MesoParams

P = MesoParams(ell_ec=0.05, h_a=5e-3).with_(lam_inf=1.2, gamma_SV1=1.0)
T = [0.0, 1e-3, 1e-2, 0.1, 0.3, 1.0]


def _spreading(periodic: bool) -> tuple[MesoDynamics, np.ndarray]:
    """A 30 deg cap of half-width 0.9 (the drop spreads), its edge smoothed over ~h_a."""
    if periodic:
        x = np.linspace(-2.5, 2.5, 200, endpoint=False)
        d = MesoDynamics(P, x, Kinetics(1.0, 1.0), period=5.0)
    else:
        x = np.linspace(-2.5, 2.5, 201)
        d = MesoDynamics(P, x, Kinetics(1.0, 1.0))
    theta = math.radians(30)
    R = 0.9 / math.sin(theta)
    z = np.sqrt(np.maximum(R**2 - x**2, 0)) - R * math.cos(theta)
    h = P.h_a + 0.5 * (z + np.sqrt(z**2 + P.h_a**2))
    return d, d.state(h, 0 * x, d.du * x)


def _bdf2(d: MesoDynamics, y: np.ndarray, t_end: float, rtol: float) -> np.ndarray:
    diff = np.ones(d.N, bool)
    diff[d.algebraic] = False
    st = BDF2State(0.0, y.copy(), 1e-6)
    return bdf2(d, st, t_end, StepOptions(rtol=rtol), diff, energy=d.free_energy).y


@pytest.mark.parametrize(("periodic", "linsolver"),
                         [(False, "band"), (False, "sparse"), (True, "sparse")])
def test_ida_matches_bdf2_conserves_volume_and_decreases_energy(periodic, linsolver):
    d, y0 = _spreading(periodic)
    r = ida_integrate(d, y0, T, rtol=1e-6, linsolver=linsolver)
    assert r.success and r.y.shape == (len(T), d.N) and np.array_equal(r.y[0], y0)
    assert 0 < r.stats["steps"] <= r.stats["residual_evaluations"]
    assert r.stats["jacobian_evaluations"] > 0
    # the volume is a linear invariant kept by every Newton iterate (columns of K sum to 0)
    vol = np.array([d.volume(v) for v in r.y])
    assert np.abs(vol / vol[0] - 1).max() < 1e-12
    energy = np.array([d.free_energy(v) for v in r.y])
    assert np.all(np.diff(energy) < 0)
    # both are tolerance-controlled; bdf2's error test skips p, and its error against an IDA
    # reference at rtol = 1e-10 is ~2e-5 max h at t = 1 (IDA's ~1e-8): allow 1e-4 max h
    a, b = d.fields(r.y[-1]), d.fields(_bdf2(d, y0, T[-1], 1e-6))
    scale = d.fields(y0)["h"].max()
    for k in ("h", "xi", "u"):
        assert np.abs(a[k] - b[k]).max() < 1e-4 * scale, k


def test_initial_derivative_is_consistent():
    d, y0 = _spreading(False)
    yp = initial_derivative(d, y0)
    assert np.all(yp[d.algebraic] == 0) and np.all(yp[d.dirichlet] == 0)
    assert np.abs(d.residual(y0, yp)).max() < 1e-12 * np.abs(d.residual(y0, 0 * y0)).max()


def test_bad_input_and_failure_are_reported():
    d, y0 = _spreading(False)
    dp, yp0 = _spreading(True)
    with pytest.raises(ParameterError, match="linsolver"):
        ida_integrate(dp, yp0, [0.0, 1.0], linsolver="band")
    with pytest.raises(ParameterError, match="t_eval"):
        ida_integrate(d, y0, [1.0, 0.0])
    bad = y0.copy()
    bad[d.algebraic] += 1.0
    with pytest.raises(ParameterError, match="y0"):
        ida_integrate(d, bad, [0.0, 1.0])
    with pytest.raises(ConvergenceError, match="max_steps"):
        ida_integrate(d, y0, [0.0, 1.0], max_steps=3)

    class Broken:  # the residual turns non-finite after the start: IDA gives up
        def __init__(self) -> None:
            self.calls = 0

        def __getattr__(self, name):
            return getattr(d, name)

        def residual(self, y, yp):
            self.calls += 1
            return d.residual(y, yp) * (np.nan if self.calls > 5 else 1.0)

    with pytest.raises(ConvergenceError, match="IDA failed"):
        ida_integrate(Broken(), y0, [0.0, 1.0])


def test_on_step_sees_every_step_and_can_stop():
    d, y0 = _spreading(False)
    seen = []
    r = ida_integrate(d, y0, T, on_step=lambda t, y: seen.append((t, y)))
    assert len(seen) == r.stats["steps"] and not r.stopped
    t = np.array([s[0] for s in seen])
    assert np.all(np.diff(t) > 0) and t[-1] == T[-1] == r.t_final
    np.testing.assert_array_equal(seen[-1][1], r.y_final)
    np.testing.assert_array_equal(r.y[-1], r.y_final)
    assert r.dt_last == pytest.approx(t[-2] - t[-3])  # the last step only lands on T[-1]
    # stopped after the first step beyond 0.05: the outputs reached so far, the state there
    s = ida_integrate(d, y0, T, on_step=lambda t, y: t > 0.05)
    assert s.stopped and 0.05 < s.t_final < 0.1 and list(s.t) == T[:3]
    np.testing.assert_array_equal(s.y, r.y[:3])  # deterministic: the same steps
    assert s.t_final == t[t > 0.05][0] and s.stats["steps"] == np.count_nonzero(t <= s.t_final)


def test_consistent_state_fixes_only_the_algebraic_unknowns():
    d, y0 = _spreading(False)
    bad = y0.copy()
    bad[d.algebraic] += 1.0
    bad[d.dirichlet] = 1e-3
    y = consistent_state(d, bad)
    diff = np.ones(d.N, bool)
    diff[np.union1d(d.algebraic, d.dirichlet)] = False
    np.testing.assert_array_equal(y[diff], bad[diff])
    np.testing.assert_allclose(y, y0, rtol=1e-12, atol=1e-14)
    assert np.all(y[d.dirichlet] == 0)
    assert ida_integrate(d, y, [0.0, 1e-3]).success


def test_restart_late_in_the_run_is_cheap():
    """Restarted from a (made consistent) late state, IDA goes on with few steps when the
    pressures are out of its error test; with them in (absolute tolerance 1e-7 on p ~ 1), it
    is held back at low order and small steps (worse on finer meshes)."""
    d, y0 = _spreading(False)
    r = ida_integrate(d, y0, [0.0, 10.0])
    y = consistent_state(d, r.y_final)
    fast = ida_integrate(d, y, [10.0, 13.0], first_step=r.dt_last)
    slow = ida_integrate(d, y, [10.0, 13.0], first_step=r.dt_last, suppress_alg=False)
    assert fast.stats["steps"] <= 25 and 2 * fast.stats["steps"] < slow.stats["steps"]
    scale = d.fields(y0)["h"].max()
    assert np.abs(fast.y[-1] - slow.y[-1])[::4].max() < 1e-4 * scale


def test_runs_are_deterministic():
    d, y0 = _spreading(True)
    a, b = ida_integrate(d, y0, T[:4]), ida_integrate(d, y0, T[:4])
    np.testing.assert_array_equal(a.y, b.y)
    assert a.stats == b.stats


def test_openmp_team_of_the_bundled_runtime():
    lib = _bundled_openmp()
    if lib is None:
        assert limit_openmp_threads(1) is False
        pytest.skip("scikit-sundae without a bundled OpenMP runtime")
    before = lib.omp_get_max_threads()
    try:
        assert limit_openmp_threads(1) and lib.omp_get_max_threads() == 1
    finally:
        lib.omp_set_num_threads(before)
