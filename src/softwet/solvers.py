"""Tolerances and statistics of the nonlinear solvers, shared by both models (SUNDIALS style).

Both models solve their equilibrium equations by Newton's method with a backtracking line search
and take the same ``NewtonOptions``; each model states what its residual norm is (the
mesoscopic model: the max norm of the pointwise variations in units of gamma_LV; the neo-Hookean
model: the Euclidean norm of the finite-element residual) and has its own default instance
(``softwet.meso.NEWTON``, ``softwet.macro.NEWTON``). Every solve returns its ``NewtonStats``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from threadpoolctl import ThreadpoolController

from softwet.parameters import check, param


@dataclass(frozen=True)
class NewtonOptions:
    """Newton's method with an Armijo backtracking line search."""

    tol: float = param(1e-9, "Newton tolerance on the residual norm", lo=1e-15, hi=1e-2)
    max_iter: int = param(40, "Newton iterations per solve", lo=1, hi=10000)
    min_damping: float = param(1e-4, "smallest line-search damping before giving up", lo=0,
                               hi=1, lo_open=True, hi_open=True)
    armijo: float = param(1e-4, "sufficient-decrease factor of the line search", lo=0, hi=1,
                          hi_open=True)
    floor: float = param(1e3, "accept a stagnating residual below FLOOR * tol (round-off)",
                         lo=1)

    def __post_init__(self) -> None:
        check(self, "solver.")


@dataclass
class NewtonStats:
    """What a nonlinear solve did (or a sequence of solves, merged)."""

    iterations: int = 0
    residuals: list[float] = field(default_factory=list)
    backtracks: int = 0
    linear_solves: int = 0
    jacobians: int = 0          # factorised Jacobians (fewer than iterations where reused)
    seconds: float = 0.0
    converged: bool = False

    def merge(self, other: NewtonStats) -> None:
        self.iterations += other.iterations
        self.residuals += other.residuals
        self.backtracks += other.backtracks
        self.linear_solves += other.linear_solves
        self.jacobians += other.jacobians
        self.seconds += other.seconds
        self.converged = other.converged

    def as_dict(self) -> dict:
        return {"iterations": self.iterations, "backtracks": self.backtracks,
                "linear_solves": self.linear_solves, "jacobians": self.jacobians,
                "seconds": self.seconds,
                "converged": self.converged,
                "final_residual": self.residuals[-1] if self.residuals else float("nan")}


@functools.cache
def _openblas() -> ThreadpoolController:
    """The loaded OpenBLAS libraries (looked up at the first solve, when they are loaded)."""
    return ThreadpoolController().select(internal_api="openblas")


def serial_openblas(func: Callable) -> Callable:
    """Run ``func`` with OpenBLAS (numpy's, scipy's, NGSolve's) on one thread. The solvers'
    dense products are small (the bordered columns, the banded LAPACK of the dynamics), and
    OpenBLAS's idle threads spin after each on the cores that the next step needs (NGSolve's
    assembly, PARDISO, the element loops); measured: docs/benchmarks.md."""
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with _openblas().limit(limits=1):
            return func(*args, **kwargs)
    return wrapper
