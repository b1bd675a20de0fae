"""Time evolution runs (softwet.meso.evolution) with IDA (the default) and BDF2: files,
conservation, energy decay, stopping, failures and resuming, initial conditions and drop
statistics."""

import math

import numpy as np
import pytest
import xarray as xr

from softwet.errors import ConvergenceError, ParameterError
from softwet.meso.diagnostics import drops, single_drop_angle
from softwet.meso.dynamics import Kinetics
from softwet.meso.evolution import EvolveError, evolve, output_times
from softwet.meso.initial import cap, film, spinodal_wavelength
from softwet.meso.integrate import IntegrationError, StepOptions
from softwet.meso.mesh import MeshOptions
from softwet.meso.params import MesoParams
from softwet.meso.runfile import FIELDS, SCALARS, STEPS

COARSE = MeshOptions(dx_cl=1.0, growth=0.2)
SMALL = {"h_a": 5e-3, "mesh": COARSE}


@pytest.fixture(scope="module", params=["ida", "bdf2"])
def spreading(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("evolve") / "run.nc"
    calls = {"snap": 0, "step": 0}

    def callback(t, fields, scalars):
        calls["snap"] += 1
        assert set(FIELDS) <= set(fields) and "energy" in scalars

    def progress(t, dt, energy):
        calls["step"] += 1

    kw = {"integrator": "ida"} if request.param == "ida" else {}  # BDF2 is the default
    ds = evolve(**SMALL, t_end=10.0, snapshots=10, out=out, callback=callback, progress=progress,
                **kw)
    return ds, out, calls


STATS = {"ida": ("steps", "residual_evaluations", "jacobian_evaluations", "restarts", "seconds"),
         "bdf2": ("steps", "rejected", "rejected_energy", "newton_iterations", "linear_solves",
                  "seconds")}


def test_file_has_documented_variables_and_attrs(spreading):
    ds, out, calls = spreading
    with xr.open_dataset(out) as f:
        assert set(FIELDS) | set(SCALARS) | set(STEPS) <= set(f.data_vars)
        assert f["h"].dims == ("time", "x") and f["step_time"].dims == ("step",)
        assert f.sizes["time"] == 11 and f["time"].values[0] == 0.0
        assert f["time"].values[-1] == pytest.approx(10.0, rel=1e-14)
        a = f.attrs
        assert a["kind"] == "meso_evolve" and a["status"] == "finished" and a["stopped"] == ""
        assert a["integrator"] in STATS and a["initial"] == "cap" and a["h_a"] == 5e-3
        assert a["eta"] == 1.0 and a["step_rtol"] == StepOptions().rtol
        for k in STATS[a["integrator"]]:
            assert f"stats_{k}" in a
        assert a["stats_steps"] == f.sizes["step"] - 1  # step 0 is the initial state
        if a["integrator"] == "ida":  # restarted at each output time, which are steps
            assert a["stats_restarts"] == 10
            np.testing.assert_array_equal(np.intersect1d(f["step_time"], f["time"]), f["time"])
        assert a["initial_angle"] == pytest.approx(1.5 * a["theta_Y_inf_deg"])
        xr.testing.assert_identical(f.load(), ds)
    assert calls["snap"] == 11 and calls["step"] == ds.attrs["stats_steps"]
    assert out.with_name("run.nc.ckpt.npz").exists()


def test_volume_conserved_and_energy_decays(spreading):
    ds, _, _ = spreading
    v = ds["volume"].values
    assert v[0] == pytest.approx(MesoParams().volume_value, rel=1e-12)  # the cap's volume
    assert np.abs(v / v[0] - 1).max() < 1e-12
    e, t, D = (ds[k].values for k in ("step_energy", "step_time", "step_dissipation"))
    # no step raised F (bdf2 rejects such steps; IDA cannot, and counts them)
    assert ds.attrs["energy_increases"] == 0
    assert np.all(np.diff(e) <= 1e-12 * ds.attrs["energy_flat"])
    # dF/dt = -(D_h + D_xi + D_u): F(t) - F(0) = -int D dt, to the trapezoidal rule on the
    # steps and to the accuracy of D there. IDA's F(10) - F(0) is within 1e-5 of a tight
    # reference, but its D (quadratic in the pressure gradients, so in third derivatives of h)
    # scatters by up to 1% between steps: the balance holds to 3.3e-3. bdf2's, with the same
    # Newton test and constant (a third of the error tolerance), holds to 1.8e-4, as it did
    # with a tenth
    rel = 6e-3 if ds.attrs["integrator"] == "ida" else 1e-3
    assert e[-1] - e[0] == pytest.approx(-np.trapezoid(D, t), rel=rel)
    Ds = ds["D_h"] + ds["D_xi"] + ds["D_u"]
    assert np.allclose(np.interp(ds["time"], t, D), Ds, rtol=1e-10)


def test_spreading_drop_widens(spreading):
    ds, _, _ = spreading
    theta, r = ds["theta_L_deg"].values, ds["r"].values
    assert theta[0] == pytest.approx(1.5 * ds.attrs["theta_Y_inf_deg"], abs=0.1)
    assert theta[-1] < theta[0] - 3 and r[-1] > r[0]
    assert np.all(ds["n_drops"].values == 1)
    assert np.all(np.diff(ds["steps"].values) >= 0)


def test_receding_drop_narrows():
    ds = evolve(**SMALL, initial_angle=12.0, t_end=300.0, snapshots=3, step=StepOptions(rtol=1e-3))
    theta, r = ds["theta_L_deg"].values, ds["r"].values
    assert theta[0] == pytest.approx(12.0, abs=0.1)
    assert theta[-1] > theta[0] + 3 and r[-1] < r[0] - 0.2


@pytest.mark.parametrize("integrator", ["ida", "bdf2"])
def test_until_steady_stops_early(tmp_path, integrator):
    kw = dict(SMALL, t_end=1e4, snapshots=10, until_steady=1e-3, out=tmp_path / "s.nc",
              integrator=integrator)
    ds = evolve(**kw)
    t_last = float(ds["time"][-1])
    assert t_last < 1e4
    assert ds.attrs["status"] == "steady" and "steady state" in ds.attrs["stopped"]
    e, t = ds["step_energy"].values, ds["step_time"].values
    rate = abs(e[-1] - e[-2]) / (t[-1] - t[-2]) / max(abs(e[-1]), 5e-3)
    assert rate < 1e-3 and t[-1] == t_last
    again = evolve(**kw, resume=True)  # a finished run: nothing left to do
    xr.testing.assert_identical(again.drop_attrs(), ds.drop_attrs())
    assert again.attrs["stopped"] == ds.attrs["stopped"]


def test_film_dewets_into_drops():
    p = MesoParams(h_a=5e-3)
    ds = evolve(p, initial="film", length=1.5, film_dx=1.0, amplitude=1e-2, t_end=200.0,
                snapshots=4, step=StepOptions(rtol=1e-3))
    assert ds.attrs["periodic"] == 1 and ds.attrs["period"] == pytest.approx(1.5)
    n = ds["n_drops"].values
    assert n[0] == 0 and n[-1] >= 2  # a film at first, drops at the end
    assert np.isnan(ds["theta_L_deg"].values[-1])
    v = ds["volume"].values
    assert np.abs(v / v[0] - 1).max() < 1e-12
    assert ds["mean_drop_volume"].values[-1] * n[-1] <= v[-1]
    assert ds["h"].values[0].mean() == pytest.approx(3 * p.h_a, rel=1e-12)
    assert 1.5 / spinodal_wavelength(p, 3 * p.h_a) == pytest.approx(2.95, rel=0.01)


def test_substrate_bump_relaxes_exponentially():
    kin = Kinetics(1.0, 2.0)
    p = MesoParams(h_a=5e-3)
    ds = evolve(p, kinetics=kin, initial="substrate", t_end=0.05, snapshots=5,
                step=StepOptions(rtol=1e-6, atol=1e-10))
    X, t = ds["xi_integral"].values, ds["time"].values
    # sec:mesomodel-summ: d Xi / dt = -(kappa / zeta) Xi
    assert X[0] == pytest.approx(0.01 * 0.3 * math.sqrt(2 * math.pi), rel=1e-6)
    assert np.allclose(X, X[0] * np.exp(-p.kappa / kin.zeta * t), rtol=2e-3)
    assert np.all(ds["n_drops"].values == 0) and np.all(np.isnan(ds["r"].values))


def test_in_memory_run_matches_file(tmp_path):
    kw = dict(SMALL, t_end=0.1, snapshots=3)
    a = evolve(**kw)
    b = evolve(**kw, out=tmp_path / "b.nc")
    for k in (*FIELDS, "energy", "step_energy"):
        np.testing.assert_array_equal(a[k].values, b[k].values)


def test_failure_writes_data_and_checkpoint_then_resumes(tmp_path):
    """bdf2 fails (dt_min) and is resumed with bdf2 and other tolerances; the checkpoint can
    also be taken over by IDA."""
    out = tmp_path / "f.nc"
    bad = StepOptions(rtol=1e-9, atol=1e-12, dt0=1e-4, dt_min=1e-5)
    kw = dict(SMALL, t_end=0.01, snapshots=3, out=out)
    with pytest.raises(IntegrationError, match="time integration failed.*checkpoint") as err:
        evolve(**kw, step=bad, integrator="bdf2")
    assert isinstance(err.value, EvolveError)
    with xr.open_dataset(out) as f:
        assert f.attrs["status"] == "failed" and "dt_min" in f.attrs["stopped"]
        assert f.sizes["time"] >= 1
    ckpt = out.with_name(out.name + ".ckpt.npz")
    saved = ckpt.read_bytes(), out.read_bytes()
    ds = evolve(**kw, resume=True, integrator="bdf2")
    assert ds.attrs["status"] == "finished" and ds.sizes["time"] == 4
    assert ds.attrs["integrator"] == "bdf2"
    ckpt.write_bytes(saved[0])
    out.write_bytes(saved[1])
    other = evolve(**kw, resume=True, integrator="ida")  # IDA goes on from the bdf2 state
    assert other.attrs["status"] == "finished" and other.attrs["integrator"] == "ida"
    assert float(abs(other["h"] - ds["h"]).max()) < 1e-4 * float(ds["h"].max())


RESUME = dict(SMALL, t_end=10.0, snapshots=6, integrator="ida")


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    return evolve(**RESUME, out=tmp_path_factory.mktemp("ref") / "ref.nc")


def _same_run(a: xr.Dataset, b: xr.Dataset) -> None:
    """Bitwise the same snapshots, step history and solver statistics (but the seconds)."""
    assert a.sizes == b.sizes and b.attrs["status"] == "finished"
    for k in (*FIELDS, *SCALARS, *STEPS, "time"):
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    stats = [k for k in a.attrs if k.startswith("stats_") and k != "stats_seconds"]
    assert len(stats) == 6 and all(a.attrs[k] == b.attrs[k] for k in stats)
    assert a.attrs["energy_increases"] == b.attrs["energy_increases"] == 0


def test_ida_failure_writes_data_and_checkpoint_then_resumes(tmp_path, monkeypatch,
                                                           uninterrupted):
    """IDA fails in the 4th output interval: the checkpoint holds the 3rd output time and the
    steps up to it; resumed, the run is bitwise the uninterrupted one."""
    import softwet.meso.ida as ida

    out, real, calls = tmp_path / "i.nc", ida.ida_integrate, {"n": 0}

    def failing(*args, on_step=None, **kw):
        calls["n"] += 1
        if calls["n"] < 4:
            return real(*args, on_step=on_step, **kw)

        def broken(t, y):
            on_step(t, y)
            raise ConvergenceError(f"IDA failed at t = {t:.6g}: a test")

        return real(*args, on_step=broken, **kw)

    monkeypatch.setattr(ida, "ida_integrate", failing)
    with pytest.raises(EvolveError, match="IDA failed.*checkpoint"):
        evolve(**RESUME, out=out, checkpoint_every=1e-9)
    monkeypatch.setattr(ida, "ida_integrate", real)
    with xr.open_dataset(out) as f:
        assert f.attrs["status"] == "failed" and f.sizes["time"] == 4
        n_file = f.sizes["step"]
    with np.load(out.with_name(out.name + ".ckpt.npz")) as ck:
        assert str(ck["integrator"]) == "ida" and int(ck["next_index"]) == 4
        assert float(ck["t"]) == float(uninterrupted["time"][3])
        assert ck["steps"].shape[0] == n_file - 1  # the failed interval's step is dropped
        assert ck["steps"][-1, 0] == float(ck["t"])
    _same_run(uninterrupted, evolve(**RESUME, out=out, resume=True))


def test_ida_interrupt_between_output_times_then_resume(tmp_path, uninterrupted):
    """A KeyboardInterrupt between output times: the checkpoint is the last output time."""
    out, seen = tmp_path / "k.nc", {"n": 0}

    def progress(t, dt, energy):
        seen["n"] += 1
        if seen["n"] == 100:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(**RESUME, out=out, progress=progress)
    with np.load(out.with_name(out.name + ".ckpt.npz")) as ck:
        assert str(ck["status"]) == "interrupted"
        k = int(ck["next_index"])
        assert 1 < k < 7 and float(ck["t"]) == float(uninterrupted["time"][k - 1])
        assert ck["steps"][-1, 0] == float(ck["t"])
    _same_run(uninterrupted, evolve(**RESUME, out=out, resume=True))


def test_ida_and_bdf2_agree():
    """Cross-check at rtol 1e-6. Against IDA at rtol 1e-10, bdf2's error is <= 1.7e-5 max h at
    any snapshot (mostly from its first, backward Euler, steps) and 2.5e-6 at t = 10, IDA's
    <= 2e-6: their difference is bounded by 2e-5 max h (final state: 5e-6)."""
    kw = dict(SMALL, t_end=10.0, snapshots=5, step=StepOptions(rtol=1e-6))
    a, b = evolve(**kw, integrator="ida"), evolve(**kw, integrator="bdf2")
    assert a.attrs["integrator"] == "ida" and b.attrs["integrator"] == "bdf2"
    scale = float(a["h"].max())
    for k in FIELDS:
        assert float(abs(a[k] - b[k]).max()) < 5e-5 * scale, k
        assert float(abs(a[k][-1] - b[k][-1]).max()) < 1e-5 * scale, k
    v = a["volume"].values  # exact up to round-off over the IDA run and its 5 restarts
    assert np.abs(v / v[0] - 1).max() < 1e-12
    assert a.attrs["energy_increases"] == 0


def test_periodic_drop_statistics_and_angle():
    p = MesoParams(h_a=5e-3)
    xg, hg, _, _, _ = cap(p, mesh=COARSE)
    x = np.linspace(-3.0, 3.0, 2401)[:-1]  # uniform, so that rolling translates the drop
    period = 6.0
    h, xi, w = np.interp(x, xg, hg), np.zeros_like(x), np.full_like(x, period / x.size)
    shift = x.size // 2  # the drop now straddles the end of the period
    n, size, vol = drops(np.roll(h, shift), w, p.h_a, True)
    assert (n, size, vol) == pytest.approx(drops(h, w, p.h_a, True), rel=1e-12)
    assert n == 1 and vol == pytest.approx(p.volume_value, rel=1e-3)
    assert size == pytest.approx(2 * 0.807, rel=0.02)
    assert drops(np.roll(h, shift), w, p.h_a, False)[0] == 2  # cut in two without periodicity
    assert drops(np.full_like(x, 3 * p.h_a), w, p.h_a, True)[0] == 0  # a film is no drop
    th0 = single_drop_angle(x, h, xi, p, period)
    th1 = single_drop_angle(x, np.roll(h, shift), xi, p, period)
    assert th1 == pytest.approx(th0, rel=1e-9)
    assert th0[0] == pytest.approx(1.5 * p.theta_Y_inf_deg, abs=0.2)


@pytest.mark.parametrize("kw, name", [
    ({"initial": "puddle"}, "initial"),
    ({"initial": "film", "film_height": 1.1}, "film_height"),
    ({"initial_angle": 95.0}, "initial_angle"),
    ({"integrator": "rk4"}, "integrator"),
    ({"until_steady": -1.0}, "until_steady"),
    ({"times": [-1.0, 2.0]}, "times"),
])
def test_bad_input(kw, name):
    kw = {"t_end": 1.0, **kw}
    with pytest.raises(ParameterError, match=name):
        evolve(**SMALL, **kw)


def test_output_times():
    t = output_times(10.0, 5)
    assert t.size == 5 and t[0] == pytest.approx(1e-5) and t[-1] == 10.0
    assert list(output_times(None, times=[2.0, 1.0])) == [1.0, 2.0]
    assert list(output_times(3.0, times=[1.0])) == [1.0, 3.0]
    with pytest.raises(ParameterError, match="t_end"):
        output_times(None)
    with pytest.raises(ParameterError, match="t_end"):
        output_times(1.0, times=[2.0])


def test_film_initial_condition_is_reproducible():
    p = MesoParams(h_a=5e-3)
    a, b = film(p, length=1.0, seed=3), film(p, length=1.0, seed=3)
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[1], film(p, length=1.0, seed=4)[1])
    rel = a[1] / (3 * p.h_a) - 1
    assert np.sqrt(np.mean(rel**2)) == pytest.approx(1e-3, rel=1e-9) and a[4] == 1.0
