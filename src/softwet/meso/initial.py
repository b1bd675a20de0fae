"""Initial states of the mesoscopic dynamics: a drop (circular cap), a film, a bare substrate.

Each returns the nodes x, the fields h, xi, u on them and the period (None on open domains);
``initial_condition`` also returns the settings that define the state (its defaults resolved),
which the run's checkpoint stores to refuse a resume with other settings.
"""

from __future__ import annotations

import math
from dataclasses import asdict, replace
from typing import Any

import numpy as np

from softwet.errors import ParameterError
from softwet.meso.mesh import MAX_NODES, NODE_BYTES, MeshOptions, graded_mesh
from softwet.meso.options import InitialCondition
from softwet.meso.params import H_PIN, MesoParams

CAP_MARGIN = 40.0  # h_a beyond the contact line's travel covered by the fine mesh window
SUBSTRATE_BUMP = (0.01, 0.3)  # amplitude and width (standard deviation) of the xi bump
MESH = MeshOptions()
#: elements per spinodal wavelength a film needs at least
FILM_RESOLUTION = 10.0
#: above this film height (h_a) a drop is its circular cap (rigid_drop)
H_CORE = 30.0
#: around an axis the domain is capped where the adsorption layer beyond the drop would hold
#: this share of the liquid (MeshOptions.film_share; no cap in the plane by default)
FILM_SHARE = 1e-3

Initial = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]


def _periodic(x: np.ndarray, periodic: bool) -> tuple[np.ndarray, float | None]:
    """Nodes on [x0, x1]; periodic: drop the last node, period x1 - x0."""
    return (x[:-1], float(x[-1] - x[0])) if periodic else (x, None)


def default_angle(params: MesoParams) -> float:
    """1.5 theta_Y(lam_inf): a spreading drop."""
    return 1.5 * params.theta_Y_inf_deg


def cap(params: MesoParams, initial_angle: float | None = None, mesh: MeshOptions = MESH,
        periodic: bool = False) -> Initial:
    """Circular cap of volume ``params.volume_value`` at ``initial_angle`` (deg) on the flat
    prestretched substrate, its edge smoothed over ~h_a as in MesoProblem.cap_state.

    The fine mesh window covers the contact line's travel from the initial half-width to the one
    at Young's angle theta_Y(lam_inf), plus CAP_MARGIN h_a. The cap radius is adjusted so that
    the discrete volume is exact. Around an axis the nodes are the radii [0, L] (the axis is
    regular: no mirror image), and the cap a spherical one.
    """
    th_deg = default_angle(params) if initial_angle is None else initial_angle
    if not 0 < th_deg < 90:
        raise ParameterError("initial_angle", th_deg, "0 < initial_angle < 90 degrees")
    th, h_a, V = math.radians(th_deg), params.h_a, params.volume_value
    geom = params.geom
    r0 = geom.cap_half_width(V, th)
    rY = geom.cap_half_width(V, math.radians(params.theta_Y_inf_deg))  # at rest
    half = abs(rY - r0) / 2 + CAP_MARGIN * h_a
    opts = replace(mesh, window=max(mesh.window, half / h_a))
    thY = math.radians(params.theta_Y_inf_deg)
    P = geom.laplace_pressure(params.surface.gamma_LV, rY, thY)  # of the drop at rest
    x, _ = graded_mesh((r0 + rY) / 2, h_a, params.ell_ec, opts, full=geom.mirrored,
                       L=domain_length(params, mesh, max(r0, rY), P))
    x, period = _periodic(x, periodic)
    w = geom.nodal_weights(x if period is None else np.append(x, x[0] + period))
    if period is not None:  # node 0 is also the end of the period
        w = np.append(w[0] + w[-1], w[1:-1])
    s = h_a / math.log(2.0)  # h = H_PIN h_a where the cap meets the base

    def profile(r: float) -> np.ndarray:
        c = geom.cap_height(x, r, th)
        return h_a + (H_PIN - 1) * s * np.logaddexp(0.0, c / s)

    r = r0
    for _ in range(30):  # volume ~ r^(d + 1), d = geom.dimension
        v = float(np.dot(w, profile(r) - h_a))
        if abs(v / V - 1) < 1e-14:
            break
        r *= (V / v) ** (1 / (geom.dimension + 1))
    du = params.surface.du_inf
    return x, profile(r), np.zeros_like(x), du * x, period


