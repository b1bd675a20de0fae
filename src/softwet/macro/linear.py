r"""Exact linear-elastic surface displacement of a finite layer under a 2D or a round drop.

This is an *independent test oracle* for the finite-strain macro model: in the small-load limit the
neo-Hookean solution must reduce to the Fourier-series solution below, which shares no code with it.

Problem. A layer :math:`X\in[-W/2,W/2]`, :math:`Y\in[-H,0]` of an incompressible linear solid with shear
modulus :math:`G` obeys :math:`G\nabla^2\mathbf U-\nabla P=0`, :math:`\nabla\cdot\mathbf U=0`, with
:math:`\sigma=-P\,I+G(\nabla\mathbf U+\nabla\mathbf U^T)`. The bottom is clamped (:math:`\mathbf U=0` at
:math:`Y=-H`); the sides slide (:math:`U_x=0`, :math:`\sigma_{xy}=0` at :math:`X=\pm W/2`), i.e. the
layer is one cell of an even periodic array, so :math:`U_y` is a cosine and :math:`U_x` a sine series
in :math:`X` with :math:`k_n=2\pi n/W`.

One mode. With the stream function :math:`\psi=\sin(kX)\,\phi(Y)`, :math:`U_x=\psi_Y`,
:math:`U_y=-\psi_X` (incompressible by construction), the curl of the momentum balance gives
:math:`\nabla^4\psi=0`, so :math:`\phi=(A+BY)\cosh kY+(C+DY)\sinh kY`. The :math:`x`-momentum balance
gives :math:`P=-G\cos(kX)(\phi'''-k^2\phi')/k`, hence
:math:`\sigma_{yy}=G\cos(kX)[(\phi'''-k^2\phi')/k-2k\phi']` and
:math:`\sigma_{xy}=G\sin(kX)(\phi''+k^2\phi)`. The surface displacement is
:math:`\xi(X)=U_y(X,0)=\sum_n\xi_n\cos k_nX` with :math:`\xi_n=-k\phi(0)`. Four conditions fix the
mode: :math:`\phi(-H)=\phi'(-H)=0` (clamped), :math:`\phi''(0)+k^2\phi(0)=0` (no surface shear) and the
normal balance of a surface element with constant tension :math:`\gamma_s` under the upward load
:math:`f` (force per length), :math:`\sigma_{yy}=f+\gamma_s\xi''`, i.e. per mode

.. math:: G[(\phi'''-k^2\phi')/k-2k\phi'](0)=f_n-\gamma_s k^2\xi_n .

The 4x4 system is solved numerically for every mode (``np.linalg.solve``, vectorised). Because
:math:`\cosh kH` overflows for :math:`kH>710` and the cosh/sinh basis cancels catastrophically long
before, two bounded bases are used (both span the same solution space; only the round-off differs):

* :math:`kH\ge 1`: :math:`e^{kY},\ kY e^{kY},\ e^{-k(Y+H)},\ k(Y+H)e^{-k(Y+H)}` -- all :math:`\le 1`
  on the layer, condition number ~5 for every :math:`kH`, so :math:`k` up to 1e5 and beyond is exact
  (the last two simply underflow to 0: the half-space limit).
* :math:`kH<1`: the fundamental solutions :math:`F_i(s)`, :math:`s=k(Y+H)`, with
  :math:`F_i^{(j)}(0)=\delta_{ij}`, summed as Taylor series. The clamped rows are then unit rows (a0=a1=0
  exactly), and the surface values :math:`F_2\approx s^2/2`, :math:`F_3\approx s^3/6` carry no
  cancellation, so the thin-layer compliance :math:`\propto(kH)^3` keeps full relative accuracy (the
  exponential basis loses ~1e-7 at :math:`kH=10^{-3}`, ~1e-5 at 1e-4).

Known limits the tests check: half-space :math:`\xi_n/f_n=1/(2Gk+\gamma_s k^2)`; thin layer
:math:`\xi_n/f_n\to H^3k^2/(3G)` (lubrication: Poiseuille-like flux with clamped bottom, free-slip top);
in general (Style et al.'s incompressible-layer kernel)
:math:`\xi_n/f_n=1/(1/c_0+\gamma_s k^2)`, :math:`c_0=(\sinh 2kH-2kH)/(2Gk[\cosh 2kH+1+2(kH)^2])`.

Drop load. Contact lines at :math:`X=\pm R` pull up with :math:`\gamma_{LV}\sin\theta` each; the Laplace
pressure :math:`\Delta P=\gamma_{LV}\sin\theta/R` pushes down on :math:`|X|<R`, so the net force is zero
and :math:`f_n=(2/W)[2\gamma_{LV}\sin\theta\cos k_nR-2\Delta P\sin(k_nR)/k_n]`. The :math:`n=0` mode is a
uniform pressure that an incompressible, laterally confined layer carries with no displacement; a nonzero
net force would signal an inconsistent load, so it raises ``ValueError``. By default
(``surface_pull=None``) the horizontal contact-line force :math:`\gamma_{LV}\cos\theta` is ignored
and the oracle is exact only for :math:`\theta=90^\circ`; with ``surface_pull`` a number (issue 14)
the contact lines also carry the outward horizontal force ``surface_pull`` minus
:math:`\gamma_{LV}\cos\theta` (``surface_pull`` = :math:`\Upsilon_{SV}-\Upsilon_{SL}`, the jump of the
solid's surface stress, eq:surftens), acting through the 2x2 compliance below.

Compressible layers (issue 14): ``surface_compliance`` solves the Navier equations per mode as a
first-order system in the depth (its docstring), for :math:`0\le\nu\le1/2`, and gives the 2x2 matrix
between the (normal, tangential) surface tractions and the (vertical, horizontal) surface
displacements; ``LinearLayer(poisson=...)`` and ``LinearCylinder(poisson=...)`` use it (the Fourier
and the Fourier-Bessel modes share it). At :math:`\nu=1/2` the stream function below stays the
vertical compliance, and the new one agrees with it to round-off.

Convergence. :math:`\xi_n\sim f_n/(2Gk_n)` for :math:`\gamma_s=0`: the series diverges logarithmically at
:math:`X=\pm R` (the 2D point-force displacement :math:`-F\ln|X\mp R|/(2\pi G)` -- physics, not a bug;
each doubling of ``n_modes`` adds :math:`\gamma_{LV}\sin\theta\ln 2/(2\pi G)` there). With
:math:`\gamma_s>0`, :math:`\xi_n\sim f_n/(\gamma_s k_n^2)` and the series converges uniformly like
:math:`1/N`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from softwet.errors import ParameterError

__all__ = ["LinearLayer", "LinearCylinder", "drop_surface_displacement", "surface_compliance",
           "cosine_load_coefficients", "sine_load_coefficients", "bessel_load_coefficients",
           "bessel_tangential_coefficients"]

_KH_SWITCH = 1.0  # below: Taylor-series fundamental basis; above: bounded exponentials
_N_TAYLOR = 32  # s <= 1: the truncated terms are < 1 / 32! ~ 4e-36
_CLAMP_ROW_SCALE = 10.0  # makes the clamped rows the LU pivots, so a0 = a1 = 0 exactly (kH < 1)
_CHUNK = 2_000_000  # entries of the cos(k X) block summed at once (16 MB)


def _taylor_table(n_terms: int) -> np.ndarray:
    """d^m F_i / ds^m at s = 0, m < n_terms + 3, from F'''' = 2 F'' - F; row i is F_i."""
    d = np.zeros((4, n_terms + 4))
    d[:, :4] = np.eye(4)
    for m in range(n_terms):
        d[:, m + 4] = 2.0 * d[:, m + 2] - d[:, m]
    return d


_TAYLOR = _taylor_table(_N_TAYLOR)
_INV_FACT = np.array([1.0 / math.factorial(m) for m in range(_N_TAYLOR)])


def _fundamental(s: np.ndarray, order: int) -> np.ndarray:
    """d^order F_i/ds^order at s (shape (..., 4)); exact for 0 <= s <= 1 without cancellation."""
    powers = s[..., None] ** np.arange(_N_TAYLOR) * _INV_FACT  # (..., m)
    return powers @ _TAYLOR[:, order : order + _N_TAYLOR].T


def _exponential(eta: np.ndarray, h: np.ndarray, order: int) -> np.ndarray:
    """d^order/deta^order of e^eta, eta e^eta, e^-s, s e^-s (s = eta + h); all bounded on the layer."""
    s = eta + h
    e_up, e_dn, sign = np.exp(eta), np.exp(-s), (-1.0) ** order
    return np.stack([e_up, (eta + order) * e_up, sign * e_dn, sign * (s - order) * e_dn], axis=-1)


def _basis(kY: np.ndarray, h: np.ndarray, order: int) -> np.ndarray:
    """Dimensionless basis derivatives (d/d(kY))^order at kY for layers of thickness h = kH."""
    kY, h = np.broadcast_arrays(np.asarray(kY, float), np.asarray(h, float))
    out = np.empty(kY.shape + (4,))
    thin = h < _KH_SWITCH
    out[thin] = _fundamental(kY[thin] + h[thin], order)
    out[~thin] = _exponential(kY[~thin], h[~thin], order)
    return out


def _series(mode: Any, X: np.ndarray, k: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """sum_n coef_n mode(k_n X) at the points X (shape kept), in blocks of _CHUNK entries."""
    flat = X.ravel()
    out = np.empty(flat.size)
    step = max(1, _CHUNK // k.size)
    for i in range(0, flat.size, step):
        out[i : i + step] = mode(np.outer(flat[i : i + step], k)) @ coef
    return out.reshape(X.shape)


def cosine_load_coefficients(
    k: np.ndarray, width: float, R: float, point_force: float, pressure: float
) -> np.ndarray:
    """Cosine coefficients of two upward point forces at +-R and a downward pressure on |X| < R.

    Raises ``ValueError`` if the net force 2 F - 2 R P is not zero (relative 1e-12): the n = 0 mode
    would be absorbed by a uniform pressure without displacement, hiding an unbalanced load.
    """
    net, scale = 2.0 * point_force - 2.0 * R * pressure, 2.0 * abs(point_force) + 2.0 * R * abs(pressure)
    if abs(net) > 1e-12 * scale:
        raise ValueError(f"net vertical load {net!r} is not zero (relative 1e-12 of {scale!r})")
    k = np.asarray(k, float)
    return (2.0 / width) * (2.0 * point_force * np.cos(k * R) - 2.0 * pressure * np.sin(k * R) / k)


def _positive(name: str, value: float, strict: bool = True) -> float:
    """Finite positive (or non-negative) float, else a ParameterError naming the parameter."""
    ok = isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)
    if not ok or (value <= 0 if strict else value < 0):
        raise ParameterError(name, value, "a finite number " + ("> 0" if strict else ">= 0"))
    return float(value)


def sine_load_coefficients(k: np.ndarray, width: float, R: float, force: float) -> np.ndarray:
    """Sine coefficients of the horizontal point forces +force at X = R and -force at X = -R
    (both outward for force > 0): (2/W) 2 force sin(k R)."""
    return (2.0 / width) * 2.0 * force * np.sin(np.asarray(k, float) * R)


def _poisson(value: float) -> float:
    """A Poisson ratio 0 <= nu <= 1/2, else a ParameterError naming ``poisson``."""
    ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
    if not ok or not 0.0 <= value <= 0.5:
        raise ParameterError("poisson", value, "a finite number 0 <= poisson <= 0.5")
    return float(value)


# -- the compressible layer: the 2x2 surface compliance of one mode ----------------------------
def _state_matrix(nu: float) -> np.ndarray:
    """A of z' = A z, z = (G k U, G k V, S, N) as functions of kY (``surface_compliance``):
    bounded for 0 <= nu <= 1/2, Stokes' at nu = 1/2."""
    c = 1.0 - nu
    return np.array([[0.0, 1.0, 1.0, 0.0],
                     [-nu / c, 0.0, 0.0, (1.0 - 2.0 * nu) / (2.0 * c)],
                     [2.0 / c, 0.0, 0.0, nu / c],
                     [0.0, 0.0, -1.0, 0.0]])


def _eigen_basis(nu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """v1, v2, w1, w2 with (A - 1) v1 = 0, (A - 1) v2 = v1, (A + 1) w1 = 0, (A + 1) w2 = w1
    (each double eigenvalue +-1 of A has one eigenvector); independent for every nu."""
    return (np.array([-1.0, 1.0, -2.0, 2.0]), np.array([2 * nu - 2, 2 * nu - 1, -2.0, 0.0]),
            np.array([-1.0, -1.0, 2.0, 2.0]), np.array([2 - 2 * nu, 2 * nu - 1, -2.0, 0.0]))


def _exp_taylor(A: np.ndarray, h: np.ndarray) -> np.ndarray:
    """exp(A h) for 0 <= h < 1 (shape (n, 4, 4)) by its Taylor series: |A|_2 <= 4.24 (at
    nu = 1/2), so the truncated terms are below 4.24^32 / 32! ~ 4e-16; the lowest-order term of
    each entry is computed directly, without cancellation, so the thin-layer compliances keep
    their relative accuracy."""
    powers = np.empty((_N_TAYLOR, 4, 4))
    powers[0] = np.eye(4)
    for m in range(1, _N_TAYLOR):
        powers[m] = powers[m - 1] @ A / m
    return np.einsum("nm,mij->nij", h[:, None] ** np.arange(_N_TAYLOR), powers)


def surface_compliance(k: npt.ArrayLike, G: float, depth: float, poisson: float = 0.5,
                       gamma_s: float = 0.0) -> np.ndarray:
    r"""Per-mode surface compliance of a compressible layer clamped at Y = -H, shape
    k.shape + (2, 2): [[xi/f, xi/tau], [U/f, U/tau]] (the 2x2 of issue 14).

    Mode: :math:`u_x=U(Y)\sin kX`, :math:`u_y=V(Y)\cos kX`. Around an axis,
    :math:`u_r=U(z)J_1(kr)`, :math:`u_z=V(z)J_0(kr)` gives the same depth problem:
    :math:`\nabla\cdot u=(kU+V')J_0` (as :math:`(kU+V')\cos kX`), the vector Laplacian gives
    :math:`(U''-k^2U)J_1` and :math:`(V''-k^2V)J_0` by Bessel's equations of orders 1 and 0,
    :math:`\partial_r J_0(kr)=-kJ_1`, and :math:`\sigma_{rz}=G(U'-kV)J_1`,
    :math:`\sigma_{zz}=[\lambda(kU+V')+2GV']J_0` are the plane ones with sin, cos -> J_1, J_0;
    so one compliance serves the Fourier and the Fourier-Bessel series (checked symbolically
    when this was written). The surface load is :math:`\sigma_{yy}=(f-\gamma_sk^2\xi)\cos kX`
    (upward normal traction f, constant tension gamma_s) and :math:`\sigma_{xy}=\tau\sin kX`
    (tangential traction along +X); the surface displacements are :math:`\xi=V(0)` and U(0).

    Navier, :math:`G\nabla^2u+(\lambda+G)\nabla\nabla\cdot u=0`, as a first-order system in
    :math:`\eta=kY` for :math:`z=(GkU,GkV,S,N)` with the shear :math:`S=G(U'-kV)` and the
    normal stress :math:`N=\lambda(kU+V')+2GV'`, using :math:`\lambda/G=2\nu/(1-2\nu)`:
    :math:`(GkU)'=S+GkV`, :math:`(GkV)'=[(1-2\nu)N/2-\nu\,GkU]/(1-\nu)`,
    :math:`S'=[2GkU+\nu N]/(1-\nu)` (x balance: :math:`S_Y=k\sigma_{xx}`) and :math:`N'=-S`
    (y balance). A has the double eigenvalues +-1 (solutions :math:`(a+b\eta)e^{\pm\eta}`) and
    no entry singular at nu = 1/2, where it is Stokes' (the compliance is ``LinearLayer``'s).

    Bases (both span the solutions; only the round-off differs), as for the incompressible
    layer: kH >= 1: :math:`e^{\eta}v_1`, :math:`e^{\eta}(v_2+\eta v_1)`,
    :math:`e^{-(\eta+h)}w_1`, :math:`e^{-(\eta+h)}(w_2+(\eta+h)w_1)` with the generalised
    eigenvectors of A, all bounded on the layer (the last two underflow to the half-space at
    large kH), and four conditions: U = V = 0 at the bottom, S(0) = tau,
    N(0) + gamma_s k^2 V(0) = f. kH < 1: z(0) = exp(A kH) z(-H) with z(-H) = (0, 0, S_b, N_b)
    (clamped exactly), the exponential by its Taylor series, and the two surface conditions.

    Limits (tests/macro/test_compressible.py): nu = 1/2 is Style et al.'s c_0 with the
    tension (``LinearLayer``); the half-space, with :math:`g=\gamma_sk/G`,
    :math:`\xi/f=(1-\nu)/(Gk(1+g(1-\nu)))`, :math:`\xi/\tau=U/f=(1-2\nu)/(2Gk(1+g(1-\nu)))`,
    :math:`U/\tau=[1-\nu+g(3-4\nu)/4]/(Gk(1+g(1-\nu)))`, at gamma_s = 0 the Fourier
    transforms of Flamant's (Boussinesq) and Cerruti's line loads; reciprocity (the matrix is
    symmetric); the thin layer, :math:`\xi/f\to H(1-2\nu)/(2G(1-\nu))` (uniaxial strain) and
    :math:`U/\tau\to H/G` (simple shear).
    """
    k_arr = np.asarray(k, float)
    shape = k_arr.shape
    k_arr = k_arr.ravel()
    if k_arr.size == 0 or not np.all(np.isfinite(k_arr) & (k_arr > 0)):
        raise ParameterError("k", k, "finite wavenumbers > 0")
    G, depth = _positive("G", G), _positive("depth", depth)
    gamma_s, nu = _positive("gamma_s", gamma_s, strict=False), _poisson(poisson)
    A = _state_matrix(nu)
    v1, v2, w1, w2 = _eigen_basis(nu)
    h = k_arr * depth
    g = gamma_s * k_arr / G
    out = np.empty((k_arr.size, 2, 2))
    unit = np.array([[0.0, 1.0], [1.0, 0.0]])   # columns: unit f, unit tau; rows: S, N + g V
    thin = h < _KH_SWITCH
    if np.any(thin):
        Q = _exp_taylor(A, h[thin])[:, :, 2:]          # z(0) per unit (S_b, N_b)
        top = np.stack([Q[:, 2], Q[:, 3] + g[thin, None] * Q[:, 1]], axis=1)
        z0 = Q[:, :2] @ np.linalg.solve(top, np.broadcast_to(unit, top.shape))
        out[thin] = z0[:, ::-1]                         # rows (GkV, GkU): xi, U
    thick = ~thin
    if np.any(thick):
        n = int(thick.sum())
        hk, e_h = h[thick, None], np.exp(-h[thick, None])
        const = [np.broadcast_to(v, (n, 4)) for v in (v1, v2, w1, w2)]
        bottom = np.stack([e_h * v1, e_h * (v2 - hk * v1), const[2], const[3]], axis=-1)
        surface = np.stack([const[0], const[1], e_h * w1, e_h * (w2 + hk * w1)], axis=-1)
        M = np.stack([bottom[:, 0], bottom[:, 1], surface[:, 2],
                      surface[:, 3] + g[thick, None] * surface[:, 1]], axis=1)
        b = np.zeros((n, 4, 2))
        b[:, 2:] = unit
        z0 = surface[:, :2] @ np.linalg.solve(M, b)
        out[thick] = z0[:, ::-1]
    return (out / (G * k_arr)[:, None, None]).reshape(shape + (2, 2))


def _horizontal(surface_pull: float | None, gamma_LV: float, theta_deg: float) -> float:
    """The outward horizontal force at the contact line X = +R: the jump of the solid's surface
    stress ``surface_pull`` minus the liquid's gamma_LV cos theta; 0 if ``surface_pull`` is None
    (vertical loads only)."""
    if surface_pull is None:
        return 0.0
    ok = isinstance(surface_pull, (int, float, np.floating, np.integer))
    if not ok or isinstance(surface_pull, bool) or not math.isfinite(surface_pull):
        raise ParameterError("surface_pull", surface_pull, "a finite number or None")
    return float(surface_pull) - gamma_LV * math.cos(math.radians(theta_deg))


@dataclass(frozen=True)
class LinearLayer:
    """Linear-elastic layer, clamped below, sliding sides, surface tension gamma_s; incompressible
    (``poisson`` = 1/2, the stream function of the module docstring) or compressible (the 2x2
    compliance of ``surface_compliance``)."""

    G: float
    width: float
    depth: float
    gamma_s: float = 0.0
    poisson: float = 0.5

    def __post_init__(self) -> None:
        """Reject unphysical layers up front so every method can trust its fields."""
        _positive("G", self.G)
        _positive("width", self.width)
        _positive("depth", self.depth)
        _positive("gamma_s", self.gamma_s, strict=False)
        _poisson(self.poisson)

    # -- one Fourier mode -----------------------------------------------------------------------------
    def _solve(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Dimensionless coefficients a (phi = f/(G k^2) sum a_i b_i(kY)) and surface basis values.

        Returns ``a`` (n, 4) for f_n = 1 and ``top`` (4 orders, n, 4) = d^j b_i/d(kY)^j at Y = 0.
        """
        k = np.asarray(k, float).ravel()
        if k.size == 0 or not np.all(np.isfinite(k) & (k > 0)):
            raise ParameterError("k", k, "finite wavenumbers > 0")
        if self.poisson != 0.5:   # the stream function is the incompressible layer's
            raise ParameterError("poisson", self.poisson, "0.5 for the stream-function mode",
                                 "a compressible layer's modes are surface_compliance's")
        h = k * self.depth
        g = self.gamma_s * k / self.G  # elastocapillary number of the mode
        bot = [_basis(-h, h, j) for j in (0, 1)]
        top = np.stack([_basis(np.zeros_like(h), h, j) for j in range(4)])
        M = np.empty((k.size, 4, 4))
        M[:, 0] = _CLAMP_ROW_SCALE * bot[0]  # phi(-H) = 0
        M[:, 1] = _CLAMP_ROW_SCALE * bot[1]  # phi'(-H) = 0
        M[:, 2] = top[2] + top[0]  # phi''(0) + k^2 phi(0) = 0: no surface shear
        # G[(phi''' - k^2 phi')/k - 2 k phi'] - gamma_s k^3 phi = f, divided by G k^2 (1 + g)
        M[:, 3] = (top[3] - 3.0 * top[1] - g[:, None] * top[0]) / (1.0 + g[:, None])
        rhs = np.zeros((k.size, 4, 1))
        rhs[:, 3, 0] = 1.0 / (1.0 + g)
        return np.linalg.solve(M, rhs)[..., 0], top

    def mode_response(self, k: npt.ArrayLike) -> np.ndarray:
        """xi_n / f_n for wavenumbers k > 0 (the surface compliance of each mode; > 0: up is up);
        the stream function when incompressible, else ``compliance``'s normal entry."""
        if self.poisson != 0.5:
            return self.compliance(k)[..., 0, 0]
        shape = np.shape(k)
        a, top = self._solve(np.asarray(k, float))
        kk = np.asarray(k, float).ravel()
        return (-np.einsum("ni,ni->n", a, top[0]) / (self.G * kk)).reshape(shape)

    def compliance(self, k: npt.ArrayLike) -> np.ndarray:
        """[[xi/f, xi/tau], [U/f, U/tau]] per mode (``surface_compliance``, any poisson)."""
        return surface_compliance(k, self.G, self.depth, self.poisson, self.gamma_s)

    def mode_phi(self, k: float, Y: npt.ArrayLike, f_n: float = 1.0) -> np.ndarray:
        """phi, phi', phi'', phi''' (axis 0) of the solved mode k at depths Y, to check the BCs."""
        Y = np.asarray(Y, float)
        a, _ = self._solve(np.array([k], float))
        h = np.full(Y.shape, float(k) * self.depth)
        scale = f_n / (self.G * float(k) ** 2)
        return np.stack([scale * float(k) ** j * (_basis(k * Y, h, j) @ a[0]) for j in range(4)])

    def mode_coefficients(
        self, k: npt.ArrayLike, f_n: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of phi = (A + B Y) cosh kY + (C + D Y) sinh kY, from the surface Cauchy data.

        At Y = 0: phi = A, phi' = B + k C, phi'' = k^2 A + 2 k D, phi''' = 3 k^2 B + k^3 C. The
        coefficients are finite for every k; evaluating them at depth overflows only for kH > 710.
        """
        shape = np.shape(k)
        kk = np.asarray(k, float).ravel()
        a, top = self._solve(kk)
        p0, p1, p2, p3 = (f_n / (self.G * kk**2) * kk**j * np.einsum("ni,ni->n", a, top[j])
                          for j in range(4))
        A = p0
        B = (p3 - kk**2 * p1) / (2.0 * kk**2)
        C = (p1 - B) / kk
        D = (p2 - kk**2 * A) / (2.0 * kk)
        return tuple(x.reshape(shape) for x in (A, B, C, D))  # type: ignore[return-value]

    # -- the drop ---------------------------------------------------------------------------------------
    def _check_drop(self, R: float, gamma_LV: float, theta_deg: float, n_modes: int) -> None:
        """Validate the drop parameters against this layer."""
        R = _positive("R", R)
        if R >= self.width / 2:
            raise ParameterError("R", R, f"0 < R < width/2 = {self.width / 2!r}", "contact lines inside")
        _positive("gamma_LV", gamma_LV, strict=False)
        if not (isinstance(theta_deg, (int, float, np.number)) and 0.0 <= theta_deg <= 180.0):
            raise ParameterError("theta_deg", theta_deg, "0 <= theta_deg <= 180")
        if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
            raise ParameterError("n_modes", n_modes, "an integer >= 1")

    def drop_coefficients(
        self, R: float, gamma_LV: float = 1.0, theta_deg: float = 90.0, n_modes: int = 20000
    ) -> tuple[np.ndarray, np.ndarray]:
        """(k_n, f_n) for n = 1..n_modes: the cosine coefficients of the vertical drop load."""
        self._check_drop(R, gamma_LV, theta_deg, n_modes)
        k = 2.0 * np.pi * np.arange(1, n_modes + 1) / self.width
        force = gamma_LV * math.sin(math.radians(theta_deg))
        return k, cosine_load_coefficients(k, self.width, R, force, force / R)

    def tangential_coefficients(self, R: float, gamma_LV: float = 1.0, theta_deg: float = 90.0,
                                n_modes: int = 20000, surface_pull: float | None = None
                                ) -> tuple[np.ndarray, np.ndarray]:
        """(k_n, tau_n): sine coefficients of the horizontal contact-line forces, outward at
        X = +R (mirrored at -R): the solid's pull ``surface_pull`` (Upsilon_SV - Upsilon_SL,
        the jump of the surface stress, eq:surftens) minus the liquid's gamma_LV cos theta;
        ``surface_pull`` None: no horizontal load (tau_n = 0, the oracle before issue 14)."""
        self._check_drop(R, gamma_LV, theta_deg, n_modes)
        k = 2.0 * np.pi * np.arange(1, n_modes + 1) / self.width
        return k, sine_load_coefficients(k, self.width, R,
                                         _horizontal(surface_pull, gamma_LV, theta_deg))

    def _modes(self, R: float, gamma_LV: float, theta_deg: float, n_modes: int,
               surface_pull: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k_n and the surface displacements (xi_n, U_n) of the drop's vertical and horizontal
        loads; at nu = 1/2 without a horizontal load xi_n is the stream function's alone."""
        k, f = self.drop_coefficients(R, gamma_LV, theta_deg, n_modes)
        _, tau = self.tangential_coefficients(R, gamma_LV, theta_deg, n_modes, surface_pull)
        C = self.compliance(k)
        return k, self.mode_response(k) * f + C[:, 0, 1] * tau, C[:, 1, 0] * f + C[:, 1, 1] * tau

    def _points(self, X: npt.ArrayLike) -> np.ndarray:
        X = np.asarray(X, float)
        if not np.all(np.isfinite(X)) or np.any(np.abs(X) > self.width / 2 * (1 + 1e-12)):
            raise ParameterError("X", X, f"finite values in [-W/2, W/2] = +-{self.width / 2!r}")
        return X

    def surface_displacement(
        self,
        X: npt.ArrayLike,
        R: float,
        gamma_LV: float = 1.0,
        theta_deg: float = 90.0,
        n_modes: int = 20000,
        surface_pull: float | None = None,
    ) -> np.ndarray:
        """xi(X) = sum_n xi_n cos(k_n X) for the drop load (X in [-W/2, W/2], shape kept): the
        vertical loads, and with ``surface_pull`` a number the horizontal ones
        (``tangential_coefficients``) through the cross-compliance; None: the vertical loads
        alone (the oracle before issue 14, exact at theta = 90 deg without a solid pull)."""
        X = self._points(X)
        if surface_pull is None:
            k, f = self.drop_coefficients(R, gamma_LV, theta_deg, n_modes)
            return _series(np.cos, X, k, self.mode_response(k) * f)
        k, xi, _ = self._modes(R, gamma_LV, theta_deg, n_modes, surface_pull)
        return _series(np.cos, X, k, xi)

    def horizontal_displacement(self, X: npt.ArrayLike, R: float, gamma_LV: float = 1.0,
                                theta_deg: float = 90.0, n_modes: int = 20000,
                                surface_pull: float | None = None) -> np.ndarray:
        """u_x(X) = sum_n U_n sin(k_n X) at the surface (it diverges logarithmically at the
        contact lines when they carry a horizontal force: no surface elasticity is modelled)."""
        X = self._points(X)
        k, _, U = self._modes(R, gamma_LV, theta_deg, n_modes, surface_pull)
        return _series(np.sin, X, k, U)


