"""The explorer's engine: mesoscopic equilibria on demand, warm-started from the nearest state.

No web code here (softwet.explore.page is the page): ``Engine.solve(controls)`` returns a ``View``,
the equilibrium of softwet.meso for the slider values ``Controls`` or the message of the model's
refusal. A new request starts from the converged state of the cache whose slider values are
closest (``distance``) and walks to the target one parameter at a time, each by a short natural
continuation (``walk``): the homotopy in log ell_ec of softwet.meso.equilibria for the softness,
tangent predictors (the exact parameter derivatives of the registry CONTINUATION) for lam_inf
and gamma_SV^1, plain Newton from the neighbour for theta_Y^0 (it is not a continuation
parameter). A step that fails is halved. Only a geometry without any cached state starts cold
(softwet.meso.equilibria.initial_state, as ``equilibrium`` does).

The state reached is the same equilibrium as ``softwet.meso.equilibrium`` computes from scratch
on its own mesh: theta_L agrees to the mesh dependence of the discretisation (measured <= 1.1e-5 deg,
docs/explorer.md), below the three decimals the page shows.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from softwet.errors import ConvergenceError, ParameterError
from softwet.meso.params import CONTINUATION, MESO_GEOMETRIES, THETA_MAX, THETA_MIN, MesoParams
from softwet.parameters import check, param

#: the Shuttleworth coefficient gamma_SL^1 the ratio slider multiplies (the model's default,
#: fig:transition: gamma_LV / 3)
GAMMA_SL1 = 1.0 / 3.0

#: how far a parameter's slider moves for one unit of ``distance`` (its whole range is a few
#: units): the nearest cached state is the one with the fewest, shortest walks to go
SCALE = {"ell_ec": math.log(10.0), "theta_Y0": 10.0, "sv_over_sl": 1.0, "lam_inf": 0.2}

#: the order of the walks: the surface parameters first, at the cached softness, since a drop
#: on a stiff substrate follows them most easily; the softness last
ORDER = ("theta_Y0", "sv_over_sl", "lam_inf", "ell_ec")

#: converged states kept (a state is a few hundred kB)
CACHE_SIZE = 48

#: a walk gives up when its step has been halved below this fraction of the change
MIN_FRACTION = 1.0 / 64


@dataclass(frozen=True)
class Controls:
    """The explorer's sliders: the parameters of one mesoscopic equilibrium (``params``).

    The ranges are those of the sliders; the model may still refuse a combination (e.g. a
    Young angle beyond THETA_MAX at the prestretch, or a negative substrate tension under the
    adsorption layer): ``Engine.solve`` reports that as a message.
    """

    theta_Y0: float = param(21.06, "Young's angle theta_Y^0 at lam = 1 [deg]", lo=THETA_MIN,
                            hi=THETA_MAX, why="the Young angles of the mesoscopic model")
    ell_ec: float = param(0.1, "elastocapillary length ell_ec / R, R the reference drop's "
                          "half-width (a log slider)", lo=1e-3, hi=100.0,
                          why="rigid (Young) to soft (Neumann) limit")
    sv_over_sl: float = param(1.0, "Shuttleworth ratio gamma_SV^1 / gamma_SL^1 "
                              f"(gamma_SL^1 = {GAMMA_SL1:.4g} gamma_LV)", lo=0.0, hi=4.0)
    lam_inf: float = param(1.0, "prestretch lam_inf", lo=0.8, hi=1.6)
    geometry: str = param("plane", "geometry of the drop", choices=MESO_GEOMETRIES)

    def __post_init__(self) -> None:
        check(self)

    def params(self) -> MesoParams:
        """The model's parameters: gamma_SV^1 = sv_over_sl gamma_SL^1 (eq:gammasvmacro), the
        rest of MesoParams at its defaults. Raises ParameterError where the model refuses."""
        return MesoParams().with_(theta_Y0=self.theta_Y0, ell_ec=self.ell_ec,
                                  gamma_SL1=GAMMA_SL1, gamma_SV1=self.sv_over_sl * GAMMA_SL1,
                                  lam_inf=self.lam_inf, geometry=self.geometry)

    def with_(self, **changes: Any) -> Controls:
        return replace(self, **changes)

    def family(self) -> tuple:
        """Everything but the softness: the states of one theta_L(ell_ec / r) curve."""
        return (self.theta_Y0, self.sv_over_sl, self.lam_inf, self.geometry)


def coordinate(name: str, value: float) -> float:
    """A slider's value in ``distance`` units (log ell_ec for the softness)."""
    return (math.log(value) if name == "ell_ec" else value) / SCALE[name]


def distance(a: Controls, b: Controls) -> float:
    """How far apart two slider settings are (infinite across geometries: no walk between)."""
    if a.geometry != b.geometry:
        return math.inf
    return sum(abs(coordinate(k, getattr(a, k)) - coordinate(k, getattr(b, k))) for k in ORDER)


@dataclass
class View:
    """What the page shows for one request: the equilibrium, or why there is none."""

    controls: Controls
    result: Any = None  # softwet.meso.MesoEquilibrium
    message: str = ""
    seconds: float = 0.0
    start: str = ""  # where the warm start came from
    iterations: int = 0  # Newton iterations of this request
    curve: list[tuple[float, float]] = field(default_factory=list)  # (ell_ec / r, theta_L)

    @property
    def ok(self) -> bool:
        return self.result is not None