#: steps of the Young-Laplace estimate of a heavy drop's cold start (gravity_cap)
GRAVITY_STEPS = 40


def _sessile_end(b: float, bond: float, c: int, theta: float) -> tuple[float, float, float]:
    """Half-width r, apex height H and volume V of the rigid-substrate sessile drop of apex
    curvature b (gamma_LV = 1): the Young-Laplace equation of softwet.analysis.sessile with the
    tangent angle phi as the variable, dx/dphi = cos(phi) / K, dzeta/dphi = sin(phi) / K,
    K = c b + Bo zeta - (c - 1) sin(phi) / x (b on the axis), by classical RK4 in
    w = asinh(phi / phi0), phi0 = b / sqrt(Bo): x(phi) turns from phi / b to a logarithm at
    phi ~ phi0 (a puddle's flat apex), smooth in w. An estimate (to ~1e-4 in r)."""
    phi0 = b / math.sqrt(bond)
    n = GRAVITY_STEPS
    dw = math.asinh(theta / phi0) / n

    def rates(w: float, x: float, zeta: float) -> tuple[float, float, float]:
        phi = phi0 * math.sinh(w)
        k = c * b + bond * zeta
        if c == 2:
            k = k - math.sin(phi) / x if x > 0 else b
        g = phi0 * math.cosh(w) / k  # dphi/dw / K
        dx = math.cos(phi) * g
        return dx, math.sin(phi) * g, (2 * math.pi * x if c == 2 else 1.0) * zeta * dx

    x = zeta = q = 0.0
    for i in range(n):
        w = i * dw
        a1 = rates(w, x, zeta)
        a2 = rates(w + dw / 2, x + dw / 2 * a1[0], zeta + dw / 2 * a1[1])
        a3 = rates(w + dw / 2, x + dw / 2 * a2[0], zeta + dw / 2 * a2[1])
        a4 = rates(w + dw, x + dw * a3[0], zeta + dw * a3[1])
        x += dw / 6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0])
        zeta += dw / 6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1])
        q += dw / 6 * (a1[2] + 2 * a2[2] + 2 * a3[2] + a4[2])
    # q = int zeta dx (around an axis int zeta 2 pi x dx): zeta is the depth below the apex
    volume = 2 * (x * zeta - q) if c == 1 else math.pi * x**2 * zeta - q
    return x, zeta, volume


def gravity_cap(params: MesoParams) -> tuple[float, float]:
    """Half-width r and pressure P of the rigid-substrate sessile drop of the drop's volume at
    Young's angle theta_Y(lam_inf) under gravity (``params.bond`` > 0, full curvature): where
    the cold start of softwet.meso.equilibria puts its contact line. P is the model's
    pressure at the level of the undeformed surface, gamma_LV kappa_apex + rho g H
    (eq:varimeso-h with the hydrostatic term rho g (h + xi), docs/meso.md "Gravity").

    A cheap estimate of softwet.analysis.sessile_drop (whose root finding costs as much as the
    extra Newton iterations it saves): ``_sessile_end`` and a root in log b to 1e-8."""
    from scipy.optimize import brentq

    geom, bond = params.geom, params.bond
    c = 1 if geom.mirrored else 2
    theta = math.radians(params.theta_Y_inf_deg)
    gLV = params.surface.gamma_LV
    V = params.volume_value
    # in units gamma_LV = 1 the Bond number is rho g / gamma_LV (docs/meso.md, "Gravity")
    r0 = geom.cap_half_width(V, theta)

    def g(logb: float) -> float:
        return math.log(_sessile_end(math.exp(logb), bond, c, theta)[2] / V)

    # the circle's apex curvature sin(theta) / r0 is the largest: gravity flattens the apex
    hi = math.log(math.sin(theta) / r0)
    lo = hi
    g_lo = g(lo)
    while g_lo < 0:
        hi, lo = lo, lo - 2.0
        g_lo = g(lo)
    logb = lo if g_lo == 0 else brentq(g, lo, hi, xtol=1e-8)
    b = math.exp(logb)
    r, H, _ = _sessile_end(b, bond, c, theta)
    return r, gLV * (c * b + bond * H)


