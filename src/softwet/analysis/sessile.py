"""The rigid-substrate sessile drop with gravity: the Young-Laplace oracle (issue 14).

Independent of both models: the free surface of a drop on a flat rigid substrate solves the
Young-Laplace equation with hydrostatic pressure, gamma_LV kappa = p_0 + rho g zeta (zeta the
depth below the apex, kappa the total curvature), and meets the substrate at the angle theta.
It is integrated by shooting from the apex in the arclength parametrisation s, with phi the
angle of the tangent against the horizontal, in units gamma_LV = 1 and rho g / gamma_LV = Bo
(lengths in the unit of the Bond number, l_c = Bo^(-1/2)):

    dx/ds = cos phi,  dzeta/ds = sin phi,
    dphi/ds = c b + Bo zeta - (c - 1) sin(phi) / x,      c = 1 (plane), 2 (around an axis),

from x = zeta = phi = 0 with the apex curvature b (one principal curvature in the plane, two
equal ones on the axis, where sin(phi)/x -> dphi/ds gives dphi/ds = b + Bo zeta / 2). The
surface reaches the substrate where phi = theta: there x is the half-width r and zeta the apex
height H. A root finder in log b meets a given half-width or volume. At Bo = 0 this is the
circular cap (softwet.physics.geometry: cap_volume, cap_height); large plane drops flatten to
H = 2 l_c sin(theta / 2) (the first integral of the plane equation), puddles around an axis too
up to O(l_c / r). The vertical force balance of the drop, (p_0 + Bo H) A_base = Bo V +
sin(theta) L_cl (pressure on the wetted base against weight and the contact-line pull, L_cl = 2
or 2 pi r), holds to the integration tolerance (``SessileDrop.vertical_forces``). The liquid
angle's fit (``fit_sessile``) takes the profile as a graph zeta(x) instead, by Chebyshev
collocation (``graph_profile``).

    >>> drop = sessile_drop(60.0, bond=1.0, geometry="plane", half_width=1.0)
    >>> drop.apex_height, drop.volume, drop.x, drop.z   # z: height above the substrate
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from numpy.polynomial import chebyshev as cheb

from softwet.errors import ParameterError
from softwet.physics import Geometry
from softwet.physics import geometry as _geometry

#: relative and absolute tolerance of the shooting integration (DOP853)
RTOL, ATOL = 1e-11, 1e-14
#: the root in log b: brentq's tolerance
XTOL = 1e-13
#: the profile fitted to a drop's core (fit_sessile): 1e-9 moved theta_L by < 1e-8 deg
FIT_RTOL = 1e-9
#: the fitted apex curvature lies below the circle's: searched down to exp(-FIT_DECADES) times it
FIT_DECADES = 25.0
#: Gauss-Newton iterations of the fit before the scalar search takes over
FIT_ITER = 12
#: Chebyshev nodes of the fit's spectral profile (``graph_profile``), tried in turn until its
#: coefficients decay below SPECTRAL_TAIL; beyond them the adaptive integration takes over
#: (from ~96 nodes threaded BLAS makes the dense solves cost more than the integration)
SPECTRAL_NODES = (32, 64)
SPECTRAL_TAIL = 1e-12
#: Newton iterations of one spectral profile (3-5 from the flat start)
SPECTRAL_ITER = 30


@dataclass(frozen=True)
class SessileDrop:
    """A rigid-substrate sessile drop (lengths in the unit of ``bond``; gamma_LV = 1).

    ``x``, ``z``: the free surface from the apex (x = 0) to the contact line (x = half_width),
    z its height above the substrate; ``volume`` is the area of the whole drop in the plane
    geometry (both halves), the volume of revolution around an axis; ``pressure`` the Laplace
    pressure at the apex, p_0 = c b (c = 1 in the plane, 2 around an axis).
    """

    theta_deg: float
    bond: float
    geometry: str
    half_width: float
    apex_height: float
    volume: float
    apex_curvature: float
    pressure: float
    x: np.ndarray
    z: np.ndarray

    @property
    def capillary_length(self) -> float:
        """l_c = sqrt(gamma_LV / (rho g)) = Bo^(-1/2) (inf without gravity)."""
        return math.inf if self.bond == 0 else self.bond ** -0.5

    def vertical_forces(self) -> dict[str, float]:
        """The vertical forces on the drop: the pressure on the wetted base, (p_0 + Bo H)
        A_base, against the weight Bo V and the contact-line pull sin(theta) L_cl. Their
        balance ``residual`` = pressure - weight - pull is zero for an exact solution."""
        theta = math.radians(self.theta_deg)
        r = self.half_width
        plane = self.geometry == "plane"
        base, line = (2 * r, 2.0) if plane else (math.pi * r**2, 2 * math.pi * r)
        p = (self.pressure + self.bond * self.apex_height) * base
        weight, pull = self.bond * self.volume, math.sin(theta) * line
        return {"pressure": p, "weight": weight, "pull": pull, "residual": p - weight - pull}


def _rhs(c: int, b: float, bond: float):
    def f(s: float, y: np.ndarray) -> list[float]:
        x, zeta, phi, _ = y
        k = c * b + bond * zeta
        if c == 2:  # the second curvature sin(phi)/x; on the axis its limit dphi/ds
            dphi = k - math.sin(phi) / x if x > 0 else k / 2
            dq = 2 * math.pi * x * zeta * math.cos(phi)
        else:
            dphi = k
            dq = zeta * math.cos(phi)
        return [math.cos(phi), math.sin(phi), dphi, dq]
    return f


def shoot(apex_curvature: float, bond: float, geometry: str | Geometry, *,
          angle: float | None = None, depth: float | None = None, width: float | None = None,
          dense: bool = False) -> Any:
    """Integrate the Young-Laplace profile from the apex with curvature ``apex_curvature`` until
    the tangent angle reaches ``angle`` (rad), the depth below the apex reaches ``depth`` or the
    distance from the axis reaches ``width`` (whichever comes first; phi = pi ends it
    otherwise). Returns the solve_ivp solution; its
    last state is (x, zeta, phi, Q), Q = int zeta dx in the plane, int zeta 2 pi x dx around an
    axis (the volume then follows from the half-width and height)."""
    from scipy.integrate import solve_ivp

    geom = _geometry(geometry)
    c = 1 if geom.mirrored else 2
    b = float(apex_curvature)
    events = []

    def stop(target: float, i: int):
        def ev(s: float, y: np.ndarray) -> float:
            return y[i] - target
        ev.terminal, ev.direction = True, 1
        return ev

    events.append(stop(math.pi if angle is None else min(angle, math.pi), 2))
    if depth is not None:
        events.append(stop(depth, 1))
    if width is not None:
        events.append(stop(width, 0))
    # dphi/ds >= b on the way (curvature and depth only grow): s <= pi / b
    s_max = 2 * math.pi / b
    sol = solve_ivp(_rhs(c, b, float(bond)), (0.0, s_max), [0.0, 0.0, 0.0, 0.0],
                    method="DOP853", rtol=RTOL, atol=ATOL, events=events, dense_output=dense)
    if sol.status != 1:
        raise RuntimeError(f"the Young-Laplace profile did not reach its end: {sol.message}")
    return sol


@cache
def _chebyshev(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The n Chebyshev points of the first kind on [0, 1] (increasing; none on the axis, where
    the hoop curvature is a limit), the map from values there to Chebyshev coefficients, and
    the spectral integration from 0: values of f -> values of int_0^t f."""
    t = (cheb.chebpts1(n) + 1) / 2
    to_coef = np.linalg.inv(cheb.chebvander(2 * t - 1, n - 1))
    integral = cheb.chebint(np.eye(n), lbnd=-1, scl=0.5, axis=0)  # coefficients, from t = 0
    return t, to_coef, cheb.chebvander(2 * t - 1, n) @ integral @ to_coef


