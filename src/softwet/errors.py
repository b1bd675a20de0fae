"""Errors raised by softwet: bad parameters and solvers that did not converge."""

from __future__ import annotations


class ParameterError(ValueError):
    """A parameter is outside its admissible range; the message names it, its value and the range."""

    def __init__(self, name: str, value: object, allowed: str, why: str = "") -> None:
        self.name, self.value, self.allowed, self.why = name, value, allowed, why
        msg = f"{name} = {value!r} is not allowed: expected {allowed}"
        super().__init__(msg + (f" ({why})" if why else ""))


class ConvergenceError(RuntimeError):
    """A nonlinear solve failed; carries the residual history so nothing is hidden."""

    def __init__(self, message: str, history: list[float] | None = None) -> None:
        self.history = list(history or [])
        hist = ", ".join(f"{r:.3e}" for r in self.history[-12:])
        super().__init__(f"{message}; residual history (last {min(12, len(self.history))}): [{hist}]")


class InadmissibleError(ConvergenceError):
    """The solver converged to a state that is not physical or not admissible (a liquid angle
    outside (0, 180) degrees, a stretch where lam*gamma(lam) is not convex, complete wetting, no
    drop): it is refused, never returned as a result."""
