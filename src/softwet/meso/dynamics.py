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

Around an axis (Axisymmetric, issue 13) x is the radius r in [0, L]: the radial thin-film flow
dh/dt = (1/r) d/dr [r Q(h) dp/dr] in weak form on 2 pi r dr, i.e. K's element mobility times
the element's mean measure 2 pi r_mid (``Geometry.element_measure``; exact for the element-wise
constant flux), w the disc weights; v = 0 on the axis (u = 0, regularity) and at r = L.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.linalg
import scipy.sparse as sps
from scipy.linalg.lapack import dgbtrf, dgbtrs

from softwet.errors import ParameterError
from softwet.meso.energy import NFIELD, MesoEnergy
from softwet.meso.options import Kinetics
from softwet.meso.params import MesoParams

NDYN = 4  # h, xi, v, p per node


SUBNORMAL_GUARD = 1e-200
#: structurally nonzero entries of the node blocks (row field, column field; h, xi, v, p): the
#: h rows hold K(h) p and its h derivative, the xi, v and p rows the energy Hessian in (h, xi, u)
PATTERN = np.array([[1, 0, 0, 1], [1, 1, 1, 0], [1, 1, 1, 0], [1, 1, 1, 0]], dtype=bool)
DIAG_PATTERN = PATTERN | np.eye(NDYN, dtype=bool)  # and the mass, p = dF/dh / w
BAND = 2 * NDYN - 1  # lower and upper bandwidth of dF/dy + cj dF/dy' (neighbouring nodes)


class BandedLU:
    """LAPACK banded LU (gbtrf) of a matrix in gbtrf storage ``ab`` (kl = ku = b, the first b
    rows free for the fill-in): ab[2 b + i - j, j] = A[i, j]."""

    def __init__(self, ab: np.ndarray, b: int = BAND) -> None:
        self.lu, self.piv, info = dgbtrf(ab, b, b, overwrite_ab=True)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular Jacobian (gbtrf info = {info})")
        self.b = b

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x, info = dgbtrs(self.lu, self.b, self.b, rhs, self.piv)
        if info != 0:
            raise np.linalg.LinAlgError(f"gbtrs info = {info}")
        return x