@dataclass(frozen=True)
class GraphProfile:
    """The Young-Laplace profile zeta(x) of apex curvature exp(log_b) on [0, length] as
    Chebyshev series in 2 x / length - 1: the depth below the apex, its derivative in log b and
    s = sin(phi); ``values``, ``values_b``: zeta and zeta_b on the nodes (a next solve's start)."""

    length: float
    log_b: float
    zeta: np.ndarray
    zeta_b: np.ndarray
    sin: np.ndarray
    values: np.ndarray
    values_b: np.ndarray

    def __call__(self, x: np.ndarray, coef: np.ndarray | None = None) -> np.ndarray:
        return cheb.chebval(2 * np.asarray(x) / self.length - 1, self.zeta if coef is None
                            else coef)


def _graph_solve(b: float, bond: float, c: int, length: float, n: int,
                 near: GraphProfile | None = None) -> GraphProfile | None:
    """The profile on n nodes (None where it turns vertical or Newton fails): as a graph,
    s = sin(phi) has ds/dx = c b + Bo zeta - (c - 1) s / x (the curvature of ``shoot``), so
    x^(c-1) s = int_0^x t^(c-1) (c b + Bo zeta) dt (regular on the axis), and zeta =
    int_0^x s / sqrt(1 - s^2): the Volterra equation zeta = Q g(A (c b + Bo zeta)), solved by
    Newton on the collocation values (Q the spectral integral, A = Q in the plane and
    x^-1 Q x around an axis), from the flat apex or from the tangent of the profile ``near``
    (another b, the same nodes)."""
    t, to_coef, Q = _chebyshev(n)
    x, Q = length * t, length * Q
    A = Q if c == 1 else (Q * x) / x[:, None]
    k0 = A @ np.full(n, c * b)  # s of the circle of curvature b (Bo = 0)
    log_b = math.log(b)
    zeta = np.zeros(n)
    if near is not None and near.length == length and near.values.size == n:
        zeta = near.values + (log_b - near.log_b) * near.values_b
    for _ in range(SPECTRAL_ITER):
        s = k0 + bond * (A @ zeta)
        if not np.all(np.abs(s) < 1):
            return None
        q = 1 - s * s
        dg = q ** -1.5
        # J = I - Q g'(s) A Bo, g(s) = s / sqrt(1 - s^2): dzeta/dx = tan(phi)
        J = np.eye(n) - bond * (Q * dg) @ A
        dz = np.linalg.solve(J, zeta - Q @ (s / np.sqrt(q)))
        zeta = zeta - dz
        if np.max(np.abs(dz)) <= 1e-14 * np.max(np.abs(zeta)):
            break
    else:
        return None
    s = k0 + bond * (A @ zeta)
    if not np.all(np.abs(s) < 1):
        return None
    # d zeta / d log b: J zeta_b = Q g'(s) A c b (dk0 / d log b = k0), on the last Newton
    # iteration's J (the converged one to round-off: zeta_b only steers the fit)
    zeta_b = np.linalg.solve(J, Q @ (dg * k0))
    return GraphProfile(length, log_b, to_coef @ zeta, to_coef @ zeta_b, to_coef @ s, zeta,
                        zeta_b)


