"""The neo-Hookean drop problem as NGSolve forms: one energy, the drop's work, eq:mueq.

Unknowns: the displacement U (P2) and the pressure p (P1) of the Taylor-Hood pair, plus six
numbers: theta_L, the current contact-line position r = x(R, 0), and the one-sided surface
tangents r'(R-) = (a_i, b_i), r'(R+) = (a_o, b_o). The energy eq:Echi is written once
(``energy_densities``); its first and second variations come from NGSolve's automatic
differentiation (``Variation``), the same expressions give the energy's value. The drop's
traction eq:work is a follower load (point forces gamma_LV t at the contact lines, the Laplace
pressure Delta P = gamma_LV sin(theta_L) / r along the current normal) whose Jacobian NGSolve
linearises exactly, and theta_L is closed by mu_SV(lam_o) = mu_SL(lam_i) (eq:mueq).

One-sided tangents: along a surface edge of a P2 field r'(X) is linear, so its end value is
extracted exactly as int w r' dX with the weight w = (4 - 6 s / d) / d on the adjacent segment of
length d (s = distance from the contact line), which integrates 1 and s^1 to 1 and 0.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import ngsolve as ng
import numpy as np

from softwet.errors import ConvergenceError, ParameterError
from softwet.macro.drop import DropShape, drop_shape
from softwet.macro.params import MacroParams
from softwet.physics.surface import gamma, mu

#: Names of the scalar unknowns, in the order of the NumberSpaces.
NUMBERS = ("theta", "r", "a_i", "b_i", "a_o", "b_o")
#: the scalar unknown added by gravity (bond > 0): the contact-line height y_cl = U_y(R, 0)
GRAVITY_NUMBERS = ("y_cl",)


_THREADS = [0]  # the task manager's thread count, once set


def parallel() -> ng.TaskManager:
    """NGSolve's task manager for an assembly: it halves a residual or a linearisation on two
    cores (docs/benchmarks.md). Entered per call, not around a whole solve: its idle threads
    would compete with PARDISO's. MKL_NUM_THREADS, where set (a sweep worker sharing the cores:
    softwet.sweep.pool), bounds the threads of both."""
    n = os.environ.get("MKL_NUM_THREADS", "")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    n = int(n) if n.isdigit() and int(n) > 0 else cores or 1
    if _THREADS[0] != n:
        ng.SetNumThreads(n)
        _THREADS[0] = n
    return ng.TaskManager()


def surface_tangent(u: Any) -> Any:
    """r'(X) = (I + grad_s U) e_X on Y = 0: the current surface tangent per reference length."""
    return (ng.Id(2) + ng.Grad(u).Trace()) * ng.CF((1.0, 0.0))


def weighted(expr: Any, factor: Any) -> Any:
    """expr times a geometry factor (none in the plane, where the factor is 1)."""
    return expr if isinstance(factor, int) and factor == 1 else expr * factor


