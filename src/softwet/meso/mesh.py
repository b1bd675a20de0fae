"""Graded 1D meshes for the mesoscopic model.

The spacing is ``dx_cl * h_a / max(1, s)**1.5`` in a window of half-width ``window * h_a`` around
each contact line, s being the slope of the front: the disjoining-pressure zone of a steep
front, where h falls from a few h_a to h_a and the ridge tip turns, is a fraction of h_a wide. A
drop at a large angle on a soft substrate (theta_Y^0 = 48 deg: s = 2 to 4) is not resolved at 0.25
h_a: discrete states 1.3 deg apart coexist there, and Newton fails on remeshing (measured: at s =
2.1 the states merge below 0.11 h_a, at s = 3.9 below 0.04 h_a; the exponent 1.5 fits both). Fronts
with s <= 1 (theta_Y^0 = 21 deg: s <= 0.8) keep dx_cl h_a. Beyond the window the spacing grows
linearly with the distance d from it (``growth * d``), capped at ``dx_max``. Spacing proportional
to distance resolves every scale that decays away from the contact line (the ridge, of width
ell_ec, and the drop, of size r) with ~1/growth nodes per e-fold, without wasting nodes far away.
The half-length of the domain is max(L_min r, r + L_ell ell_ec): in the soft regime the substrate
relaxes over lengths of order ell_ec. Convergence criterion (docs/meso.md): theta_L changes by <
0.01 deg when all spacings are halved (``refined()``) and when the domain is doubled.

Steep fronts (s > 1) on a graded window (``graded``, the default; ``curvature_spacing``): a
uniform window at the fine spacing costs 80 h_a / spacing nodes, and on soft substrates at
theta_Y^0 = 48.19 deg the ridge tip carries a slope peak (|h'| 10 to 20, 0.02 h_a wide at
ell_ec = 100, resolved here with ~1e-3 h_a) whose element slopes grow as the mesh refines: the
steepest-slope rule refined it without end (24k, 38k, 76k, ... 617k nodes at ell_ec = 100,
docs/meso.md). The graded window is built from the state of the previous mesh: uniform in a
zone across the contact line (``front_zone``, the film thinner than ``zone`` h_a, the dry side
up to where it is flat), at the spacing over which the sharpest slope change there is a
fraction ``curvature`` of the slope; elsewhere in the window that same rule, node by node,
between the zone's spacing and dx_cl h_a; the growth rule outside. s is the chord of the front
over the zone (``zone_slope``). The window of a gentle front (s <= 1) is the uniform one, node
for node.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace

import numpy as np

from softwet.errors import ParameterError
from softwet.parameters import check, param


@dataclass(frozen=True)
class MeshOptions:
    """Mesh grading; lengths in units of h_a (dx_cl, window) or of the drop (dx_max, L_*)."""

    dx_cl: float = param(0.25, "spacing at the contact line [h_a / max(1, |h'|)^1.5]", lo=1e-3,
                         hi=10)
    window: float = param(40.0, "half-width of the fine window [h_a]", lo=1, hi=1e4)
    growth: float = param(0.05, "growth of the spacing with distance", lo=0, hi=0.5,
                          lo_open=True)
    dx_max: float = param(0.25, "largest spacing [drop units, times max(1, ell_ec / r)]", lo=0,
                          hi=1, lo_open=True)
    L_min: float = param(3.0, "smallest domain half-length [r]", lo=1.2, hi=1e3, lo_open=True,
                         why="the domain must reach beyond the drop")
    L_ell: float = param(15.0, "domain half-length beyond the drop [ell_ec]", lo=0, hi=1e3,
                         lo_open=True)
    max_dilation: float = param(0.05, "remesh when the mesh has been stretched by more than "
                                "this", lo=0, hi=0.5, lo_open=True)
    graded: bool = param(True, "steep fronts (|h'| > 1): grade the window by the state "
                         "(a uniform contact-line zone, elsewhere the slopes' turning) instead "
                         "of the uniform slope rule")
    curvature: float = param(0.1, "graded window: the spacing over which a slope u' changes "
                             "by this fraction of max(1, |u'|)", lo=0, hi=1, lo_open=True)
    zone: float = param(10.0, "graded window: the uniform contact-line zone reaches to where "
                        "the film is this thick [h_a]", lo=1, hi=1e3)
    film_share: float | None = param(
        None, "cap the domain where the adsorption layer beyond the drop would hold this share "
        "of the liquid (it thickens by P / f''(h_a) under the drop's pressure P, over an area "
        "~ L^2 around an axis) [default: 1e-3 around an axis, no cap in the plane]", lo=0,
        hi=1, lo_open=True)

    def __post_init__(self) -> None:
        check(self, "mesh.")

    def refined(self, factor: float = 2.0) -> MeshOptions:
        """All spacings divided by ``factor``."""
        return replace(self, dx_cl=self.dx_cl / factor, growth=self.growth / factor,
                       dx_max=self.dx_max / factor, curvature=self.curvature / factor)

    def refined_front(self) -> MeshOptions:
        """The contact-line spacing halved (the slope rule and the curvature rule), for a
        front steeper than the rule expects."""
        return replace(self, dx_cl=self.dx_cl / 2, curvature=self.curvature / 2)

    def domain_length(self, r: float, ell_ec: float) -> float:
        return max(self.L_min * r, r + self.L_ell * ell_ec)

    def fine_spacing(self, h_a: float, front_slope: float = 0.0) -> float:
        """Spacing in the contact-line window for a front of steepest slope ``|h'|`` = front_slope."""
        return self.dx_cl * h_a / max(1.0, front_slope) ** 1.5


