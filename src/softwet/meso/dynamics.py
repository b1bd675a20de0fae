"""Gradient dynamics of the mesoscopic model (eq:graddyn1 .. eq:graddyn3), mixed form.

Unknowns per node, interleaved: h, xi, v = u - u'_inf x and the pressure p = dF/dh. On a fixed
mesh with lumped (nodal) mass w_i, the discrete equations are

  w dh/dt  + K(h) p        = 0      K: stiffness of the mobility Q(h) = h^3 / (3 eta)
  w dxi/dt + dF/dxi / zeta = 0
  w dv/dt  + dF/du  / zeta = 0      (v = 0 at the ends unless periodic)
  w p      - dF/dh         = 0      (algebraic)

with dF/dy the exact gradient of the one discrete energy (softwet.meso.energy). The columns of K
sum to zero, so sum(w h) is conserved exactly by any linear multistep method whose coefficients
sum to zero, and dF/dt = -(D_h + D_xi + D_u) with D_h = p.K p, D_xi = sum (dF/dxi)^2 / (zeta w),
D_u = sum (dF/du)^2 / (zeta w) (fig:dynamics (d)). The system is written in the implicit form
F(y, y') = 0 with Jacobian dF/dy + cj dF/dy', shared by the BDF2 integrator here and by IDA.

Periodic domains (films, many drops): x holds n distinct nodes and the last element joins node
n-1 to node 0 across the period; u = u'_inf x + v with v periodic.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla
from scipy.linalg.lapack import dgbtrf, dgbtrs

from softwet.errors import ParameterError
from softwet.meso.energy import NFIELD, MesoEnergy
from softwet.meso.options import Kinetics
from softwet.meso.params import MesoParams

NDYN = 4  # h, xi, v, p per node


class BandedLU:
    """LAPACK banded LU of a matrix given as COO triplets (duplicates summed)."""

    def __init__(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, n: int,
                 b: int) -> None:
        ab = np.zeros((3 * b + 1, n))  # gbtrf needs b extra rows for the fill-in
        np.add.at(ab, (2 * b + rows - cols, cols), vals)
        self.lu, self.piv, info = dgbtrf(ab, b, b)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular Jacobian (gbtrf info = {info})")
        self.b = b

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x, info = dgbtrs(self.lu, self.b, self.b, rhs, self.piv)
        if info != 0:
            raise np.linalg.LinAlgError(f"gbtrs info = {info}")
        return x


class MesoDynamics:
    """The semi-discrete gradient dynamics on nodes ``x`` (``period`` for periodic domains)."""

    def __init__(self, params: MesoParams, x: np.ndarray, kinetics: Kinetics | None = None,
                 period: float | None = None) -> None:
        self.params, self.kinetics = params, kinetics or Kinetics()
        self.x = np.asarray(x, dtype=float)
        self.n = self.x.size
        self.N = NDYN * self.n
        self.periodic = period is not None
        if self.periodic:
            if not period > self.x[-1] - self.x[0]:
                raise ParameterError("period", period, f"> x[-1] - x[0] = {np.ptp(self.x):g}")
            self.period = float(period)
            xe = np.append(self.x, self.x[0] + period)  # node n is node 0, one period on
            self.node = np.append(np.arange(self.n), 0)
        else:
            xe = self.x
            self.node = np.arange(self.n)
        self.energy = MesoEnergy.of(xe, params)
        self.par = params.energy_params()
        w = params.geom.nodal_weights(xe)
        self.w = np.bincount(self.node, weights=w, minlength=self.n)
        self.dx = np.diff(xe)
        self.du = params.surface.du_inf
        self.xe = xe
        # dofs: differential (h, xi, v) and algebraic (p); v fixed at the ends if not periodic
        idx = NDYN * np.arange(self.n)
        self.algebraic = idx + 3
        self.dirichlet = np.array([] if self.periodic else [2, self.N - 2], dtype=int)

    # -- layout ---------------------------------------------------------------------------------
    def split(self, y: np.ndarray) -> np.ndarray:
        return y.reshape(-1, NDYN)

    def energy_state(self, y: np.ndarray) -> np.ndarray:
        """Interleaved (h, xi, u) on the energy's (extended) nodes."""
        f = self.split(y)[self.node]
        return np.column_stack([f[:, 0], f[:, 1], f[:, 2] + self.du * self.xe]).ravel()

    def state(self, h: np.ndarray, xi: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Consistent state: p = dF/dh / w for the given fields."""
        y = np.column_stack([h, xi, u - self.du * self.x, np.zeros(self.n)]).ravel()
        G = self._nodal(self.energy.gradient(self.energy_state(y), self.par))
        self.split(y)[:, 3] = G[:, 0] / self.w
        return y

    def _nodal(self, G: np.ndarray) -> np.ndarray:
        """Fold an energy gradient (extended nodes) onto the distinct nodes: (n, 3)."""
        g = G.reshape(-1, NFIELD)
        out = np.zeros((self.n, NFIELD))
        np.add.at(out, self.node, g)
        return out

    # -- mobility -------------------------------------------------------------------------------
    def _mobility(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element mobility Q_e = (Q(h_a) + Q(h_b)) / 2 / dx and dQ_e/dh at both nodes."""
        eta = self.kinetics.eta
        he = h[self.node]
        Q = he**3 / (3 * eta)
        dQ = he**2 / eta
        return (Q[:-1] + Q[1:]) / (2 * self.dx), np.stack([dQ[:-1], dQ[1:]], 1) / (2 * self.dx[:, None])

    # -- implicit form F(y, y') ------------------------------------------------------------------
    def residual(self, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        f, fp = self.split(y), self.split(yp)
        G = self._nodal(self.energy.gradient(self.energy_state(y), self.par))
        Qe, _ = self._mobility(f[:, 0])
        p = f[:, 3][self.node]
        flux = Qe * (p[:-1] - p[1:])  # flux from node a to node b of each element
        Kp = np.zeros(self.n)
        np.add.at(Kp, self.node[:-1], flux)
        np.add.at(Kp, self.node[1:], -flux)
        z = self.kinetics.zeta
        R = np.empty((self.n, NDYN))
        R[:, 0] = self.w * fp[:, 0] + Kp
        R[:, 1] = self.w * fp[:, 1] + G[:, 1] / z
        R[:, 2] = self.w * fp[:, 2] + G[:, 2] / z
        R[:, 3] = self.w * f[:, 3] - G[:, 0]
        R = R.ravel()
        R[self.dirichlet] = y[self.dirichlet]
        return R

    def jacobian(self, y: np.ndarray, cj: float) -> sps.csc_matrix:
        """dF/dy + cj dF/dy' as a sparse matrix."""
        rows, cols, vals = self._jacobian_coo(y, cj)
        return sps.csc_matrix((vals, (rows, cols)), shape=(self.N, self.N))

    def linearize(self, y: np.ndarray, cj: float) -> Any:
        """Factorised dF/dy + cj dF/dy' with a ``solve(rhs)`` method: banded LAPACK LU (gbtrf,
        bandwidth 2 NDYN - 1) on open domains, sparse LU on periodic ones (which wrap around)."""
        if self.periodic:
            return spla.splu(self.jacobian(y, cj))
        rows, cols, vals = self._jacobian_coo(y, cj)
        return BandedLU(rows, cols, vals, self.N, 2 * NDYN - 1)

    def _jacobian_coo(self, y: np.ndarray, cj: float) -> tuple[np.ndarray, ...]:
        f = self.split(y)
        _, r, c, v = self.energy.gradient_and_hessian_coo(self.energy_state(y), self.par)
        # energy dofs (node, field) -> dynamics rows: xi, u rows get H/zeta, p rows get -H(h, .)
        rn, rf = self.node[r // NFIELD], r % NFIELD
        cn, cf = self.node[c // NFIELD], c % NFIELD
        z = self.kinetics.zeta
        row_dyn = np.where(rf == 0, NDYN * rn + 3, NDYN * rn + rf)
        val = np.where(rf == 0, -v, v / z)
        rows, cols, vals = [row_dyn], [NDYN * cn + cf], [val]
        # mass terms and the algebraic p = dF/dh / w
        idx = NDYN * np.arange(self.n)
        for k in range(3):
            rows.append(idx + k), cols.append(idx + k), vals.append(cj * self.w)
        rows.append(idx + 3), cols.append(idx + 3), vals.append(self.w)
        # mobility: K(h) p and its derivative in h
        Qe, dQe = self._mobility(f[:, 0])
        a, b = self.node[:-1], self.node[1:]
        p = f[:, 3][self.node]
        dp = p[:-1] - p[1:]
        for ra, sign in ((a, 1.0), (b, -1.0)):
            rows += [NDYN * ra, NDYN * ra]
            cols += [NDYN * a + 3, NDYN * b + 3]
            vals += [sign * Qe, -sign * Qe]
            rows += [NDYN * ra, NDYN * ra]
            cols += [NDYN * a, NDYN * b]
            vals += [sign * dQe[:, 0] * dp, sign * dQe[:, 1] * dp]
        rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        if self.dirichlet.size:  # v = 0 rows: identity
            keep = ~np.isin(rows, self.dirichlet)
            rows = np.concatenate([rows[keep], self.dirichlet])
            cols = np.concatenate([cols[keep], self.dirichlet])
            vals = np.concatenate([vals[keep], np.ones(self.dirichlet.size)])
        return rows, cols, vals

    # -- diagnostics -----------------------------------------------------------------------------
    def fields(self, y: np.ndarray) -> dict[str, np.ndarray]:
        f = self.split(y)
        return {"h": f[:, 0].copy(), "xi": f[:, 1].copy(), "u": f[:, 2] + self.du * self.x,
                "p": f[:, 3].copy()}

    def free_energy(self, y: np.ndarray) -> float:
        return self.energy.value(self.energy_state(y), self.par)

    def energy_parts(self, y: np.ndarray) -> dict[str, float]:
        return self.energy.parts(self.energy_state(y), self.par)

    def volume(self, y: np.ndarray) -> float:
        """Liquid volume sum w (h - h_a) (conserved exactly)."""
        return float(np.dot(self.w, self.split(y)[:, 0] - self.params.h_a))

    def dissipation(self, y: np.ndarray) -> dict[str, float]:
        """D_h = p.K p, D_xi and D_u = sum (dF/dxi)^2 / (zeta w) (fig:dynamics (d))."""
        f = self.split(y)
        G = self._nodal(self.energy.gradient(self.energy_state(y), self.par))
        Qe, _ = self._mobility(f[:, 0])
        p = f[:, 3][self.node]
        z = self.kinetics.zeta
        free = np.ones(self.n, bool)
        if not self.periodic:
            free[[0, -1]] = False  # u is held at the ends: no dissipation there
        return {"D_h": float(np.sum(Qe * (p[:-1] - p[1:]) ** 2)),
                "D_xi": float(np.sum(G[:, 1] ** 2 / self.w) / z),
                "D_u": float(np.sum(G[free, 2] ** 2 / self.w[free]) / z)}

    def xi_integral(self, y: np.ndarray) -> float:
        return float(np.dot(self.w, self.split(y)[:, 1]))
