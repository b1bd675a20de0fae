"""Mesoscopic gradient-dynamics model (sec:mesomodel-summ): energy, equilibria, branches, dynamics.

The public API: ``equilibrium``, ``branch``, ``evolve``, the parameters ``MesoParams``,
``MeshOptions``, ``Kinetics``, ``StepOptions``, ``ContinuationOptions``, ``NewtonOptions`` with
the model's default ``NEWTON``, the registry ``CONTINUATION`` and the results
``MesoEquilibrium`` and ``EvolveError``, and ``InitialCondition``, ``RunOptions`` (the settings of
``evolve``). The submodules load on first use (``import softwet.meso``
stays cheap: no sympy, scipy or solvers).
"""

from softwet.lazy import lazy_exports

_EXPORTS = {"equilibrium": "equilibria", "MesoEquilibrium": "equilibria",
            "branch": "continuation", "ContinuationOptions": "continuation",
            "evolve": "evolution", "output_times": "evolution", "EvolveError": "runfile",
            "MesoParams": "params", "CONTINUATION": "params", "MeshOptions": "mesh",
            "NEWTON": "options", "Kinetics": "options", "InitialCondition": "options",
            "RunOptions": "options", "StepOptions": "integrate",
            "spinodal_wavelength": "initial", "dissipated": "diagnostics",
            "NewtonOptions": "softwet.solvers"}
__all__ = list(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
