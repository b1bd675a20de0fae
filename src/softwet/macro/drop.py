"""The drop's free surface with gravity: (theta_L, r, Bo) -> pressure, apex height, volume.

With a Bond number Bo = rho g R^2 / gamma_LV (R = 1, the length unit) the liquid surface is no
circular cap: it solves the Young-Laplace equation with hydrostatic pressure (docs/macro.md,
"Gravity"; the paper's eq:work has the uniform Delta P of Bo = 0),

    gamma_LV kappa = p_a + rho g z,     z the depth below the apex, p_a the apex pressure,

between the two contact points at half-width r, where it meets the horizontal at theta_L. In
the tangent angle psi (0 at the apex, theta_L at the contact line) the surface is

    dx/dpsi = sigma cos psi,  dz/dpsi = sigma sin psi,   sigma = ds/dpsi,
    1 / sigma + (c - 1) sin(psi) / x = (p_a + rho g z) / gamma_LV   (c = 1 plane, 2 axis).

The substrate sees p_cl = p_a + rho g H at the contact-line height (H the apex height above the
contact line), growing by rho g per unit depth below it (the follower load of
softwet.macro.model). The neo-Hookean Newton iteration needs p_cl and its derivatives in theta
and r (``DropShape.dp_dtheta``, ``dp_dr``, exact derivatives of the discrete map by the
implicit function theorem), so that its linearisation stays exact.

Two methods, neither the shooting of the oracle (softwet.analysis.sessile):

* plane: the first integral gamma (1 - cos psi) = p_a z + rho g z^2 / 2 gives
  q(psi) = p_a + rho g z = sqrt(p_a^2 + 2 rho g gamma (1 - cos psi)), so r and the area are
  quadratures in psi (Gauss-Legendre, in psi = a sinh(w) with a = p_a / sqrt(rho g gamma) where
  the apex is flat, i.e. where 1/q varies on the scale a << theta), and p_a is the root of
  r(p_a) = r (Newton);
* axisymmetric: Chebyshev collocation in t = psi / theta of (x, z, sigma) and p_a, solved by
  Newton from the spherical cap (continued in Bo where that is too far) or from the last shape.

At Bo = 0 both give the circular cap of softwet.physics.geometry (tests/macro/test_gravity.py).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from softwet.errors import ConvergenceError, ParameterError

#: Gauss-Legendre nodes of the plane quadratures (converged to round-off up to Bo = 100 with
#: the sinh map; 128 changes p_cl by < 1e-15 relative, tests/macro/test_gravity.py)
PLANE_NODES = 64
#: Chebyshev intervals of the axisymmetric collocation
AXIS_NODES = 48
#: Newton tolerance (relative) of the drop solvers
TOL = 1e-13
#: residual of the axisymmetric collocation at its round-off floor (x, z, sigma ~ r)
AXIS_FLOOR = 1e-12


@dataclass(frozen=True)
class DropShape:
    """The drop's free surface at (theta, r, bond), lengths in R, pressures in gamma_LV / R.

    ``apex_height``: H, the apex above the contact-line height; ``volume``: the liquid above the
    contact-line level (both halves in the plane: an area; around an axis: the volume of
    revolution); ``lv_area``: the liquid-vapour surface (a length in the plane); ``z_moment``:
    int z dV over that liquid (for its potential energy); ``p_cl``: the pressure at the
    contact-line height; ``x``, ``z``: the surface from the apex (x = 0) to the contact line
    (x = r), z the depth below the apex.
    """

    theta: float
    r: float
    bond: float
    geometry: str
    p_apex: float
    p_cl: float
    apex_height: float
    volume: float
    lv_area: float
    z_moment: float
    dp_dtheta: float
    dp_dr: float
    x: np.ndarray = field(repr=False)
    z: np.ndarray = field(repr=False)
    state: np.ndarray | None = field(default=None, repr=False)  # collocation unknowns

    def surface(self, y_cl: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The whole free surface (x, y) from -r to r (plane) or 0 to r (axis, the meridian),
        y the height with the contact line at ``y_cl``."""
        y = y_cl + self.apex_height - self.z
        if self.geometry == "plane":
            return np.concatenate([-self.x[:0:-1], self.x]), np.concatenate([y[:0:-1], y])
        return self.x.copy(), y


