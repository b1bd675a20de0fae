"""Bordered equilibrium equations of the mesoscopic model and the bordered banded solver."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softwet.meso.energy import NFIELD, banded_to_dense
from softwet.meso.equilibria import make_problem
from softwet.meso.mesh import MeshOptions
from softwet.meso.params import CONTINUATION, MesoParams
from softwet.meso.problem import MesoProblem, initial_radius
from softwet.meso.solver import Bordered
from softwet.physics import SurfaceEnergies

H_A = 1e-2
COARSE = MeshOptions(dx_cl=2, window=10, growth=0.3)
PARAMS = {
    "asym_prestretch": MesoParams(surface=SurfaceEnergies(gamma_SV1=1.0, lam_inf=1.2), h_a=H_A),
    "sym_longwave": MesoParams(surface=SurfaceEnergies(lam_inf=1.1), h_a=H_A, ell_ec=0.3,
                               long_wave=True),
}


def dense(J: Bordered) -> np.ndarray:
    return np.block([[banded_to_dense(J.ab, J.bands), J.B], [J.C, J.D]])


def build(name: str, symmetric: bool, seed: int = 0) -> tuple[MesoProblem, np.ndarray]:
    """Problem on a coarse mesh and a generic admissible state near the cap (a != 1, Q != 0)."""
    params = PARAMS[name].with_(full_domain=not symmetric)
    pr = make_problem(params, initial_radius(params), COARSE)
    rng = np.random.default_rng(seed)
    z = pr.cap_state()
    f = pr.fields(z)
    # a smooth cap (its edge rounded over ~h_a) rather than the resolved rigid profile, whose
    # contact region varies on a fraction of this coarse mesh's spacing
    th = math.radians(params.theta_Y_inf_deg)
    cap = params.geom.cap_height(pr.X, abs(pr.X[pr.i_pin]), th)
    s = params.h_a / math.log(2.0)
    f[:, 0] = params.h_a + s * np.logaddexp(0.0, cap / s)
    f[:, 0] *= np.exp(0.2 * rng.uniform(-1, 1, pr.n))
    f[:, 1] += 1e-3 * rng.standard_normal(pr.n)
    f[:, 2] += 1e-3 * rng.standard_normal(pr.n)
    z[pr.N: -1] *= 1 + 0.1 * rng.uniform(-1, 1, pr.k - 1)
    if not symmetric:
        z[pr.N + 1] = 0.3  # centre multiplier Q
    z[-1] = 1.03
    assert pr.admissible(z)
    return pr, z


def direction(pr: MesoProblem, rng) -> np.ndarray:
    """Random direction with each unknown on its natural scale."""
    v = np.zeros(pr.N + pr.k)
    fv = pr.fields(v)
    fv[:, 0] = H_A * rng.standard_normal(pr.n)
    fv[:, 1] = 1e-2 * rng.standard_normal(pr.n)
    fv[:, 2] = 1e-2 * rng.standard_normal(pr.n)
    v[pr.N: -1] = rng.standard_normal(pr.k - 1)
    v[-1] = 0.1 * rng.standard_normal()
    return v


def unit(pr: MesoProblem, i: int, size: float = 1.0) -> np.ndarray:
    v = np.zeros(pr.N + pr.k)
    v[i] = size
    return v


CASES = [(name, sym) for name in PARAMS for sym in (True, False)]
IDS = [f"{name}-{'half' if sym else 'full'}" for name, sym in CASES]

# Central FD with steps 1e-6 of the natural scales: truncation ~ 1e-12 relative, round-off
# ~ 1e-16 / 1e-6 relative to the largest scaled residual; 1e-6 is a margin of >~ 100.
EPS = 1e-6
RTOL = 1e-6


def assert_close_scaled(pr, z, an, fd, msg=""):
    s = pr.scale(z)
    a, b = s * an, s * fd
    err = np.max(np.abs(a - b))
    ref = max(np.max(np.abs(a)), np.max(np.abs(b)))
    assert ref > 0, msg
    assert err <= RTOL * ref, f"{msg}: scaled error {err:.3e} vs size {ref:.3e}"


@pytest.mark.parametrize("name, symmetric", CASES, ids=IDS)
def test_jacobian_directional_derivative(name, symmetric):
    pr, z = build(name, symmetric)
    R, J = pr.residual_jacobian(z)
    assert R.shape == z.shape
    M = dense(J)
    assert M.shape == (z.size, z.size)
    rng = np.random.default_rng(1)
    dirs = {"random-1": direction(pr, rng), "random-2": direction(pr, rng),
            "dilation a": unit(pr, z.size - 1, 0.1), "pressure P": unit(pr, pr.N)}
    if not symmetric:
        dirs["centre Q"] = unit(pr, pr.N + 1)
    # Dirichlet u at both ends and the pin node's h
    for i in (*pr.dirichlet, NFIELD * pr.i_pin):
        dirs[f"dof {i}"] = unit(pr, i, 1e-2 if i % NFIELD else H_A)
    for label, v in dirs.items():
        fd = (pr.residual(z + EPS * v) - pr.residual(z - EPS * v)) / (2 * EPS)
        assert_close_scaled(pr, z, M @ v, fd, f"{name} {label}")


@pytest.mark.parametrize("name, symmetric", CASES, ids=IDS)
def test_residual_rows(name, symmetric):
    """Constraint and Dirichlet rows hold what the docstring says."""
    pr, z = build(name, symmetric)
    R = pr.residual(z)
    a, f, x = z[-1], pr.fields(z), pr.x_of(z)
    p = pr.params
    du = p.surface.du_inf
    np.testing.assert_allclose(R[pr.dirichlet], f[[0, -1], 2] - du * x[[0, -1]], atol=1e-15)
    vol = a * np.dot(pr.W, f[:, 0] - p.h_a)
    assert R[pr.N] == pytest.approx(vol - p.volume_value / pr.multiplicity, abs=1e-14)
    assert R[-1] == pytest.approx(f[pr.i_pin, 0] - 2 * p.h_a, abs=1e-15)
    if not symmetric:
        assert R[pr.N + 1] == pytest.approx(
            np.dot(pr.W * x * a, f[:, 0] - p.h_a), abs=1e-14)


def _rebuilt(pr: MesoProblem, params: MesoParams) -> MesoProblem:
    return MesoProblem(params, pr.X, pr.i_pin)


@pytest.mark.parametrize("name, symmetric", CASES, ids=IDS)
@pytest.mark.parametrize("par", list(CONTINUATION))
def test_dresidual_vs_fd(name, symmetric, par):
    pr, z = build(name, symmetric)
    p = pr.params
    d = 1e-6
    if par == "ell_ec":  # log scale
        pp, pm = (p.with_(ell_ec=p.ell_ec * math.exp(s * d)) for s in (1, -1))
    elif par == "lam_inf":
        pp, pm = (p.with_(lam_inf=p.surface.lam_inf + s * d) for s in (1, -1))
    elif par == "gamma_SV1":
        pp, pm = (p.with_(gamma_SV1=p.surface.gamma_SV1 + s * d) for s in (1, -1))
    elif par == "bond":  # bond >= 0 and the residual is linear in it: a one-sided difference
        pp, pm = p.with_(bond=p.bond + 2 * d), p
    else:
        pp, pm = (p.with_(volume=p.volume_value + s * d) for s in (1, -1))
    fd = (_rebuilt(pr, pp).residual(z) - _rebuilt(pr, pm).residual(z)) / (2 * d)
    assert_close_scaled(pr, z, pr.dresidual(z, par), fd, par)


def test_dresidual_unknown_name():
    pr, z = build("asym_prestretch", True)
    with pytest.raises(ValueError, match="theta_Y0"):
        pr.dresidual(z, "theta_Y0")


# -- bordered banded solver ----------------------------------------------------------------------
def random_bordered(n=23, bands=(2, 3), k=2, seed=0):
    rng = np.random.default_rng(seed)
    lo, up = bands
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - lo), min(n, i + up + 1)):
            A[i, j] = rng.standard_normal()
        A[i, i] += 4.0  # keep the banded block well conditioned (no pivoting issues)
    ab = np.zeros((lo + up + 1, n))
    for i in range(n):
        for j in range(max(0, i - lo), min(n, i + up + 1)):
            ab[up + i - j, j] = A[i, j]
    B = rng.standard_normal((n, k))
    C = rng.standard_normal((k, n))
    D = rng.standard_normal((k, k))
    return Bordered(ab, bands, B, C, D), A


@pytest.mark.parametrize("k", [0, 1, 3])
def test_bordered_solve_matches_dense(k):
    J, A = random_bordered(k=k)
    np.testing.assert_array_equal(banded_to_dense(J.ab, J.bands), A)
    M = np.block([[A, J.B], [J.C, J.D]])
    rng = np.random.default_rng(5)
    ab0 = J.ab.copy()
    rhs = rng.standard_normal(M.shape[0])
    # condition numbers are O(10-100): agreement to ~1e-13 relative
    np.testing.assert_allclose(J.solve(rhs), np.linalg.solve(M, rhs), rtol=1e-10, atol=1e-12)
    R2 = rng.standard_normal((M.shape[0], 4))
    np.testing.assert_allclose(J.solve(R2), np.linalg.solve(M, R2), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(J.ab, ab0)  # the factorisation does not overwrite ab


@pytest.mark.parametrize("k", [0, 2])
def test_bordered_extend(k):
    J, A = random_bordered(k=k, seed=3)
    rng = np.random.default_rng(7)
    m = A.shape[0] + k
    col, row, corner = rng.standard_normal(m), rng.standard_normal(m), 1.7
    Je = J.extend(col, row, corner)
    M = np.block([[A, J.B], [J.C, J.D]])
    Me = np.block([[M, col[:, None]], [row[None, :], np.array([[corner]])]])
    np.testing.assert_array_equal(dense(Je), Me)
    rhs = rng.standard_normal(m + 1)
    np.testing.assert_allclose(Je.solve(rhs), np.linalg.solve(Me, rhs), rtol=1e-10, atol=1e-12)
    # the original is unchanged
    assert J.B.shape[1] == k and J.D.shape == (k, k)


def test_problem_jacobian_solve_is_newton_step():
    """J.solve on the problem's own bordered Jacobian inverts the dense matrix."""
    pr, z = build("asym_prestretch", False)
    R, J = pr.residual_jacobian(z)
    np.testing.assert_allclose(dense(J) @ J.solve(R), R, rtol=0, atol=1e-9 * np.max(np.abs(R)))


@pytest.mark.parametrize("name, symmetric", CASES, ids=IDS)
def test_the_residual_alone_is_the_jacobians_residual(name, symmetric):
    """MesoProblem.residual (the gradient without the Hessian, for line-search trials) and
    residual_jacobian give the same residual to round-off."""
    pr, z = build(name, symmetric)
    R, _ = pr.residual_jacobian(z)
    s = pr.scale(z)
    assert np.max(np.abs(s * (pr.residual(z) - R))) <= 1e-12 * np.max(np.abs(s * R))