def d2f_dh2(params: MesoParams, h: float) -> float:
    """d2f/dh2 of the wetting potential at the prestretch (negative: spinodal; for eq:fhlambda
    at h > 2^(1/3) h_a), from its one symbolic expression (softwet.physics.wetting)."""
    return float(params.wetting.d2f_dh2(h, params.J_inf))


def domain_length(params: MesoParams, mesh: MeshOptions, r: float, pressure: float) -> float:
    """The domain's half-length (radius around an axis): mesh.domain_length(r, ell_ec), capped
    where the adsorption layer would hold more than ``film_share`` of the liquid, at least
    mesh.L_min r.

    Under the drop's pressure P the layer is h_a + P / f''(h_a) thick (eq:varimeso-h of the
    flat film, f'(h) = P, linearised), so the domain of area A(L) holds A(L) P / f''(h_a) of the
    volume int (h - h_a) dA. Around an axis A = pi L^2: on the default domain r + 15 ell_ec at
    h_a = 5e-4 the layer held 4 % of the liquid at ell_ec = 10 and took almost all of it at
    ell_ec = 40 (the drop, smaller, has a higher P: it dissolves into the layer), while
    theta_L changes by < 0.003 deg between L = r + 3 ell_ec and r + 15 ell_ec up to ell_ec =
    20 (docs/meso.md, "Axisymmetric drops"). In the plane A = L, 2e-4 of the liquid at ell_ec
    = 40: no cap by default there.
    """
    L = mesh.domain_length(r, params.ell_ec)
    share = mesh.film_share if mesh.film_share is not None else (
        None if params.geom.mirrored else FILM_SHARE)
    if share is None or not pressure > 0:
        return L
    geom = params.geom
    thick = pressure / d2f_dh2(params, params.h_a)  # the layer's excess thickness
    per_domain = params.volume_value / (2 if geom.mirrored else 1)
    unit = float(np.sum(geom.nodal_weights(np.array([0.0, 1.0]))))  # A(L) = unit L^dimension
    cap = (share * per_domain / (thick * unit)) ** (1 / geom.dimension)
    return max(min(L, cap), mesh.L_min * r)


def spinodal_wavelength(params: MesoParams, h0: float) -> float:
    """Fastest-growing wavelength 2 pi sqrt(2 gamma_LV / -f''(h0)) of a flat film on a rigid
    substrate (thin-film linear stability of eq:graddyn1)."""
    fpp = d2f_dh2(params, h0)
    if fpp >= 0:
        raise ParameterError("film_height", h0 / params.h_a,
                             f"> 2^(1/3) = {2 ** (1 / 3):.4f} (in h_a; spinodal, d2f/dh2 < 0)")
    return 2 * math.pi * math.sqrt(2 * params.surface.gamma_LV / -fpp)