class Engine:
    """A cache of converged states and the walks between them (thread-safe: one solve at a
    time, which is what two cores allow anyway)."""

    def __init__(self, cache_size: int = CACHE_SIZE) -> None:
        from softwet.meso.mesh import MeshOptions
        from softwet.meso.options import NEWTON

        self.mesh, self.solver = MeshOptions(), NEWTON
        self.cache_size = cache_size
        self._states: OrderedDict[Controls, Any] = OrderedDict()  # Controls -> State
        self._curves: dict[tuple, dict[float, tuple[float, float]]] = {}
        self._lock = threading.Lock()

    def warm(self, controls: Controls | None = None) -> View:
        """Solve once (the sympy energy is compiled on the first call of a process)."""
        return self.solve(controls or Controls())

    def solve(self, controls: Controls) -> View:
        """The equilibrium for ``controls``, warm-started from the nearest cached state."""
        clock = time.perf_counter()
        view = View(controls)
        try:
            target = controls.params()
            target.check_drop()
        except ParameterError as err:
            view.message = f"The model refuses these parameters: {err}"
            view.seconds = time.perf_counter() - clock
            return view
        with self._lock:
            try:
                state, view.start = self._reach(controls, target)
                view.iterations = 0 if view.start == "cache" else state.stats.iterations
                view.result = self._result(state)
            except ConvergenceError as err:  # InadmissibleError included
                view.message = ("No equilibrium found for these parameters: "
                                + str(err).split("; residual history")[0])
            except ParameterError as err:  # an intermediate point the model refuses
                view.message = f"The model refuses a point on the way: {err}"
            if view.ok:
                self._remember(controls, state, view.result)
            view.curve = sorted(self._curves.get(controls.family(), {}).values())
        view.seconds = time.perf_counter() - clock
        return view

    def _result(self, state: Any) -> Any:
        from softwet.meso.equilibria import result_from_state

        return result_from_state(state, self.mesh)

    def _remember(self, controls: Controls, state: Any, result: Any) -> None:
        self._states[controls] = state
        self._states.move_to_end(controls)
        while len(self._states) > self.cache_size:
            old, _ = self._states.popitem(last=False)
            curve = self._curves.get(old.family(), {})
            curve.pop(old.ell_ec, None)
        self._curves.setdefault(controls.family(), {})[controls.ell_ec] = (
            float(result.ell_ec_over_r), float(result.theta_L_deg))

    def _reach(self, controls: Controls, target: MesoParams) -> tuple[Any, str]:
        """(state, where it started) for ``target``: the nearest cached state walked
        there one slider at a time, or a cold start in a geometry not seen yet."""
        from softwet.meso.equilibria import State, initial_state
        from softwet.solvers import NewtonStats

        if controls in self._states:
            self._states.move_to_end(controls)
            return self._states[controls], "cache"
        near = min(self._states, key=lambda c: distance(c, controls), default=None)
        if near is None or math.isinf(distance(near, controls)):
            return initial_state(target, self.mesh, self.solver), "cold start"
        # fresh statistics: the state's count is this request's (and does not grow forever)
        old = self._states[near]
        state, at = State(old.problem, old.z, NewtonStats(converged=True)), near
        for name in ORDER:
            value = getattr(controls, name)
            if getattr(at, name) != value:
                at = at.with_(**{name: value})
                state = self.walk(state, at, name)
        return state, "warm start from " + _describe(near)

    def walk(self, state: Any, to: Controls, name: str) -> Any:
        """Natural continuation of ``state`` in the one slider ``name`` to the slider values
        ``to``. The softness goes by the model's homotopy in log ell_ec."""
        from softwet.meso.equilibria import homotopy, resolve

        target = to.params()
        if name == "ell_ec":
            return homotopy(state, target, self.mesh, self.solver)
        # the model's parameter behind the slider (gamma_SV^1 for the ratio)
        key = {"sv_over_sl": "gamma_SV1"}.get(name, name)
        value = lambda p: p.flat()[key]  # noqa: E731
        cp = CONTINUATION.get(key)
        t0, t1 = value(state.params), value(target)
        t, step = t0, t1 - t0
        while t != t1:
            t_try = t1 if abs(t1 - t) <= abs(step) else t + step
            p = target if t_try == t1 else target.with_(**{key: t_try})
            try:
                # the tangent predictor where the model has the parameter derivative (cp)
                state = resolve(state, p, self.mesh, self.solver, key if cp else "ell_ec",
                                (t_try - t) if cp else None, fallback=False)
            except (ConvergenceError, ValueError) as err:
                step /= 2
                if abs(step) < MIN_FRACTION * abs(t1 - t0):
                    if isinstance(err, ParameterError):
                        raise
                    raise ConvergenceError(f"the continuation in {key} stalled at {key} = "
                                           f"{t:.4g} on the way to {t1:.4g}: {err}",
                                           getattr(err, "history", [])) from None
                continue
            t = t_try
            step *= 2
        return state


def _describe(c: Controls) -> str:
    return ", ".join(f"{f.name} = {getattr(c, f.name):.4g}" for f in fields(c)
                     if f.name != "geometry")


def as_record(view: View) -> dict[str, Any]:
    """The controls and the result's scalars of a view, JSON-ready (for the page's readout)."""
    out: dict[str, Any] = dict(asdict(view.controls))
    if view.ok:
        out |= {k: v for k, v in view.result.scalars.items() if isinstance(v, int | float)}
    return out