def graph_profile(b: float, bond: float, geometry: str | Geometry, length: float,
                  near: GraphProfile | None = None) -> GraphProfile | None:
    """The Young-Laplace profile of apex curvature b as a graph zeta(x), 0 <= x <= length, by
    Chebyshev collocation (``_graph_solve``; the spectral series converge geometrically on a
    graph): on the fewest SPECTRAL_NODES whose coefficients decay to SPECTRAL_TAIL. None where
    it turns vertical before ``length`` or is not resolved (puddles far wider than l_c): the
    caller integrates instead. ``near``: a profile of a nearby b to start Newton from."""
    c = 1 if _geometry(geometry).mirrored else 2
    for n in SPECTRAL_NODES:
        prof = _graph_solve(float(b), float(bond), c, float(length), n, near)
        if prof is None:
            return None
        z = np.abs(prof.zeta)
        if np.max(z[-3:]) <= SPECTRAL_TAIL * np.max(z):
            return prof
    return None


def _crossing(b: float, bond: float, geom: Geometry, depth: float,
              width: float) -> tuple[float, float] | None:
    """The half-width x and tangent angle phi (rad) where the profile of apex curvature b
    reaches ``depth`` below the apex, from its spectral graph on [0, L] with L from 1.5
    ``width`` (the core's: the crossing lies near width / core) growing until the crossing is
    inside; None where that fails (the caller shoots)."""
    from scipy.optimize import brentq

    length, prof = 1.5 * width, None
    for _ in range(3):
        prof = graph_profile(b, bond, geom, length)
        if prof is None or prof(length) >= depth:  # zeta grows from 0 at the apex
            break
        length *= 1.5
    if prof is None or prof(length) < depth:
        return None
    x = brentq(lambda xx: float(prof(xx)) - depth, 0.0, length, xtol=1e-15,
               rtol=4 * np.finfo(float).eps)
    return x, math.asin(float(prof(x, prof.sin)))


def _measure(drop_x: float, zeta: float, q: float, plane: bool) -> float:
    """The drop's volume from its half-width r, height H and Q (see ``shoot``)."""
    if plane:
        return 2 * (drop_x * zeta - q)
    return math.pi * drop_x**2 * zeta - q


def _end(b: float, bond: float, geom: Geometry, theta: float) -> tuple[float, float, float]:
    sol = shoot(b, bond, geom, angle=theta)
    x, zeta, _, q = sol.y[:, -1]
    return x, zeta, _measure(x, zeta, q, geom.mirrored)


