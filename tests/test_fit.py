"""softwet.fit: the statistics against an exactly linear model (estimates, covariance, profile
intervals = Wald intervals, 95 % coverage), the identifiability warning, the mesoscopic forward
model's sensitivities against Newton differences, the rigid limit against Young's law
(eq:Young), the result file, the figure, the TOML configuration and the command line, bad input.
The recovery of a known truth over noise realisations is the slow test at the end."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import softwet
from softwet.errors import ParameterError
from softwet.fit import NonIdentifiableWarning, Observation, load
from softwet.fit.core import CHI2_95
from softwet.io.data import AngleData, ProfileData, write_csv
from softwet.physics import SurfaceEnergies

Z95 = math.sqrt(CHI2_95)


class Linear:
    """theta = c + A p at the prestretches ``lam``: chi^2 is exactly quadratic, so the estimate is
    ordinary least squares, the covariance (A^T W A)^-1 and the profile interval the Wald one."""

    def __init__(self, lam: np.ndarray, A: np.ndarray, c: float, names: list[str]) -> None:
        self.A, self.c, self.names = A, c, names
        self.observations = [Observation("angles", tuple(float(v) for v in lam))]
        self.evaluations = self.perturbed = 0

    def __call__(self, values: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        return self.c + self.A @ np.asarray(values)

    def jacobian(self, values: np.ndarray, steps: object, which: list[int] | None = None
                 ) -> np.ndarray:
        return self.A if which is None else self.A[:, which]

    def equilibria(self, values: np.ndarray) -> dict:
        return {}


LAM = np.array([1.0, 1.125, 1.25, 1.375, 1.5])
A2 = np.column_stack([-8.0 * (LAM - 1) ** 2 - 1.0, 7.0 * (LAM - 1) ** 2 + 2.0 * (LAM - 1)])
TRUE2 = np.array([0.6, 0.3])
UNK2 = {"gamma_SV1": (0.0, 1.5, 0.5), "gamma_SL1": (0.0, 1.5, 0.5)}


def _linear_fit(seed: int, sigma: float = 0.1, **kw: object) -> softwet.fit.FitResult:
    rng = np.random.default_rng(seed)
    model = Linear(LAM, A2, 30.0, list(UNK2))
    y = model(TRUE2) + rng.normal(0, sigma, LAM.size)
    data = AngleData(LAM, y, np.full(LAM.size, sigma))
    return softwet.fit(data, UNK2, forward=model, **kw)


def test_linear_model_statistics() -> None:
    """Estimate = weighted least squares, stderr and correlation from (A^T A / sigma^2)^-1,
    profile interval = estimate -+ 1.96 stderr (to the CI tolerance), chi2 and dof."""
    rng = np.random.default_rng(3)
    y = 30.0 + A2 @ TRUE2 + rng.normal(0, 0.1, LAM.size)
    res = _linear_fit(3)
    p_ols = np.linalg.lstsq(A2, y - 30.0, rcond=None)[0]
    cov = np.linalg.inv(A2.T @ A2 / 0.01)
    assert np.allclose(res.estimate, p_ols, atol=1e-7)
    assert np.allclose(res.stderr, np.sqrt(np.diag(cov)), rtol=1e-9)
    assert res.corr[0][1] == pytest.approx(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1]),
                                           rel=1e-9)
    assert res.chi2 == pytest.approx(float(np.sum((A2 @ p_ols + 30 - y) ** 2) / 0.01), rel=1e-8)
    assert res.dof == 3 and all(res.identifiable) and not res.warnings
    for (lo, hi), e, s in zip(res.ci, res.estimate, res.stderr, strict=True):
        # |q - 3.841| < CI_TOL = 0.1 at the bound: |v - (e -+ 1.96 s)| < 0.1 / (2 * 1.96) s
        assert lo == pytest.approx(e - Z95 * s, abs=0.026 * s)
        assert hi == pytest.approx(e + Z95 * s, abs=0.026 * s)


def test_linear_model_coverage() -> None:
    """Over 100 noise realisations the 95 % profile intervals contain the truth 95 % of the
    time (binomial: 3 sd = 6.5 %)."""
    hits = np.zeros(2)
    n = 100
    for seed in range(n):
        res = _linear_fit(seed, profile_ci=True)
        hits += [lo <= t <= hi for (lo, hi), t in zip(res.ci, TRUE2, strict=True)]
    assert np.all(np.abs(hits / n - 0.95) < 0.065), hits / n


def test_non_identifiable_warns() -> None:
    """One angle for two coefficients: the warning, in the result too, with infinite stderr;
    two proportional columns: the same."""
    model = Linear(LAM[-1:], A2[-1:], 30.0, list(UNK2))
    data = AngleData(LAM[-1:], np.array([27.0]), np.array([0.1]))
    with pytest.warns(NonIdentifiableWarning) as record:  # both, so that none is re-emitted
        res = softwet.fit(data, UNK2, forward=model)
    messages = [str(w.message) for w in record]
    assert any("do not determine" in m for m in messages)
    assert any("correlated by -1.0000" in m for m in messages)
    assert {Path(w.filename).name for w in record} == {Path(__file__).name}  # the user's line
    assert res.identifiable == [False, False] and all(math.isinf(s) for s in res.stderr)
    assert any("gamma_SV1 from gamma_SL1" in w for w in res.warnings)
    assert all(math.isnan(v) for ci in res.ci for v in ci)  # no interval for them
    A = np.column_stack([A2[:, 0], -2 * A2[:, 0]])
    model = Linear(LAM, A, 30.0, list(UNK2))
    with pytest.warns(NonIdentifiableWarning):
        res = softwet.fit(AngleData(LAM, model(TRUE2), np.full(5, 0.1)), UNK2, forward=model)
    assert res.identifiable == [False, False]


def test_identifiable_fit_does_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", NonIdentifiableWarning)
        res = _linear_fit(1)
    assert all(res.identifiable)


def test_estimated_sigma() -> None:
    """Without sigma the set's sigma is estimated, sqrt(chi2_unit / (n - p)), which for a
    linear model makes chi2 = n - p exactly."""
    rng = np.random.default_rng(5)
    model = Linear(LAM, A2, 30.0, list(UNK2))
    y = model(TRUE2) + rng.normal(0, 0.2, LAM.size)
    res = softwet.fit(AngleData(LAM, y), UNK2, forward=model, profile_ci=False)
    r = y - model(np.array(res.estimate))
    assert res.data[0]["sigma"][0] == pytest.approx(math.sqrt(np.sum(r**2) / 3), rel=1e-6)
    assert res.chi2 == pytest.approx(3.0, rel=1e-6) and not res.data[0]["sigma_given"]


def test_save_load_and_plot(tmp_path: Path) -> None:
    res = _linear_fit(2, out=tmp_path / "fit.json", plot=tmp_path / "fit.png")
    back = load(tmp_path / "fit.json")
    assert back.estimate == res.estimate and back.ci == res.ci and back.names == res.names
    assert back.data[0]["columns"]["theta_L"] == res.data[0]["columns"]["theta_L"]
    assert (tmp_path / "fit.png").stat().st_size > 10_000
    fig = back.plot(tmp_path / "again.pdf")
    assert len(fig.axes) == 2 and (tmp_path / "again.png").exists()
    assert json.loads((tmp_path / "fit.json").read_text())["kind"] == "softwet_fit"
    (tmp_path / "other.json").write_text('{"kind": "x"}')
    with pytest.raises(ParameterError, match="fit file"):
        load(tmp_path / "other.json")


@pytest.mark.parametrize("kw, match", [
    ({"unknowns": {"gamma_XX": (0, 1)}}, "unknown"),
    ({"unknowns": {"gamma_SV1": (1, 0)}}, "bounds of gamma_SV1"),
    ({"unknowns": {"gamma_SV1": (0, 1, 2)}}, "start of gamma_SV1"),
    ({"unknowns": {}}, "at least one"),
    ({"model": "fem"}, "model"),
    ({"known": {"colour": 1}}, "known"),
    ({"data": [ProfileData(np.array([1.0]), np.array([0.0]))]}, "lam_inf of profile"),
    ({"data": [{"file": "a.csv"}]}, "kind"),
    ({"data": []}, "at least one data set"),
])
def test_bad_input(kw: dict, match: str) -> None:
    args = {"data": AngleData(LAM, np.full(5, 25.0)), "unknowns": {"gamma_SV1": (0, 1)}, **kw}
    with pytest.raises(ParameterError, match=match):
        softwet.fit(**args)


# -- the mesoscopic forward model -----------------------------------------------------------------
RIGID = {"theta_Y0": 30.0, "ell_ec": 1e-3, "gamma_SL1": 0.3}


def _young(lam: np.ndarray, gamma_SV1: float) -> np.ndarray:
    """eq:Young at the plane prestretch (J_inf = lam_inf): the rigid-limit liquid angle."""
    s = SurfaceEnergies(theta_Y0=RIGID["theta_Y0"], gamma_SL1=RIGID["gamma_SL1"],
                        gamma_SV1=gamma_SV1)
    return np.array([float(s.theta_Y(v)) for v in lam])


RIGID_LAM = np.array([1.0, 1.25, 1.5])


@pytest.fixture(scope="module")
def rigid_forward() -> object:
    """The warm-started forward model of the rigid-limit fits (its cold starts made once)."""
    from softwet.fit import forward_model

    data = AngleData(RIGID_LAM, _young(RIGID_LAM, 0.6), np.full(3, 0.1))
    return forward_model(data, {"gamma_SV1": (0.2, 1.2, 0.4)}, known=RIGID)


def test_rigid_limit_recovers_young(rigid_forward: object) -> None:
    """Angles from eq:Young (an oracle independent of the solver) at three prestretches; the
    mesoscopic fit at ell_ec = 1e-3 returns gamma_SV1 to within the soft correction
    (theta_L - theta_Y ~ -1e-2 deg there: docs/fitting.md)."""
    lam = RIGID_LAM
    data = AngleData(lam, _young(lam, 0.6), np.full(3, 0.1))
    res = softwet.fit(data, {"gamma_SV1": (0.2, 1.2, 0.4)}, known=RIGID, forward=rigid_forward)
    assert res.value("gamma_SV1") == pytest.approx(0.6, abs=5e-3)
    # one parameter: the profile interval is the chi^2 curve's, close to Wald's
    lo, hi = res.ci[0]
    assert lo < 0.6 < hi and (hi - lo) == pytest.approx(2 * Z95 * res.stderr[0], rel=0.05)
    # the standard error of a linear model in sin(theta) d theta = g(lam) d gamma_SV1
    g = lam - 1 - np.log(lam)
    se = 0.1 / np.sqrt(np.sum((np.degrees(g) / np.sin(np.radians(data.theta_L_deg))) ** 2))
    assert res.stderr[0] == pytest.approx(se, rel=0.02)


def test_sensitivity_jacobian_matches_newton() -> None:
    """The Jacobian from the exact sensitivities (no Newton) against differences of converged
    equilibria (Newton on the same mesh), and against eq:Young's derivative in the rigid limit."""
    from softwet.fit import MesoForward

    x = np.linspace(0.7, 1.3, 7)
    obs = [Observation("angles", (1.0, 1.5)), Observation("profile", (1.5,), x)]
    f = MesoForward({"theta_Y0": 30.0, "ell_ec": 1e-3}, ["gamma_SV1", "gamma_SL1"], obs)
    v = np.array([0.6, 0.3])
    J = f.jacobian(v, [1e-4, 1e-4])
    f.linear = False
    Jn = f.jacobian(v, [1e-4, 1e-4])
    assert np.allclose(J, Jn, rtol=1e-3, atol=1e-3 * np.abs(J).max())
    # theta_Y: d theta / d gamma_SV1 = -g(lam) / sin(theta) (rad) at lam = 1.5
    g = 0.5 - math.log(1.5)
    dth = -math.degrees(g / math.sin(math.radians(_young(np.array([1.5]), 0.6)[0])))
    assert J[1, 0] == pytest.approx(dth, rel=0.01)
    assert J[1, 1] == pytest.approx(-dth, rel=0.01)  # only gamma_SV1 - gamma_SL1 counts there
    assert abs(J[0, 0]) < 1e-2 * abs(dth)  # g(1) = 0


