"""Fitting the Shuttleworth coefficients (and other parameters) to measured angles and profiles.

The weighted least-squares problem (docs/fitting.md, "Statistics"): with the predictions f(p)
of a forward model (softwet.fit.forward: the equilibria of eq:thinfilm / eq:Echi, theta_L by
eq:mueq's liquid angle) and data y_i with standard deviations sigma_i,

    chi^2(p) = sum_i ((f_i(p) - y_i) / sigma_i)^2,

minimised within bounds by scipy.optimize.least_squares (trust-region reflective) with the
forward model's Jacobian. From the weighted Jacobian J_w at the minimum: the covariance
(J_w^T J_w)^-1, standard errors, correlations, and the singular values that flag a parameter
the data cannot determine (NonIdentifiableWarning). The 95 % intervals are profile-likelihood
ones, {p_k : min over the others chi^2 - chi^2_min <= 3.841} (chi^2 with one degree of
freedom), found by a few Newton-like steps on the profile from the Wald bounds.
"""

from __future__ import annotations

import math
import os
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from softwet.errors import ConvergenceError, ParameterError
from softwet.fit.forward import MacroForward, MesoForward, Observation, fd_steps
from softwet.io.data import AngleData, ProfileData, read_data

#: chi^2 quantile of one degree of freedom at 95 %: the profile-likelihood threshold
CHI2_95 = 3.841458820694124
#: two parameters (one of them not identifiable) correlated beyond this: their combination is
#: what the data determine (named in the warning)
CORR_MAX = 0.99
#: a direction of the scaled Jacobian whose singular value is below this fraction of the largest
#: is not determined by the data (condition number 1e4: a relative error 1e-4 in the data
#: moves the estimate along it by O(1) of its scale)
SINGULAR_MIN = 1e-4
#: the parameters a fit may estimate, with the models that have them
FITTABLE = {"gamma_SV1": ("meso", "macro"), "gamma_SL1": ("meso", "macro"),
            "gamma_SL0": ("meso", "macro"), "ell_ec": ("meso", "macro"),
            "theta_Y0": ("meso", "macro")}
#: the default noise of a data set without sigma, for the first pass (then estimated)
SIGMA_GUESS = {"angles": 0.1, "profile": 1e-3}
#: least_squares' relative tolerances: chi^2 ~ N converged to 1e-7 N, far below the 0.05 that
#: matters for an interval; the parameters to 1e-7 of their values, far below their errors
FTOL, XTOL = 1e-7, 1e-7
#: the residual of a step without an admissible equilibrium, in units of the best one's rms
PENALTY = 1e3
#: accepted change of chi^2 at a profile-likelihood bound
CI_TOL = 0.1


class NonIdentifiableWarning(UserWarning):
    """The data do not determine a fitted parameter (a near-singular Jacobian or a correlation
    near +-1): its estimate and interval are not meaningful alone."""


@dataclass(frozen=True)
class Unknown:
    """A fitted parameter: its name, bounds and start (default: the middle of the bounds)."""

    name: str
    lo: float
    hi: float
    start: float | None = None

    def __post_init__(self) -> None:
        if self.name not in FITTABLE:
            raise ParameterError("unknown", self.name, "one of " + ", ".join(FITTABLE))
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi):
            raise ParameterError(f"bounds of {self.name}", (self.lo, self.hi),
                                 "finite lo < hi")
        if self.start is not None and not self.lo <= self.start <= self.hi:
            raise ParameterError(f"start of {self.name}", self.start,
                                 f"within [{self.lo:g}, {self.hi:g}]")

    @property
    def x0(self) -> float:
        return (self.lo + self.hi) / 2 if self.start is None else float(self.start)


