"""Mesoscopic gradient-dynamics model (sec:mesomodel-summ): energy, equilibria, branches, dynamics.

The public API: ``equilibrium``, ``branch``, ``evolve``, the parameters ``MesoParams``,
``MeshOptions``, ``Kinetics``, ``StepOptions``, ``ContinuationOptions``, ``NewtonOptions`` with
the model's default ``NEWTON``, the registry ``CONTINUATION`` and the results
``MesoEquilibrium`` and ``EvolveError``. The submodules load on first use (``import softwet.meso``
stays cheap: no sympy, scipy or solvers).
"""

import importlib
from typing import Any

_EXPORTS = {"equilibrium": "equilibria", "MesoEquilibrium": "equilibria", "NEWTON": "equilibria",
            "branch": "continuation", "ContinuationOptions": "continuation",
            "evolve": "evolution", "output_times": "evolution", "EvolveError": "runfile",
            "MesoParams": "params", "CONTINUATION": "params", "MeshOptions": "mesh",
            "Kinetics": "dynamics", "StepOptions": "integrate",
            "spinodal_wavelength": "initial", "dissipated": "diagnostics"}

__all__ = [*_EXPORTS, "NewtonOptions"]


def __getattr__(name: str) -> Any:
    if name == "NewtonOptions":
        from softwet.solvers import NewtonOptions

        return NewtonOptions
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"softwet.meso.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'softwet.meso' has no attribute {name!r}")