def test_config_and_cli(tmp_path: Path) -> None:
    """`softwet fit CONFIG.toml`: the CSV data, the TOML, the printed estimate, the JSON."""
    from softwet.cli.main import main

    lam = np.array([1.0, 1.25, 1.5])
    write_csv(AngleData(lam, _young(lam, 0.6), np.full(3, 0.1)), tmp_path / "angles.csv")
    (tmp_path / "fit.toml").write_text(
        'model = "meso"\nprofile_ci = false\nout = "result.json"\n'
        "[known]\ntheta_Y0 = 30.0\nell_ec = 1e-3\ngamma_SL1 = 0.3\n"
        "[unknowns]\ngamma_SV1 = {lo = 0.2, hi = 1.2, start = 0.4}\n"
        '[[data]]\nkind = "angles"\nfile = "angles.csv"\n')
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "fit.toml")])
    assert r.exit_code == 0, r.output
    est = float(r.output.split("gamma_SV1 = ")[1].split()[0])
    assert est == pytest.approx(0.6, abs=5e-3)
    assert load(tmp_path / "result.json").value("gamma_SV1") == pytest.approx(est, rel=1e-5)
    (tmp_path / "bad.toml").write_text('model = "meso"\ncolour = 1\n')
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "bad.toml")])
    assert r.exit_code == 2 and "colour" in r.output