class PeriodicLU:
    """The periodic (cyclic block-tridiagonal) Jacobian by bordering: node 0 is the border.

    In the order (nodes 1 .. n-1, node 0) the matrix is [[A11, A12], [A21, A22]] with A11
    banded (the chain of nodes 1 .. n-1, bandwidth BAND) and the border node 0 coupled to nodes
    1 and n-1 only. A11 is factorised by gbtrf; X = A11^-1 A12 (4 columns) and the Schur
    complement S = A22 - A21 X (4 x 4) give x2 = S^-1 (r2 - A21 A11^-1 r1),
    x1 = A11^-1 r1 - X x2. A11 is the Jacobian with node 0 held fixed (a Dirichlet problem),
    nonsingular wherever the periodic one is, as far as these systems go; a singular A11 or S
    raises LinAlgError like a singular Jacobian.

    A12 loads the chain at its two ends, and X decays away from them (on the dewetting film to
    1e-16 of its largest entry within 540-5800 of 20k nodes, median 1470): X is the sum of the
    solutions on an end segment of the chain each (its leading and trailing principal
    submatrices, X zero beyond them), accepted where they have fallen below END_TOL of their
    largest entry at the segment's inner end, so that the neglected coupling is below
    round-off. Each segment doubles from END_NODES nodes (a failed try costs at most the one
    that succeeds), and the whole chain is solved where one would reach its middle. The
    segments depend on the matrix only, so a resumed run refactorises bitwise.
    """

    END_NODES = 2048
    END_TOL = 1e-16

    def __init__(self, ab11: np.ndarray, a12: tuple[np.ndarray, np.ndarray],
                 a21: tuple[np.ndarray, np.ndarray], a22: np.ndarray) -> None:
        n4 = ab11.shape[1]
        # the columns of X decay away from the chain's ends, through the subnormal range,
        # where arithmetic is ~100 times slower (measured 10x on this solve and on every X x2).
        # A uniform offset 1e-200 |A12| keeps them normal; it changes X by ~1e-200 relative to
        # the ||A11^-1|| ||A12|| that round-off already perturbs it by.
        guard = SUBNORMAL_GUARD * max(np.max(np.abs(a12[0])), np.max(np.abs(a12[1])), 1.0)

        def columns(rows: slice) -> np.ndarray:  # A12 (with the guard) on these rows of A11
            out = np.full((rows.stop - rows.start, NDYN), guard, order="F")
            if rows.start == 0:
                out[:NDYN] += a12[0]  # node 1's coupling to node 0
            if rows.stop == n4:
                out[-NDYN:] += a12[1]  # node n-1's
            return out

        self.blocks = self._end_segments(ab11, columns)  # before gbtrf overwrites ab11
        self.lu11 = BandedLU(ab11)
        if self.blocks is None:
            whole = slice(0, n4)
            self.blocks = [(whole, self.lu11.solve(columns(whole)))]
        top = sum(B[:NDYN] for sl, B in self.blocks if sl.start == 0)
        bottom = sum(B[-NDYN:] for sl, B in self.blocks if sl.stop == n4)
        self.a21 = a21  # node 0's couplings to nodes 1 and n-1
        S = a22 - a21[0] @ top - a21[1] @ bottom
        self.S = scipy.linalg.lu_factor(S, check_finite=False)
        if (not all(np.all(np.isfinite(B)) for _, B in self.blocks)
                or np.min(np.abs(np.diag(self.S[0]))) == 0):
            raise np.linalg.LinAlgError("singular Jacobian (Schur complement of the border)")

    def _end_segments(self, ab11: np.ndarray, columns: Callable[[slice], np.ndarray]
                      ) -> list | None:
        """[(rows, X there)] for the two end segments (each grown on its own), or None if one
        would reach the chain's middle."""
        n4 = ab11.shape[1]
        ends = []
        for at_top in (True, False):
            m = NDYN * self.END_NODES
            while 2 * m <= n4:
                rows = slice(0, m) if at_top else slice(n4 - m, n4)
                try:  # a principal submatrix may be singular where the chain is not
                    B = BandedLU(ab11[:, rows].copy(order="F")).solve(columns(rows))
                except np.linalg.LinAlgError:
                    return None
                inner = B[-2 * NDYN:] if at_top else B[:2 * NDYN]  # the two innermost nodes
                if np.max(np.abs(inner)) <= self.END_TOL * np.max(np.abs(B)):
                    ends.append((rows, B))
                    break
                m *= 2
            else:
                return None
        return ends

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        z = self.lu11.solve(rhs[NDYN:])
        r2 = rhs[:NDYN] - self.a21[0] @ z[:NDYN] - self.a21[1] @ z[-NDYN:]
        x2 = scipy.linalg.lu_solve(self.S, r2, check_finite=False)
        out = np.empty_like(rhs)
        out[:NDYN] = x2
        x1 = out[NDYN:]
        x1[:] = z
        for rows, B in self.blocks:
            for k in range(NDYN):  # X x2 column by column: no BLAS call on the long vector
                x1[rows] -= B[:, k] * x2[k]
        return out


def _band(S: np.ndarray) -> np.ndarray:
    """gbtrf storage (kl = ku = BAND) of the block-tridiagonal matrix held in the segment
    layout S (4, 12, m) of MesoDynamics._blocks: column c of node j of the matrix holds, from
    row 4 (j - 1) on, the 12 entries S[c, :, j] (upper block of the element ending at j, the
    diagonal block of j, the lower block of the element starting at j)."""
    m = S.shape[-1]
    # ab is Fortran-ordered, as gbtrf wants it: built as its transpose, column NDYN j + c of ab
    # at [j, c, :], one block copy per column field; gbtrf does not read the first BAND rows
    # (room for its fill-in), the rest of the band outside the segments is zeroed
    abt = np.empty((m, NDYN, 3 * BAND + 1))
    for c in range(NDYN):
        lo = 2 * BAND - NDYN - c  # row of ab of the segment's first entry
        abt[:, c, lo:lo + 3 * NDYN] = S[c].T
        abt[:, c, BAND:lo] = 0.0
        abt[:, c, lo + 3 * NDYN:] = 0.0
    return abt.reshape(NDYN * m, 3 * BAND + 1).T


