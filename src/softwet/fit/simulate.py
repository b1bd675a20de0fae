"""Synthetic data from the forward model, for validating fits against a known truth.

The equilibria are computed cold (softwet.meso.equilibrium: cold start and homotopy in ell_ec
on a fresh mesh at every prestretch), a path independent of the fit's warm starts; the noise is
Gaussian (docs/fitting.md, "Fitting recovers known truth").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from softwet.io.data import AngleData, ProfileData


def clean(params: Mapping[str, Any], lam_inf: Sequence[float], profile_lam: float,
          profile_x: Sequence[float] | None = None, n_profile: int = 41
          ) -> tuple[AngleData, ProfileData]:
    """Noise-free theta_L_deg at ``lam_inf`` and the profile xi at ``profile_lam`` (at
    ``profile_x``; default ``n_profile`` points across the ridge, r +- 0.3) of the mesoscopic
    model at ``params`` (MesoParams fields and surface fields)."""
    from softwet.meso import equilibrium

    res = {float(lam): equilibrium(lam_inf=float(lam), **params)
           for lam in sorted({*map(float, lam_inf), float(profile_lam)})}
    theta = np.array([res[float(lam)].theta_L_deg for lam in lam_inf])
    rp = res[float(profile_lam)]
    x = (np.linspace(rp.r - 0.3, rp.r + 0.3, n_profile) if profile_x is None
         else np.asarray(profile_x, float))
    xi = np.interp(x, rp.x, rp.xi)
    return (AngleData(np.asarray(lam_inf, float), theta, source="synthetic angles"),
            ProfileData(x, xi, source="synthetic profile", meta={"lam_inf": float(profile_lam)}))


def synthetic(params: Mapping[str, Any], lam_inf: Sequence[float] = (1.0, 1.125, 1.25, 1.375, 1.5),
              profile_lam: float = 1.5, sigma_deg: float = 0.1, sigma_rel: float = 0.01,
              seed: int | np.random.Generator | None = 0, n_profile: int = 41,
              base: tuple[AngleData, ProfileData] | None = None
              ) -> tuple[AngleData, ProfileData]:
    """Noisy data: theta_L + N(0, sigma_deg) at ``lam_inf``, xi + N(0, sigma_rel * ridge
    height) on the profile at ``profile_lam``; sigma given with the data. ``base`` reuses the
    noise-free data of ``clean`` (one forward solve for many realisations)."""
    angles, prof = base or clean(params, lam_inf, profile_lam, n_profile=n_profile)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    height = float(np.max(prof.xi) - np.min(prof.xi))  # the ridge above its surroundings
    s_xi = sigma_rel * height
    a = AngleData(angles.lam_inf, angles.theta_L_deg + rng.normal(0, sigma_deg, angles.lam_inf.size),
                  np.full(angles.lam_inf.size, sigma_deg), "synthetic angles", dict(angles.meta))
    p = ProfileData(prof.x, prof.xi + rng.normal(0, s_xi, prof.x.size), None,
                    np.full(prof.x.size, s_xi), "1", "synthetic profile", dict(prof.meta))
    return a, p
