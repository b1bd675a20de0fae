"""The liquid angle of a mesoscopic drop.

Definition (docs/meso.md): fit a circle (full curvature; a parabola in the long-wave version)
to the free surface h + xi of the drop's core, |x - x_c| < core * r, where the disjoining
pressure is negligible; theta_L is the angle between that arc and the horizontal where the arc
crosses the film surface above the ridge tip, y* = xi_tip + h_a. For a rigid substrate the first
integral of the Euler-Lagrange equation, gamma_LV / m(h') - P (h - h_a) = gamma_LV + f(h_a), gives
exactly Young's angle at that crossing, so the definition carries no O(h_a) offset; r is the
crossing's distance from the centre (the Eulerian half-width).
"""

from __future__ import annotations

import math

import numpy as np


def _circle_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Algebraic (Kasa) least-squares circle: centre (xc, yc) and radius."""
    A = np.column_stack([x, y, np.ones_like(x)])
    b = -(x**2 + y**2)
    (D, E, F), *_ = np.linalg.lstsq(A, b, rcond=None)
    xc, yc = -D / 2, -E / 2
    return float(xc), float(yc), float(math.sqrt(xc**2 + yc**2 - F))


def _tip(x: np.ndarray, xi: np.ndarray, i: int) -> tuple[float, float]:
    """Parabolic refinement of a discrete maximum of xi at node i."""
    if 0 < i < x.size - 1:
        X, Y = x[i - 1: i + 2], xi[i - 1: i + 2]
        c = np.polyfit(X - X[1], Y, 2)
        if c[0] < 0:
            s = -c[1] / (2 * c[0])
            if abs(s) <= max(X[2] - X[1], X[1] - X[0]):
                return float(X[1] + s), float(np.polyval(c, s))
    return float(x[i]), float(xi[i])


def liquid_angle(x: np.ndarray, h: np.ndarray, xi: np.ndarray, h_a: float,
                 long_wave: bool = False, core: float = 0.7, bond: float = 0.0,
                 geometry: str = "plane", pressure: float | None = None) -> dict[str, float]:
    """Liquid angle and contact-line geometry of a single drop on the full domain. Under
    gravity (``bond`` > 0, full curvature) the arc is the Young-Laplace profile fitted to the
    core instead of the circle (softwet.analysis.sessile.fit_sessile; docs/meso.md, Gravity).
    ``pressure``, the drop's P / gamma_LV at the level z = 0 (the mesoscopic model's), gives
    the fit its first guess of the apex curvature."""
    y = h + xi
    wet = h > 10 * h_a
    if wet.sum() < 5:
        raise ValueError("no drop found: fewer than 5 nodes with h > 10 h_a")
    idx = np.flatnonzero(wet)
    x_left, x_right = x[idx[0]], x[idx[-1]]
    xc0, half = (x_left + x_right) / 2, (x_right - x_left) / 2
    core_mask = np.abs(x - xc0) < core * half
    # ridge tips: the maxima of xi near each edge of the wetted region
    tips = []
    for edge in (x_left, x_right):
        near = np.flatnonzero(np.abs(x - edge) < max(0.2 * half, 100 * h_a))
        tips.append(_tip(x, xi, int(near[np.argmax(xi[near])])))
    y_star = max(t[1] for t in tips) + h_a
    out: dict[str, float] = {}
    if long_wave:
        c2, c1, c0 = np.polyfit(x[core_mask], y[core_mask], 2)
        disc = c1**2 - 4 * c2 * (c0 - y_star)
        roots = np.sort(np.real(np.roots([c2, c1, c0 - y_star]))) if disc > 0 else None
        if roots is None:
            raise ValueError("the fitted parabola does not reach the ridge tip height")
        xs_l, xs_r = roots
        slope = abs(2 * c2 * xs_r + c1)
        theta = math.degrees(math.atan(slope))
        xc, R = -c1 / (2 * c2), float("nan")
    else:
        xc, yc, R = _circle_fit(x[core_mask], y[core_mask])
        if abs(y_star - yc) >= R:
            raise ValueError("the fitted arc does not reach the ridge tip height")
        dxs = math.sqrt(R**2 - (y_star - yc) ** 2)
        xs_l, xs_r = xc - dxs, xc + dxs
        theta = math.degrees(math.acos((y_star - yc) / R))
        if bond > 0:  # the drop is no circle: the same crossing on its Young-Laplace profile
            from softwet.analysis.sessile import fit_sessile

            start = None
            if pressure is not None:  # the apex: kappa = P - Bo y (eq:varimeso-h with gravity)
                from softwet.physics import geometry as _geometry

                c = 1 if _geometry(geometry).mirrored else 2  # c b: the apex's curvature
                start = (pressure - bond * float(np.max(y[core_mask]))) / c
            fit = fit_sessile(x[core_mask], y[core_mask], bond, geometry, xc, y_star, 1 / R,
                              start)
            theta, xs_l, xs_r = fit["theta_L_deg"], xc - fit["r"], xc + fit["r"]
    slopes = np.diff(y) / np.diff(x)
    out.update(theta_L_deg=theta, r=(xs_r - xs_l) / 2, x_center=xc, x_cl_left=xs_l,
               x_cl_right=xs_r, arc_radius=R, y_star=y_star,
               ridge_height=max(t[1] for t in tips), x_tip_left=tips[0][0],
               x_tip_right=tips[1][0],
               theta_max_slope_deg=math.degrees(math.atan(np.abs(slopes).max())))
    return out