#: the dry side of the contact-line zone ends where h - h_a falls below this [h_a]
FLAT = 0.01
#: the zone's spacing is at least the slope rule for this multiple of the front's slope
KINK = 10.0
#: the largest mesh the models build, and the memory one node takes (fields, Jacobian, LU)
MAX_NODES = 2_000_000
NODE_BYTES = 2000


def estimated_nodes(r_cl: float, L: float, fine: float, half: float, growth: float,
                    dx_max: float) -> float:
    """The nodes of graded_mesh on [0, L] without building it: the fine window, then spacing
    fine + growth d (d the distance beyond the window) up to dx_max, on both sides."""
    d_cap = (dx_max - fine) / growth  # where the spacing reaches dx_max

    def side(length: float) -> float:
        d = max(length - half, 0.0)
        graded = min(d, d_cap)
        return (min(length, half) / fine + math.log1p(growth * graded / fine) / growth
                + max(d - d_cap, 0.0) / dx_max)

    return side(r_cl) + side(L - r_cl)


def front_zone(x: np.ndarray, h: np.ndarray, r_cl: float, h_a: float,
               opts: MeshOptions) -> tuple[float, float]:
    """The contact-line zone [r_cl - w, r_cl + w] of a profile (the drop at x < r_cl): w
    reaches on the wet side to where the film is ``zone`` h_a thick and on the dry side to
    where it is flat (h - h_a < FLAT h_a), whichever is farther, within the window.

    There the wetting potential (eq:fhlambda, f ~ (h_a / h)^2) varies fast, also along a front
    that is straight, and the spacing must be uniform across the contact line: a spacing that
    changes there moves theta_L at first order in the spacing (measured at theta_Y^0 = 48.19
    deg, ell_ec = 1, spacing 0.05 h_a: halved on [0, 0.5] h_a of the dry side, theta_L moves by
    +0.02 deg, on [-0.5, 0] h_a by -0.014 deg, on [-2, 2] h_a by 1e-4 deg). Under the
    adsorption layer the solid has almost no tension at that angle (docs/meso.md), so the
    contact line's force is taken up node by node, in proportion to the nodes' weights.
    """
    i = int(np.searchsorted(x, r_cl))
    thick = np.nonzero(h[:i] >= (1 + opts.zone) * h_a)[0]
    flat = np.nonzero(h[i:] - h_a <= FLAT * h_a)[0]
    w = max(r_cl - (x[thick[-1]] if thick.size else x[0]),
            (x[i + flat[0]] if flat.size else x[-1]) - r_cl)
    w = min(w, opts.window * h_a)
    return r_cl - w, r_cl + w