def unknowns_from(spec: Mapping[str, Any] | Sequence[Unknown]) -> list[Unknown]:
    """Unknowns from {name: (lo, hi) | (lo, hi, start) | {"lo":, "hi":, "start":}}."""
    if not isinstance(spec, Mapping):
        return list(spec)
    out = []
    for name, v in spec.items():
        if isinstance(v, Unknown):
            out.append(v)
        elif isinstance(v, Mapping):
            bad = set(v) - {"lo", "hi", "start"}
            if bad or not {"lo", "hi"} <= set(v):
                raise ParameterError(f"unknowns.{name}", dict(v), "a table with lo, hi and "
                                     "optionally start")
            out.append(Unknown(name, float(v["lo"]), float(v["hi"]),
                               None if v.get("start") is None else float(v["start"])))
        else:
            t = tuple(v)
            if len(t) not in (2, 3):
                raise ParameterError(f"unknowns.{name}", v, "(lo, hi) or (lo, hi, start)")
            out.append(Unknown(name, float(t[0]), float(t[1]),
                               float(t[2]) if len(t) == 3 else None))
    if not out:
        raise ParameterError("unknowns", spec, "at least one parameter to fit")
    return out


@dataclass
class DataSet:
    """One data set of a fit: the values, their sigma (given or estimated) and its observation."""

    data: AngleData | ProfileData
    sigma: np.ndarray
    sigma_given: bool
    obs: Observation
    name: str

    @property
    def values(self) -> np.ndarray:
        d = self.data
        if isinstance(d, AngleData):
            return d.theta_L_deg
        return d.xi if d.u is None else np.concatenate([d.xi, d.u])


def _dataset(item: Any, kind: str | None, index: int, radius: Any = None) -> DataSet:
    """A DataSet from AngleData/ProfileData or {"file"/"data", "kind", "lam_inf", "sigma",
    "radius"} (the TOML [[data]] table)."""
    opts: dict[str, Any] = {}
    if isinstance(item, Mapping):
        opts = dict(item)
        bad = set(opts) - {"file", "data", "kind", "lam_inf", "sigma", "radius"}
        if bad:
            raise ParameterError(f"data[{index}] key", sorted(bad)[0],
                                 "file, kind, lam_inf, sigma, radius")
        kind = opts.get("kind", kind)
        item = opts.get("data", opts.get("file"))
        if item is None:
            raise ParameterError(f"data[{index}]", opts, "a 'file' (CSV or NetCDF)")
    if isinstance(item, str | os.PathLike):
        if kind not in ("angles", "profile"):
            raise ParameterError(f"data[{index}].kind", kind, "angles or profile")
        item = read_data(item, kind)
    if isinstance(item, AngleData):
        sig = item.sigma_deg
        if opts.get("sigma") is not None:
            sig = np.full(item.lam_inf.size, float(opts["sigma"]))
        obs = Observation("angles", tuple(float(v) for v in item.lam_inf))
        given = sig is not None
        sig = sig if given else np.full(item.lam_inf.size, SIGMA_GUESS["angles"])
        return DataSet(item, np.asarray(sig, float), given, obs, item.source or f"angles{index}")
    if isinstance(item, ProfileData):
        item = item.in_drop_units(opts.get("radius", radius))
        lam = opts.get("lam_inf", item.lam_inf)
        if lam is None:
            raise ParameterError(f"lam_inf of profile {item.source or index}", None,
                                 "the prestretch of the profile (metadata '# lam_inf = ...' or "
                                 "lam_inf in its [[data]] table)")
        n = item.x.size * (1 if item.u is None else 2)
        sig = item.sigma_xi
        if opts.get("sigma") is not None:
            sig = np.full(item.x.size, float(opts["sigma"]))
        given = sig is not None
        if given:
            sig = np.concatenate([sig, sig]) if item.u is not None else sig
        else:
            sig = np.full(n, SIGMA_GUESS["profile"])
        obs = Observation("profile", (float(lam),), item.x, item.u is not None)
        return DataSet(item, np.asarray(sig, float), given, obs, item.source or f"profile{index}")
    raise ParameterError(f"data[{index}]", type(item).__name__,
                         "AngleData, ProfileData, a file name or a [[data]] table")


