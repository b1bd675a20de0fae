"""Forward models of a fit: the observables (liquid angles, profiles) as functions of the unknowns.

A forward model maps the values of the unknowns to one vector of predictions, ordered as the data
(``Observation``s). ``MesoForward`` keeps one converged state per prestretch and warm-starts from
it (softwet.meso.equilibria.resolve): a neighbouring equilibrium costs a few Newton iterations
instead of a cold start and homotopy in ell_ec, so the evaluations run in-process, in sequence
(docs/fitting.md, "Cost"). Its Jacobian is one-sided differences on the *same* mesh (no remesh
between the base and the perturbed state, which would move theta_L by the discretisation error)
of the states linearised with the sensitivities dz/dt = -J^-1 dG/dt (dG/dt exact from the
registry softwet.meso.params.CONTINUATION for gamma_SV1 and ell_ec).
``MacroForward`` solves the neo-Hookean model anew for every evaluation, through the sweep
engine (a local pool or a Dask cluster run an evaluation's prestretches and a Jacobian's columns
in parallel).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from softwet.errors import ConvergenceError, ParameterError

#: the relative step of the one-sided differences (of max(|value|, the bounds' width / 10)):
#: small against the curvature of theta_L in the coefficients, large against Newton's tolerance
FD_STEP = 1e-4
#: the relative step of the neo-Hookean model's differences (MacroForward.jacobian)
MACRO_STEP = 1e-2


@dataclass(frozen=True)
class Observation:
    """The predictions a data set needs: ``kind`` "angles" (theta_L_deg at each of ``lam_inf``)
    or "profile" (xi, and u - (lam_inf - 1) X if ``with_u``, at the positions ``x``, drop units,
    at the one prestretch ``lam_inf[0]``)."""

    kind: str
    lam_inf: tuple[float, ...]
    x: np.ndarray | None = None
    with_u: bool = False

    @property
    def size(self) -> int:
        if self.kind == "angles":
            return len(self.lam_inf)
        assert self.x is not None
        return self.x.size * (2 if self.with_u else 1)


def predictions(obs: Observation, results: Mapping[float, Any], axisymmetric: bool
                ) -> np.ndarray:
    """The predictions of ``obs`` from the equilibria ``results`` (by lam_inf): theta_L_deg;
    or the profile xi (and u_rel) interpolated linearly at the data's x (the radius |x| around
    an axis)."""
    if obs.kind == "angles":
        return np.array([float(results[lam].theta_L_deg) for lam in obs.lam_inf])
    res = results[obs.lam_inf[0]]
    assert obs.x is not None
    x = np.abs(obs.x) if axisymmetric else obs.x
    x_model, xi = np.asarray(res.x), np.asarray(res.xi)
    if x.min() < x_model.min() or x.max() > x_model.max():
        raise ParameterError("profile x", (float(x.min()), float(x.max())),
                             f"within the model's domain [{x_model.min():.3g}, "
                             f"{x_model.max():.3g}] (drop units)")
    out = [np.interp(x, x_model, xi)]
    if obs.with_u:
        out.append(np.interp(x, x_model, np.asarray(res.u_rel)))
    return np.concatenate(out)


def prestretches(observations: Sequence[Observation]) -> list[float]:
    """The distinct prestretches the observations need, each solved once."""
    return sorted({lam for o in observations for lam in o.lam_inf})


class MesoForward:
    """The mesoscopic model at the ``known`` parameters (MesoParams fields and surface fields,
    ``softwet.meso.MesoParams.with_``) with the unknowns ``names``; warm-started (module docstring).

    The Jacobian comes from the sensitivities dz/dp = -J^-1 dG/dp of the converged states: dG/dp
    the registry's exact parameter derivative (softwet.meso.params.parameter_derivatives) for a
    continuation parameter (gamma_SV1, ell_ec), else the difference of the residuals of the two
    parameter sets at z (gamma_SL1, gamma_SL0, theta_Y0); the observables of z + h dz/dp, on
    the same mesh, without a Newton solve. The sensitivities also predict the next base state,
    z + sum_j dz/dp_j dp_j, so that a step of the fit costs one or two Newton iterations.
    """

    model = "meso"

    def __init__(self, known: Mapping[str, Any], names: Sequence[str],
                 observations: Sequence[Observation], mesh: Any = None) -> None:
        from softwet.meso import NEWTON, MeshOptions, MesoParams

        self.base = MesoParams().with_(**{k: v for k, v in known.items() if k != "lam_inf"})
        self.names = tuple(names)
        self.observations = tuple(observations)
        self.mesh = mesh or MeshOptions()
        self.solver = NEWTON
        self.lams = prestretches(observations)
        self.states: dict[float, Any] = {}
        #: {lam: (values, state, dz/dt columns)} of the last Jacobian (the predictor)
        self.sens: dict[float, tuple[np.ndarray, Any, np.ndarray]] = {}
        #: linearised Jacobian columns (False: a Newton solve per column, for comparison)
        self.linear = True
        self.evaluations = 0  # converged equilibria (base states)
        self.perturbed = 0  # perturbed states of the Jacobian (linear or by Newton)
        self._last: tuple[tuple[float, ...], dict[float, Any]] | None = None

    def params(self, values: Sequence[float], lam: float) -> Any:
        return self.base.with_(lam_inf=lam, **dict(zip(self.names, map(float, values),
                                                        strict=True)))

    def _t(self, values: Sequence[float]) -> np.ndarray:
        """The continuation coordinates t of the values (log(ell_ec), else the value)."""
        from softwet.meso import CONTINUATION

        return np.array([CONTINUATION[n].to_t(float(v)) if n in CONTINUATION else float(v)
                         for n, v in zip(self.names, values, strict=True)])

    def _solve(self, values: Sequence[float]) -> dict[float, Any]:
        """The converged states at ``values``, one per prestretch, from the last ones."""
        from softwet.meso.equilibria import State, initial_state, resolve

        key = tuple(map(float, values))
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        out = {}
        for lam in self.lams:
            p = self.params(values, lam)
            prev = self.states.get(lam)
            if lam in self.sens:  # the first-order predictor from the last sensitivities
                v0, st0, dz = self.sens[lam]
                zp = st0.z + dz @ (self._t(values) - self._t(v0))
                if st0.problem.admissible(zp):
                    prev = State(st0.problem, zp, st0.stats)
            try:
                state = (resolve(prev, p, self.mesh, self.solver) if prev is not None
                         else initial_state(p, self.mesh, self.solver))
            except ConvergenceError:  # too far from the last state: a cold start
                state = initial_state(p, self.mesh, self.solver)
            out[lam] = state
            self.evaluations += 1
        self.states = dict(out)
        self._last = (key, out)
        return out

    def _results(self, states: Mapping[float, Any]) -> dict[float, Any]:
        from softwet.meso.equilibria import result_from_state

        return {lam: result_from_state(st, self.mesh) for lam, st in states.items()}

    def _vector(self, results: Mapping[float, Any]) -> np.ndarray:
        axi = self.base.geometry == "axisymmetric"
        return np.concatenate([predictions(o, results, axi) for o in self.observations])

    def __call__(self, values: Sequence[float]) -> np.ndarray:
        """The predictions at ``values`` (of ``names``); an inadmissible or failed equilibrium
        raises, and the last good states stay the warm starts."""
        saved = self.states, self._last
        try:
            return self._vector(self._results(self._solve(values)))
        except (ConvergenceError, ValueError):
            self.states, self._last = saved
            raise

    def equilibria(self, values: Sequence[float]) -> dict[float, Any]:
        """The MesoEquilibrium at each prestretch (for plots and the result file)."""
        return self._results(self._solve(values))

    def jacobian(self, values: Sequence[float], steps: Sequence[float],
                 which: Sequence[int] | None = None) -> np.ndarray:
        """d predictions / d values (the columns ``which``, default all) by one-sided
        differences on the base states' meshes (class docstring)."""
        from softwet.meso import CONTINUATION
        from softwet.meso.equilibria import State, solve
        from softwet.meso.problem import MesoProblem
        from softwet.solvers import NewtonStats

        which = list(range(len(self.names)) if which is None else which)
        states = self._solve(values)
        f0 = self._vector(self._results(states))
        t0 = self._t(values)
        dz: dict[float, np.ndarray] = {}
        if self.linear:
            for lam, st in states.items():
                pr = st.problem
                _, J = pr.residual_jacobian(st.z)
                cols = []
                for j, n in enumerate(self.names):
                    if n in CONTINUATION:  # the registry's exact dG/dt
                        dG = pr.dresidual(st.z, n)
                    else:  # dG/dp from the residuals of the two parameter sets at z (one
                        # Newton step's right-hand side; exact where G is affine in p, as in
                        # gamma_SL1, gamma_SL0: eq:gammaslmacro)
                        v = np.array(values, dtype=float)
                        v[j] += steps[j]
                        moved = MesoProblem(self.params(v, lam), pr.X, pr.i_pin)
                        dG = (moved.residual(st.z) - pr.residual(st.z)) / steps[j]
                    cols.append(-J.solve(dG))
                dz[lam] = np.column_stack(cols)
                self.sens[lam] = (np.array(values, float), st, dz[lam])
        cols = []
        for j in which:
            h = steps[j]
            v = np.array(values, dtype=float)
            v[j] += h
            dt = self._t(v)[j] - t0[j]
            moved = {}
            for lam, st in states.items():
                new = MesoProblem(self.params(v, lam), st.problem.X, st.problem.i_pin)
                if self.linear:
                    moved[lam] = State(new, st.z + dt * dz[lam][:, j], st.stats)
                else:
                    z, stats = solve(new, st.z, self.solver, NewtonStats())
                    moved[lam] = State(new, z, stats)
                self.perturbed += 1
            cols.append((self._vector(self._results(moved)) - f0) / h)
        return np.column_stack(cols)