def zone_slope(x: np.ndarray, h: np.ndarray, r_cl: float, h_a: float,
               opts: MeshOptions) -> float:
    """The slope of the front: the chord of h over the wet part of the contact-line zone.

    Not the steepest element slope: on soft substrates at theta_Y^0 = 48.19 deg the ridge tip
    has a slope peak whose element slopes grow as the mesh refines (and a coarse mesh admits
    one-element steps of the solid there), and a spacing set by them refines without end."""
    i = int(np.searchsorted(x, r_cl))
    thick = np.nonzero(h[:i] >= (1 + opts.zone) * h_a)[0]
    lo = max(x[thick[-1]] if thick.size else x[0], r_cl - opts.window * h_a)
    if lo >= r_cl:
        return float(np.max(np.abs(np.diff(h) / np.diff(x))))
    return abs(float(np.interp(lo, x, h) - np.interp(r_cl, x, h))) / (r_cl - lo)


def curvature_spacing(x: np.ndarray, fields: np.ndarray, r_cl: float, h_a: float,
                      opts: MeshOptions, front_slope: float, dx_max: float) -> np.ndarray:
    """Target spacing at the nodes ``x`` of a profile (``fields``: one column per field, h
    first) around the contact line at r_cl, for a front of slope ``front_slope``.

    Where a field's slope u' turns: ``opts.curvature * max(1, |u'|) / |u''|``, the length over
    which the slope changes by that fraction of itself (of 1 where it is gentle; the P1 error of
    a field is dx^2 |u''| / 8). In the contact-line zone (``front_zone``) the spacing is uniform:
    the smallest that rule asks there (the ridge tip's slope peak, the foot of the front), at
    most the slope rule ``fine_spacing`` and at least the slope rule for KINK times the front's
    slope; elsewhere in the window between the zone's spacing and dx_cl h_a; outside the window
    the growth rule. The result is made Lipschitz with constant ``growth`` (the lower envelope
    of cones of that slope): the spacing never changes faster than the growth rule lets it.
    """
    fine = opts.fine_spacing(h_a, front_slope)
    floor = opts.fine_spacing(h_a, KINK * front_slope)
    base = _base_spacing(x, r_cl, opts.dx_cl * h_a, opts.window * h_a, opts.growth, dx_max)
    dx = np.diff(x)
    slopes = np.diff(fields, axis=0) / dx[:, None]
    turn = np.abs(np.diff(slopes, axis=0)) / np.maximum(
        1.0, np.maximum(np.abs(slopes[1:]), np.abs(slopes[:-1])))
    K = np.zeros(x.size)  # relative turning of the slopes per unit length
    K[1:-1] = np.max(turn, axis=1) / ((dx[1:] + dx[:-1]) / 2)
    with np.errstate(divide="ignore"):
        t = opts.curvature / K
    lo, hi = front_zone(x, fields[:, 0], r_cl, h_a, opts)
    zone = (x >= lo) & (x <= hi)
    uniform = max(floor, min(fine, float(np.min(t[zone], initial=np.inf))))
    t = np.where(zone, uniform, np.maximum(uniform, np.minimum(base, t)))
    t = np.where(np.abs(x - r_cl) <= opts.window * h_a, t, base)
    gx = opts.growth * x
    t = np.minimum(t, gx + np.minimum.accumulate(t - gx))
    return np.minimum(t, np.minimum.accumulate((t + gx)[::-1])[::-1] - gx)