# -- recovery of a known truth --------------------------------------------------------------------
#: the truth of the synthetic experiments (docs/fitting.md): theta_Y0 = 45 deg keeps the
#: axisymmetric prestretch J = lam_inf^2 = 2.25 in partial wetting
TRUTH = {"theta_Y0": 45.0, "ell_ec": 0.1, "gamma_SV1": 0.6, "gamma_SL1": 0.3}
UNK = {"gamma_SV1": (0.0, 1.5, 0.45), "gamma_SL1": (0.0, 1.5, 0.45)}


def _recovery(geometry: str, n: int, lam: tuple[float, ...], n_profile: int,
              profile_ci: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n noise realisations (0.1 deg, 1 % of the ridge height) of theta_L at ``lam`` and of
    the ridge profile at lam_inf = 1.5, fitted for gamma_SV1, gamma_SL1: the estimates, the
    standard errors and the 95 % intervals, (n, 2) and (n, 2, 2)."""
    from softwet.fit import clean, forward_model, synthetic

    truth = {**TRUTH, "geometry": geometry}
    known = {k: v for k, v in truth.items() if k not in UNK}
    base = clean(truth, lam, 1.5, n_profile=n_profile)
    fwd = forward_model(list(base), UNK, known=known)
    est, se, ci = [], [], []
    for seed in range(n):
        data = synthetic(truth, base=base, seed=seed)
        res = softwet.fit(list(data), UNK, known=known, forward=fwd, profile_ci=profile_ci)
        assert all(res.identifiable), res.warnings
        est.append(res.estimate)
        se.append(res.stderr)
        ci.append(res.ci)
    return np.array(est), np.array(se), np.array(ci)


def test_recovery_small() -> None:
    """The small version: one realisation of 3 angles and an 11-point ridge profile (plane):
    the estimates within 3 standard errors of the truth."""
    est, se, _ = _recovery("plane", 1, (1.0, 1.25, 1.5), 11, profile_ci=False)
    truth = np.array([TRUTH["gamma_SV1"], TRUTH["gamma_SL1"]])
    assert np.all(np.abs(est[0] - truth) < 3 * se[0]), (est, se)
    assert np.all(se[0] < 0.1)  # the profile separates the coefficients


@pytest.mark.slow
@pytest.mark.parametrize("geometry", ["plane", "axisymmetric"])
def test_recovery_of_known_truth(geometry: str) -> None:
    """Issue 15: theta_L at 5 prestretches in [1, 1.5] and a ridge profile (41 points) with
    Gaussian noise of 0.1 deg and 1 % of the ridge height, 20 realisations: the 95 % profile
    intervals contain the truth at least 17 times, and the mean estimate is within the
    (mean) standard error of the truth."""
    est, se, ci = _recovery(geometry, 20, (1.0, 1.125, 1.25, 1.375, 1.5), 41)
    truth = np.array([TRUTH["gamma_SV1"], TRUTH["gamma_SL1"]])
    hits = np.sum((ci[:, :, 0] <= truth) & (truth <= ci[:, :, 1]), axis=0)
    print(f"{geometry}: hits {hits}, mean {est.mean(0)}, sd {est.std(0, ddof=1)}, "
          f"mean se {se.mean(0)}")
    assert np.all(hits >= 17), hits
    assert np.all(np.abs(est.mean(0) - truth) < se.mean(0)), (est.mean(0), se.mean(0))
    # the reported errors are the scatter's (a chi^2 of 19 dof: sd / se within [0.6, 1.4])
    assert np.all(np.abs(est.std(0, ddof=1) / se.mean(0) - 1) < 0.4)


@pytest.mark.slow
def test_neo_hookean_fit_recovers_gamma_SV1() -> None:
    """One fit with the neo-Hookean model (3 refinement levels, ell_ec = 0.1): noise-free angles
    of the same model at lam_inf = 1.25, 1.5 for gamma_SV1 = 0.6 (theta_Y0 = 45 deg,
    gamma_SL1 = 0.3), sigma 0.1 deg; gamma_SV1 fitted from 0.5: the truth to 1e-2 (the
    adaptive meshes of nearby parameters differ), chi^2 ~ 0, and a standard error near
    eq:Young's, whose slope the soft substrate lowers (measured d theta_L / d gamma_SV1 = -4.3
    deg against Young's -8.1 at lam_inf = 1.5 on 3 levels)."""
    from softwet.macro import RefineOptions, equilibrium

    lam = np.array([1.25, 1.5])
    known = {"theta_Y0": 45.0, "ell_ec": 0.1, "gamma_SL1": 0.3}
    opts = RefineOptions(levels=3, ell_resolution=0)
    theta = np.array([equilibrium(lam_inf=v, gamma_SV1=0.6, refine_opts=opts, **known).theta_L_deg
                      for v in lam])
    res = softwet.fit(AngleData(lam, theta, np.full(2, 0.1)), {"gamma_SV1": (0.2, 1.0, 0.5)},
                      model="macro", known=known, levels=3, profile_ci=False)
    assert res.value("gamma_SV1") == pytest.approx(0.6, abs=1e-2)
    assert res.chi2 < 0.05
    g = lam - 1 - np.log(lam)
    se_young = math.radians(0.1) / math.sqrt(np.sum((g / np.sin(np.radians(theta))) ** 2))
    assert se_young < res.stderr[0] < 3 * se_young


def test_neo_hookean_evaluations_on_the_sweep_engine(tmp_path: Path) -> None:
    """The neo-Hookean forward model runs its equilibria as sweep cases named by their
    parameters (softwet.sweep.Evaluator): a Jacobian column is the difference of the model's
    own equilibria (solved here directly, the same numbers to round-off), an evaluation asked
    for again is read back, not solved, and a new forward model on the same sweep_dir (a fit
    run again after it died) solves nothing and gives the same numbers bit for bit."""
    from softwet.fit import forward_model
    from softwet.fit.forward import FD_STEP, MACRO_STEP
    from softwet.macro import RefineOptions, equilibrium

    known = {"theta_Y0": 45.0, "ell_ec": 0.1, "gamma_SL1": 0.3}
    data = AngleData(np.array([1.5]), np.array([40.0]), np.array([0.1]))
    unk = {"gamma_SV1": (0.2, 1.0)}
    fwd = forward_model(data, unk, model="macro", known=known, levels=1, sweep_dir=tmp_path)
    h = 1e-4
    J = fwd.jacobian([0.6], [h])
    assert (fwd.evaluations, fwd.evaluator.computed, fwd.evaluator.reused) == (2, 2, 0)
    opts = RefineOptions(levels=1, ell_resolution=0)
    theta = [equilibrium(lam_inf=1.5, gamma_SV1=g, refine_opts=opts, **known).theta_L_deg
             for g in (0.6, 0.6 + h * MACRO_STEP / FD_STEP)]
    assert J[0, 0] == pytest.approx((theta[1] - theta[0]) / (h * MACRO_STEP / FD_STEP),
                                    rel=1e-9)
    assert fwd([0.6])[0] == pytest.approx(theta[0], abs=1e-12)
    assert (fwd.evaluator.computed, fwd.evaluator.reused) == (2, 1)
    fwd.close()
    assert len(list((tmp_path / "cases").glob("macro-*.nc"))) == 2  # kept: a sweep_dir
    again = forward_model(data, unk, model="macro", known=known, levels=1, sweep_dir=tmp_path)
    assert np.array_equal(again.jacobian([0.6], [h]), J)
    assert (again.evaluations, again.evaluator.reused) == (0, 2)
    again.close()


def test_sweep_options_of_a_fit(tmp_path: Path) -> None:
    """workers, scheduler and sweep_dir are the neo-Hookean model's: with the mesoscopic one
    (warm-started in this process) they are an error naming them; in a TOML configuration
    they are keys, sweep_dir and scheduler_security relative to the file."""
    from softwet.fit.config import fit_config

    data = AngleData(RIGID_LAM, np.full(3, 28.0))
    with pytest.raises(ParameterError, match="workers.*mesoscopic"):
        softwet.fit(data, {"gamma_SV1": (0.2, 1.2)}, known={"theta_Y0": 30.0}, workers=2)
    with pytest.raises(ParameterError, match="sweep_dir"):
        softwet.fit(data, {"gamma_SV1": (0.2, 1.2)}, sweep_dir=tmp_path)
    with pytest.raises(ParameterError, match="workers"):
        softwet.fit(data, {"gamma_SV1": (0.2, 1.2)}, model="macro", workers=0)
    (tmp_path / "fit.toml").write_text(
        'model = "macro"\nworkers = 2\nsweep_dir = "eq"\nscheduler_security = "tls.yaml"\n'
        '[unknowns]\ngamma_SV1 = {lo = 0.2, hi = 1.2}\n'
        '[[data]]\nkind = "angles"\nfile = "angles.csv"\n')
    kw = fit_config(tmp_path / "fit.toml")
    assert kw["workers"] == 2 and kw["sweep_dir"] == tmp_path / "eq"
    assert kw["security"] == tmp_path / "tls.yaml"


@pytest.mark.slow
def test_neo_hookean_fit_on_a_pool_a_cluster_and_resumed(tmp_path: Path) -> None:
    """The neo-Hookean fit of gamma_SV1 (2 levels, angles at lam_inf = 1.25, 1.5) in this
    process, on 2 local workers, on a Dask LocalCluster of 2 workers, and by the command line
    killed (SIGKILL) after its first equilibria and run again on the same sweep_dir: the same
    estimate (1e-8: the workers' MKL threads change the round-off), and the run after the kill
    reads back what the killed one had solved."""
    import os
    import signal
    import subprocess
    import sys
    import time

    distributed = pytest.importorskip("distributed")
    from softwet.macro import RefineOptions, equilibrium

    lam = np.array([1.25, 1.5])
    known = {"theta_Y0": 45.0, "ell_ec": 0.1, "gamma_SL1": 0.3}
    opts = RefineOptions(levels=2, ell_resolution=0)
    theta = [equilibrium(lam_inf=v, gamma_SV1=0.6, refine_opts=opts, **known).theta_L_deg
             for v in lam]
    data = AngleData(lam, np.array(theta), np.full(2, 0.1))
    unk = {"gamma_SV1": (0.2, 1.0, 0.5)}
    kw = dict(model="macro", known=known, levels=2, profile_ci=False)
    inline = softwet.fit(data, unk, **kw)
    assert inline.value("gamma_SV1") == pytest.approx(0.6, abs=1e-2)
    pooled = softwet.fit(data, unk, workers=2, **kw)
    assert pooled.value("gamma_SV1") == pytest.approx(inline.value("gamma_SV1"), abs=1e-8)
    assert pooled.evaluations["workers"] == 2
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = softwet.fit(data, unk, scheduler=client, sweep_dir=tmp_path / "dask", **kw)
    assert dask.value("gamma_SV1") == pytest.approx(inline.value("gamma_SV1"), abs=1e-8)

    write_csv(data, tmp_path / "angles.csv")
    (tmp_path / "fit.toml").write_text(
        'model = "macro"\nlevels = 2\nprofile_ci = false\nout = "fit.json"\n'
        'sweep_dir = "eq"\n[known]\ntheta_Y0 = 45.0\nell_ec = 0.1\ngamma_SL1 = 0.3\n'
        "[unknowns]\ngamma_SV1 = {lo = 0.2, hi = 1.0, start = 0.5}\n"
        '[[data]]\nkind = "angles"\nfile = "angles.csv"\n')
    cmd = [sys.executable, "-m", "softwet.cli", "fit", str(tmp_path / "fit.toml")]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cases = tmp_path / "eq" / "cases"
    deadline = time.monotonic() + 300
    while len(list(cases.glob("macro-*.nc"))) < 3 and time.monotonic() < deadline:
        assert proc.poll() is None, "the fit ended before it could be killed"
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    solved = len(list(cases.glob("macro-*.nc")))
    assert solved >= 3 and not (tmp_path / "fit.json").exists()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    resumed = load(tmp_path / "fit.json")
    assert resumed.evaluations["stored_equilibria"] >= solved
    assert resumed.value("gamma_SV1") == pytest.approx(inline.value("gamma_SV1"), abs=1e-10)
    assert resumed.evaluations["equilibria"] + resumed.evaluations["stored_equilibria"] == \
        inline.evaluations["equilibria"] + inline.evaluations["stored_equilibria"]


def test_known_parameters_with_units() -> None:
    """Known parameters with units are converted once (softwet.units): gamma_LV = 63 mN/m, a
    Winkler stiffness and R give ell_ec = sqrt(gamma_LV / kappa) / R; the forward model built
    from them has the dimensionless parameters; the radius converts a profile in um."""
    from softwet.fit import forward_model

    kappa = 0.063 / (1e-3 * 50e-6) ** 2  # N/m^3: ell_ec = 1e-3
    known = {"gamma_LV": "63 mN/m", "winkler_stiffness": f"{kappa} N/m^3", "radius": "50 um",
             "theta_Y0": 30.0, "gamma_SL1": 0.3}
    prof = ProfileData(np.array([45.0, 55.0]), np.array([0.0, 0.05]), units="um",
                       meta={"lam_inf": 1.5})
    fwd = forward_model([AngleData(RIGID_LAM, np.full(3, 28.0)), prof],
                        {"gamma_SV1": (0.2, 1.2)}, known=known)
    assert fwd.base.ell_ec == pytest.approx(1e-3, rel=1e-12)
    assert fwd.base.surface.gamma_LV == 1.0
    assert np.allclose(fwd.observations[1].x, [0.9, 1.1], rtol=1e-14)