def drop_surface_displacement(
    X: npt.ArrayLike,
    *,
    G: float,
    width: float,
    depth: float,
    R: float,
    gamma_s: float,
    gamma_LV: float = 1.0,
    theta_deg: float = 90.0,
    n_modes: int = 20000,
    poisson: float = 0.5,
    surface_pull: float | None = None,
) -> np.ndarray:
    """Convenience wrapper: the linear surface displacement xi(X) of a layer under a 2D drop."""
    layer = LinearLayer(G=G, width=width, depth=depth, gamma_s=gamma_s, poisson=poisson)
    return layer.surface_displacement(X, R, gamma_LV=gamma_LV, theta_deg=theta_deg, n_modes=n_modes,
                                      surface_pull=surface_pull)


# -- the axisymmetric drop on a finite cylinder (issue 13) ---------------------------------------------
def bessel_load_coefficients(k: np.ndarray, radius: float, R: float, line_force: float,
                             pressure: float) -> np.ndarray:
    """Fourier-Bessel coefficients (modes J0(k r) with J1(k radius) = 0) of an upward line force
    on the circle r = R and a downward pressure on r < R. Raises ``ValueError`` for a net force
    (as ``cosine_load_coefficients``): the uniform mode would hide it."""
    from scipy.special import j0, j1

    net = 2 * math.pi * R * line_force - math.pi * R**2 * pressure
    scale = 2 * math.pi * R * abs(line_force) + math.pi * R**2 * abs(pressure)
    if abs(net) > 1e-12 * scale:
        raise ValueError(f"net vertical load {net!r} is not zero (relative 1e-12 of {scale!r})")
    k = np.asarray(k, float)
    weight = radius**2 * j0(k * radius) ** 2 / 2   # int_0^W J0(k r)^2 r dr where J1(k W) = 0
    return (line_force * R * j0(k * R) - pressure * R * j1(k * R) / k) / weight