def film(params: MesoParams, film_height: float = 3.0, amplitude: float = 1e-3, seed: int = 0,
         length: float | None = None, dx: float = 0.5, periodic: bool = True) -> Initial:
    """Flat film of mean height ``film_height`` h_a with a random perturbation.

    The perturbation is a sum of Fourier modes of the domain with wavenumbers up to twice the
    marginal one, sqrt(-f''/gamma_LV), normal random coefficients (``seed``) and RMS
    ``amplitude * film_height * h_a``. Uniform mesh of spacing ``dx`` h_a on [0, length]; the
    default length is 100 spinodal wavelengths (about 100 drops form).
    """
    h_a = params.h_a
    h0 = film_height * h_a
    lam_s = spinodal_wavelength(params, h0)
    L = 100 * lam_s if length is None else length
    if not (math.isfinite(L) and L > 0):
        raise ParameterError("length", L, "a finite value > 0")
    if not (math.isfinite(dx) and dx > 0):
        raise ParameterError("film_dx", dx, "a finite value > 0")
    if not (math.isfinite(amplitude) and 0 <= amplitude < 0.5):
        raise ParameterError("amplitude", amplitude, "0 <= amplitude < 0.5")
    if dx * h_a > lam_s / FILM_RESOLUTION:
        raise ParameterError("film_dx", dx, f"film_dx <= {lam_s / FILM_RESOLUTION / h_a:.4g}",
                             f"the spinodal wavelength {lam_s:.4g} needs {FILM_RESOLUTION:g} "
                             "elements")
    n = math.ceil(L / (dx * h_a))
    if n > MAX_NODES:
        raise ParameterError("film_dx" if length is None else "length", dx if length is None
                             else L, f"a film of at most {MAX_NODES:.0e} nodes",
                             f"length / (film_dx h_a) = {n:.3g} nodes (about "
                             f"{n * NODE_BYTES / 2**30:.3g} GiB)")
    n = max(n, 8)
    x, period = _periodic(np.linspace(0.0, L, n + 1), periodic)
    k_c = math.sqrt(-d2f_dh2(params, h0) / params.surface.gamma_LV)
    J = min(max(int(2 * k_c * L / (2 * math.pi)), 1), n // 2 - 1)
    a, b = np.random.default_rng(seed).standard_normal((2, J))
    c = np.zeros(n // 2 + 1, complex)
    c[1: J + 1] = a - 1j * b
    pert = np.fft.irfft(c, n)  # sum of a_j cos(k_j x) + b_j sin(k_j x), k_j = 2 pi j / L
    if not periodic:
        pert = np.append(pert, pert[0])
    rms = float(np.sqrt(np.mean(pert**2)))
    h = h0 + (amplitude * h0 / rms) * pert if rms > 0 else np.full_like(x, h0)
    return x, h, np.zeros_like(x), params.surface.du_inf * x, period


def substrate(params: MesoParams, mesh: MeshOptions = MESH,
              periodic: bool = False) -> Initial:
    """No drop (h = h_a) on a substrate with a Gaussian bump xi = 0.01 exp(-x^2 / (2 0.3^2)).

    Its integral relaxes as exp(-kappa t / zeta) (sec:mesomodel-summ). Uniform mesh on
    [-L, L] ([0, L] around an axis), L = mesh.domain_length(1, ell_ec), spacing
    min(0.3, ell_ec) / 10 (at least mesh.dx_cl h_a).
    """
    amp, width = SUBSTRATE_BUMP
    L = mesh.domain_length(1.0, params.ell_ec)
    dx = max(min(width, params.ell_ec) / 10, mesh.dx_cl * params.h_a)
    x0 = -L if params.geom.mirrored else 0.0
    n = int(math.ceil((L - x0) / dx))
    x, period = _periodic(np.linspace(x0, L, n + 1), periodic)
    xi = amp * np.exp(-(x**2) / (2 * width**2))
    return x, np.full_like(x, params.h_a), xi, params.surface.du_inf * x, period


def initial_condition(params: MesoParams, ic: InitialCondition,
                      mesh: MeshOptions = MESH) -> tuple[Initial, dict[str, Any]]:
    """The initial state and the settings that define it (defaults resolved). Around an axis
    the domain is the disc r in [0, L]: a periodic one is refused (a film defaults to open)."""
    initial = ic.initial
    mirrored = params.geom.mirrored
    if ic.periodic and not mirrored:
        raise ParameterError("periodic", True, f"False for the geometry {params.geometry!r}",
                             "its domain r in [0, L] is bounded by the axis")
    periodic = (initial == "film" and mirrored) if ic.periodic is None else ic.periodic
    meshs = {f"mesh_{k}": v for k, v in asdict(mesh).items()}
    if initial == "cap":
        params.check_drop()
        angle = default_angle(params) if ic.initial_angle is None else ic.initial_angle
        settings: dict[str, Any] = {"initial_angle": angle, **meshs}
        state = cap(params, angle, mesh, periodic)
    elif initial == "film":
        hf = 3.0 if ic.film_height is None else ic.film_height
        amplitude = 1e-3 if ic.amplitude is None else ic.amplitude
        seed = 0 if ic.seed is None else ic.seed
        film_dx = 0.5 if ic.film_dx is None else ic.film_dx
        L = 100 * spinodal_wavelength(params, hf * params.h_a) if ic.length is None else ic.length
        settings = {"film_height": hf, "amplitude": amplitude, "seed": seed, "length": L,
                    "film_dx": film_dx}
        state = film(params, hf, amplitude, seed, ic.length, film_dx, periodic)
    else:
        settings = dict(meshs)
        state = substrate(params, mesh, periodic)
    return state, {"initial": initial, "periodic": periodic, **settings}


def rigid_drop(params: MesoParams, x: np.ndarray, r_pin: float, theta: float
               ) -> tuple[np.ndarray, float]:
    """The equilibrium film h(x) of a drop on the rigid prestretched substrate, and its Laplace
    pressure P: the initial guess of the equilibrium solver, good up to theta -> 90 deg.

    On a flat substrate the Euler-Lagrange equation of eq:thinfilm has the first integral
    gamma_LV / m(h') + f(h) - P h = gamma_LV + f(h_a) - P h_a (full curvature; gamma_LV h'^2 / 2
    = f(h) - f(h_a) - P (h - h_a) in the long-wave form), which gives h' as a function of h. The
    core of the drop, where f is negligible, is the circular cap of angle theta (rad) with
    P = gamma_LV sin(theta) / r; the contact region, from 30 h_a down to the film, is integrated
    from h'(h); the profile is placed so that h = H_PIN h_a at |x| = r_pin. Around an axis the
    core is the spherical cap, P = 2 gamma_LV sin(theta) / r, and the contact region takes the
    plane integral with the meridional part P / 2 of the pressure (the hoop curvature, ~ sin
    theta / r across the thin contact region, balances the rest): no exact first integral there.
    """
    s, h_a = params.surface, params.h_a
    gLV, lam = s.gamma_LV, params.J_inf  # the argument of f far away (eq:fhlambda)
    wet = params.wetting
    f_a = float(wet(h_a, lam))
    hc = H_CORE * h_a
    # h from the film to hc, clustered at h_a, where the slope vanishes exponentially
    hh = h_a + (hc - h_a) * np.geomspace(1e-6, 1.0, 400)
    geom = params.geom
    # the core: the circular cap; in the long-wave form a parabola of edge slope 2 sin(theta/2),
    # where gamma_LV h'^2 / 2 = gamma_LV (1 - cos theta) far from the substrate
    curvatures = geom.laplace_pressure(1.0, 1.0, math.pi / 2)  # principal curvatures: 1 or 2
    edge = 2 * math.sin(theta / 2)

    def core(ax: np.ndarray, r: float, P: float) -> np.ndarray:
        if params.long_wave:
            return P / (2 * curvatures * gLV) * (r**2 - ax**2)
        return geom.cap_height(ax, r, theta)

    r = r_pin
    for _ in range(3):  # place h = H_PIN h_a at r_pin
        P = (curvatures * gLV * edge / r if params.long_wave
             else geom.laplace_pressure(gLV, r, theta))
        rest = f_a - wet(hh, lam) + P / curvatures * (hh - h_a)
        slope = (np.sqrt(np.maximum(-2 * rest / gLV, 0.0)) if params.long_wave else
                 np.sqrt(np.maximum(1 / np.minimum(1 + rest / gLV, 1.0) ** 2 - 1, 0.0)))
        slope = np.maximum(slope, 1e-12)
        # distance from the point where the cap reaches hc: the integral of dh / h' up to hc
        inv = 1 / slope
        steps = (inv[1:] + inv[:-1]) / 2 * np.diff(hh)
        grid = np.linspace(0.0, r, 2001)
        x_core = float(np.interp(-(hc - h_a), -core(grid, r, P), grid))  # core(x_core) = hc - h_a
        x_h = x_core + np.concatenate([np.cumsum(steps[::-1])[::-1], [0.0]])  # decreasing in h
        r += r_pin - float(np.interp(H_PIN * h_a, hh, x_h))
    ax = np.abs(np.asarray(x, float))
    h = h_a + np.maximum(core(ax, r, P), 0.0)
    edge = ax > x_core
    h[edge] = np.interp(ax[edge], x_h[::-1], hh[::-1], left=hc, right=h_a)
    return h, float(P)