def sessile_drop(theta_deg: float, bond: float, geometry: str | Geometry = "plane",
                 half_width: float | None = None, volume: float | None = None,
                 points: int = 201) -> SessileDrop:
    """The rigid-substrate sessile drop at contact angle ``theta_deg`` and Bond number ``bond``
    (rho g L^2 / gamma_LV, L the length unit), given its ``half_width`` (default 1) or its
    ``volume`` (area of the whole drop in the plane geometry). ``points`` samples of the free
    surface, uniform in arclength, are returned as x, z."""
    from scipy.optimize import brentq

    geom = _geometry(geometry)
    if not 0 < theta_deg < 180:
        raise ParameterError("theta_deg", theta_deg, "0 < theta_deg < 180")
    if not (bond >= 0 and math.isfinite(bond)):
        raise ParameterError("bond", bond, "a finite bond >= 0")
    if half_width is not None and volume is not None:
        raise ParameterError("volume", volume, "None when half_width is given",
                             "the drop is fixed by one of them")
    for name, value in (("half_width", half_width), ("volume", volume)):
        if value is not None and not (value > 0 and math.isfinite(value)):
            raise ParameterError(name, value, f"a finite {name} > 0")
    if points < 2:
        raise ParameterError("points", points, "points >= 2")
    theta = math.radians(theta_deg)
    if volume is None:
        target, which = (1.0 if half_width is None else float(half_width)), 0
        r0 = target
    else:
        target, which = float(volume), 2
        r0 = geom.cap_half_width(target, theta)
    # without gravity the apex curvature is sin(theta) / r0 (the circular cap); gravity at the
    # same b makes the drop narrower and smaller, so the root lies below: bracket it downwards
    b_hi = math.sin(theta) / r0

    def g(logb: float) -> float:
        return math.log(_end(math.exp(logb), bond, geom, theta)[which] / target)

    hi = math.log(b_hi)
    g_hi = g(hi)
    if g_hi >= 0:  # Bo = 0 (to round-off): the cap itself
        logb = hi
    else:
        lo, g_lo = hi, g_hi
        while g_lo < 0:
            hi, lo = lo, lo - 2.0
            g_lo = g(lo)
            if lo < -800:
                raise RuntimeError("no apex curvature found for this sessile drop")
        logb = brentq(g, lo, hi, xtol=XTOL, rtol=4 * np.finfo(float).eps)
    b = math.exp(logb)
    sol = shoot(b, bond, geom, angle=theta, dense=True)
    r, H, q = sol.y[0, -1], sol.y[1, -1], sol.y[3, -1]
    s = np.linspace(0.0, sol.t[-1], points)
    prof = sol.sol(s)
    return SessileDrop(theta_deg=float(theta_deg), bond=float(bond), geometry=geom.name,
                       half_width=float(r), apex_height=float(H),
                       volume=float(_measure(r, H, q, geom.mirrored)), apex_curvature=b,
                       pressure=(1 if geom.mirrored else 2) * b, x=prof[0], z=H - prof[1])


