"""The options of the mesoscopic model that are not its physics (softwet.meso.params): the
default Newton tolerances, the kinetics, the initial condition and the run control of the
dynamics. Light (no solvers imported), so that the command line can build its options from them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from softwet.errors import ParameterError
from softwet.parameters import check, param
from softwet.solvers import NewtonOptions

#: the default Newton options of the mesoscopic model (max norm of the scaled residual)
NEWTON = NewtonOptions()
INITIAL = ("cap", "film", "substrate")
INTEGRATORS = ("bdf2", "ida")
#: the latest end time of a run (a coarsening film is tested to 1e6)
T_MAX = 1e12


@dataclass(frozen=True)
class Kinetics:
    """Liquid viscosity eta (mobility h^3 / (3 eta)) and substrate friction zeta."""

    eta: float = param(1.0, "liquid viscosity eta: mobility h^3 / (3 eta) (eq:graddyn1)", lo=0,
                       lo_open=True)
    zeta: float = param(1.0, "substrate friction zeta (eq:graddyn2, eq:graddyn3)", lo=0,
                        lo_open=True)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class InitialCondition:
    """Which initial state, and its settings; a setting that does not apply to the chosen kind
    is refused by name (None leaves the default of the kind)."""

    initial: str = param("cap", "initial condition: circular cap, perturbed flat film, or no "
                         "drop and a bump in xi", choices=INITIAL)
    initial_angle: float | None = param(None, "angle of the initial cap [deg; default 1.5 "
                                        "theta_Y(lam_inf); below theta_Y(lam_inf) the drop "
                                        "recedes]", lo=0, hi=90, lo_open=True, hi_open=True)
    film_height: float | None = param(None, "mean height of the film [h_a; default 3]", lo=0,
                                      hi=100, lo_open=True)
    amplitude: float | None = param(None, "relative RMS amplitude of the film's random "
                                    "perturbation [default 1e-3]", lo=0, hi=0.5, hi_open=True)
    seed: int | None = param(None, "seed of the film's perturbation [default 0]", kind=int, lo=0)
    periodic: bool | None = param(None, "periodic domain [default: only for films]", kind=bool)
    length: float | None = param(None, "length of the film's domain [default: 100 spinodal "
                                 "wavelengths]", lo=0, lo_open=True)
    film_dx: float | None = param(None, "mesh spacing of the film [h_a; default 0.5]", lo=0,
                                  lo_open=True)

    #: the settings each kind takes (periodic: all of them)
    APPLIES: ClassVar[dict[str, tuple[str, ...]]] = {
        "cap": ("initial_angle",),
        "film": ("film_height", "amplitude", "seed", "length", "film_dx"),
        "substrate": ()}

    def __post_init__(self) -> None:
        check(self)
        for kind, settings in self.APPLIES.items():
            for k in settings:
                if kind != self.initial and getattr(self, k) is not None:
                    raise ParameterError(k, getattr(self, k), "no value with initial = "
                                         f"{self.initial!r}", f"it applies to initial = {kind!r}")


@dataclass(frozen=True)
class RunOptions:
    """What a run records and when it stops (evolve's output file and checkpoint are paths)."""

    t_end: float | None = param(None, "end time (required unless --times is given)", lo=0,
                                hi=T_MAX, lo_open=True)
    snapshots: int = param(50, "number of log-spaced output times (besides t = 0)", lo=1,
                           hi=100_000)
    times: list[float] | None = param(None, "output times instead of --snapshots, e.g. "
                                      "0.1,1,10", kind=list)
    checkpoint_every: float = param(60.0, "wall-clock seconds between checkpoints", lo=0,
                                    lo_open=True)
    until_steady: float | None = param(None, "stop when |dF/dt| / max(|F|, gamma_LV h_a) < TOL "
                                       "[1/time]", lo=0, lo_open=True)
    integrator: str = param("bdf2", "time stepper: our adaptive BDF2 (rejects steps that would "
                            "raise the energy; faster with many output times) or SUNDIALS IDA "
                            "(variable order, restarted at each output time; faster with few)",
                            choices=INTEGRATORS)

    def __post_init__(self) -> None:
        check(self)
