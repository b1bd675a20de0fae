"""The mesoscopic model around an axis (issue 13): the radial energy and its derivatives, the
limits (rigid: Young at J = lam_inf^2; soft: Neumann), conservation, a radial spreading run,
continuation, the command line and what the geometry refuses."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import quad

from softwet.cli import main
from softwet.errors import ParameterError
from softwet.meso.continuation import branch
from softwet.meso.dynamics import MesoDynamics
from softwet.meso.energy import NFIELD, PARAMS, MesoEnergy, area_stretch_of, banded_to_dense
from softwet.meso.equilibria import equilibrium
from softwet.meso.evolution import evolve
from softwet.meso.integrate import StepOptions
from softwet.meso.params import MesoParams
from softwet.meso.runfile import FIELDS, SCALARS, STEPS
from softwet.physics import Axisymmetric, Plane, SurfaceEnergies, VanDerWaals

AXI = Axisymmetric()
ASYM = [1 / 3, 1.0, 3.0]  # gamma_SV1 / gamma_SL1 (fig:transition), gamma_SL1 = gamma_SL0 = 1/3
H_A = 0.02


# -- the radial energy ------------------------------------------------------------------------
def _par(lam_inf: float = 1.2, gamma_SV1: float = 1.0) -> dict:
    s = SurfaceEnergies(gamma_SV1=gamma_SV1, lam_inf=lam_inf)
    return MesoParams(surface=s, ell_ec=0.05, h_a=H_A, geometry="axisymmetric").energy_params()


def _mesh(x0: float, n: int = 14, seed: int = 0) -> np.ndarray:
    dx = 0.02 * np.random.default_rng(seed).uniform(0.5, 1.5, n - 1)
    return np.concatenate([[x0], x0 + np.cumsum(dx)])


def _state(x: np.ndarray, par: dict, seed: int = 1) -> np.ndarray:
    """Smooth random h (a few h_a), xi and u around the prestretched state, u = 0 on the axis."""
    rng = np.random.default_rng(seed)
    t = (x - x[0]) / (x[-1] - x[0])
    c = rng.uniform(-1, 1, (3, 3))
    modes = np.array([np.sin(np.pi * k * t) for k in (1, 2, 3)])
    y = np.zeros((x.size, NFIELD))
    y[:, 0] = par["h_a"] * (1.0 + (1.5 + c[0] @ modes) ** 2)
    y[:, 1] = 0.01 * (c[1] @ modes)
    y[:, 2] = par["du_inf"] * x + 0.005 * (c[2] @ modes) * (x > 0)
    return y.ravel()


def _steps(y: np.ndarray, par: dict, rel: float = 1e-5) -> np.ndarray:
    s = np.full_like(y, rel * 1e-2)
    s[0::NFIELD] = rel * par["h_a"]
    return s


CASES = [(lw, x0) for lw in (False, True) for x0 in (0.0, 0.1)]


@pytest.fixture(params=CASES, ids=[f"{'lw' if lw else 'full'}-x0={x0:g}" for lw, x0 in CASES])
def case(request):
    lw, x0 = request.param
    par = _par()
    x = _mesh(x0)
    return MesoEnergy(x, lw, AXI), par, _state(x, par)


def test_radial_gradient_hessian_dilation_and_parameters_vs_fd(case):
    """The generated derivatives of the radial energy (from the one _densities, with the hoop
    stretch and the measure 2 pi x) against finite differences: on a mesh that starts on the
    axis and on one that does not."""
    E, par, y = case
    s = _steps(y, par)
    eye = np.eye(y.size)
    fd = np.array([(E.value(y + s[i] * eye[i], par) - E.value(y - s[i] * eye[i], par))
                   / (2 * s[i]) for i in range(y.size)])
    g = E.gradient(y, par)
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(g)))
    G2, ab = E.gradient_and_hessian(y, par)
    np.testing.assert_allclose(G2, g, rtol=1e-13, atol=1e-14 * np.max(np.abs(g)))
    H = banded_to_dense(ab)
    Hfd = np.array([(E.gradient(y + s[i] * eye[i], par) - E.gradient(y - s[i] * eye[i], par))
                    / (2 * s[i]) for i in range(y.size)]).T
    np.testing.assert_allclose(H, Hfd, rtol=1e-5, atol=1e-5 * np.max(np.abs(H)))
    np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-12 * np.max(np.abs(H)))
    e = 1e-6  # the dilation x -> (1 + e) x: the weights scale as (1 + e)^2
    fdd = (MesoEnergy((1 + e) * E.x, E.long_wave, AXI).gradient(y, par)
           - MesoEnergy((1 - e) * E.x, E.long_wave, AXI).gradient(y, par)) / (2 * e)
    an = E.dgradient_dilation(y, par)
    np.testing.assert_allclose(an, fdd, rtol=1e-6, atol=1e-6 * np.max(np.abs(an)))
    for name in PARAMS:
        ds = 1e-6 * par[name] if name == "h_a" else 1e-4 * max(abs(par[name]), 0.1)
        pp, pm = dict(par), dict(par)
        pp[name] += ds
        pm[name] -= ds
        fdp = (E.gradient(y, pp) - E.gradient(y, pm)) / (2 * ds)
        anp = E.dgradient(y, par, name)
        scale = max(np.max(np.abs(fdp)), np.max(np.abs(anp)))
        np.testing.assert_allclose(anp, fdp, rtol=1e-6, atol=1e-6 * scale, err_msg=name)


def test_pull_back_with_the_midpoint_u_is_dx_Bt_g_and_dx_Bt_H_B():
    """Six element locals (h', xi', u', h_a, h_b, u_m): the structured pull-backs against B."""
    x = _mesh(0.0)
    E = MesoEnergy(x, False, AXI)
    assert E.gen["nloc"] == 6 and MesoEnergy(x).gen["nloc"] == 5  # the plane keeps five
    ne = E.n - 1
    rng = np.random.default_rng(3)
    g, he = list(rng.standard_normal((6, ne))), list(rng.standard_normal((36, ne)))
    B = np.zeros((ne, 6, 2 * NFIELD))
    for k in range(NFIELD):
        B[:, k, k], B[:, k, NFIELD + k] = -1 / E.dx, 1 / E.dx
    B[:, 3, 0] = B[:, 4, NFIELD] = 1.0
    B[:, 5, 2] = B[:, 5, NFIELD + 2] = 0.5
    Hl = np.array(he).reshape(6, 6, ne).transpose(2, 0, 1)
    K = E.dx[:, None, None] * np.einsum("eki,ekl,elj->eij", B, Hl, B)
    np.testing.assert_allclose(E._pull_back2(he).transpose(2, 0, 1), K, rtol=1e-12,
                               atol=1e-13 * np.abs(K).max())
    el = E.dx[:, None] * np.einsum("ek,eki->ei", np.array(g).T, B)
    np.testing.assert_allclose(E._pull_back(g).T, el, rtol=1e-12, atol=1e-13 * np.abs(el).max())


def _continuum_energy(par: dict, s: SurfaceEnergies, L: float) -> float:
    """eq:thinfilm in radial form by quadrature for smooth fields on [0, L]: h, xi, u, the
    stretches lam_s = m(xi') / (1 - u') (eq:stretch), lam_t = r / (r - u) (eq:defu1), J."""
    wp = VanDerWaals(s, H_A)

    def fields(r: float) -> tuple[float, ...]:
        c = math.cos(math.pi * r / L)
        h = H_A * (1 + 2 * (1 + c) ** 2)
        dh = -H_A * 4 * (1 + c) * math.sin(math.pi * r / L) * math.pi / L
        xi, dxi = 0.01 * c, -0.01 * math.pi / L * math.sin(math.pi * r / L)
        u = par["du_inf"] * r + 0.004 * math.sin(math.pi * r / L) * r / L
        du = par["du_inf"] + 0.004 * (math.cos(math.pi * r / L) * math.pi * r / L
                                      + math.sin(math.pi * r / L)) / L
        return h, dh, xi, dxi, u, du

    def density(r: float) -> float:
        h, dh, xi, dxi, u, du = fields(r)
        lam_t = 1 / (1 - du) if r == 0 else r / (r - u)
        J = math.sqrt(1 + dxi**2) / (1 - du) * lam_t
        e = (s.gamma_LV * math.sqrt(1 + (dh + dxi) ** 2)
             + math.sqrt(1 + dxi**2) * (float(s.gamma_SL(J)) + float(wp(h, J)))
             + par["kappa"] / 2 * (xi**2 + (u - par["du_inf"] * r) ** 2))
        return 2 * math.pi * r * e

    return quad(density, 0, L, epsabs=0, epsrel=1e-13, limit=200)[0], fields


def test_discrete_radial_energy_converges_to_the_continuum_one():
    """The one discrete energy, around an axis, against eq:thinfilm on 2 pi r dr by quadrature:
    second order in the spacing (an oracle independent of the generated code)."""
    s = SurfaceEnergies(gamma_SV1=1.0, lam_inf=1.2)
    par = _par()
    L = 0.5
    exact, fields = _continuum_energy(par, s, L)
    errors = []
    for n in (81, 161, 321):
        x = np.linspace(0, L, n)
        y = np.array([fields(r) for r in x])[:, [0, 2, 4]].ravel()
        errors.append(abs(MesoEnergy(x, False, AXI).value(y, par) - exact))
    assert errors[-1] < 1e-5 * abs(exact)
    assert 3.5 < errors[0] / errors[1] < 4.5 and 3.5 < errors[1] / errors[2] < 4.5


def test_flat_prestretched_disc_is_solid_vapour_at_J_inf():
    """u = u'_inf r: lam_s = lam_t = lam_inf on every element, the one on the axis included,
    J = lam_inf^2 (equibiaxial), and F = gamma_SV(J_inf) pi L^2, stationary inside."""
    s = SurfaceEnergies(gamma_SV1=1.0, lam_inf=1.2)
    par = _par()
    x = _mesh(0.0, 20, seed=2)
    y = np.zeros((x.size, NFIELD))
    y[:, 0], y[:, 2] = H_A, par["du_inf"] * x
    J = area_stretch_of(x, y[:, 1], y[:, 2], False, AXI)
    np.testing.assert_allclose(J, 1.2**2, rtol=1e-13)
    E = MesoEnergy(x, False, AXI)
    area = math.pi * x[-1] ** 2
    assert E.value(y.ravel(), par) / area == pytest.approx(float(s.gamma_SV(1.44)), rel=1e-13)
    G = E.gradient(y.ravel(), par).reshape(-1, NFIELD)
    assert np.max(np.abs(G[1:-1])) <= 1e-12 and np.max(np.abs(G[:, :2])) <= 1e-12


def test_a_thin_ring_far_from_the_axis_is_the_plane_ridge():
    """Fields that vary only near r = R >> their width: the radial energy change is 2 pi R times
    the plane one, to O(width / R) (lam_inf = 1: the hoop stretch r / (r - u) -> 1)."""
    par = _par(lam_inf=1.0)
    for R in (10.0, 100.0):
        x = np.linspace(R - 0.2, R + 0.2, 201)
        t = np.clip((x - x[0]) / 0.4, 0, 1)
        bump = np.sin(np.pi * t) ** 2
        y = np.zeros((x.size, NFIELD))
        y[:, 0] = H_A * (1 + 3 * bump)
        y[:, 1], y[:, 2] = 0.01 * bump, 0.002 * bump
        flat = np.zeros_like(y)
        flat[:, 0] = H_A
        d_axi = (MesoEnergy(x, False, AXI).value(y.ravel(), par)
                 - MesoEnergy(x, False, AXI).value(flat.ravel(), par))
        d_plane = (MesoEnergy(x, False, Plane()).value(y.ravel(), par)
                   - MesoEnergy(x, False, Plane()).value(flat.ravel(), par))
        assert d_axi / (2 * math.pi * R) == pytest.approx(d_plane, rel=2 / R)


# -- equilibria ---------------------------------------------------------------------------------
@pytest.mark.parametrize("ratio", ASYM)
@pytest.mark.parametrize("lam_inf", [1.0, 1.2])
def test_rigid_limit_is_young_at_the_area_prestretch(ratio, lam_inf):
    """theta_L = theta_Y(J_inf), cos theta_Y = gamma_SV(J) - gamma_SL(J), J = lam_inf^2, at
    ell_ec / r = 1e-3 (measured: -0.024 to -0.036 deg in the six cases: a line tension of the
    mesoscopic contact line, O(h_a / r), and the softness 1e-3 itself; docs/meso.md)."""
    res = equilibrium(ell_ec=1e-3, lam_inf=lam_inf, gamma_SV1=ratio / 3, geometry="axisymmetric")
    assert res.ell_ec_over_r == pytest.approx(1e-3, rel=0.25)
    J = lam_inf**2
    s = res.params.surface
    expect = math.degrees(math.acos(float(s.gamma_SV(J) - s.gamma_SL(J)) / s.gamma_LV))
    assert res.params.theta_Y_inf_deg == pytest.approx(expect, abs=1e-9)
    assert abs(res.theta_L_deg - expect) < 0.1


def test_long_wave_rigid_limit():
    # long-wave Young's law: slope^2 / 2 = 1 - cos theta_Y(J_inf) (m = 1 + z^2/2)
    res = equilibrium(ell_ec=1e-3, lam_inf=1.2, gamma_SV1=1.0, long_wave=True,
                      geometry="axisymmetric")
    slope = math.sqrt(2 * (1 - math.cos(math.radians(res.theta_Y_inf_deg))))
    assert abs(res.theta_L_deg - math.degrees(math.atan(slope))) < 0.1


SOFT = [(r, lam) for lam in (1.0, 1.2) for r in ASYM if (r, lam) != (3.0, 1.2)]


@pytest.mark.parametrize("ratio, lam_inf", SOFT)
def test_soft_limit_obeys_neumann_and_mu_is_continuous(ratio, lam_inf):
    """Neumann's balance of the local tensions at the tip (at J) within 0.3 deg (measured
    <= 0.033 deg), and the no-pinning condition mu_SL = mu_SV (eq:mueq at J) as the model gives
    it: the one-sided fits agree to 1 % of mu, and mu has no jump from element to element."""
    res = equilibrium(ell_ec=40.0, lam_inf=lam_inf, gamma_SV1=ratio / 3, geometry="axisymmetric")
    assert res.ell_ec_over_r >= 30
    assert abs(res.theta_L_deg - res.theta_neumann_deg) < 0.3
    assert abs(res.mu_SL - res.mu_SV) <= 0.01 * max(abs(res.mu_SV), 1e-3)
    mu = res.mu
    assert np.max(np.abs(np.diff(mu))) < 0.02 * np.max(np.abs(mu))


def test_strong_asymmetry_on_a_stretched_disc_leaves_partial_wetting():
    """gamma_SV1 / gamma_SL1 = 3 at lam_inf = 1.2: J_inf = 1.44 is close to complete wetting
    (theta_Y = 10.4 deg, |cos theta_Y(J)| < 1 only for J < 1.52), and the wet side's stretch
    passes that bound on soft substrates: the branch stops there by name."""
    ds = branch(param="ell_ec", start=1e-3, stop=1.0, min_points=8, lam_inf=1.2,
                gamma_SV1=1.0, geometry="axisymmetric")
    assert "edge of the admissible states" in ds.attrs["stopped"]
    assert "partial wetting" in ds.attrs["stopped"]


def test_conservation_at_equilibrium():
    """int xi 2 pi r dr = 0 (Winkler, to solver tolerance) and the liquid volume int (h - h_a)
    2 pi r dr to round-off."""
    res = equilibrium(ell_ec=0.5, lam_inf=1.2, gamma_SV1=1 / 9, geometry="axisymmetric")
    x = res.x[res.x >= 0]
    w = AXI.nodal_weights(x)
    n = x.size
    xi, h = res.xi[-n:], res.h[-n:]
    assert abs(res.xi_integral) <= 1e-8 * np.sum(w * np.abs(xi))
    assert abs(np.sum(w * xi)) <= 1e-8 * np.sum(w * np.abs(xi))
    assert res.volume == pytest.approx(res.params.volume_value, rel=1e-12)
    assert np.sum(w * (h - res.params.h_a)) == pytest.approx(res.params.volume_value, rel=1e-12)
    assert res.stats.converged and res.admissible


def test_axis_regularity():
    """u = 0 on the axis; the free surface h + xi is the sphere's meridian up to the axis (no
    cusp or dip there: zero slope is the natural condition of the weak form on 2 pi r dr, whose
    measure vanishes on the axis); measured: within 6e-7 of the cap's height in the core."""
    for ell in (0.01, 3.0):
        res = equilibrium(ell_ec=ell, geometry="axisymmetric")
        i = int(np.argmin(np.abs(res.x)))
        assert res.x[i] == 0 and res.u[i] == 0
        a = res.angle
        R, th = a["arc_radius"], math.radians(a["theta_L_deg"])
        yc = a["y_star"] - R * math.cos(th)  # the fitted circle's centre height
        core = np.abs(res.x) < 0.7 * res.r
        circle = yc + np.sqrt(R**2 - (res.x[core] - a["x_center"]) ** 2)
        height = yc + R - a["y_star"]
        assert np.max(np.abs((res.h + res.xi)[core] - circle)) < 1e-5 * height
        assert abs(a["x_center"]) < 1e-12


def test_axisymmetric_drop_is_flatter_than_the_ridge_at_equal_softness():
    """The Laplace pressure doubles around an axis (two curvatures), so at the same ell_ec the
    round drop sinks deeper and its liquid angle falls further than the ridge's."""
    a = equilibrium(ell_ec=0.3, geometry="axisymmetric")
    p = equilibrium(ell_ec=0.3)
    assert a.pressure == pytest.approx(2 * math.sin(math.radians(a.theta_L_deg)) / a.r, rel=0.05)
    assert a.theta_Y_inf_deg == p.theta_Y_inf_deg
    assert a.theta_L_deg < p.theta_L_deg


def test_branch_in_ell_ec():
    ds = branch(param="ell_ec", start=1e-3, stop=1.0, min_points=10, geometry="axisymmetric")
    assert ds.attrs["stopped"] == "" and ds.sizes["point"] >= 10
    th = ds["theta_L_deg"].values
    assert abs(th[0] - 21.06) < 0.1 and np.all(np.diff(th) < 1e-6)
    single = equilibrium(ell_ec=1.0, geometry="axisymmetric")
    assert th[-1] == pytest.approx(single.theta_L_deg, abs=1e-3)


# -- dynamics ------------------------------------------------------------------------------------
SPREAD = {"ell_ec": 0.05, "lam_inf": 1.2, "h_a": 5e-3, "geometry": "axisymmetric"}


@pytest.fixture(scope="module", params=["bdf2", "ida"])
def spreading(request):
    return evolve(**SPREAD, t_end=1e4, snapshots=20, integrator=request.param)


def test_radial_spreading_run(spreading):
    """Energy never increasing, mass to 1e-12, the drop widens from 1.5 theta_Y and ends at the
    equilibrium of the same parameters (theta_L within 0.05 deg; measured 4e-4 deg)."""
    ds = spreading
    E = ds["step_energy"].values
    assert np.all(np.diff(E) <= 1e-12 * np.abs(E).max())
    assert ds.attrs["energy_increases"] == 0
    V = ds["volume"].values
    assert np.abs(V / V[0] - 1).max() < 1e-12
    r = ds["r"].values
    assert r[-1] > 1.1 * r[0]  # radius ~ theta^(-1/3) at a fixed volume: 1.16 from 1.5 theta_Y
    eq = equilibrium(**SPREAD)
    assert abs(float(ds["theta_L_deg"][-1]) - eq.theta_L_deg) < 0.05
    assert float(ds["r"][-1]) == pytest.approx(eq.r, rel=1e-3)
    assert float(ds.x[0]) == 0.0  # the radius: no mirror image


def test_radial_dynamics_conserves_mass_exactly_and_relaxes_the_winkler_integral():
    """sum w h is conserved by the radial flux (columns of K sum to zero) and int xi dA relaxes
    as exp(-kappa t / zeta) (sec:mesomodel-summ) from a bump on the disc."""
    p = MesoParams(ell_ec=0.1, h_a=5e-3, geometry="axisymmetric")
    ds = evolve(p, initial="substrate", t_end=0.05, snapshots=5,
                step=StepOptions(rtol=1e-6, atol=1e-10))
    xi = ds["xi_integral"].values
    t = ds["time"].values
    np.testing.assert_allclose(xi[1:] / xi[0], np.exp(-p.kappa * t[1:]), rtol=2e-3)
    x = ds.x.values
    sysm = MesoDynamics(p, x)
    y = sysm.state(ds["h"].values[0], ds["xi"].values[0], ds["u"].values[0])
    Qe, _ = sysm._mobility(sysm.split(y)[:, 0], derivative=False)
    np.testing.assert_allclose(Qe * 2 * sysm.dx,  # the element flux times 2 dx: Q sum, 2 pi r
                               (lambda Q: Q[:-1] + Q[1:])(sysm.split(y)[:, 0] ** 3 / 3)
                               * math.pi * (x[:-1] + x[1:]), rtol=1e-13)


def test_radial_run_resumes_bitwise_after_an_interrupt(tmp_path):
    kw = dict(SPREAD, t_end=10.0, snapshots=6)
    ref = evolve(**kw, out=tmp_path / "ref.nc")
    out, seen = tmp_path / "k.nc", {"n": 0}

    def progress(t, dt, energy):
        seen["n"] += 1
        if seen["n"] == 40:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(**kw, out=out, progress=progress, checkpoint_every=1e-9)
    with np.load(out.with_name(out.name + ".ckpt.npz")) as ck:
        assert str(ck["status"]) == "interrupted"
    again = evolve(**kw, out=out, resume=True)
    for k in (*FIELDS, *SCALARS, *STEPS, "time"):
        np.testing.assert_array_equal(ref[k].values, again[k].values, err_msg=k)
    with pytest.raises(ParameterError, match="geometry"):  # another geometry: refused by name
        evolve(**{**kw, "geometry": "plane"}, out=out, resume=True)


# -- interfaces and refusals -----------------------------------------------------------------------
def test_command_line_equilibrium():
    res = CliRunner().invoke(main, ["meso", "equilibrium", "--geometry", "axisymmetric",
                                    "--ell-ec", "0.01", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["params"]["geometry"] == "axisymmetric"
    assert abs(out["theta_L_deg"] - 21.06) < 0.2
    assert out["volume"] == pytest.approx(AXI.cap_volume(1.0, math.radians(21.06)), rel=1e-12)


@pytest.mark.parametrize("args, name", [
    (["meso", "equilibrium", "--geometry", "axisymmetric", "--full-domain"], "full_domain"),
    (["meso", "evolve", "--geometry", "axisymmetric", "--initial", "film", "--periodic",
      "--t-end", "1", "--out", "{tmp}/run.nc"], "periodic"),
])
def test_command_line_refuses_what_the_axis_does_not_allow(args, name, tmp_path):
    res = CliRunner().invoke(main, [a.format(tmp=tmp_path) for a in args])
    assert res.exit_code != 0 and name in res.output


def test_unsupported_options_are_refused_by_name():
    with pytest.raises(ParameterError, match="full_domain"):
        MesoParams(geometry="axisymmetric", full_domain=True)
    with pytest.raises(ParameterError, match="full_domain"):
        equilibrium(geometry="axisymmetric", full_domain=True)
    with pytest.raises(ParameterError, match="periodic"):
        evolve(geometry="axisymmetric", h_a=5e-3, initial="film", periodic=True, t_end=1.0)
    p = MesoParams(geometry="axisymmetric")
    with pytest.raises(ParameterError, match="period"):
        MesoDynamics(p, np.linspace(0, 1, 11), period=2.0)
    with pytest.raises(ParameterError, match="lam_inf"):  # J_inf = lam_inf^2 must be convex too
        MesoParams(geometry="axisymmetric").with_(lam_inf=0.6)
