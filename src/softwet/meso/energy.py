"""The discrete free energy of the mesoscopic model, written once (eq:thinfilm).

F[h, xi, u] = F_cap + F_wet + F_el + F_grav with
  F_cap  = int m(h' + xi') gamma_LV + m(xi') gamma_SL(lam) dA      (eq:fcapbis)
  F_wet  = int m(xi') f(h, lam) dA                                 (eq:fwet, eq:fhlambda)
  F_el   = int kappa/2 xi^2 + kappa_t/2 (u - u'_inf x)^2 dA        (eq:winklerstretch)
  F_grav = int rho g [(h^2 - h_a^2)/2 + (h - h_a) xi] dA           (docs/meso.md, Gravity)
  lam   = m(xi') / (1 - u') times the geometry's out-of-plane stretch (eq:stretch)
with m(z) = sqrt(1 + z^2) (full curvature) or m(z) = 1 + z^2/2 (long wave, app-longwave), and
dA the geometry's measure on the current (Eulerian) position x: dx in the plane, where lam is
the one stretch; 2 pi x dx around an axis, where lam is the area stretch J = lam_s lam_t of the
meridional stretch lam_s (eq:stretch) and the hoop stretch lam_t = x / X, X = x - u (eq:defu1),
the argument of gamma(J) and f(h, J) (issue 13, docs/meso.md "Axisymmetric drops").

Discretisation: h, xi, u piecewise linear on a 1D mesh. Slopes and lam are constant per element
(the hoop stretch at the element's midpoint, from the mean of its two nodal u: an element that
ends on the axis has lam_t = 1 / (1 - u'), the regular limit); the element-constant densities
are integrated exactly on the measure (``Geometry.element_measure``), f with the element's
lumped weights (``Geometry.element_average``: the trapezoidal rule in the plane) and the Winkler
and hydrostatic terms with nodal (lumped) quadrature: the same weights that define the liquid
volume (so that the hydrostatic pressure rho g (h + xi) meets the Laplace pressure node by node).
kappa_t = kappa except for a thin layer (softwet.meso.params.winkler_stiffness); F_grav is the
potential energy rho g int z dz of the liquid between the adsorption layer's surface xi + h_a
and the liquid surface xi + h, per unit current area, zero where the substrate is dry. The element
density phi and the nodal density psi are sympy expressions built from softwet.physics (the
surface energies, the wetting potential's ``density`` and the geometry's measure and stretch);
their gradients,
Hessians and parameter derivatives are generated symbolically, so the discrete equations are the
exact derivatives of this one discrete energy (eq:varimeso-h .. eq:varimeso-u in the continuum).
Degrees of freedom are interleaved per node, (h_i, xi_i, u_i), so the Hessian is banded (5, 5).
The element's locals are (h', xi', u', h_a, h_b), and u_m = (u_a + u_b) / 2 where the density
depends on it (the hoop stretch); its end positions (x_a, x_b) enter as data.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property
from typing import Any

import numpy as np
import sympy as sp

from softwet.meso.params import PHYSICAL, energy_parameters
from softwet.physics import POTENTIALS, Geometry, Plane, surface
from softwet.physics.codegen import lambdify

PLANE = Plane()

#: Parameters of the discrete energy (softwet.meso.params.energy_parameters), in the order the
#: generated functions take them.
PARAMS = tuple(energy_parameters(dict.fromkeys(PHYSICAL, 1.0)))
NFIELD = 3
BANDS = (2 * NFIELD - 1, 2 * NFIELD - 1)  # lower and upper bandwidth of the Hessian

_ELOC = sp.symbols("p q v hA hB", real=True)  # h', xi', u' and the two nodal h of an element
_UMID = sp.Symbol("um", real=True)  # u at the element's midpoint (the hoop stretch)
_XEL = sp.symbols("xa xb", real=True)  # the element's end positions (data, not unknowns)
_NLOC = sp.symbols("h xi u x", real=True)  # the nodal fields and the node's position
_PSYM = sp.symbols(PARAMS, real=True)


def _metric(z: Any, long_wave: bool) -> Any:
    return 1 + z**2 / 2 if long_wave else sp.sqrt(1 + z**2)


def _densities(long_wave: bool, geom: Geometry, potential: str) -> tuple[dict, dict]:
    """Element density parts (per unit length) and the nodal density parts (Winkler, gravity)."""
    p, q, v, hA, hB = _ELOC
    xa, xb = _XEL
    h, xi, u, x = _NLOC
    P = dict(zip(PARAMS, _PSYM, strict=True))
    mq = _metric(q, long_wave)
    xm = (xa + xb) / 2
    # eq:stretch (eq:stretch-approx in the long-wave version) times the geometry's out-of-plane
    # stretch x / X at the midpoint, X = x - u (eq:defu1): the area stretch J (lam in the plane)
    lam = geom.area_stretch(mq / (1 - v), xm - _UMID, xm, sp)
    m = geom.element_measure(xa, xb, sp)  # 1 in the plane, pi (xa + xb) around an axis
    f = POTENTIALS[potential].density
    fbar = geom.element_average(f(hA, lam, P, sp), f(hB, lam, P, sp), xa, xb, sp)
    parts = {
        "LV": m * P["gamma_LV"] * _metric(p + q, long_wave),  # eq:fcapbis
        "SL": m * mq * surface.gamma(lam, P["gamma_SL0"], P["gamma_SL1"], sp),  # eq:fcapbis
        "wet": mq * fbar,  # eq:fwet with eq:fhlambda
    }
    nodal = {
        # eq:winklerstretch, with its own horizontal stiffness (kappa_t = kappa but for a layer)
        "el": P["kappa"] / 2 * xi**2 + P["kappa_t"] / 2 * (u - P["du_inf"] * x) ** 2,
        # rho g int_{xi + h_a}^{xi + h} z dz: the liquid above the adsorption layer (its weight
        # is rho g times the volume int (h - h_a) dA; docs/meso.md, Gravity)
        "grav": P["rho_g"] * ((h**2 - P["h_a"] ** 2) / 2 + (h - P["h_a"]) * xi),
    }
    return parts, nodal


def _shaped(r: Any, shape: tuple) -> np.ndarray:
    """A generated entry as a float array of ``shape``. Most already are one; np.broadcast_to
    on every entry cost a fifth of a Jacobian, np.full is cheaper for the constants."""
    if isinstance(r, np.ndarray) and r.shape == shape and r.dtype == float:
        return r
    if np.ndim(r) == 0:
        return np.full(shape, r, dtype=float)
    return np.broadcast_to(np.asarray(r, dtype=float), shape)


def _vectorise(fun):
    def call(*args):
        shape = np.broadcast(*args[:3]).shape
        # trial states of a line search may leave the domain (lam <= 0): NaNs are caught upstream
        with np.errstate(invalid="ignore", divide="ignore"):
            return [_shaped(r, shape) for r in fun(*args)]
    return call


@cache
def _generated(long_wave: bool, geom: Geometry = PLANE, potential: str = "vdw") -> dict:
    parts, nodal = _densities(long_wave, geom, potential)
    phi = sum(parts.values())
    psi = sum(nodal.values())
    dofs = _NLOC[:NFIELD]  # the nodal density's unknowns (h, xi, u); x is data
    eloc = (*_ELOC, _UMID) if phi.has(_UMID) else _ELOC  # the midpoint u only where it enters
    nl = len(eloc)
    grad = [sp.diff(phi, a) for a in eloc]
    hess = [sp.diff(grad[i], eloc[j]) for i in range(nl) for j in range(nl)]
    eargs = (*eloc, *_XEL, *_PSYM)
    nargs = (*_NLOC, *_PSYM)
    solid = tuple(i for i, a in enumerate(eloc) if a not in (_ELOC[0], _ELOC[3], _ELOC[4]))
    positional = phi.has(*_XEL)
    out = {
        "nloc": nl,
        "parts": {k: _vectorise(lambdify(eargs, [e])) for k, e in parts.items()},
        # the densities as one function each: the integrator's energy test at every step
        "phi": _vectorise(lambdify(eargs, [phi])),
        "psi": _vectorise(lambdify(nargs, [psi])),
        "grad_hess": _vectorise(lambdify(eargs, grad + hess)),
        "grad": _vectorise(lambdify(eargs, grad)),
        # the entries of the solid's locals (xi', u'[, u_m]) alone: the dissipations D_xi, D_u
        "grad_solid": _vectorise(lambdify(eargs, [grad[i] for i in solid])),
        "solid": solid,
        # x_a d/dx_a + x_b d/dx_b of the gradient: its change under a dilation of the mesh
        "grad_x": _vectorise(lambdify(eargs, [sum(c * sp.diff(gi, c) for c in _XEL)
                                              for gi in grad]))
        if positional else None,
        "psi_parts": {k: _vectorise(lambdify(nargs, [e])) for k, e in nodal.items()},
        "psi_grad": _vectorise(lambdify(nargs, [sp.diff(psi, a) for a in dofs])),
        "psi_grad_solid": _vectorise(lambdify(nargs, [sp.diff(psi, a) for a in dofs[1:]])),
        # row-major (h, xi, u) x (h, xi, u); psi_nonzero: the entries not identically zero
        "psi_hess": _vectorise(lambdify(nargs, [sp.diff(psi, a, b) for a in dofs for b in dofs])),
        "psi_nonzero": tuple((i, j) for i, a in enumerate(dofs) for j, b in enumerate(dofs)
                             if sp.diff(psi, a, b) != 0),
        "psi_grad_x": _vectorise(lambdify(nargs, [sp.diff(psi, a, _NLOC[3]) for a in dofs])),
        "dgrad": {}, "dpsi_grad": {},
    }
    for k, s in zip(PARAMS, _PSYM, strict=True):
        out["dgrad"][k] = _vectorise(lambdify(eargs, [sp.diff(gi, s) for gi in grad]))
        out["dpsi_grad"][k] = _vectorise(lambdify(nargs, [sp.diff(psi, a, s) for a in dofs]))
    return out


def lam_of(xi_slope: Any, u_slope: Any, long_wave: bool) -> Any:
    """Stretch of eq:stretch (or eq:stretch-approx), numerically, for diagnostics."""
    mq = 1 + xi_slope**2 / 2 if long_wave else np.sqrt(1 + xi_slope**2)
    return mq / (1 - u_slope)


def area_stretch_of(x: np.ndarray, xi: np.ndarray, u: np.ndarray, long_wave: bool,
                    geom: Geometry) -> np.ndarray:
    """The surface energies' argument per element, numerically, for diagnostics: the
    geometry's area stretch of lam (eq:stretch) at the element's midpoint, as in the energy
    (lam in the plane; lam x / X, X = x - u (eq:defu1), around an axis, and lam^2 on an element
    centred on the axis, the regular limit x / X -> 1 / (1 - u'))."""
    dx = np.diff(x)
    v = np.diff(u) / dx
    lam = lam_of(np.diff(xi) / dx, v, long_wave)
    xm, um = (x[1:] + x[:-1]) / 2, (u[1:] + u[:-1]) / 2
    on_axis = xm == 0
    return geom.area_stretch(lam, np.where(on_axis, 1.0, xm - um),
                             np.where(on_axis, 1 / (1 - v), xm), np)


@dataclass(frozen=True)
class MesoEnergy:
    """Discrete energy on a mesh ``x`` (nodes), as functions of the interleaved dof vector."""

    x: np.ndarray
    long_wave: bool = False
    geometry: Geometry = PLANE
    potential: str = "vdw"

    @classmethod
    def of(cls, x: np.ndarray, params: Any) -> MesoEnergy:
        """The energy of MesoParams ``params`` on nodes x."""
        return cls(x, params.long_wave, params.geom, params.potential)

    @property
    def gen(self) -> dict:
        return _generated(self.long_wave, self.geometry, self.potential)

    @property
    def n(self) -> int:
        return self.x.size

    # cached: a residual and its Jacobian use them several times on the same nodes (the
    # instance is frozen, and the problem makes a new one for every dilation of the mesh)
    @cached_property
    def dx(self) -> np.ndarray:
        return np.diff(self.x)

    @cached_property
    def weights(self) -> np.ndarray:
        """Lumped quadrature weights: sum(w * h) is the discrete liquid volume."""
        return self.geometry.nodal_weights(self.x)

    def _locals(self, y: np.ndarray) -> tuple:
        """The element locals (h', xi', u', h_a, h_b[, u_m]) and end positions (x_a, x_b), the
        arguments of the generated element functions, and the nodal fields."""
        z = y.reshape(-1, NFIELD)
        dx = self.dx
        d = np.diff(z, axis=0) / dx[:, None]
        loc = (d[:, 0], d[:, 1], d[:, 2], z[:-1, 0], z[1:, 0])
        if self.gen["nloc"] > 5:
            loc += ((z[:-1, 2] + z[1:, 2]) / 2,)
        return (*loc, self.x[:-1], self.x[1:]), z

    # The element's locals are (p, q, v, hA, hB[, um]) = B (h, xi, u at its nodes a, b): the
    # slopes (z_b - z_a) / dx, the two nodal h and (where the hoop stretch needs it) the mean of
    # the two nodal u. B is applied by its structure (a difference and a selection) on one
    # contiguous array per entry: as (ne, 5, 6) batched matrix products or on (ne, 6, 6) blocks
    # it cost several times the generated derivatives themselves.
    def _pull_back(self, g: list) -> np.ndarray:
        """dx B^T g for the 5 (or 6) element arrays g on the locals: (6, ne) on the element
        dofs (h, xi, u of node a, then of node b)."""
        el = np.empty((2 * NFIELD, self.n - 1))
        for k in range(NFIELD):
            el[k] = -g[k]
            el[NFIELD + k] = g[k]
        el[0] += self.dx * g[3]
        el[NFIELD] += self.dx * g[4]
        if len(g) > 5:  # u_m = (u_a + u_b) / 2
            half = self.dx * g[5] / 2
            el[2] += half
            el[NFIELD + 2] += half
        return el

    def _pull_back2(self, he: list) -> np.ndarray:
        """dx B^T he B for the nl^2 element arrays he (row-major nl x nl, nl = 5 or 6) on the
        locals: (6, 6, ne)."""
        dx = self.dx
        nl = 6 if len(he) > 25 else 5
        K = np.empty((2 * NFIELD, 2 * NFIELD, self.n - 1))
        for k in range(NFIELD):  # slope x slope: d(slope)/dz_b = -d(slope)/dz_a = 1/dx
            for m in range(NFIELD):
                s = he[nl * k + m] / dx
                K[k, m] = s
                K[NFIELD + k, NFIELD + m] = s
                K[k, NFIELD + m] = -s
                K[NFIELD + k, m] = -s
        ends = ((0, -1.0, 3), (NFIELD, 1.0, 4))  # (first dof, sign of the slope, local of h)
        for a, sa, _ in ends:  # slope x nodal h, and its transpose
            for b, _, hb in ends:
                for k in range(NFIELD):
                    K[a + k, b] += sa * he[nl * k + hb]
                    K[b, a + k] += sa * he[nl * hb + k]
        for a, _, ha in ends:  # nodal h x nodal h
            for b, _, hb in ends:
                K[a, b] += dx * he[nl * ha + hb]
        if nl > 5:  # u_m = (u_a + u_b) / 2 against the other locals and itself
            um = (2, NFIELD + 2)
            others = [(a + k, sa, k) for a, sa, _ in ends for k in range(NFIELD)]
            others += [(a, dx, h) for a, _, h in ends]  # (dof, dx B there, local)
            for i, c, k in others:
                for j in um:
                    K[i, j] += c * he[nl * k + 5] / 2
                    K[j, i] += c * he[nl * 5 + k] / 2
            for i in um:
                for j in um:
                    K[i, j] += dx * he[nl * 5 + 5] / 4
        return K

    def parts(self, y: np.ndarray, par: dict) -> dict[str, float]:
        """Energy parts: LV, SL (capillary), wet (wetting), el (Winkler) and grav (gravity)."""
        gen = self.gen
        loc, z = self._locals(y)
        pv = [par[k] for k in PARAMS]
        # sums of products, not np.dot: BLAS threads stall on a shared, loaded machine
        out = {k: float(np.sum(self.dx * f(*loc, *pv)[0])) for k, f in gen["parts"].items()}
        for k, f in gen["psi_parts"].items():
            out[k] = float(np.sum(self.weights * f(z[:, 0], z[:, 1], z[:, 2], self.x, *pv)[0]))
        return out

    def value(self, y: np.ndarray, par: dict) -> float:
        """The sum of ``parts``, from the total densities."""
        gen = self.gen
        loc, z = self._locals(y)
        pv = [par[k] for k in PARAMS]
        return float(np.sum(self.dx * gen["phi"](*loc, *pv)[0])
                     + np.sum(self.weights * gen["psi"](z[:, 0], z[:, 1], z[:, 2], self.x, *pv)[0]))

    def gradient(self, y: np.ndarray, par: dict) -> np.ndarray:
        gen = self.gen
        loc, z = self._locals(y)
        pv = [par[k] for k in PARAMS]
        ge = gen["grad"](*loc, *pv)
        return self._assemble_grad(ge, z, gen["psi_grad"](*z.T, self.x, *pv))

    def gradient_solid(self, y: np.ndarray, par: dict) -> np.ndarray:
        """dF/dxi and dF/du alone, (n, 2): the h entries of the gradient are not evaluated."""
        gen = self.gen
        loc, z = self._locals(y)
        pv = [par[k] for k in PARAMS]
        zero = np.zeros(self.n - 1)
        ge = [zero] * gen["nloc"]
        for i, g in zip(gen["solid"], gen["grad_solid"](*loc, *pv), strict=True):
            ge[i] = g
        gpsi = [np.zeros(self.n), *gen["psi_grad_solid"](*z.T, self.x, *pv)]
        return self._assemble_grad(ge, z, gpsi).reshape(-1, NFIELD)[:, 1:]

    def _assemble_grad(self, ge: list, z: np.ndarray, gpsi: list) -> np.ndarray:
        el = self._pull_back(ge)
        G = np.zeros((self.n, NFIELD))
        G[:-1] += el[:NFIELD].T
        G[1:] += el[NFIELD:].T
        w = self.weights
        for k in range(NFIELD):
            G[:, k] += w * gpsi[k]
        return G.ravel()

    def _grad_hess(self, y: np.ndarray, par: dict) -> list:
        """The generated element gradient and Hessian entries at y (the costliest call of a
        Jacobian: gradient_hessian_dilation evaluates it once for both of its parts)."""
        loc, _ = self._locals(y)
        return self.gen["grad_hess"](*loc, *[par[k] for k in PARAMS])

    def _hessian_parts(self, y: np.ndarray, par: dict, res: list | None = None) -> tuple:
        """Gradient, element Hessians (6, 6, ne) on the dofs of nodes (e, e+1), nodal Hessians
        (9 entries, (h, xi, u) x (h, xi, u) row-major, the Winkler and hydrostatic terms) times
        the weights. ``res``: _grad_hess(y, par) if already evaluated."""
        gen = self.gen
        _, z = self._locals(y)
        pv = [par[k] for k in PARAMS]
        res = self._grad_hess(y, par) if res is None else res
        nl = gen["nloc"]
        G = self._assemble_grad(res[:nl], z, gen["psi_grad"](*z.T, self.x, *pv))
        Ke = self._pull_back2(res[nl:])
        hp = gen["psi_hess"](*z.T, self.x, *pv)
        return G, Ke, [self.weights * h for h in hp]

    def gradient_and_hessian(self, y: np.ndarray, par: dict, res: list | None = None
                             ) -> tuple[np.ndarray, np.ndarray]:
        """Gradient and Hessian in LAPACK banded storage ab[u + i - j, j] = H[i, j], (l, u) = BANDS."""
        G, Ke, hp = self._hessian_parts(y, par, res)
        l, u = BANDS
        ab = np.zeros((l + u + 1, self.n * NFIELD))
        ne = self.n - 1
        for a in range(2 * NFIELD):
            for b in range(2 * NFIELD):  # columns NFIELD e + b
                ab[u + a - b, b:b + NFIELD * ne:NFIELD] += Ke[a, b]
        node = NFIELD * np.arange(self.n)
        for a, b in self.gen["psi_nonzero"]:
            ab[u + a - b, node + b] += hp[NFIELD * a + b]
        return G, ab

    def gradient_hessian_dilation(self, y: np.ndarray, par: dict
                                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """gradient_and_hessian and dgradient_dilation, the generated derivatives evaluated
        once for both (a Newton iteration's Jacobian needs all three)."""
        res = self._grad_hess(y, par)
        return (*self.gradient_and_hessian(y, par, res), self.dgradient_dilation(y, par, res))

    def dgradient_dilation(self, y: np.ndarray, par: dict, res: list | None = None
                           ) -> np.ndarray:
        """d/de of the gradient when the mesh is dilated, x -> (1 + e) x, at e = 0.

        Element part: E_e = dx phi(loc, x_a, x_b) with slopes ~ 1/dx, so d/de [dx B^T grad phi]
        = dx B_v^T grad phi + dx B^T (H_phi dloc/de + (x_a d/dx_a + x_b d/dx_b) grad phi),
        dloc/de = (-p, -q, -v, 0, 0[, 0]) (the last term where the density depends on the
        position: around an axis); nodal part, with weights of degree d = geometry.dimension:
        d/de [w grad psi(x)] = d w grad psi + w x d(grad psi)/dx.
        """
        gen = self.gen
        loc, z = self._locals(y)
        pv = [par[k] for k in PARAMS]
        res = self._grad_hess(y, par) if res is None else res
        nl = gen["nloc"]
        ge, he = res[:nl], res[nl:]
        zero = np.zeros_like(loc[0])
        # dx B_v^T ge: the nodal rows of B only, h and u_m (the slope rows scale with 1/dx)
        gv = [zero, zero, zero, *ge[3:]]
        hd = [-(he[nl * i] * loc[0] + he[nl * i + 1] * loc[1] + he[nl * i + 2] * loc[2])
              for i in range(nl)]  # H_phi dloc/de
        if gen["grad_x"] is not None:
            hd = [a + b for a, b in zip(hd, gen["grad_x"](*loc, *pv), strict=True)]
        el = self._pull_back(gv) + self._pull_back(hd)
        G = np.zeros((self.n, NFIELD))
        G[:-1] += el[:NFIELD].T
        G[1:] += el[NFIELD:].T
        w = self.weights
        d = self.geometry.dimension
        gp = gen["psi_grad"](*z.T, self.x, *pv)
        gx = gen["psi_grad_x"](*z.T, self.x, *pv)
        for k in range(NFIELD):
            G[:, k] += w * (d * gp[k] + self.x * gx[k])
        return G.ravel()

    def dgradient(self, y: np.ndarray, par: dict, name: str) -> np.ndarray:
        """Exact derivative of the gradient with respect to the energy parameter ``name``."""
        gen = self.gen
        loc, z = self._locals(y)
        pv = [par[k] for k in PARAMS]
        ge = gen["dgrad"][name](*loc, *pv)
        return self._assemble_grad(ge, z, gen["dpsi_grad"][name](*z.T, self.x, *pv))


def banded_to_dense(ab: np.ndarray, bands: tuple[int, int] = BANDS) -> np.ndarray:
    """Dense copy of a banded matrix (for tests and small problems only)."""
    l, u = bands
    N = ab.shape[1]
    A = np.zeros((N, N))
    for i in range(N):
        for j in range(max(0, i - l), min(N, i + u + 1)):
            A[i, j] = ab[u + i - j, j]
    return A