def fit_sessile(x: np.ndarray, y: np.ndarray, bond: float, geometry: str | Geometry,
                x_center: float, y_star: float, curvature: float,
                start: float | None = None) -> dict[str, float]:
    """The liquid angle of a drop under gravity: the Young-Laplace profile (Bond number
    ``bond``) fitted to the free surface y(x) of the drop's core, crossed with the level
    ``y_star`` (the film surface above the ridge tip, as the circle of
    softwet.analysis.liquid_angle without gravity, which it replaces for bond > 0).

    The profile is symmetric about ``x_center``; its apex curvature b is fitted in log b by
    least squares (Gauss-Newton from ``curvature``, the fitted circle's 1 / R, with the
    profile's sensitivity to log b; a bounded scalar search where that fails), the apex height
    eliminated in closed form (the mean offset). ``start`` (default ``curvature``) is a better
    first guess of b for the Gauss-Newton iteration, e.g. from the drop's pressure; the scalar
    search's bounds stay those of ``curvature``. The profiles are the spectral graphs of
    ``graph_profile`` (the core's, and for the crossing one reaching beyond it), each a few
    dense Newton solves on 32 nodes instead of ~200 Python steps of an adaptive integrator;
    where they fail (steep or very flat), the integrations of ``depth_at`` and ``shoot``.
    Returns theta_L_deg (the profile's angle at the
    crossing), r (the crossing's distance from the centre), the apex height y_apex and the
    apex curvature b. Raises ValueError if the profile does not reach y_star.
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize_scalar

    geom = _geometry(geometry)
    xs, ys = np.abs(np.asarray(x, float) - x_center), np.asarray(y, float)
    width = float(xs.max())

    c = 1 if geom.mirrored else 2
    x_eval, back = np.unique(xs, return_inverse=True)  # both halves of the core: pairs
    last: list[GraphProfile | None] = [None]  # the latest spectral profile: the next's start

    def depth_at(b: float, sensitivity: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
        """zeta at xs on the profile of apex curvature b, and d zeta / d log b (the variational
        equation) with ``sensitivity``, integrated in x (the core's profile is a graph, phi <
        pi/2): dzeta/dx = tan(phi), dphi/dx = K / cos(phi), K = c b + Bo zeta - (c - 1)
        sin(phi) / x (K / c on the axis). The spectral graph (``graph_profile``) where it
        resolves the core: the same profile to ~1e-11 at a few percent of the cost."""
        prof = graph_profile(b, bond, geom, width, last[0])
        if prof is not None:
            last[0] = prof
            return prof(xs), (prof(xs, prof.zeta_b) if sensitivity else np.zeros_like(xs))

        def rhs(xx: float, yy: np.ndarray) -> list[float]:
            zeta, phi = yy[0], yy[1]
            k = c * b + bond * zeta
            cos = math.cos(phi)
            if c == 2:
                k_x = k - math.sin(phi) / xx if xx > 0 else k / 2
            else:
                k_x = k
            out = [math.tan(phi), k_x / cos]
            if sensitivity:  # (zeta_b, phi_b) = d(zeta, phi)/d log b
                zb, pb = yy[2], yy[3]
                dk = c * b + bond * zb - ((c - 1) * cos * pb / xx if xx > 0 else b)
                out += [pb / cos**2, dk / cos + k_x * math.sin(phi) / cos**2 * pb]
            return out

        def steep(xx: float, yy: np.ndarray) -> float:
            return yy[1] - 0.49 * math.pi
        steep.terminal = True
        y0 = [0.0] * (4 if sensitivity else 2)
        # the step size is controlled on the profile only: the sensitivity only steers the
        # iteration, whose end the profile's misfit decides
        atol = [1e-14, 1e-14, 1e30, 1e30][: len(y0)]
        sol = solve_ivp(rhs, (0.0, width), y0, method="DOP853", rtol=FIT_RTOL, atol=atol,
                        t_eval=x_eval, events=steep)
        if sol.status != 0:  # vertical before the core's edge: b too large
            return None
        return sol.y[0][back], (sol.y[2][back] if sensitivity else np.zeros_like(xs))

    def misfit(logb: float) -> float:
        got = depth_at(math.exp(logb))
        if got is None:
            return math.inf
        d = ys + got[0]
        return float(np.sum((d - d.mean()) ** 2))

    # Gauss-Newton in log b from start or the circle's curvature (the residual ys + zeta - mean,
    # its Jacobian the centred sensitivity); a flat apex (b -> 0, where the core no longer
    # depends on b) or a failure falls back to a bounded scalar search
    b0 = math.log(curvature)
    t, b = (b0 if start is None or not start > 0 else math.log(start)), None
    y_apex = None
    for _ in range(FIT_ITER):
        got = depth_at(math.exp(t), sensitivity=True)
        if got is None:
            break
        d, jac = ys + got[0], got[1]
        d, jac = d - d.mean(), jac - jac.mean()
        jj = float(np.dot(jac, jac))
        if not jj > 0:
            break
        step = -float(np.dot(jac, d)) / jj
        t += max(-2.0, min(2.0, step))
        if abs(step) < 1e-9:
            b = math.exp(t)
            # the apex height at the last profile, moved by the step to first order (an error
            # of O(step^2)): no further shooting
            y_apex = float(np.mean(ys + got[0]) + step * np.mean(got[1]))
            break
        if t < b0 - FIT_DECADES:
            break
    if b is None:
        res = minimize_scalar(misfit, bounds=(b0 - FIT_DECADES, b0 + 1.0), method="bounded",
                              options={"xatol": 1e-6})
        b = math.exp(res.x)
    if y_apex is None:
        y_apex = float(np.mean(ys + depth_at(b)[0]))
    cross = _crossing(b, bond, geom, y_apex - y_star, width)
    if cross is None:  # steep or flat beyond the spectral graph's reach: shoot in arclength
        sol = shoot(b, bond, geom, depth=y_apex - y_star)
        if sol.y[1, -1] < (y_apex - y_star) * (1 - 1e-9):
            raise ValueError("the fitted Young-Laplace profile does not reach the ridge tip "
                             "height")
        cross = float(sol.y[0, -1]), float(sol.y[2, -1])
    return {"theta_L_deg": math.degrees(cross[1]), "r": float(cross[0]), "y_apex": y_apex,
            "apex_curvature": b}
