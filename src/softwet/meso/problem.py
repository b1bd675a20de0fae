"""The equilibrium equations of the mesoscopic model on one (dilating) mesh.

Unknowns z = (y, P[, Q], a): y the interleaved nodal (h, xi, u) on the nodes x = a X of a
reference mesh X, P the Laplace pressure (multiplier of the volume), Q the multiplier of the
centre condition (full domain only; the translation mode, zero at equilibrium) and a the
dilation of the mesh. The equations are
  dF/dy - P dV/dy [- Q dC/dy] = 0,  V(y, a) = volume,  [C(y, a) = 0],  h(a X_pin) = h_pin,
with V = sum w (h - h_a) the liquid volume and C = sum w x (h - h_a). The last equation pins the
contact line to the node X_pin of the reference mesh, in the middle of its fine window: when the
contact line moves, the mesh stretches with it instead of the profile sliding through the mesh,
which keeps Newton's method in its quadratic regime (a thin-film contact line is a steep front).
Dirichlet rows u = u'_inf x at the domain ends (u = 0 on the symmetry axis) replace their
equations. On the half domain [0, L] the energy and volume are those of half the drop; around an
axis (Axisymmetric) [0, L] is the radius and they are those of the whole drop, with the weights
on 2 pi r dr, so that V and the weights scale as a^2 under the dilation (a^d, d =
``Geometry.dimension``). The axis is regular: u = 0 there, and h' = xi' = 0 are natural (the
measure vanishes on it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from softwet.meso.energy import BANDS, NFIELD, MesoEnergy
from softwet.meso.initial import rigid_drop
from softwet.meso.params import H_PIN, MesoParams, parameter_derivatives
from softwet.meso.solver import Bordered


@dataclass
class MesoProblem:
    params: MesoParams
    X: np.ndarray
    i_pin: int

    def __post_init__(self) -> None:
        self.symmetric = not self.params.full_domain
        self.par = self.params.energy_params()
        self.n = self.X.size
        self.N = NFIELD * self.n
        self.W = self.params.geom.nodal_weights(self.X)
        self.k = 3 if not self.symmetric else 2  # multipliers (P[, Q]) and the dilation a
        self.dirichlet = np.array([NFIELD - 1, self.N - 1])  # u at both ends of the domain
        self.free = np.ones(self.N, bool)
        self.free[self.dirichlet] = False
        self.h_pin = H_PIN * self.params.h_a

    # -- bookkeeping ----------------------------------------------------------------------------
    @property
    def volume_target(self) -> float:
        return self.params.volume_value / self.multiplicity

    @property
    def multiplicity(self) -> int:
        """Factor from the computed domain to the whole drop (2 on a mirrored half domain)."""
        return 2 if self.symmetric and self.params.geom.mirrored else 1

    @property
    def dimension(self) -> int:
        """The weights scale as a^dimension under the dilation (Geometry.dimension)."""
        return self.params.geom.dimension

    def x_of(self, z: np.ndarray) -> np.ndarray:
        return z[-1] * self.X

    def energy_of(self, z: np.ndarray) -> MesoEnergy:
        return MesoEnergy.of(self.x_of(z), self.params)

    def fields(self, z: np.ndarray) -> np.ndarray:
        return z[: self.N].reshape(-1, NFIELD)

    # -- states ---------------------------------------------------------------------------------
    def cap_state(self, theta_deg: float | None = None) -> np.ndarray:
        """The drop of the rigid prestretched substrate (softwet.meso.initial.rigid_drop) at
        Young's angle, h = H_PIN h_a at the pin node, with its Laplace pressure."""
        p = self.params
        th = math.radians(p.theta_Y_inf_deg if theta_deg is None else theta_deg)
        r = self.X[self.i_pin] if self.symmetric else abs(self.X[self.i_pin])
        z = np.zeros(self.N + self.k)
        f = self.fields(z)
        f[:, 0], z[self.N] = rigid_drop(p, self.X, r, th)
        f[:, 2] = p.surface.du_inf * self.X
        z[-1] = 1.0
        return z

    def interpolate(self, other: MesoProblem, z: np.ndarray) -> np.ndarray:
        """State ``z`` of ``other`` carried onto this mesh (a = 1); far field beyond its end."""
        f = other.fields(z)
        xo = other.x_of(z)
        out = np.zeros(self.N + self.k)
        g = self.fields(out)
        du = self.params.surface.du_inf
        h_a = self.params.h_a
        g[:, 0] = np.interp(self.X, xo, f[:, 0], left=h_a, right=h_a)
        g[:, 1] = np.interp(self.X, xo, f[:, 1], left=0.0, right=0.0)
        g[:, 2] = np.interp(self.X, xo, f[:, 2] - du * xo, left=0.0, right=0.0) + du * self.X
        out[self.N] = z[other.N]
        out[-1] = 1.0
        return out

    def admissible(self, z: np.ndarray) -> bool:
        f = self.fields(z)
        if not np.all(np.isfinite(z)) or z[-1] <= 0 or np.any(f[:, 0] <= 0):
            return False
        return bool(np.all(np.diff(self.X) * z[-1] - np.diff(f[:, 2]) > 0))

    # -- equations ------------------------------------------------------------------------------
    def _constraints(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Constraint gradients (rows, on y), values minus targets, and derivatives in a."""
        a = z[-1]
        d = self.dimension
        hx = self.fields(z)[:, 0] - self.params.h_a
        rows = np.zeros((self.k, self.N))
        rows[0, 0::NFIELD] = a**d * self.W
        vals = [a**d * np.dot(self.W, hx) - self.volume_target]
        da = [d * a ** (d - 1) * np.dot(self.W, hx)]
        if not self.symmetric:
            WX = self.W * self.X
            rows[1, 0::NFIELD] = a**2 * WX
            vals.append(a**2 * np.dot(WX, hx))
            da.append(2 * a * np.dot(WX, hx))
        rows[-1, NFIELD * self.i_pin] = 1.0
        vals.append(self.fields(z)[self.i_pin, 0] - self.h_pin)
        da.append(0.0)
        return rows, np.array(vals), np.array(da)

    def _residual(self, z: np.ndarray, G: np.ndarray, rows: np.ndarray, vals: np.ndarray
                  ) -> np.ndarray:
        """The residual from the energy's gradient G and the constraints: the multipliers'
        terms, the constraint values and the Dirichlet rows u = u'_inf a X at the ends."""
        mult = z[self.N: -1]
        R = np.concatenate([G - rows[: mult.size].T @ mult, vals])
        du = self.params.surface.du_inf
        for i, Xd in zip(self.dirichlet, self.X[[0, -1]], strict=True):
            R[i] = z[i] - du * z[-1] * Xd
        return R

    def residual_jacobian(self, z: np.ndarray) -> tuple[np.ndarray, Bordered]:
        y, a = z[: self.N], z[-1]
        mult = z[self.N: -1]
        E = self.energy_of(z)
        G, ab, dG_dilation = E.gradient_hessian_dilation(y, self.par)
        rows, vals, dvals = self._constraints(z)
        R = self._residual(z, G, rows, vals)
        m = rows.shape[0] - 1  # number of multipliers
        B = np.zeros((self.N, self.k))
        B[:, :m] = -rows[:m].T
        col_a = dG_dilation / a
        # multiplier terms: rows scale with a^d (volume) and a^2 (centre)
        col_a -= self.dimension * rows[0] / a * mult[0]
        if m > 1:
            col_a -= 2 * rows[1] / a * mult[1]
        B[:, -1] = col_a
        l, u = BANDS
        du = self.params.surface.du_inf
        for i, Xd in zip(self.dirichlet, self.X[[0, -1]], strict=True):
            B[i] = 0.0
            B[i, -1] = -du * Xd
            j = np.arange(max(0, i - l), min(self.N, i + u + 1))
            ab[u + i - j, j] = 0.0
            ab[u, i] = 1.0
        D = np.zeros((self.k, self.k))
        D[:, -1] = dvals
        return R, Bordered(ab, BANDS, B, rows, D)

    def residual(self, z: np.ndarray) -> np.ndarray:
        """The residual alone: the energy's gradient without its Hessian (a few times cheaper;
        the trial states of a line search need no more)."""
        rows, vals, _ = self._constraints(z)
        return self._residual(z, self.energy_of(z).gradient(z[: self.N], self.par), rows, vals)

    def scale(self, z: np.ndarray) -> np.ndarray:
        """Residual scaling: pointwise variations dF/dy_i / w_i in units of gamma_LV, Dirichlet
        rows as they are, constraints relative to the volume and h_a."""
        w3 = np.repeat(z[-1] ** self.dimension * self.W, NFIELD) * self.params.surface.gamma_LV
        s = np.where(self.free, 1 / w3, 1.0)
        c = np.full(self.k, 1 / self.params.volume_value)
        c[-1] = 1 / self.params.h_a
        return np.concatenate([s, c])

    def roundoff(self, z: np.ndarray) -> float:
        """Round-off level of the scaled residual: the stored y carry errors ~ eps |y|, which the
        capillary terms amplify by ~ 4 / dx^2 on the finest elements (a steep front on a very
        soft substrate is resolved with dx ~ 1e-5, where this exceeds floor * tol)."""
        dx = z[-1] * np.min(np.diff(self.X))
        return float(4 * np.finfo(float).eps * np.max(np.abs(z[: self.N])) / dx**2)

    def dresidual(self, z: np.ndarray, name: str) -> np.ndarray:
        """Exact derivative of the residual with respect to a continuation parameter.

        The chain rule through the energy parameters, whose derivatives come from the registry
        (softwet.meso.params.CONTINUATION, parameter_derivatives): t = log(ell_ec) for ell_ec.
        """
        y = z[: self.N]
        E = self.energy_of(z)
        out = np.zeros_like(z)
        for k, de in parameter_derivatives(name, self.params.physical()).items():
            if k == "volume":  # enters the constraint V = volume (per computed domain)
                out[self.N] -= de / self.multiplicity
                continue
            d = np.zeros_like(z)
            d[: self.N] = E.dgradient(y, self.par, k)
            d[self.dirichlet] = 0.0
            if k == "du_inf":  # the Dirichlet rows u = u'_inf x at the domain ends
                d[self.dirichlet] = -self.x_of(z)[[0, -1]]
            out += de * d
        return out


def initial_radius(params: MesoParams) -> float:
    return params.geom.cap_half_width(params.volume_value, math.radians(params.theta_Y_inf_deg))