def bessel_tangential_coefficients(k: np.ndarray, radius: float, R: float,
                                   line_force: float) -> np.ndarray:
    """Fourier-Bessel coefficients (modes J1(k r) with J1(k radius) = 0) of an outward radial
    line force on the circle r = R: line_force R J1(k R) / (radius^2 J0(k radius)^2 / 2), the
    weight int_0^W J1(k r)^2 r dr = W^2 J1'(k W)^2 / 2 and J1' = J0 at the zeros of J1."""
    from scipy.special import j0, j1

    k = np.asarray(k, float)
    return line_force * R * j1(k * R) / (radius**2 * j0(k * radius) ** 2 / 2)


@dataclass(frozen=True)
class LinearCylinder:
    r"""Incompressible linear-elastic cylinder :math:`r\in[0,W]`, :math:`z\in[-H,0]` (W = radius,
    H = depth), clamped below, its wall sliding (:math:`u_r=0`, :math:`\sigma_{rz}=0` at r = W),
    surface tension gamma_s, under an axisymmetric drop: the oracle of the axisymmetric model.

    With the Stokes stream function :math:`\psi=rJ_1(kr)\phi(z)`: :math:`u_r=-J_1(kr)\phi'`,
    :math:`u_z=kJ_0(kr)\phi` (incompressible by construction) and
    :math:`E^2(rJ_1\phi)=rJ_1(\phi''-k^2\phi)`, so :math:`E^4\psi=0` is the plane mode's ODE
    :math:`(d^2/dz^2-k^2)^2\phi=0`. The momentum balance gives :math:`P=GJ_0(\phi'''-k^2\phi')/k`,
    hence :math:`\sigma_{rz}=-GJ_1(\phi''+k^2\phi)` and
    :math:`\sigma_{zz}=GJ_0[2k\phi'-(\phi'''-k^2\phi')/k]`; :math:`J_0(kr)` is an eigenfunction of
    the axisymmetric surface Laplacian with eigenvalue :math:`-k^2`. These are the plane mode's
    conditions with :math:`\phi\to-\phi`, so each Fourier-Bessel mode :math:`\xi_nJ_0(k_nr)` has
    the plane compliance :math:`\xi_n/f_n` (``LinearLayer.mode_response``), and the wall
    conditions hold for :math:`J_1(k_nW)=0`.

    The drop: a line force :math:`F=\gamma_{LV}\sin\theta` per unit length of the circle r = R and
    the spherical cap's Laplace pressure :math:`P=2\gamma_{LV}\sin\theta/R` on r < R. The net force
    :math:`2\pi RF-\pi R^2P` is zero and the k = 0 mode (a uniform pressure) carries no
    displacement; :math:`f_n=[FRJ_0(k_nR)-PRJ_1(k_nR)/k_n]/(W^2J_0(k_nW)^2/2)` (a Dini series).

    Compressible (``poisson`` < 1/2, issue 14): :math:`u_r=U(z)J_1(kr)`, :math:`u_z=V(z)J_0(kr)`
    share the plane mode's depth problem (``surface_compliance``), so the 2x2 compliance of the
    plane serves here too; the horizontal loads, the outward radial line force ``surface_pull``
    minus the liquid's :math:`\gamma_{LV}\cos\theta` per unit length of the circle, are a
    series in :math:`J_1(k_nr)` (``bessel_tangential_coefficients``; :math:`J_1(k_nW)=0` is the
    wall's :math:`u_r=0`, :math:`\sigma_{rz}=0`).
    """

    G: float
    radius: float
    depth: float
    gamma_s: float = 0.0
    poisson: float = 0.5

    def __post_init__(self) -> None:
        _positive("radius", self.radius)
        self._layer()   # validates G, depth and gamma_s

    def _layer(self) -> LinearLayer:
        """The plane layer whose modes these are (its width plays no part in them)."""
        return LinearLayer(self.G, 2 * self.radius, self.depth, self.gamma_s, self.poisson)

    def mode_response(self, k: npt.ArrayLike) -> np.ndarray:
        """xi_n / f_n: the plane compliance (the modes share their depth problem)."""
        return self._layer().mode_response(k)

    def drop_coefficients(self, R: float, gamma_LV: float = 1.0, theta_deg: float = 90.0,
                          n_modes: int = 20000) -> tuple[np.ndarray, np.ndarray]:
        """(k_n, f_n), n = 1..n_modes: the Fourier-Bessel coefficients of the vertical load."""
        from scipy.special import jn_zeros

        self._layer()._check_drop(R, gamma_LV, theta_deg, n_modes)
        if R >= self.radius:
            raise ParameterError("R", R, f"0 < R < radius = {self.radius!r}", "the contact line "
                                 "inside the cylinder")
        k = jn_zeros(1, n_modes) / self.radius
        F = gamma_LV * math.sin(math.radians(theta_deg))
        return k, bessel_load_coefficients(k, self.radius, R, F, 2 * F / R)

    def tangential_coefficients(self, R: float, gamma_LV: float = 1.0, theta_deg: float = 90.0,
                                n_modes: int = 20000, surface_pull: float | None = None
                                ) -> tuple[np.ndarray, np.ndarray]:
        """(k_n, tau_n): the J1 coefficients of the outward radial line force on r = R,
        ``surface_pull`` (Upsilon_SV - Upsilon_SL) minus gamma_LV cos theta (None: none)."""
        k, _ = self.drop_coefficients(R, gamma_LV, theta_deg, n_modes)
        return k, bessel_tangential_coefficients(k, self.radius, R,
                                                 _horizontal(surface_pull, gamma_LV, theta_deg))

    def _modes(self, R: float, gamma_LV: float, theta_deg: float, n_modes: int,
               surface_pull: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k_n and the surface displacements (xi_n, U_n), as LinearLayer._modes."""
        k, f = self.drop_coefficients(R, gamma_LV, theta_deg, n_modes)
        _, tau = self.tangential_coefficients(R, gamma_LV, theta_deg, n_modes, surface_pull)
        C = self._layer().compliance(k)
        return k, self.mode_response(k) * f + C[:, 0, 1] * tau, C[:, 1, 0] * f + C[:, 1, 1] * tau

    def _points(self, r: npt.ArrayLike) -> np.ndarray:
        r = np.asarray(r, float)
        if not np.all(np.isfinite(r)) or np.any(r < 0) or np.any(r > self.radius * (1 + 1e-12)):
            raise ParameterError("r", r, f"finite values in [0, radius] = [0, {self.radius!r}]")
        return r

    def surface_displacement(self, r: npt.ArrayLike, R: float, gamma_LV: float = 1.0,
                             theta_deg: float = 90.0, n_modes: int = 20000,
                             surface_pull: float | None = None) -> np.ndarray:
        """xi(r) = sum_n xi_n J0(k_n r) for r in [0, radius] (shape kept)."""
        from scipy.special import j0

        r = self._points(r)
        if surface_pull is None:   # the vertical loads alone, as LinearLayer
            k, f = self.drop_coefficients(R, gamma_LV, theta_deg, n_modes)
            return _series(j0, r, k, self.mode_response(k) * f)
        k, xi, _ = self._modes(R, gamma_LV, theta_deg, n_modes, surface_pull)
        return _series(j0, r, k, xi)

    def horizontal_displacement(self, r: npt.ArrayLike, R: float, gamma_LV: float = 1.0,
                                theta_deg: float = 90.0, n_modes: int = 20000,
                                surface_pull: float | None = None) -> np.ndarray:
        """u_r(r) = sum_n U_n J1(k_n r) at the surface."""
        from scipy.special import j1

        r = self._points(r)
        k, _, U = self._modes(R, gamma_LV, theta_deg, n_modes, surface_pull)
        return _series(j1, r, k, U)