def _check(theta: float, r: float, bond: float) -> None:
    if not 0 < theta < math.pi:
        raise ParameterError("theta_L", math.degrees(theta), "0 < theta_L < 180 deg")
    if not r > 0:
        raise ParameterError("r", r, "r > 0")
    if not bond >= 0:
        raise ParameterError("bond", bond, "bond >= 0")


def drop_shape(theta: float, r: float, bond: float, geometry: str = "plane",
               gamma_LV: float = 1.0, start: DropShape | None = None,
               surface: bool = True) -> DropShape:
    """The free surface with contact angle ``theta`` (rad) at half-width ``r`` under gravity
    ``bond`` (rho g R^2 / gamma_LV with R = 1); ``start``: a nearby shape to warm-start the
    axisymmetric collocation; ``surface`` false: the plane drop without its sampled surface x, z
    (inside Newton only the numbers are needed, and the samples cost 100 quadratures). Raises
    ConvergenceError if the shape solver fails."""
    _check(theta, r, bond)
    if geometry == "plane":
        d = _plane(theta, r, bond, surface)
    elif geometry == "axisymmetric":
        d = _axisymmetric(theta, r, bond, start if start is not None and start.state is not None
                          and start.geometry == geometry else None)
    else:
        raise ParameterError("geometry", geometry, "plane or axisymmetric")
    if gamma_LV == 1.0:
        return d
    # the equations are linear in gamma_LV at fixed rho g / gamma_LV: pressures scale with it
    return DropShape(d.theta, d.r, d.bond, d.geometry, gamma_LV * d.p_apex, gamma_LV * d.p_cl,
                     d.apex_height, d.volume, d.lv_area, d.z_moment, gamma_LV * d.dp_dtheta,
                     gamma_LV * d.dp_dr, d.x, d.z, d.state)


# -- plane: quadrature of the first integral ---------------------------------------------------
_GL = np.polynomial.legendre.leggauss(PLANE_NODES)