def energy_densities(u: Any, p: Any, params: MacroParams, G: Any,
                     gamma_SV1: Any = None) -> tuple[Any, Any, Any]:
    """Densities of eq:Echi per reference measure: bulk W(F) with the pressure multiplier, and
    the surface energies J gamma_SL(J), J gamma_SV(J) with J the area stretch.

    W = G/2 (I_1 - 3) - p (det F - 1) (incompressible neo-Hookean; in the plane, plane strain:
    G/2 (tr F F^T - 2) - p (det F - 1)); in the plane J = lam = |r'| (eq:stretch, eq:rheology).
    The geometry supplies the invariants and the area stretch (softwet.physics.geometry).

    A compressible substrate (``params.poisson`` nu < 1/2) adds the perturbed-Lagrangian term
    -(1 - 2 nu) (p - G)^2 / (2 G): eliminating p (p = G - Lambda' (det F - 1)) gives
    W = G/2 (I_1 - 3) - G (det F - 1) + Lambda'/2 (det F - 1)^2 with Lambda' = G / (1 - 2 nu),
    stress free at F = I, whose linearisation is G eps:eps + lambda/2 (tr eps)^2 with the Lame
    lambda = 2 G nu / (1 - 2 nu) (docs/macro.md, Compressible substrates). The mixed form keeps
    the Taylor-Hood pair free of locking as nu -> 1/2; at nu = 1/2 the term is left out, so the
    incompressible forms are those of the paper bit for bit.
    """
    s, geom = params.surface, params.geom
    F = ng.Id(2) + ng.Grad(u)
    X, x = ng.x, ng.x + u[0]
    I1_minus_3, det = geom.bulk_invariants(F, X, x, ng)
    W = G / 2 * I1_minus_3 - p * (det - 1)
    if params.poisson != 0.5:
        W = W - (1 - 2 * params.poisson) / (2 * G) * (p - G) ** 2
    lam = geom.area_stretch(ng.Norm(surface_tangent(u)), X, x, ng)
    e_wet = lam * gamma(lam, s.gamma_SL0, s.gamma_SL1, xp=ng)
    g1 = s.gamma_SV1 if gamma_SV1 is None else gamma_SV1
    e_dry = lam * gamma(lam, s.gamma_SV0_value, g1, xp=ng)
    m = geom.measure(X, ng)
    return weighted(W, m), weighted(e_wet, m), weighted(e_dry, m)


def extraction_weight(d: Any, inside: bool, R: float = 1.0) -> Any:
    """Weight whose integral over the segment next to X = R gives the end value of a linear field."""
    s = (R - ng.x) if inside else (ng.x - R)
    return ng.IfPos(s, ng.IfPos(d - s, (4 - 6 * s / d) / d, 0.0), 0.0)


class GravityLoad:
    """The drop's pressure on the wetted substrate under gravity (docs/macro.md, Gravity):
    p(y) = p_cl(theta, r) + rho g (y_cl - y), y the current height of the substrate point, y_cl
    that of the contact line and p_cl the pressure there from the drop's free surface
    (softwet.macro.drop: Young-Laplace with hydrostatic pressure, the Bo > 0 form of eq:work's
    Delta P). In units R = 1, rho g = Bo gamma_LV.

    p_cl enters the forms as its linear model about (theta*, r*), p_cl* + dp/dtheta (theta -
    theta*) + dp/dr (r - r*), whose coefficients are ``ngsolve.Parameter``s that ``update``
    refreshes from the drop solver at every state the residual or the Jacobian is evaluated at:
    the residual is then exact and the Jacobian Newton's. One instance is shared by the model
    and its enriched copy (refinement indicators).
    """

    def __init__(self, params: MacroParams) -> None:
        s = params.surface
        self.params = params
        self.rho_g = params.bond * s.gamma_LV
        shape = drop_shape(math.radians(params.theta_Y_inf_deg), s.lam_inf, params.bond,
                           params.geometry, s.gamma_LV)   # the start: x(R) = lam_inf R
        self.shape: DropShape = shape
        self.p0, self.dp_theta, self.dp_r = (ng.Parameter(v) for v in
                                             (shape.p_cl, shape.dp_dtheta, shape.dp_dr))
        self.theta0, self.r0 = ng.Parameter(shape.theta), ng.Parameter(shape.r)

    def pressure(self, theta: Any, r: Any, y_cl: Any, u: Any) -> Any:
        """p(y) on the current wetted surface (y = U_y on Y = 0) as a coefficient function."""
        p_cl = self.p0 + self.dp_theta * (theta - self.theta0) + self.dp_r * (r - self.r0)
        return p_cl + self.rho_g * (y_cl - u[1])

    def update(self, theta: float, r: float, surface: bool = False) -> DropShape:
        """The drop shape at (theta, r) (warm-started from the last one; ``surface``: with its
        sampled free surface) and the linear model of p_cl about it; raises
        ParameterError/ConvergenceError where there is no shape."""
        s = self.params.surface
        shape = drop_shape(theta, r, self.params.bond, self.params.geometry, s.gamma_LV,
                           start=self.shape, surface=surface)
        self.shape = shape
        for par, val in ((self.p0, shape.p_cl), (self.dp_theta, shape.dp_dtheta),
                         (self.dp_r, shape.dp_dr), (self.theta0, theta), (self.r0, r)):
            par.Set(val)
        return shape