@dataclass
class FitResult:
    """Estimates, standard errors, correlation, 95 % intervals, diagnostics, and the inputs."""

    model: str
    names: list[str]
    estimate: list[float]
    stderr: list[float]
    corr: list[list[float]]
    ci: list[list[float]]  # profile-likelihood 95 % [lo, hi] (NaN: not computed / not found)
    ci_wald: list[list[float]]
    chi2: float
    dof: int
    singular_values: list[float]
    identifiable: list[bool]
    warnings: list[str]
    known: dict[str, Any]
    unknowns: list[dict[str, Any]]
    data: list[dict[str, Any]]  # per set: kind, name, columns, sigma, sigma_given, predictions
    evaluations: dict[str, Any] = field(default_factory=dict)
    model_curves: dict[str, Any] = field(default_factory=dict)

    def value(self, name: str) -> float:
        return self.estimate[self.names.index(name)]

    def summary(self) -> dict[str, Any]:
        """Per parameter: estimate, stderr, ci; chi2, dof and the warnings."""
        return {"params": {n: {"estimate": e, "stderr": s, "ci95": c, "identifiable": i}
                           for n, e, s, c, i in zip(self.names, self.estimate, self.stderr,
                                                    self.ci, self.identifiable, strict=True)},
                "chi2": self.chi2, "dof": self.dof, "warnings": self.warnings}

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Everything (inputs included) as strict JSON (softwet.io.files.write_json)."""
        from softwet.io.files import write_json

        return write_json({"kind": "softwet_fit", **asdict(self)}, path)

    def plot(self, path: str | os.PathLike[str] | None = None) -> Any:
        from softwet.fit.plot import plot_fit

        return plot_fit(self, path)


def load(path: str | os.PathLike[str]) -> FitResult:
    """A FitResult written by FitResult.save."""
    import json

    raw = json.loads(Path(path).read_text())
    if raw.pop("kind", None) != "softwet_fit":
        raise ParameterError("fit file", os.fspath(path), "a JSON file written by softwet fit")

    def nan(v: Any) -> Any:  # strict JSON wrote NaN as null
        if isinstance(v, list):
            return [nan(x) for x in v]
        return math.nan if v is None else v

    for k in ("stderr", "corr", "ci", "ci_wald"):
        raw[k] = nan(raw[k])
    return FitResult(**raw)


class _Problem:
    """The weighted residual of all data sets, and its Jacobian, for a subset of the unknowns
    (the others held: profile likelihood)."""

    def __init__(self, forward: Any, sets: list[DataSet], unknowns: list[Unknown]) -> None:
        self.forward, self.sets, self.unknowns = forward, sets, unknowns
        self.y = np.concatenate([s.values for s in sets])
        self.bounds = [(u.lo, u.hi) for u in unknowns]
        self.nfev = 0
        self.njev = 0
        self.failures = 0
        self.best_cost: float | None = None

    @property
    def sigma(self) -> np.ndarray:
        return np.concatenate([s.sigma for s in self.sets])

    def full(self, free: np.ndarray, fixed: Mapping[int, float]) -> np.ndarray:
        out = np.empty(len(self.unknowns))
        idx = [i for i in range(len(self.unknowns)) if i not in fixed]
        out[idx] = free
        for i, v in fixed.items():
            out[i] = v
        return out

    def residual(self, values: np.ndarray) -> np.ndarray:
        """The weighted residual; where the model has no admissible equilibrium (e.g. complete
        wetting at a large prestretch) a large constant one, so that least_squares rejects the
        step and shortens its trust region (at the start: the error)."""
        self.nfev += 1
        try:
            r = (self.forward(values) - self.y) / self.sigma
        except (ConvergenceError, ValueError) as err:
            if self.best_cost is None:
                raise ParameterError("start", dict(zip([u.name for u in self.unknowns],
                                                       values.tolist(), strict=True)),
                                     "values where the model has an equilibrium", str(err)
                                     ) from err
            self.failures += 1
            return np.full(self.y.size, PENALTY * math.sqrt(max(self.best_cost, 1.0)
                                                            / self.y.size))
        cost = float(np.sum(r**2))
        self.best_cost = cost if self.best_cost is None else min(self.best_cost, cost)
        return r

    def jacobian(self, values: np.ndarray, which: Sequence[int] | None = None) -> np.ndarray:
        self.njev += 1
        J = self.forward.jacobian(values, fd_steps(values, self.bounds), which)
        return J / self.sigma[:, None]

    def minimise(self, x0: np.ndarray, fixed: Mapping[int, float] | None = None,
                 max_nfev: int = 30, ftol: float | None = None) -> tuple[np.ndarray, float]:
        """The least-squares minimum over the unknowns not ``fixed``: (values, chi2)."""
        from scipy.optimize import least_squares

        fixed = dict(fixed or {})
        free_idx = [i for i in range(len(self.unknowns)) if i not in fixed]
        if not free_idx:
            v = self.full(np.array([]), fixed)
            return v, float(np.sum(self.residual(v) ** 2))
        lo = np.array([self.bounds[i][0] for i in free_idx])
        hi = np.array([self.bounds[i][1] for i in free_idx])
        start = np.clip(np.asarray(x0, float)[free_idx], lo, hi)
        sol = least_squares(lambda f: self.residual(self.full(f, fixed)), start,
                            jac=lambda f: self.jacobian(self.full(f, fixed), free_idx),
                            bounds=(lo, hi), method="trf", x_scale="jac", max_nfev=max_nfev,
                            xtol=XTOL, ftol=ftol or FTOL, gtol=1e-10)
        v = self.full(sol.x, fixed)
        return v, float(np.sum(self.residual(v) ** 2))


def _profile_bounds(pb: _Problem, best: np.ndarray, chi2_min: float, cov: np.ndarray,
                    k: int, max_steps: int = 5) -> list[float]:
    """The profile-likelihood 95 % interval of unknown k: for each side, steps on
    q(v) = chi^2_profile(v) - chi^2_min, modelled as a (v - v_min)^2 with a taken from the last
    point, from the Wald bound v_min -+ 1.96 se, until |q - 3.841| < CI_TOL; a bound that
    passes the parameter's bound is that bound (NaN: not found in max_steps). The other
    unknowns start from their linear-model optimum at v, best + cov[:, k] / cov[k, k] (v - v_k)
    (the conditional mean), so that an inner fit takes one or two steps."""
    lo, hi = pb.bounds[k]
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    slope = cov[:, k] / cov[k, k] if cov[k, k] > 0 else np.zeros(len(best))
    out = []
    for side in (-1.0, 1.0):
        edge = lo if side < 0 else hi
        d = side * 1.959963984540054 * se[k] if np.isfinite(se[k]) and se[k] > 0 else \
            side * (hi - lo) / 10
        found = math.nan
        for _ in range(max_steps):
            v = best[k] + d
            if (v - edge) * side >= 0:  # beyond the parameter's bound: test the bound itself
                v = edge
            # chi^2 to CI_TOL / 10 absolute: ftol relative to chi^2_min + 3.84
            x, chi2 = pb.minimise(best + slope * (v - best[k]), {k: v}, max_nfev=10,
                                  ftol=CI_TOL / 10 / max(chi2_min + CHI2_95, 1.0))
            q = chi2 - chi2_min
            if abs(q - CHI2_95) < CI_TOL or (v == edge and q < CHI2_95):
                found = v
                break
            if q <= 1e-12:  # flat: the profile does not rise; go twice as far
                d *= 2
                continue
            d = (v - best[k]) * math.sqrt(CHI2_95 / q)
        out.append(found)
    return out


def _identifiability(Jw: np.ndarray, scale: np.ndarray, se: np.ndarray,
                     unknowns: Sequence[Unknown]) -> tuple[np.ndarray, list[bool], list[str]]:
    """Singular values of the weighted Jacobian with columns scaled by the parameters' scales
    (relative to the largest), the identifiable flags and the messages. A parameter is not
    identifiable when it takes part in a direction of relative singular value < SINGULAR_MIN
    (the Jacobian is rank-deficient: e.g. one angle for two coefficients), or when its standard
    error exceeds a quarter of its bounds' width (its Wald interval covers them: the data do
    not constrain it within them); two parameters correlated by more than CORR_MAX get the
    combination named."""
    names = [u.name for u in unknowns]
    _, s, vt = np.linalg.svd(Jw * scale[None, :])
    rel = s / s[0] if s.size and s[0] > 0 else np.zeros(len(names))
    rel = np.concatenate([rel, np.zeros(len(names) - rel.size)])  # fewer data than unknowns
    ok = [True] * len(names)
    msgs = []
    for i, r in enumerate(rel):
        if r < SINGULAR_MIN:
            v = vt[i]
            for n, c in zip(names, v, strict=True):
                if abs(c) > 0.1:
                    ok[names.index(n)] = False
            d = v * scale  # the direction in the parameters themselves
            d = d / d[np.argmax(np.abs(d))]
            msgs.append("the data do not determine the parameters along the direction "
                        + " + ".join(f"{c:.3g} d{n}" for n, c in zip(names, d, strict=True))
                        + f" (relative singular value {r:.2g} of the scaled Jacobian; e.g. "
                        "angles at one prestretch only do not separate gamma_SV1 from "
                        "gamma_SL1)")
    for k, u in enumerate(unknowns):
        if ok[k] and not se[k] <= (u.hi - u.lo) / 4:
            ok[k] = False
            msgs.append(f"{u.name} is not identifiable from these data: its standard error "
                        f"{se[k]:.3g} exceeds a quarter of its bounds [{u.lo:g}, {u.hi:g}]")
    corr = _corr(np.linalg.pinv(Jw.T @ Jw))
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if abs(corr[i, j]) > CORR_MAX and not (ok[i] and ok[j]):
                ok[i] = ok[j] = False  # the partner of an undetermined one is not alone either
                msgs.append(f"{names[i]} and {names[j]} are correlated by {corr[i, j]:+.4f}: "
                            "the data determine a combination of them rather than each")
    return rel, ok, msgs


def _in_null(Jw: np.ndarray, scale: np.ndarray) -> list[bool]:
    """Whether each parameter takes part in a direction of relative singular value <
    SINGULAR_MIN (or in the directions of more unknowns than data)."""
    _, s, vt = np.linalg.svd(Jw * scale[None, :])
    n = Jw.shape[1]
    rel = np.zeros(n)
    rel[: s.size] = s / s[0] if s.size and s[0] > 0 else 0.0
    out = np.zeros(n, bool)
    for i in range(n):
        if rel[i] < SINGULAR_MIN:
            out |= np.abs(vt[i]) > 0.1
    return out.tolist()


def _corr(cov: np.ndarray) -> np.ndarray:
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        return cov / np.outer(se, se)


def _prepare(data: Sequence[Any] | Any, unknowns: Mapping[str, Any] | Sequence[Unknown],
             model: str, known: Mapping[str, Any] | None
             ) -> tuple[list[DataSet], list[Unknown], dict[str, Any]]:
    if model not in ("meso", "macro"):
        raise ParameterError("model", model, "meso or macro (neo-Hookean)")
    items = data if isinstance(data, list | tuple) else [data]
    radius = (known or {}).get("radius")  # the drop's R with units: the profiles' default
    sets = [_dataset(d, None, i, radius) for i, d in enumerate(items)]
    if not sets:
        raise ParameterError("data", items, "at least one data set")
    unk = unknowns_from(unknowns)
    known = _dimensionless(model, dict(known or {}))
    for u in unk:
        if model not in FITTABLE[u.name]:
            raise ParameterError("unknown", u.name, f"a parameter of the {model} model")
        known.pop(u.name, None)
    return sets, unk, known


def _dimensionless(model: str, known: dict[str, Any]) -> dict[str, Any]:
    """Known parameters with units ('63 mN/m', radius = '50 um', shear_modulus = '3 kPa') as
    the model's dimensionless ones, converted once (softwet.units.to_dimensionless,
    docs/units.md); plain numbers pass unchanged."""
    from softwet.units import looks_physical, to_dimensionless

    if not any(looks_physical(v) for v in known.values()):
        return known
    geometry = known.pop("geometry", "plane")
    return to_dimensionless(model, geometry, **known)[0]


def forward_model(data: Sequence[Any] | Any, unknowns: Mapping[str, Any] | Sequence[Unknown],
                  *, model: str = "meso", known: Mapping[str, Any] | None = None,
                  levels: int | None = None, workers: int = 1, scheduler: Any = None,
                  security: Any = None, sweep_dir: str | os.PathLike[str] | None = None
                  ) -> MesoForward | MacroForward:
    """The forward model ``fit`` builds for these arguments; pass it to several fits of data
    of the same design (``fit(..., forward=...)``: e.g. noise realisations) to keep its warm
    states (meso) or its stored equilibria (macro). ``workers``, ``scheduler``, ``security``
    and ``sweep_dir``: where the neo-Hookean equilibria run and are kept (``fit``)."""
    sets, unk, known = _prepare(data, unknowns, model, known)
    return _make_forward(model, known, [u.name for u in unk], [s.obs for s in sets], levels,
                         dict(workers=workers, scheduler=scheduler, security=security),
                         sweep_dir)


def _make_forward(model: str, known: dict[str, Any], names: list[str],
                  obs: list[Observation], levels: int | None, engine: dict[str, Any],
                  sweep_dir: str | os.PathLike[str] | None) -> MesoForward | MacroForward:
    """The forward model; the neo-Hookean one's equilibria on the sweep engine (``engine``:
    workers, scheduler, security; ``sweep_dir`` keeps them)."""
    from softwet.sweep import Evaluator

    if model == "meso" and (engine["workers"] != 1 or engine["scheduler"] is not None
                            or sweep_dir is not None):
        given = {k: v for k, v in (*engine.items(), ("sweep_dir", sweep_dir))
                 if v is not None and (k != "workers" or v != 1)}
        raise ParameterError(", ".join(given), given, "workers = 1 and no scheduler or "
                             "sweep_dir with the mesoscopic model",
                             "its evaluations are warm-started from the last states in this "
                             "process, a few Newton iterations each, cheaper than sending "
                             "them to other processes (docs/fitting.md, Cost); the sweep "
                             "engine runs the neo-Hookean model's")
    try:
        if model == "meso":
            return MesoForward(known, names, obs)
        evaluator = Evaluator(MacroForward.TASK, sweep_dir, prefix="macro", **engine)
        return MacroForward(known, names, obs, levels, evaluator)
    except TypeError as err:  # an unknown keyword of MesoParams.with_ / MacroParams
        raise ParameterError("known", sorted(known), f"fields of the {model} parameters",
                             str(err)) from None


def _same_design(forward: Any, names: list[str], obs: list[Observation]) -> bool:
    theirs = list(forward.observations)
    return list(forward.names) == names and len(theirs) == len(obs) and all(
        a.kind == b.kind and a.lam_inf == b.lam_inf and a.with_u == b.with_u
        and (a.x is None) == (b.x is None) and (a.x is None or np.array_equal(a.x, b.x))
        for a, b in zip(theirs, obs, strict=True))


def fit(data: Sequence[Any] | Any, unknowns: Mapping[str, Any] | Sequence[Unknown], *,
        model: str = "meso", known: Mapping[str, Any] | None = None,
        profile_ci: bool = True, levels: int | None = None, max_nfev: int = 30,
        out: str | os.PathLike[str] | None = None, plot: str | os.PathLike[str] | None = None,
        forward: Any = None, workers: int = 1, scheduler: Any = None, security: Any = None,
        sweep_dir: str | os.PathLike[str] | None = None) -> FitResult:
    """Fit ``unknowns`` (e.g. ``{"gamma_SV1": (0, 2), "gamma_SL1": (0, 2)}``) of ``model``
    ("meso" or "macro" = neo-Hookean) at the ``known`` parameters (MesoParams / MacroParams
    fields and surface fields, e.g. ``{"theta_Y0": 30, "ell_ec": 0.1, "geometry":
    "axisymmetric"}``) to ``data``: AngleData, ProfileData, file names (with kind by table) or
    [[data]] tables ({"file", "kind", "lam_inf", "sigma", "radius"}).

    Data sets without sigma get one estimated from their residuals (a second pass). Writes the
    result to ``out`` (JSON) and the figure to ``plot`` if given. Warns NonIdentifiableWarning
    when the data do not determine a parameter (the message is also in ``result.warnings``).
    ``levels``: the neo-Hookean model's refinement levels. ``forward``: a forward model of the
    same design to reuse (``forward_model``; any object with its interface).

    The neo-Hookean equilibria run on the sweep engine (softwet.sweep.Evaluator): ``workers``
    local processes (1: this one) or a Dask ``scheduler`` (address or Client; ``security`` its
    TLS settings) solve an evaluation's prestretches and a Jacobian's columns in parallel;
    ``sweep_dir`` keeps every equilibrium under a hash of its parameters, so that the same fit
    run again (after it died, or with other options such as profile_ci) reads back what was
    solved instead of solving it again.
    """
    t0 = time.perf_counter()
    sets, unk, known = _prepare(data, unknowns, model, known)
    names = [u.name for u in unk]
    own = forward is None
    if own:
        forward = _make_forward(model, known, names, [s.obs for s in sets], levels,
                                dict(workers=workers, scheduler=scheduler, security=security),
                                sweep_dir)
    elif not _same_design(forward, names, [s.obs for s in sets]):
        raise ParameterError("forward", type(forward).__name__, "a forward model of the same "
                             "unknowns and data design (prestretches, profile positions)")
    try:
        res = _fit(forward, model, known, sets, unk, profile_ci, max_nfev, t0)
    finally:
        if own and hasattr(forward, "close"):
            forward.close()
    if out is not None:
        res.save(out)
    if plot is not None:
        res.plot(plot)
    return res


def _fit(forward: Any, model: str, known: dict[str, Any], sets: list[DataSet],
         unk: list[Unknown], profile_ci: bool, max_nfev: int, t0: float) -> FitResult:
    """The fit proper (``fit``'s arguments checked, its forward model made)."""
    names = [u.name for u in unk]
    ev0 = (forward.evaluations, forward.perturbed,
           getattr(getattr(forward, "evaluator", None), "reused", 0))
    pb = _Problem(forward, sets, unk)
    x0 = np.array([u.x0 for u in unk])
    best, chi2 = pb.minimise(x0, max_nfev=max_nfev)
    if not all(s.sigma_given for s in sets):  # estimate sigma of the sets without, refit
        r = pb.residual(best) * pb.sigma
        i = 0
        for s in sets:
            n = s.values.size
            if not s.sigma_given:
                # the set's share of the degrees of freedom: n (1 - p / N)
                dof = max(n * (1 - len(unk) / pb.y.size), 1.0)
                s.sigma = np.full(n, math.sqrt(float(np.sum(r[i:i + n] ** 2)) / dof))
            i += n
        best, chi2 = pb.minimise(best, max_nfev=max_nfev)
    Jw = pb.jacobian(best)
    cov = np.linalg.pinv(Jw.T @ Jw)
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    corr = _corr(cov)
    scale = np.array([max(abs(v), (u.hi - u.lo) / 10) for v, u in zip(best, unk, strict=True)])
    sv, ok, msgs = _identifiability(Jw, scale, se, unk)
    # along a direction the data do not see, the variance is unbounded (pinv's minimum-norm
    # covariance would understate it)
    se = np.where([not o and r for o, r in zip(ok, _in_null(Jw, scale), strict=True)],
                  np.inf, se)
    for m in msgs:
        warnings.warn(m, NonIdentifiableWarning, stacklevel=_outside_softwet())
    z = 1.959963984540054
    wald = [[float(b - z * s), float(b + z * s)] for b, s in zip(best, se, strict=True)]
    ci = [[math.nan, math.nan] for _ in names]
    if profile_ci:
        for k in range(len(names)):
            if ok[k]:
                ci[k] = _profile_bounds(pb, best, chi2, cov, k)
    pred = forward(best)
    res = _result(model, names, best, se, corr, ci, wald, chi2, pb, sv, ok, msgs, known, unk,
                  sets, pred, forward)
    res.evaluations.update({"residuals": pb.nfev, "jacobians": pb.njev,
                            "inadmissible_steps": pb.failures,
                            "equilibria": forward.evaluations - ev0[0],
                            "perturbed_equilibria": forward.perturbed - ev0[1],
                            "seconds": time.perf_counter() - t0})
    ev = getattr(forward, "evaluator", None)
    if ev is not None:  # the sweep engine's: where they ran, and what was read back
        res.evaluations.update({"stored_equilibria": ev.reused - ev0[2],
                                "workers": ev.workers,
                                "scheduler": None if ev.scheduler is None else str(ev.scheduler),
                                "sweep_dir": str(ev.out_dir) if ev.kept else None})
    return res


def _outside_softwet() -> int:
    """The stacklevel of warnings.warn called here that names the first frame outside the
    package: the user's line, whether fit was called as softwet.fit(...), softwet.fit.fit(...)
    or by the CLI."""
    pkg = str(Path(__file__).resolve().parents[1])
    frame, level = sys._getframe(1), 1
    while frame is not None and str(Path(frame.f_code.co_filename).resolve()).startswith(pkg):
        frame, level = frame.f_back, level + 1
    return level


def _result(model: str, names: list[str], best: np.ndarray, se: np.ndarray, corr: np.ndarray,
            ci: list[list[float]], wald: list[list[float]], chi2: float, pb: _Problem,
            sv: np.ndarray, ok: list[bool], msgs: list[str], known: dict[str, Any],
            unk: list[Unknown], sets: list[DataSet], pred: np.ndarray, forward: Any
            ) -> FitResult:
    data, i = [], 0
    curves: dict[str, Any] = {}
    eq = forward.equilibria(best)
    for s in sets:
        n = s.values.size
        cols = {k: v.tolist() for k, (v, _) in s.data.as_columns().items()}
        data.append({"kind": s.obs.kind, "name": s.name, "columns": cols,
                     "units": {k: u for k, (_, u) in s.data.as_columns().items()},
                     "meta": s.data.meta, "lam_inf": list(s.obs.lam_inf),
                     "sigma": s.sigma.tolist(), "sigma_given": s.sigma_given,
                     "predictions": pred[i:i + n].tolist()})
        if s.obs.kind == "profile":
            r = eq[s.obs.lam_inf[0]]
            x = np.asarray(r.x)
            xd = np.abs(s.obs.x) if getattr(forward, "base", None) is not None and \
                forward.base.geometry == "axisymmetric" else s.obs.x
            sel = (x >= xd.min()) & (x <= xd.max())
            curves[s.name] = {"x": x[sel].tolist(), "xi": np.asarray(r.xi)[sel].tolist()}
        i += n
    return FitResult(model=model, names=names, estimate=best.tolist(), stderr=se.tolist(),
                     corr=corr.tolist(), ci=ci, ci_wald=wald, chi2=chi2,
                     dof=int(pb.y.size - len(names)), singular_values=sv.tolist(),
                     identifiable=ok, warnings=msgs, known=known,
                     unknowns=[asdict(u) for u in unk], data=data, model_curves=curves)