def _plane_nodes(theta: float, pa: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights in psi on [0, theta]: psi = a sinh(w) where the apex is flat
    (a = pa / sqrt(b) < theta: 1/q has a peak of width a at psi = 0), plain otherwise."""
    t, w = _GL
    a = pa / math.sqrt(b) if b > 0 else math.inf
    if a >= theta:
        return theta * (t + 1) / 2, theta * w / 2
    W = math.asinh(theta / a)
    s = W * (t + 1) / 2
    return a * np.sinh(s), a * np.cosh(s) * W * w / 2


def _plane(theta: float, r: float, b: float, surface: bool = True) -> DropShape:
    """Root of r(p_a) = int_0^theta cos(psi) / q dpsi = r in log p_a, then H, the area and the
    derivatives (implicit function theorem on F(p_a, theta, r) = r(p_a, theta) - r)."""
    # 1 - cos psi is written 2 sin^2(psi / 2): at a flat apex psi ~ 1e-5 and the difference
    # would lose 10 digits (measured: r(p_a) noisy at 1e-10, Newton stalled at Bo = 100)
    pa = math.sin(theta) / r                       # the circle: exact at b = 0
    two_b = 2 * b

    def parts(pa: float) -> tuple[float, float, np.ndarray, np.ndarray, np.ndarray]:
        psi, w = _plane_nodes(theta, pa, b)
        q = np.sqrt(pa * pa + 2 * two_b * np.sin(psi / 2) ** 2)
        c = np.cos(psi)
        return float(w @ (c / q)), float(w @ (pa * c / q**3)), psi, w, q

    for _ in range(60):
        xr, dx_dpa, *_ = parts(pa)
        # Newton in log pa: x(pa) falls like 1/pa, so the step is well scaled from any start
        step = (xr - r) / (pa * dx_dpa)
        pa *= math.exp(max(-2.0, min(2.0, step)))
        if abs(step) < TOL:
            break
    else:
        raise ConvergenceError(f"plane drop shape at theta = {math.degrees(theta):.6g} deg, "
                               f"r = {r:.6g}, Bo = {b:.6g} did not converge", [])
    xr, dx_dpa, psi, w, q = parts(pa)
    q_cl = math.sqrt(pa * pa + 2 * two_b * math.sin(theta / 2) ** 2)

    def zf(qq: np.ndarray | float, ps: np.ndarray | float) -> np.ndarray | float:
        return 4 * np.sin(ps / 2) ** 2 / (qq + pa)   # z = (q - pa) / b, stable as b -> 0

    H = float(zf(q_cl, theta))
    # half area = r H - int z dx (by parts), dx = cos psi / q dpsi, ds = dpsi / q; and
    # int z dA = 2 int_0^H z x dz = 2 (r H^2 / 2 - int z^2 / 2 dx)
    z_q, dx = zf(q, psi), np.cos(psi) / q
    area = 2 * (r * H - float(w @ (z_q * dx)))
    arc = 2 * float(w @ (1 / q))
    z_moment = 2 * (r * H * H / 2 - float(w @ (z_q**2 / 2 * dx)))
    # F = x(pa, theta) - r: F_pa = -dx_dpa, F_theta = cos(theta) / q_cl, F_r = -1
    dpa_dtheta = math.cos(theta) / q_cl / dx_dpa
    dpa_dr = -1.0 / dx_dpa
    dp_dtheta = (pa * dpa_dtheta + b * math.sin(theta)) / q_cl      # p_cl = q(theta)
    dp_dr = pa * dpa_dr / q_cl
    # the surface on a uniform grid in psi, by the same quadrature on [0, psi_k]
    ps = np.linspace(0.0, theta, 101 if surface else 1)
    xs = np.array([_plane_x(p, pa, b) for p in ps])
    zs = zf(np.sqrt(pa * pa + 2 * two_b * np.sin(ps / 2) ** 2), ps)
    return DropShape(theta, r, b, "plane", pa, q_cl, H, area, arc, z_moment, dp_dtheta, dp_dr,
                     xs, zs)


def _plane_x(psi_end: float, pa: float, b: float) -> float:
    if psi_end == 0:
        return 0.0
    psi, w = _plane_nodes(psi_end, pa, b)
    return float(w @ (np.cos(psi) / np.sqrt(pa * pa + 4 * b * np.sin(psi / 2) ** 2)))


# -- axisymmetric: Chebyshev collocation in psi ------------------------------------------------
def _chebyshev(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lobatto nodes t in [0, 1] (increasing), the differentiation matrix d/dt and the
    Clenshaw-Curtis weights of int_0^1 (Trefethen, Spectral Methods in MATLAB, cheb, clencurt)."""
    k = np.arange(n + 1)
    xc = np.cos(math.pi * k / n)                    # 1 .. -1
    c = np.where((k == 0) | (k == n), 2.0, 1.0) * (-1.0) ** k
    dX = xc[:, None] - xc[None, :]
    D = np.outer(c, 1 / c) / (dX + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    w = np.zeros(n + 1)
    v = np.ones(n - 1)
    theta_k = math.pi * k[1:-1] / n
    if n % 2 == 0:
        w[0] = w[n] = 1 / (n * n - 1)
        for j in range(1, n // 2):
            v -= 2 * np.cos(2 * j * theta_k) / (4 * j * j - 1)
        v -= np.cos(n * theta_k) / (n * n - 1)
    else:
        w[0] = w[n] = 1 / (n * n)
        for j in range(1, (n - 1) // 2 + 1):
            v -= 2 * np.cos(2 * j * theta_k) / (4 * j * j - 1)
    w[1:-1] = 2 * v / n
    # t = (1 - xc) / 2 runs 0 .. 1 along k: d/dt = -2 d/dxc, weights halve
    return (1 - xc) / 2, -2 * D, w / 2


@functools.lru_cache(maxsize=4)
def _cheb(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes, the integration matrix from t = 0 (the inverse of d/dt on the nodes t > 0: the
    collocation of f' = g with f(0) = 0, solved for f) and the quadrature weights."""
    t, D, w = _chebyshev(n)
    integ = np.zeros((n + 1, n + 1))
    integ[1:, 1:] = np.linalg.inv(D[1:, 1:])
    return t, integ, w


@dataclass(frozen=True)
class _Map:
    """psi(t) on t in [0, 1]: a sinh(W t) with W = asinh(theta / a), which puts half the nodes
    on the flat apex of a heavy drop (psi < a), or theta t where the apex is not flat (a >=
    theta). ``psi``, ``dpsi`` (d psi / dt) at the nodes and their derivatives in theta at
    fixed t and a."""

    t: np.ndarray
    theta: float
    a: float

    def values(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        t, th, a = self.t, self.theta, self.a
        if a >= th:
            return th * t, np.full_like(t, th), t, np.ones_like(t)
        W = math.asinh(th / a)
        dW = 1 / math.hypot(a, th)                        # dW / dtheta
        sh, ch = np.sinh(W * t), np.cosh(W * t)
        return a * sh, a * W * ch, a * ch * t * dW, a * (ch + W * t * sh) * dW


def _axis_scale(theta: float, r: float, b: float) -> float:
    """The width a of the flat apex in psi: p_a / sqrt(rho g gamma) of the plane drop at the
    same (theta, r, Bo), a smooth estimate of the axisymmetric one (infinite at Bo = 0)."""
    return _plane(theta, r, b, surface=False).p_apex / math.sqrt(b) if b > 0 else math.inf


def _axis_curve(sig: np.ndarray, mp: _Map) -> tuple[np.ndarray, np.ndarray]:
    """x and z of the collocated x' = psi' sigma cos psi, z' = psi' sigma sin psi from the apex."""
    integ = _cheb(mp.t.size - 1)[1]
    psi, dpsi, _, _ = mp.values()
    return integ @ (dpsi * sig * np.cos(psi)), integ @ (dpsi * sig * np.sin(psi))


def _axis_residual(X: np.ndarray, r: float, b: float, mp: _Map
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Residual and Jacobian of the collocation in X = (sigma at the nodes, p_a), x and z
    eliminated (``_axis_curve``): the curvature law times sigma x,
    x + sigma sin psi = sigma x (p_a + b z), at t > 0; sigma p_a = 2 at the apex (its limit:
    two equal curvatures 1 / sigma); x(1) = r."""
    integ = _cheb(mp.t.size - 1)[1]
    m = mp.t.size
    s, pa = X[:m], X[m]
    psi, dpsi, _, _ = mp.values()
    c, sn = np.cos(psi), np.sin(psi)
    x, z = _axis_curve(s, mp)
    P = pa + b * z
    dx = integ * (dpsi * c)                       # dx / dsigma
    dz = integ * (dpsi * sn)
    F = np.empty(m + 1)
    Jm = np.empty((m + 1, m + 1))
    F[:m] = x + s * sn - s * x * P
    Jm[:m, :m] = (1 - s * P)[:, None] * dx - (s * x * b)[:, None] * dz
    Jm[:m, :m] += np.diag(sn - x * P)
    Jm[:m, m] = -s * x
    F[0] = s[0] * pa - 2
    Jm[0, :] = 0.0
    Jm[0, 0], Jm[0, m] = pa, s[0]
    F[m] = x[-1] - r
    Jm[m, :m], Jm[m, m] = dx[-1], 0.0
    return F, Jm


def _axis_cap(r: float, mp: _Map) -> np.ndarray:
    """The spherical cap (Bo = 0) as collocation unknowns: sigma = rho = r / sin theta."""
    rho = r / math.sin(mp.theta)
    return np.concatenate([np.full(mp.t.size, rho), [2 / rho]])


def _axis_newton(X: np.ndarray, r: float, b: float, mp: _Map
                 ) -> tuple[np.ndarray, np.ndarray] | None:
    """Newton on the collocation from X; None where it does not converge.

    Steps are halved until sigma and p_a stay positive: a sessile surface turns monotonically
    (sigma = ds/dpsi > 0), and the collocation has spurious solutions that do not (Newton fell
    into them from the sphere at Bo >= 10 before). The collocation matrix is ill-conditioned
    (~1e9 on a flat apex), so the steps stall near 1e-11 instead of reaching TOL: converged when
    the residual is at that floor, AXIS_FLOOR, or a step below TOL."""
    X = X.copy()
    m = X.size - 1
    for _ in range(40):
        F, Jm = _axis_residual(X, r, b, mp)
        if np.max(np.abs(F)) < AXIS_FLOOR * max(r, 1.0):
            return X, Jm
        try:
            dX = np.linalg.solve(Jm, F)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(dX)):
            return None
        alpha = 1.0
        while np.any(X[:m] - alpha * dX[:m] <= 0) or X[m] - alpha * dX[m] <= 0:
            alpha /= 2
            if alpha < 1e-3:
                return None
        X -= alpha * dX
        if alpha == 1.0 and np.max(np.abs(dX) / (1 + np.abs(X))) < TOL:
            return X, _axis_residual(X, r, b, mp)[1]
    return None


def _axisymmetric(theta: float, r: float, b: float, start: DropShape | None,
                  nodes: int = AXIS_NODES) -> DropShape:
    t, _, wcc = _cheb(nodes)
    m = t.size
    mp = _Map(t, theta, _axis_scale(theta, r, b))
    sol = None
    if start is not None and start.state is not None and start.state.size == m + 1:
        sol = _axis_newton(start.state, r, b, mp)
    if sol is None and b == 0:
        sol = _axis_newton(_axis_cap(r, mp), r, b, mp)
    if sol is None:   # from the sphere, continued in Bo (on the final map) where it is too far
        X, b_done, step = _axis_cap(r, mp), 0.0, b
        while b_done < b:
            b_try = min(b, b_done + step)
            nxt = _axis_newton(X, r, b_try, mp)
            if nxt is None:
                step /= 4
                if step < 1e-8 * max(b, 1.0):
                    raise ConvergenceError(f"axisymmetric drop shape at theta = "
                                           f"{math.degrees(theta):.6g} deg, r = {r:.6g}, Bo = "
                                           f"{b:.6g} did not converge", [])
                continue
            sol, b_done, step = nxt, b_try, step * 2
            X = sol[0]
    if sol is None:
        raise ConvergenceError("axisymmetric drop shape at the spherical cap did not converge",
                               [])
    X, Jm = sol
    s, pa = X[:m], X[m]
    x, z = _axis_curve(s, mp)
    psi, dpsi, dpsi_th, ddpsi_th = mp.values()
    H = float(z[-1])
    p_cl = float(pa + b * H)
    # V = int pi x^2 dz = pi int_0^1 x^2 sigma sin(psi) psi' dt (Clenshaw-Curtis)
    dV = math.pi * x * x * s * np.sin(psi) * dpsi          # pi x^2 dz / dt
    volume = float(wcc @ dV)
    lv_area = float(2 * math.pi * (wcc @ (x * s * dpsi)))   # 2 pi x ds
    z_moment = float(wcc @ (z * dV))
    # implicit function theorem at fixed map scale a: J dX/dq = -dF/dq for q = theta, r
    c, sn = np.cos(psi), np.sin(psi)
    integ = _cheb(nodes)[1]
    # x, z at fixed sigma move with theta through psi and psi'
    dx_th = integ @ (s * (ddpsi_th * c - dpsi * sn * dpsi_th))
    dz_th = integ @ (s * (ddpsi_th * sn + dpsi * c * dpsi_th))
    P = pa + b * z
    dF = np.zeros((m + 1, 2))
    dF[:m, 0] = (1 - s * P) * dx_th - s * x * b * dz_th + s * c * dpsi_th
    dF[0, 0] = 0.0                                 # the apex row does not depend on theta
    dF[m, 0], dF[m, 1] = dx_th[-1], -1.0
    dX = np.linalg.solve(Jm, -dF)
    # p_cl = p_a + b z(1): dH/dq = dz(1)/dsigma dsigma/dq (+ dz_th(1) for theta)
    dH = (integ[-1] * dpsi * sn) @ dX[:m] + np.array([dz_th[-1], 0.0])
    dp = dX[m] + b * dH
    return DropShape(theta, r, b, "axisymmetric", float(pa), p_cl, H, volume, lv_area, z_moment,
                     float(dp[0]), float(dp[1]), x, z, X)