@dataclass
class MacroModel:
    """Finite-element spaces and the residual form on ``mesh`` (Taylor-Hood of ``order``/order-1).

    ``G``, ``theta0`` (prescribed angle, rad) and the segment sizes next to the contact line are
    ``ngsolve.Parameter``s, so that a stiffness chain or a refined mesh reuses the forms.
    ``gravity``: the GravityLoad (bond > 0; made here unless shared with another model).
    """

    mesh: ng.Mesh
    params: MacroParams
    order: int = 2
    gravity: GravityLoad | None = None

    def __post_init__(self) -> None:
        prm, s = self.params, self.params.surface
        self.G = ng.Parameter(prm.G)
        self.gamma_SV1 = ng.Parameter(s.gamma_SV1)      # a homotopy parameter when starting
        self.theta0 = ng.Parameter(math.radians(prm.prescribed_angle or 90.0))
        self.d_in, self.d_out = ng.Parameter(1.0), ng.Parameter(1.0)
        self.mu_active = ng.Parameter(0.0 if prm.prescribed_angle is not None else 1.0)
        fixed_x = "bottom|side" + ("" if prm.full_domain else "|axis")
        V = ng.VectorH1(self.mesh, order=self.order, dirichletx=fixed_x, dirichlety="bottom",
                        autoupdate=True)
        Q = ng.H1(self.mesh, order=self.order - 1, autoupdate=True)
        # on the surface only: volume elements then do not carry the six scalars
        if prm.bond > 0 and self.gravity is None:
            self.gravity = GravityLoad(prm)
        self.names = NUMBERS + (GRAVITY_NUMBERS if prm.bond > 0 else ())
        nums = [ng.NumberSpace(self.mesh, definedon=self.mesh.Boundaries("wet|dry"), autoupdate=True)
                for _ in self.names]
        self.fes = ng.FESpace([V, Q, *nums], autoupdate=True)
        trials, tests = self.fes.TnT()
        (u, p, th, r, ai, bi, ao, bo), (v, _q, tth, tr, tai, tbi, tao, tbo) = trials[:8], tests[:8]
        gLV = s.gamma_LV
        W, e_wet, e_dry = energy_densities(u, p, prm, self.G, self.gamma_SV1)
        rp = surface_tangent(u)
        point = ng.comp.DifferentialSymbol(ng.BBND)
        clR = point(definedon=self.mesh.BBoundaries("clR"))
        a = ng.BilinearForm(self.fes)
        # Compile() flattens the expression trees (no C++ compiler; the same numbers to round-off):
        # around an axis, whose hoop terms make them deep, assembly and residuals get much faster
        a += ng.Variation(W.Compile() * ng.dx)
        a += ng.Variation(e_wet.Compile() * ng.ds("wet"))
        a += ng.Variation(e_dry.Compile() * ng.ds("dry"))
        # eq:work: Laplace pressure along the current normal, lam n = (-y', x'), on the current
        # area; the contact-line pull gamma_LV t along the current contact line. Under gravity
        # the pressure is hydrostatic, p(y) (GravityLoad), with y_cl = U_y(R, 0) extracted below
        geom = prm.geom
        if self.gravity is None:
            dP = geom.laplace_pressure(gLV, r, th, ng)
        else:
            dP = self.gravity.pressure(th, r, trials[8], u)
            a += (trials[8] - u[1]) * tests[8] * clR
        area = geom.measure(ng.x + u[0], ng)
        a += weighted(dP * (-rp[1] * v[0] + rp[0] * v[1]), area) * ng.ds("wet")
        line = geom.measure(r, ng)
        a += weighted(-gLV * ng.InnerProduct(ng.CF((-ng.cos(th), ng.sin(th))), v), line) * clR
        if prm.full_domain:
            clL = point(definedon=self.mesh.BBoundaries("clL"))
            a += weighted(-gLV * ng.InnerProduct(ng.CF((ng.cos(th), ng.sin(th))), v),
                          line) * clL
        a += (r - (ng.x + u[0])) * tr * clR
        w_i, w_o = extraction_weight(self.d_in, True), extraction_weight(self.d_out, False)
        ds_wet, ds_dry = ng.ds("wet", bonus_intorder=2), ng.ds("dry", bonus_intorder=2)
        a += w_i * (rp[0] - ai) * tai * ds_wet + w_i * (rp[1] - bi) * tbi * ds_wet
        a += w_o * (rp[0] - ao) * tao * ds_dry + w_o * (rp[1] - bo) * tbo * ds_dry
        # theta row: eq:mueq, or theta = theta0 (prescribed, or held on meshes too coarse for it);
        # mu of the area stretch J: around an axis lam_s times the hoop stretch r / R, which is
        # continuous, so the jump is one of lam_s (docs/macro.md)
        lam_i = geom.area_stretch(ng.sqrt(ai * ai + bi * bi), 1.0, r, ng)
        lam_o = geom.area_stretch(ng.sqrt(ao * ao + bo * bo), 1.0, r, ng)
        m = self.mu_active
        a += (m * (mu(lam_o, self.gamma_SV1) - mu(lam_i, s.gamma_SL1))
              + (1 - m) * (th - self.theta0)) * tth * clR
        self.form = a

    # -- evaluation (the forms on the process's cores) ------------------------------------------
    def apply(self, vec: ng.BaseVector, res: ng.BaseVector) -> None:
        """res := the residual at the state vec."""
        with parallel():
            self.form.Apply(vec, res)

    def linearize(self, vec: ng.BaseVector) -> None:
        """form.mat := the Jacobian at the state vec."""
        with parallel():
            self.form.AssembleLinearization(vec)

    # -- bookkeeping ---------------------------------------------------------------------------
    @property
    def mirror(self) -> float:
        """2 where the mesh is the half of a mirror-symmetric substrate, else 1."""
        return 2.0 if self.params.geom.mirrored and not self.params.full_domain else 1.0

    def free_mask(self) -> np.ndarray:
        """The free (not Dirichlet) dofs as a boolean array."""
        return np.array(list(self.fes.FreeDofs()), dtype=bool)

    def number_dofs(self) -> np.ndarray:
        """Global dof numbers of the scalar unknowns (``names``: NUMBERS, then GRAVITY_NUMBERS)."""
        return np.array([self.fes.Range(2 + k).start for k in range(len(self.names))])

    def update_load(self, vec: np.ndarray) -> bool:
        """Refresh the gravity load's linear model at the state ``vec`` (no-op without gravity);
        False where the drop has no shape there (a wild trial step: the caller backtracks)."""
        if self.gravity is None:
            return True
        k = self.number_dofs()
        try:
            self.gravity.update(float(vec[k[0]]), float(vec[k[1]]))
        except (ParameterError, ConvergenceError):
            return False
        return True

    def set_contact_segments(self, d_in: float, d_out: float) -> None:
        self.d_in.Set(d_in)
        self.d_out.Set(d_out)

    def homogeneous_state(self, gf: ng.GridFunction) -> None:
        """The prestretched substrate before the drop: x = lam X, y = t Y, p = G t / a, with the
        area stretch a and thickness stretch t of the geometry's prestretch (a = lam, t = 1 / lam
        in plane strain, a = lam^2, t = 1 / lam^2 equibiaxially; a compressible substrate's t
        from softwet.physics.geometry.thickness_stretch).

        p makes the flat surface traction free: the first Piola stress of W, G F - p cof F, has
        the normal component G t - p a = 0 (p = G t^2 when incompressible); theta starts at
        Young's angle at the prestretch.
        """
        lam, nu = self.params.surface.lam_inf, self.params.poisson
        a, t = self.params.geom.prestretch(lam, nu)
        comps = gf.components
        comps[0].Set(ng.CF(((lam - 1) * ng.x, (t - 1) * ng.y)))
        # t^2 = t / a when incompressible, kept in that form so that nu = 1/2 is bit for bit
        comps[1].Set(self.G.Get() * (t**2 if nu == 0.5 else t / a))
        theta = self.params.prescribed_angle or self.params.theta_Y_inf_deg
        for k, val in enumerate([math.radians(theta), lam, lam, 0.0, lam, 0.0]):
            comps[2 + k].vec[0] = val

    def wet_integrals(self, gf: ng.GridFunction) -> dict[str, float]:
        """Integrals over the current wetted surface, for the whole drop, by the quadrature of
        the forms (exact for these polynomials of the P2 state): ``area`` (the base), the
        ``depression`` int (y_cl - y) dA (liquid below the contact-line level), ``depth_moment``
        int (y_cl^2 - y^2) / 2 dA (its potential energy over rho g), and ``pressure_force``, the
        vertical force of the drop's pressure on the substrate, int p (lam n)_y dA (gravity)."""
        u = gf.components[0]
        y_cl = float(u(self.mesh(1.0, 0.0))[1])
        geom, rp = self.params.geom, surface_tangent(u)
        dA = weighted(rp[0], geom.measure(ng.x + u[0], ng))     # dA = measure(x) x'(X) dX
        parts = {"area": ng.CF(1.0), "depression": y_cl - u[1],
                 "depth_moment": (y_cl * y_cl - u[1] * u[1]) / 2}
        if self.gravity is not None:
            k = self.number_dofs()
            vec = gf.vec.FV().NumPy()
            parts["pressure_force"] = self.gravity.pressure(vec[k[0]], vec[k[1]], vec[k[6]], u)
        return {name: self.mirror * ng.Integrate(f * dA, self.mesh, order=8,
                                                 definedon=self.mesh.Boundaries("wet"))
                for name, f in parts.items()}

    def numbers(self, gf: ng.GridFunction) -> dict[str, float]:
        return {name: float(gf.components[2 + k].vec[0]) for k, name in enumerate(self.names)}

    def energy(self, gf: ng.GridFunction) -> dict[str, float]:
        """Elastic and surface energy of the state (eq:Echi), for the whole drop."""
        u, p = gf.components[0], gf.components[1]
        W, e_wet, e_dry = energy_densities(u, p, self.params, self.params.G)
        mesh = self.mesh
        mirror = self.mirror
        el = mirror * ng.Integrate(W, mesh, order=2 * self.order)
        wet = mirror * ng.Integrate(e_wet, mesh, definedon=mesh.Boundaries("wet"), order=8)
        dry = mirror * ng.Integrate(e_dry, mesh, definedon=mesh.Boundaries("dry"), order=8)
        geom = self.params.geom
        det = geom.bulk_invariants(ng.Id(2) + ng.Grad(u), ng.x, ng.x + u[0], ng)[1]
        area = mirror * ng.Integrate(weighted(det, geom.measure(ng.x, ng)), mesh,
                                     order=2 * self.order)
        ref = mirror * ng.Integrate(weighted(ng.CF(1.0), geom.measure(ng.x, ng)), mesh,
                                    order=2 * self.order)
        return {"elastic": el, "surface_SL": wet, "surface_SV": dry, "area": area,
                "reference_area": ref}

    def flat_energy(self) -> float:
        """Energy of the flat prestretched substrate without drop (the whole surface dry), by the
        same quadrature as ``energy``: the reference of the excess energy."""
        gf = ng.GridFunction(self.fes)
        self.homogeneous_state(gf)
        u, p = gf.components[0], gf.components[1]
        W, _, e_dry = energy_densities(u, p, self.params, self.params.G)
        mesh = self.mesh
        el = ng.Integrate(W, mesh, order=2 * self.order)
        dry = ng.Integrate(e_dry, mesh, definedon=mesh.Boundaries("wet|dry"), order=8)
        return self.mirror * (el + dry)