def _base_spacing(x: np.ndarray | float, r_cl: float, fine: float, half: float, growth: float,
                  dx_max: float) -> np.ndarray | float:
    """``fine`` within ``half`` of r_cl, growing by ``growth`` per unit distance beyond."""
    d = np.maximum(np.abs(x - r_cl) - half, 0.0)
    return np.minimum(fine + growth * d, dx_max)


def graded_mesh(r_cl: float, h_a: float, ell_ec: float, opts: MeshOptions,
                 full: bool = False, L: float | None = None,
                 front_slope: float = 0.0,
                 profile: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, int]:
    """Nodes on [0, L] (or the mirrored [-L, L] if ``full``) graded around a node at x = r_cl.

    With ``profile`` = (x, fields) of a state (one column per field, h first) and a steep front
    (front_slope > 1, opts.graded), the window is graded for that state (``curvature_spacing``)
    instead of by the uniform slope rule. Returns the nodes and the index of the contact-line
    node (the right one if ``full``).
    """
    L = opts.domain_length(r_cl, ell_ec) if L is None else L
    if not 0 < r_cl < L:
        raise ParameterError("r_cl", r_cl, f"0 < r_cl < L = {L:g}")
    fine, half = opts.fine_spacing(h_a, front_slope), opts.window * h_a
    dx_max = max(opts.dx_max * max(1.0, ell_ec / r_cl) * r_cl, fine)
    graded = profile is not None and opts.graded and front_slope > 1
    if graded:
        xp, fp = profile
        keep = xp >= 0  # of a full-domain profile its right half: the mesh is mirrored
        xp, fp = xp[keep], fp[keep]
        target = curvature_spacing(xp, fp, r_cl, h_a, opts, front_slope, dx_max)
        fine = opts.dx_cl * h_a  # away from the curved parts: the spacing of a gentle front
        n = (estimated_nodes(r_cl, L, fine, half, opts.growth, dx_max)
             + float(np.sum(np.diff(xp) / np.minimum(target[1:], target[:-1]))))
    else:
        n = estimated_nodes(r_cl, L, fine, half, opts.growth, dx_max)
    n *= 2 if full else 1
    if n > MAX_NODES:
        raise ParameterError("mesh", f"{n:.3g} nodes", f"at most {MAX_NODES:.0e} nodes "
                             f"(about {n * NODE_BYTES / 2**30:.3g} GiB)", "the domain is too long "
                             "or the spacing too fine: check --mesh-*, --volume, --ell-ec")

    if graded:  # where the target is finer than the base rule, as lists (a scalar lookup each)
        finer = np.nonzero(target < _base_spacing(xp, r_cl, fine, half, opts.growth, dx_max))[0]
        lo, hi = (max(finer[0] - 1, 0), min(finer[-1] + 2, xp.size)) if finer.size else (0, 0)
        xs, ts = xp[lo:hi].tolist(), target[lo:hi].tolist()

    def spacing(x: float) -> float:
        d = max(abs(x - r_cl) - half, 0.0)
        base = min(fine + opts.growth * d, dx_max)
        if graded and xs and xs[0] <= x <= xs[-1]:
            k = min(bisect.bisect_right(xs, x), len(xs) - 1)
            w = (x - xs[k - 1]) / (xs[k] - xs[k - 1])
            return min(base, ts[k - 1] + w * (ts[k] - ts[k - 1]))
        return base

    def march(x: float, end: float) -> list[float]:
        sign = 1.0 if end > x else -1.0
        out = []
        while True:
            s = spacing(x)
            s = min(s, spacing(x + sign * s))  # do not overshoot into a finer zone
            if sign * (end - x) <= 1.5 * s:
                break
            x += sign * s
            out.append(x)
        out.append(end)
        return out

    left = march(r_cl, 0.0)[::-1]
    xh = np.asarray(left + [r_cl] + march(r_cl, L))
    i_cl = len(left)
    if full:
        return np.concatenate([-xh[:0:-1], xh]), i_cl + xh.size - 1
    return xh, i_cl