class MacroForward:
    """The neo-Hookean model (softwet.macro.equilibrium) at the ``known`` parameters, solved anew
    at every evaluation (``levels`` refinement levels); the Jacobian by one-sided differences.

    The equilibria run through the sweep engine (``evaluator``, softwet.sweep.Evaluator; by
    default in this process): all prestretches of an evaluation, and all columns of a
    Jacobian, as one batch of independent cases (parallel on a local pool or a Dask cluster),
    each stored under a hash of its parameters, so that an evaluation is never solved twice and
    a fit on the same ``sweep_dir`` resumes (softwet.fit.fit).
    """

    model = "macro"
    #: the sweep task of one equilibrium
    TASK = "softwet.sweep.tasks:macro_equilibrium"

    def __init__(self, known: Mapping[str, Any], names: Sequence[str],
                 observations: Sequence[Observation], levels: int | None = None,
                 evaluator: Any = None) -> None:
        from softwet.macro import MacroParams
        from softwet.sweep import Evaluator

        for o in observations:
            if o.kind == "profile":
                raise ParameterError("data.profile", "a profile", "angles only with the "
                                     "neo-Hookean model (its profiles are on a finite-element "
                                     "mesh; not fitted yet)")
        self.known = {k: v for k, v in known.items() if k != "lam_inf"}
        self.names = tuple(names)
        MacroParams().with_(**self.known)  # names and ranges checked here, not in a worker
        self.observations = tuple(observations)
        self.levels = levels
        self.lams = prestretches(observations)
        self.evaluator = evaluator if evaluator is not None else Evaluator(self.TASK,
                                                                           prefix="macro")
        self.evaluations = 0  # equilibria solved (read back from the sweep directory: reused)
        self.perturbed = 0

    def _kwargs(self, values: Sequence[float], lam: float) -> dict[str, Any]:
        kw = dict(self.known, **dict(zip(self.names, map(float, values), strict=True)),
                  lam_inf=float(lam))
        if self.levels is not None:  # a few levels, the mesh not refined for ell_ec
            kw.update(levels=self.levels, ell_resolution=0)
        return kw

    def _batch(self, points: Sequence[Sequence[float]]) -> list[dict[float, Any]]:
        """The equilibria (Datasets by lam_inf) at each of ``points``, solved as one batch."""
        kws = [self._kwargs(p, lam) for p in points for lam in self.lams]
        before = self.evaluator.computed
        out = self.evaluator.map(kws)
        self.evaluations += self.evaluator.computed - before
        for kw, res in zip(kws, out, strict=True):
            if isinstance(res, str):
                shown = {n: kw[n] for n in (*self.names, "lam_inf")}
                raise ConvergenceError(f"the neo-Hookean equilibrium at {shown} failed: {res}")
        n = len(self.lams)
        return [dict(zip(self.lams, out[k * n:(k + 1) * n], strict=True))
                for k in range(len(points))]

    def equilibria(self, values: Sequence[float]) -> dict[float, Any]:
        """The equilibria at each prestretch (xarray Datasets of the shared vocabulary)."""
        return self._batch([values])[0]

    def _vector(self, results: Mapping[float, Any]) -> np.ndarray:
        return np.concatenate([predictions(o, results, False) for o in self.observations])

    def __call__(self, values: Sequence[float]) -> np.ndarray:
        return self._vector(self.equilibria(values))

    def jacobian(self, values: Sequence[float], steps: Sequence[float],
                 which: Sequence[int] | None = None) -> np.ndarray:
        """One-sided differences of solves from scratch, with MACRO_STEP / FD_STEP times the
        given steps: each solve refines its own mesh, whose discretisation error differs
        between nearby parameters, so the step must be large against it (theta_L is smooth
        on that scale: its curvature in gamma^1 is that of eq:Young). The base point and the
        perturbed ones are one batch."""
        which = list(range(len(self.names)) if which is None else which)
        hs, points = [], [list(map(float, values))]
        for j in which:
            hs.append(steps[j] * MACRO_STEP / FD_STEP)
            v = np.array(values, dtype=float)
            v[j] += hs[-1]
            points.append(v.tolist())
        base, *moved = [self._vector(r) for r in self._batch(points)]
        self.perturbed += len(which) * len(self.lams)
        return np.column_stack([(f - base) / h for f, h in zip(moved, hs, strict=True)])

    def close(self) -> None:
        """End the evaluator (its scheduler connection, its temporary directory)."""
        self.evaluator.close()


def fd_steps(values: Sequence[float], bounds: Sequence[tuple[float, float]]) -> list[float]:
    """The difference steps: FD_STEP times max(|value|, width of the bounds / 10), pointed
    into the bounds."""
    out = []
    for v, (lo, hi) in zip(values, bounds, strict=True):
        width = hi - lo if math.isfinite(hi - lo) else 1.0
        h = FD_STEP * max(abs(v), width / 10)
        out.append(-h if v + h > hi else h)
    return out