class MesoDynamics:
    """The semi-discrete gradient dynamics on nodes ``x`` (``period`` for periodic domains)."""

    def __init__(self, params: MesoParams, x: np.ndarray, kinetics: Kinetics | None = None,
                 period: float | None = None) -> None:
        self.params, self.kinetics = params, kinetics or Kinetics()
        self.x = np.asarray(x, dtype=float)
        self.n = self.x.size
        self.N = NDYN * self.n
        self.periodic = period is not None
        if self.periodic and not params.geom.mirrored:
            raise ParameterError("period", period, f"None for the geometry {params.geometry!r}",
                                 "its domain r in [0, L] is bounded by the axis")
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
        self.measure = np.broadcast_to(np.asarray(  # mean measure per element: 1 in the plane
            params.geom.element_measure(xe[:-1], xe[1:], np), dtype=float), self.dx.shape)
        self.du = params.surface.du_inf
        self.xe = xe
        # dofs: differential (h, xi, v) and algebraic (p); v fixed at the ends if not periodic
        idx = NDYN * np.arange(self.n)
        self.algebraic = idx + 3
        self.dirichlet = np.array([] if self.periodic else [2, self.N - 2], dtype=int)
        self._coo: tuple[np.ndarray, ...] | None = None
        self._kept_gradient: tuple[np.ndarray, np.ndarray] | None = None
        self._kept_energy: tuple[np.ndarray, float] | None = None

    # -- layout ---------------------------------------------------------------------------------
    def split(self, y: np.ndarray) -> np.ndarray:
        return y.reshape(-1, NDYN)

    def energy_state(self, y: np.ndarray) -> np.ndarray:
        """Interleaved (h, xi, u) on the energy's (extended) nodes."""
        f = self.split(y)
        out = np.empty((self.xe.size, NFIELD))
        out[:self.n] = f[:, :NFIELD]
        if self.periodic:
            out[-1] = f[0, :NFIELD]
        out[:, 2] += self.du * self.xe
        return out.ravel()

    def state(self, h: np.ndarray, xi: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Consistent state: p = dF/dh / w for the given fields."""
        y = np.column_stack([h, xi, u - self.du * self.x, np.zeros(self.n)]).ravel()
        G = self._nodal(self.energy.gradient(self.energy_state(y), self.par))
        self.split(y)[:, 3] = G[:, 0] / self.w
        return y

    def _nodal(self, G: np.ndarray) -> np.ndarray:
        """Fold an energy gradient (extended nodes) onto the distinct nodes: (n, 3)."""
        return self._fold(G.reshape(-1, NFIELD))

    def _fold(self, a: np.ndarray) -> np.ndarray:
        """Sum values on the energy's extended nodes (first axis) onto the distinct nodes."""
        if not self.periodic:
            return a
        out = a[:-1].copy()
        out[0] += a[-1]  # node n is node 0
        return out

    def _gradient(self, y: np.ndarray) -> np.ndarray:
        """dF/d(h, xi, u) on the distinct nodes, (n, 3); the one of the last linearisation is
        used if y is where it was (Newton evaluates the residual where it has just linearised)."""
        kept, self._kept_gradient = self._kept_gradient, None  # used once at most
        if kept is not None and np.array_equal(kept[0], y):
            return kept[1]
        return self._nodal(self.energy.gradient(self.energy_state(y), self.par))

    # -- mobility -------------------------------------------------------------------------------
    def _mobility(self, h: np.ndarray, derivative: bool = True
                  ) -> tuple[np.ndarray, np.ndarray | None]:
        """Element mobility Q_e = (Q(h_a) + Q(h_b)) / 2 / dx (times the element's mean measure
        around an axis) and dQ_e/dh at both nodes (if ``derivative``), Q(h) = h^3 / (3 eta)
        (eq:graddyn1)."""
        eta = self.kinetics.eta
        he = h[self.node]
        Q = he * he * he / (3 * eta)  # not he**3: numpy calls pow() for it (physics/codegen.py)
        Qe = (Q[:-1] + Q[1:]) * self.measure / (2 * self.dx)
        if not derivative:
            return Qe, None
        dQ = he**2 / eta
        return Qe, np.stack([dQ[:-1], dQ[1:]], 1) / (2 * self.dx[:, None]) * self.measure[:, None]

    def _divergence(self, flux: np.ndarray) -> np.ndarray:
        """K p from the element fluxes (node a to node b): + at a, - at b."""
        if self.periodic:  # element e joins node e to node e + 1 (mod n)
            return flux - np.roll(flux, 1)
        out = np.zeros(self.n)
        out[:-1] += flux
        out[1:] -= flux
        return out

    # -- implicit form F(y, y') ------------------------------------------------------------------
    def residual(self, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        f, fp = self.split(y), self.split(yp)
        G = self._gradient(y)
        Qe, _ = self._mobility(f[:, 0], derivative=False)
        p = f[:, 3][self.node]
        Kp = self._divergence(Qe * (p[:-1] - p[1:]))
        z = self.kinetics.zeta
        R = np.empty((self.n, NDYN))
        R[:, 0] = self.w * fp[:, 0] + Kp
        R[:, 1] = self.w * fp[:, 1] + G[:, 1] / z
        R[:, 2] = self.w * fp[:, 2] + G[:, 2] / z
        R[:, 3] = self.w * f[:, 3] - G[:, 0]
        R = R.ravel()
        R[self.dirichlet] = y[self.dirichlet]
        return R

    def _blocks(self, y: np.ndarray, cj: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """dF/dy + cj dF/dy' as node blocks, one array per entry: the diagonal blocks D
        (4, 4, n), and per element e (node a_e to node b_e) U (rows a, columns b) and L (rows b,
        columns a), (4, 4, ne). Only the structurally nonzero entries are written (_PATTERN).
        D, U, L are views of one array S (4, 12, slots) in the order of gbtrf's columns
        (_band): S[c, 0:4, j] = U[:, c] of the element ending at slot j, S[c, 4:8, j] = D[:, c]
        of node j, S[c, 8:12, j] = L[:, c] of the element starting at j; the slots are the
        nodes and, on periodic domains, node 0 once more. Keeps the gradient for the residual
        at y. Returns D, U, L, S."""
        f = self.split(y)
        G, Ke, hp = self.energy._hessian_parts(self.energy_state(y), self.par)
        self._kept_gradient = (y.copy(), self._nodal(G))
        z = self.kinetics.zeta
        ne = self.dx.size
        S = np.zeros((NDYN, 3 * NDYN, self.n + int(self.periodic)))
        D = S[:, NDYN:2 * NDYN, :self.n].transpose(1, 0, 2)
        U = S[:, :NDYN, 1:].transpose(1, 0, 2)
        L = S[:, 2 * NDYN:, :ne].transpose(1, 0, 2)
        Da, Db = np.empty((NDYN, NFIELD, ne)), np.empty((NDYN, NFIELD, ne))  # rows of a, of b
        # energy rows (node, field) -> dynamics rows: xi, u rows get H / zeta, p rows -H(h, .);
        # columns: (h, xi, u) -> (h, xi, v), v = u - u'_inf x
        for k, (row, scale) in enumerate(((3, -1.0), (1, 1 / z), (2, 1 / z))):
            np.multiply(Ke[k, NFIELD:], scale, out=U[row, :NFIELD])
            np.multiply(Ke[NFIELD + k, :NFIELD], scale, out=L[row, :NFIELD])
            np.multiply(Ke[k, :NFIELD], scale, out=Da[row])
            np.multiply(Ke[NFIELD + k, NFIELD:], scale, out=Db[row])
        # mobility: K(h) p and its derivative in h (h rows; Da, Db rows 0 are written here)
        Qe, dQe = self._mobility(f[:, 0])
        assert dQe is not None
        p = f[:, 3][self.node]
        dp = p[:-1] - p[1:]
        U[0, 3], L[0, 3] = -Qe, -Qe
        U[0, 0], L[0, 0] = dQe[:, 1] * dp, -dQe[:, 0] * dp
        Da[0] = 0.0
        Db[0] = 0.0
        Da[0, 0], Db[0, 0] = dQe[:, 0] * dp, -dQe[:, 1] * dp
        # nodal: mass terms, the algebraic p = dF/dh / w, the Winkler Hessian (xi, u rows);
        # then the elements' diagonal blocks at their two nodes
        for k in range(3):
            D[k, k] = cj * self.w
        D[3, 3] = self.w
        for i, j in self.energy.gen["psi_nonzero"]:  # (h, xi, u) x (h, xi, u), row-major
            if i == 0:  # the h row of the energy: p = dF/dh / w (gravity's rho g (h + xi))
                D[3, j] -= self._fold(hp[NFIELD * i + j])
            else:
                D[i, j] += self._fold(hp[NFIELD * i + j]) / z
        for r in range(NDYN):
            for c in range(NFIELD):
                if r == 0 and c > 0:  # h rows: h and p columns only
                    continue
                if self.periodic:  # element e joins node e to node e + 1 (mod n)
                    D[r, c] += Da[r, c]
                    D[r, c, 1:] += Db[r, c, :-1]
                    D[r, c, 0] += Db[r, c, -1]
                else:
                    D[r, c, :-1] += Da[r, c]
                    D[r, c, 1:] += Db[r, c]
        if self.periodic:
            D[0, 3] += Qe + np.roll(Qe, 1)
        else:
            D[0, 3, :-1] += Qe
            D[0, 3, 1:] += Qe
        return D, U, L, S

    def jacobian(self, y: np.ndarray, cj: float) -> sps.csc_matrix:
        """dF/dy + cj dF/dy' as a sparse matrix (its structure does not depend on y)."""
        D, U, L, _ = self._blocks(y, cj)
        rows, cols, drow, ddiag = self._pattern
        vals = np.concatenate([D[DIAG_PATTERN].ravel(), U[PATTERN].ravel(), L[PATTERN].ravel()])
        vals[drow] = 0.0  # v = 0 rows: identity
        vals[ddiag] = 1.0
        return sps.csc_matrix((vals, (rows, cols)), shape=(self.N, self.N))

    @property
    def _pattern(self) -> tuple[np.ndarray, ...]:
        """COO rows and columns of jacobian() (the entries of DIAG_PATTERN in D, of PATTERN in U
        and L), the entries in the Dirichlet rows and the diagonal ones that hold their 1."""
        if self._coo is None:
            a, b = NDYN * self.node[:-1], NDYN * self.node[1:]
            nd = NDYN * np.arange(self.n)
            f = np.arange(NDYN)
            rows, cols = [], []
            for mask, r0, c0 in ((DIAG_PATTERN, nd, nd), (PATTERN, a, b), (PATTERN, b, a)):
                ri, ci = np.nonzero(mask)
                rows.append((r0[None, :] + f[ri][:, None]).ravel())
                cols.append((c0[None, :] + f[ci][:, None]).ravel())
            rows, cols = np.concatenate(rows), np.concatenate(cols)
            drow = np.flatnonzero(np.isin(rows, self.dirichlet))
            ddiag = np.flatnonzero(np.isin(rows, self.dirichlet) & (rows == cols))
            self._coo = (rows, cols, drow, ddiag)  # D comes first: one diagonal entry each
        return self._coo

    def banded(self, y: np.ndarray, cj: float) -> tuple:
        """dF/dy + cj dF/dy' assembled from the node blocks straight into gbtrf storage (kl =
        ku = BAND): ``(ab,)`` on open domains; on periodic ones ``(ab, a12, a21, a22)``, the
        chain of nodes 1 .. n-1 (elements 1 .. n-2) and its border node 0 (PeriodicLU)."""
        D, up, lo, S = self._blocks(y, cj)
        if self.periodic:
            if self.n < 3:
                raise np.linalg.LinAlgError("a periodic Jacobian needs at least 3 nodes")
            border = ((lo[..., 0].copy(), up[..., -1].copy()), (up[..., 0].copy(),
                      lo[..., -1].copy()), D[..., 0].copy())
            # the chain is slots 1 .. n-1; node 0's rows in its first and last columns are the
            # border's
            S[:, :NDYN, 1] = 0.0
            S[:, 2 * NDYN:, self.n - 1] = 0.0
            return (_band(S[..., 1:self.n]), *border)
        ab = _band(S)
        for r in self.dirichlet:  # v = 0 rows: identity
            j = np.arange(max(0, r - BAND), min(self.N, r + BAND + 1))
            ab[2 * BAND + r - j, j] = 0.0
            ab[2 * BAND, r] = 1.0
        return (ab,)

    def linearize(self, y: np.ndarray, cj: float) -> BandedLU | PeriodicLU:
        """Factorised dF/dy + cj dF/dy' (``banded``) with ``solve(rhs)``: banded LAPACK LU on
        open domains, bordered by node 0 on periodic ones (PeriodicLU)."""
        parts = self.banded(y, cj)
        return PeriodicLU(*parts) if self.periodic else BandedLU(parts[0])

    # -- diagnostics -----------------------------------------------------------------------------
    def fields(self, y: np.ndarray) -> dict[str, np.ndarray]:
        f = self.split(y)
        return {"h": f[:, 0].copy(), "xi": f[:, 1].copy(), "u": f[:, 2] + self.du * self.x,
                "p": f[:, 3].copy()}

    def free_energy(self, y: np.ndarray) -> float:
        # kept for the last state: the integrator's energy test and the step record ask twice
        if self._kept_energy is not None and np.array_equal(self._kept_energy[0], y):
            return self._kept_energy[1]
        F = self.energy.value(self.energy_state(y), self.par)
        self._kept_energy = (y.copy(), F)
        return F

    def energy_parts(self, y: np.ndarray) -> dict[str, float]:
        return self.energy.parts(self.energy_state(y), self.par)

    def volume(self, y: np.ndarray) -> float:
        """Liquid volume sum w (h - h_a) (conserved exactly)."""
        return float(np.sum(self.w * (self.split(y)[:, 0] - self.params.h_a)))

    def dissipation(self, y: np.ndarray) -> dict[str, float]:
        """D_h = p.K p, D_xi and D_u = sum (dF/dxi)^2 / (zeta w) (fig:dynamics (d))."""
        f = self.split(y)
        G = self._fold(self.energy.gradient_solid(self.energy_state(y), self.par))
        Qe, _ = self._mobility(f[:, 0], derivative=False)
        p = f[:, 3][self.node]
        z = self.kinetics.zeta
        free = np.ones(self.n, bool)
        if not self.periodic:
            free[[0, -1]] = False  # u is held at the ends: no dissipation there
        return {"D_h": float(np.sum(Qe * (p[:-1] - p[1:]) ** 2)),
                "D_xi": float(np.sum(G[:, 0] ** 2 / self.w) / z),
                "D_u": float(np.sum(G[free, 1] ** 2 / self.w[free]) / z)}

    def xi_integral(self, y: np.ndarray) -> float:
        return float(np.sum(self.w * self.split(y)[:, 1]))  # no BLAS thread pool on a shared machine
