"""Equilibria of the neo-Hookean model on adaptively refined meshes, and stiffness chains.

``equilibrium`` solves on the 48 x 48 start mesh and refines ``levels`` times, each level warm
started from the prolongated solution of the previous one. ``chain`` follows the stiffness: every
point starts from the previous solution on the previous (finest) mesh.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import ngsolve as ng
import numpy as np
import xarray as xr

from softwet.errors import ConvergenceError, InadmissibleError, ParameterError
from softwet.macro.mesh import contact_neighbours, min_element_size, top_nodes
from softwet.macro.model import MacroModel
from softwet.macro.params import NEWTON, MacroParams, RefineOptions
from softwet.macro.refine import (
    contact_line_elements,
    goal_weights,
    indicators,
    refine,
    start_mesh,
    symmetrise,
)
from softwet.macro.solver import BorderedSolver, jacobian, newton
from softwet.physics.surface import check_admissible
from softwet.solvers import NewtonOptions, NewtonStats

#: Softness at which Newton converges from the flat substrate on any start mesh; a failing
#: solve from the flat state is continued from here (in log ell_ec, either direction).
ELL_START = 0.1
#: eq:mueq needs a stretch jump at the contact line; an element of size d resists it with a
#: force ~ G d, so with an asymmetric Shuttleworth effect the mu condition has no discrete solution
#: until G d << gamma_LV. Coarser levels hold theta_L at Young's angle (they only build the mesh).
MU_RESOLVED = 0.1
#: Newton tolerance of the levels before the last: their solutions are the next level's start
#: and its refinement indicators, whose discretisation residuals are many orders larger (the
#: final mesh and theta_L are unchanged, tests/macro/test_model.py)
INTERMEDIATE_TOL = 1e-7
#: Jacobians of the direct attempt where a continuation can take over: from a good start
#: Newton needs fewer; a longer damped search costs more than the continuation
DIRECT_JACOBIANS = 3


@dataclass
class LevelStats:
    """One refinement level: size, work and the converging quantities."""

    level: int
    elements: int
    dofs: int
    h_min: float
    newton_iterations: int
    seconds: float
    theta_L_deg: float
    ridge_height: float
    lam_SL: float
    lam_SV: float
    angle: str = "mu"          # how theta_L was fixed: "mu" (eq:mueq), "prescribed", "held", or
    #                            "pre-refined" (not solved: RefineOptions.pre_refine; NaN values)


class MacroSolver:
    """Mesh, forms, state and the enriched space of the indicator, kept across levels and chains."""

    def __init__(self, params: MacroParams, refine_opts: RefineOptions | None = None,
                 newton_opts: NewtonOptions | None = None) -> None:
        refine_opts, newton_opts = _options(refine_opts, newton_opts)
        # a solver's mesh serves one equilibrium unless a chain made "auto" concrete already
        refine_opts = refine_opts.for_mesh(False, params.prescribed_angle is not None)
        self.params, self.refine_opts, self.newton_opts = params, refine_opts, newton_opts
        self.mesh = start_mesh(params, refine_opts)   # checks the resolution first
        self.model = MacroModel(self.mesh, params)
        # one gravity load for both: the indicator sees the pressure of the converged state
        self.enriched = MacroModel(self.mesh, params, order=3, gravity=self.model.gravity)
        self.gf = ng.GridFunction(self.model.fes, autoupdate=True)
        self.gf3 = ng.GridFunction(self.enriched.fes, autoupdate=True)
        self.model.homogeneous_state(self.gf)
        self.ell_ec: float | None = None        # softness of the current converged state
        self.ell_ec_target = params.ell_ec      # softness the continuation steps solve at
        self.levels: list[LevelStats] = []
        self.newton_stats: list[NewtonStats] = []
        self.refinements = 0                    # levels refined so far (at most max_levels)
        self.coarse = False                     # solving a level that is not the last
        self.limited: MacroEquilibrium | None = None  # run_levels stopped early (constant gamma)
        self.converged: list[tuple[float, np.ndarray]] = []  # (log ell_ec, state) on this mesh
        self._jacobian: list = []   # the last factorisation of a Newton solve (solver.newton)
        #: the predictor of a warm start: the tangent (else the secant; solve(fallbacks=False)
        #: and a chain's retry of a refused point use the secant, see chain)
        self.tangent = True

    # -- solving -------------------------------------------------------------------------------
    def _newton(self, ell_ec: float, max_jacobians: int | None = None) -> NewtonStats:
        self.model.G.Set(self.params.surface.gamma_LV / ell_ec)
        opts = self.newton_opts
        if self.coarse:  # a level that only leads to the next one: INTERMEDIATE_TOL is enough
            opts = replace(opts, tol=max(opts.tol, INTERMEDIATE_TOL))
        # the residual is a force per unit length of contact line times the geometry's measure
        # there (1 in the plane, 2 pi R around an axis): scaled so, the tolerance means the same
        opts = replace(opts, tol=opts.tol * self.params.geom.measure(1.0))
        self._predict(math.log(ell_ec))
        st = newton(self.model, self.gf, opts, f" at ell_ec = {ell_ec:.4g}", max_jacobians,
                    self._jacobian)
        self.model.update_load(self.gf.vec.FV().NumPy())  # gravity: at the state newton kept
        self.newton_stats.append(st)
        self.ell_ec = ell_ec
        self.converged = [*self.converged[-1:], (math.log(ell_ec), self.gf.vec.FV().NumPy().copy())]
        return st

    def _predict(self, t: float) -> None:
        """Tangent predictor in log ell_ec from the last converged state on this mesh (the
        current state), or (``tangent`` false, or without its factorisation) the secant from
        the last two. Without a predictor the direct attempts of a half-decade chain step
        failed and fell back on a continuation; with the secant two of the 11-point chain's
        did, with the tangent none (docs/benchmarks.md). Near a fold (Neumann's triangle
        closing, chain(until_lost=True)) the tangent overshoots: there the secant is used."""
        x = self.gf.vec.FV().NumPy()
        if not self.converged:
            return
        t1, x1 = self.converged[-1]
        if t == t1 or x1.size != x.size or not np.array_equal(x, x1):
            return
        if self.tangent and self._jacobian and self._jacobian[0].n == x.size:
            x[:] = x1 + (t - t1) * self._tangent(t1)
        elif len(self.converged) == 2 and self.converged[0][0] != t1:
            t0, x0 = self.converged[0]
            x[:] = x1 + (x1 - x0) * ((t - t1) / (t1 - t0))

    def _tangent(self, t: float) -> np.ndarray:
        """dz/dt = -J^-1 dR/dt at the converged state (t = log ell_ec), J the last
        factorisation of its Newton solve. R depends on t through G = gamma_LV e^-t only, and
        affinely (eq:Echi: G/2 (I_1 - 3); a compressible substrate's (p - G)^2 / G nearly so),
        so dR/dt = -G dR/dG is a difference in G."""
        G, G_now = self.params.surface.gamma_LV * math.exp(-t), self.model.G.Get()
        vec = self.gf.vec
        mask = self.model.free_mask()
        res = vec.CreateVector()
        r = []
        for g in (G, 2 * G):
            self.model.G.Set(g)
            self.model.apply(vec, res)
            r.append(np.where(mask, res.FV().NumPy(), 0.0))
        self.model.G.Set(G_now)   # the stiffness the caller solves at
        return self._jacobian[0].solve(r[1] - r[0])     # -J^-1 (-G (r(2G) - r(G)) / G)

    def _continue(self, set_value: Callable[[float], None], t0: float, t1: float,
                  what: str) -> int:
        """Adaptive steps of t from t0 (converged) to t1, each a Newton solve; returns iterations."""
        its, t, step, history = 0, t0, (t1 - t0) / 4, []
        backup = self.gf.vec.CreateVector()
        while abs(t1 - t) > 1e-14 * max(1.0, abs(t1)):
            t_new = t + step if abs(step) < abs(t1 - t) else t1
            backup.data = self.gf.vec
            try:
                set_value(t_new)
                its += self._newton(self.ell_ec_target).iterations
                t, step = t_new, step * 1.5
            except ConvergenceError as err:
                history += err.history
                self.gf.vec.data = backup
                step /= 2
                if abs(step) < 1e-4 * max(1.0, abs(t1 - t0)):
                    set_value(t)
                    raise ConvergenceError(f"continuation in {what} stalled at {t:.6g} on the "
                                           f"way to {t1:.6g}", history) from err
        return its

    def solve(self, ell_ec: float, fallbacks: bool = True) -> int:
        """Converge at ``ell_ec`` on the current mesh; returns the Newton iterations spent.

        Newton from the current state first. If it fails: continuation in log(ell_ec) from the
        last converged softness; from the flat substrate (or if that fails too), a homotopy
        that starts at ELL_START with the symmetric Shuttleworth effect (stretch continuous),
        ramps gamma_SV^1 to its value and then ell_ec to the target. ``fallbacks`` false: Newton
        from the current state only (the caller continues itself, as ``chain(until_lost=True)``).
        Raises ConvergenceError when even the smallest step fails.
        """
        self.model.set_contact_segments(*contact_neighbours(self.mesh))
        s = self.params.surface
        backup = self.gf.vec.CreateVector()
        backup.data = self.gf.vec
        self.ell_ec_target = ell_ec
        can_continue = self.ell_ec is not None and self.ell_ec != ell_ec
        tangent, self.tangent = self.tangent, self.tangent and fallbacks
        try:
            return self._newton(ell_ec, DIRECT_JACOBIANS if can_continue else None).iterations
        except ConvergenceError as err:
            if not fallbacks:
                self.gf.vec.data = backup
                raise
            first = err
        finally:
            self.tangent = tangent

        def set_ell(t: float) -> None:
            self.ell_ec_target = math.exp(t)

        if can_continue:
            self.gf.vec.data = backup
            try:
                return self._continue(set_ell, math.log(self.ell_ec), math.log(ell_ec),
                                      "log ell_ec")
            except ConvergenceError:
                pass
        # homotopy from the flat substrate
        self.model.G.Set(s.gamma_LV / ELL_START)
        self.model.homogeneous_state(self.gf)
        self.converged = []
        self.model.gamma_SV1.Set(s.gamma_SL1)
        self.ell_ec_target = ELL_START
        try:
            its = self._newton(ELL_START).iterations
            its += self._continue(self.model.gamma_SV1.Set, s.gamma_SL1, s.gamma_SV1, "gamma_SV1")
            if ell_ec != ELL_START:
                its += self._continue(set_ell, math.log(ELL_START), math.log(ell_ec), "log ell_ec")
        except ConvergenceError as err:
            self.model.gamma_SV1.Set(s.gamma_SV1)
            raise ConvergenceError(f"no equilibrium at ell_ec = {ell_ec:.4g}: Newton failed "
                                   f"({first}) and the homotopy failed ({err})",
                                   first.history + err.history) from err
        return its

    def mu_resolved(self, ell_ec: float, d: float | None = None) -> bool:
        """Whether contact-line segments of size ``d`` (default: the mesh's) carry the stretch
        jump of eq:mueq at ``ell_ec`` (see MU_RESOLVED)."""
        s = self.params.surface
        d = max(contact_neighbours(self.mesh)) if d is None else d
        return s.gamma_SV1 == s.gamma_SL1 or s.gamma_LV / ell_ec * d <= MU_RESOLVED * s.gamma_LV

    def choose_angle_mode(self, ell_ec: float, last: bool = True) -> str:
        """Switch eq:mueq on where the mesh can carry the stretch jump (see MU_RESOLVED)."""
        if self.params.prescribed_angle is not None:
            return "prescribed"
        if self.mu_resolved(ell_ec) or last:
            self.model.mu_active.Set(1.0)
            return "mu"
        self.model.mu_active.Set(0.0)
        self.model.theta0.Set(math.radians(self.params.theta_Y_inf_deg))
        return "held"

    def refine(self, geometric: bool = False) -> int:
        """One adaptive level: indicators on the enriched space, mark, bisect, prolongate; or,
        ``geometric``, bisect the contact-line elements (RefineOptions.pre_refine)."""
        self.converged = []                     # states of the old mesh
        if geometric:
            self.refinements += 1
            return refine(self.mesh, contact_line_elements(self.mesh).astype(float), 0.5)
        ro = self.refine_opts
        eta = indicators(self.model, self.enriched, self.gf, self.gf3)
        fraction = ro.fraction
        if ro.goal == "theta_L" and self.model.mu_active.Get() > 0:
            # the share of the error in theta_L: residual times dual weight (not squared)
            eta = np.sqrt(eta) * goal_weights(self.model, self._current_jacobian())
            fraction = ro.goal_fraction
        if self.params.full_domain:
            eta = symmetrise(self.mesh, eta)
        self.refinements += 1
        return refine(self.mesh, eta, fraction)

    def _current_jacobian(self) -> BorderedSolver:
        """The factorisation Newton kept, if it is of this mesh (a solve that started converged
        keeps none), else one at the current state."""
        if self._jacobian and self._jacobian[0].n == self.model.fes.ndof:
            return self._jacobian[0]
        return jacobian(self.model, self.gf)

    def _limited(self, res: MacroEquilibrium, level: int, err: ConvergenceError
                 ) -> MacroEquilibrium:
        ridge = [st.ridge_height for st in res.levels]
        change = abs(ridge[-1] - ridge[-2]) if len(ridge) > 1 else float("nan")
        msg = (f"constant surface energies: the finite-strain contact line is singular (the solid "
               f"surface folds at the tip), and Newton failed on level {level} "
               f"(contact-line elements {min(contact_neighbours(self.mesh)):.3g} R): the result "
               f"is that of level {level - 1} (elements {res.h_min:.3g} R); the ridge height "
               f"{ridge[-1]:.6g} changed by {change:.3g} at its last level, theta_L is the "
               f"prescribed angle. A Shuttleworth coefficient gamma^1 > 0 regularises the "
               f"contact line ({str(err).split(';')[0]})")
        warnings.warn(msg, RuntimeWarning, stacklevel=3)
        res.warnings.append(msg)
        return res

    def planned_levels(self, ell_ec: float) -> int:
        """The levels ``run_levels`` refines: RefineOptions.levels, more on stiff substrates (to
        resolve ell_ec at the contact line, RefineOptions.ell_resolution), up to max_levels."""
        ro = self.refine_opts
        if ro.ell_resolution <= 0:
            return ro.levels
        d0 = max(contact_neighbours(self.mesh))
        need = math.ceil(math.log2(d0 * ro.ell_resolution / ell_ec) - 1e-9)
        return min(max(ro.levels, need), ro.max_levels)

    def run_levels(self, ell_ec: float, on_level: Callable[[LevelStats], None] | None = None) -> None:
        """Solve on the start mesh and on ``planned_levels`` refined ones.

        With constant surface energies (gamma^1 = 0 on both sides) the finite-strain contact line
        is singular: the solid surface folds at the tip under the point force and Newton fails
        once the elements resolve the fold. There the refinement stops at the last level that
        converged; ``limited`` then holds that level's result and a warning says why and how far
        the ridge height had converged (the angle is prescribed).
        """
        s = self.params.surface
        constant = s.gamma_SL1 == 0 and s.gamma_SV1 == 0
        n_levels = self.planned_levels(ell_ec)
        solved = True
        for level in range(n_levels + 1):
            if level:
                if constant:
                    snapshot = self.result(0.0)
                    snapshot._solver = None
                self.refine(geometric=not solved)
            t0 = time.perf_counter()
            angle = self.choose_angle_mode(ell_ec, last=level == n_levels)
            d = max(contact_neighbours(self.mesh))
            solved = not (self.refine_opts.pre_refine and angle == "held" and level < n_levels - 1
                          and not self.mu_resolved(ell_ec, d / 2))
            if not solved:  # a held level followed by another: it only builds the mesh
                st = LevelStats(level, self.mesh.ne, self.model.fes.ndof,
                                min_element_size(self.mesh), 0, time.perf_counter() - t0,
                                math.nan, math.nan, math.nan, math.nan, "pre-refined")
                self.levels.append(st)
                if on_level:
                    on_level(st)
                continue
            self.coarse = level < n_levels
            try:
                its = self.solve(ell_ec)
            except ConvergenceError as err:
                if not (constant and level):
                    raise
                self.limited = self._limited(snapshot, level, err)
                self.coarse = False
                return
            q = self.contact_quantities()
            st = LevelStats(level, self.mesh.ne, self.model.fes.ndof, min_element_size(self.mesh),
                            its, time.perf_counter() - t0, q["theta_L_deg"], q["ridge_height"],
                            q["lam_SL"], q["lam_SV"], angle)
            self.levels.append(st)
            if on_level:
                on_level(st)
        self.coarse = False

    def step_to(self, ell_ec: float, fallbacks: bool = True) -> LevelStats:
        """Warm start: converge at ``ell_ec`` on the current mesh from the current state, then
        refine until the contact-line elements resolve ell_ec (RefineOptions.ell_resolution,
        up to max_levels); returns the step's statistics. ``result()`` then describes it.
        ``fallbacks``: as in ``solve``. A solver that steps keeps its mesh across stiffnesses:
        build it with ``refine_opts.for_mesh(True, ...)`` (the energy indicator), as ``chain``
        does."""
        ro = self.refine_opts
        t0 = time.perf_counter()
        angle = self.choose_angle_mode(ell_ec)
        its = self.solve(ell_ec, fallbacks)
        while (ro.ell_resolution > 0 and self.refinements < ro.max_levels
               and max(contact_neighbours(self.mesh)) * ro.ell_resolution > ell_ec):
            self.refine()
            its += self.solve(ell_ec)
        self.params = self.params.with_(ell_ec=ell_ec)
        q = self.contact_quantities()
        return LevelStats(self.refinements, self.mesh.ne, self.model.fes.ndof,
                          min_element_size(self.mesh), its, time.perf_counter() - t0,
                          q["theta_L_deg"], q["ridge_height"], q["lam_SL"], q["lam_SV"], angle)

    # -- post-processing -------------------------------------------------------------------
    def contact_quantities(self) -> dict[str, float]:
        """theta_L, r, the one-sided stretches, mu, Upsilon and tip directions, Neumann's balance
        (softwet.vocabulary names)."""
        s = self.params.surface
        n = self.model.numbers(self.gf)
        th = n["theta"]
        lam_i, lam_o = math.hypot(n["a_i"], n["b_i"]), math.hypot(n["a_o"], n["b_o"])
        # the surface energies' argument: the area stretch (the hoop stretch r / R is continuous)
        geom = self.params.geom
        J_i, J_o = geom.area_stretch(lam_i, 1.0, n["r"]), geom.area_stretch(lam_o, 1.0, n["r"])
        d_SL = np.array([n["a_i"], n["b_i"]]) / lam_i
        d_SV = np.array([n["a_o"], n["b_o"]]) / lam_o
        xi_tip = float(self.gf.components[0](self.mesh(1.0, 0.0))[1])
        phi_SL, phi_SV = math.atan2(n["b_i"], n["a_i"]), math.atan2(n["b_o"], n["a_o"])
        return {"theta_L_deg": math.degrees(th), "r": n["r"], "ell_ec_over_r": self.ell_ec / n["r"],
                "ridge_height": xi_tip, "lam_SL": lam_i, "lam_SV": lam_o,
                "mu_SL": float(s.mu_SL(J_i)), "mu_SV": float(s.mu_SV(J_o)),
                "Upsilon_SL": float(s.Upsilon_SL(J_i)), "Upsilon_SV": float(s.Upsilon_SV(J_o)),
                "phi_SL_deg": math.degrees(phi_SL), "phi_SV_deg": math.degrees(phi_SV),
                "theta_neumann_deg": s.theta_neumann(J_i, J_o, math.tan(phi_SV),
                                                     math.tan(phi_SL)),
                "neumann_residual": s.neumann_residual(th, J_i, J_o, d_SL, d_SV)}

    def profiles(self) -> dict[str, np.ndarray]:
        """Surface fields against X: both ends and the middle of every surface segment.

        Along a segment the tangent r' of the P2 field is linear, so its one-sided end values
        are extrapolated exactly from two interior points (a point at a vertex could be located
        in any element touching it); U itself is continuous and is evaluated at the ends.
        """
        X = top_nodes(self.mesh)
        d = np.diff(X)
        u = self.gf.components[0]

        def at(frac: float) -> tuple[np.ndarray, np.ndarray]:
            Xs = X[:-1] + d * frac
            pts = self.mesh(Xs, np.zeros_like(Xs))
            return np.asarray(u(pts)), np.asarray(ng.Grad(u)(pts)).reshape(-1, 2, 2)[:, :, 0]

        (_, g1), (_, g3) = at(0.25), at(0.75)
        g1 = g1 + np.array([1.0, 0.0])                  # r' = (I + grad U) e_X
        g3 = g3 + np.array([1.0, 0.0])
        tangents = np.stack([1.5 * g1 - 0.5 * g3, 0.5 * (g1 + g3), 1.5 * g3 - 0.5 * g1], axis=1)
        U_nodes = np.asarray(u(self.mesh(X, np.zeros_like(X))))
        U_mid, _ = at(0.5)
        U = np.stack([U_nodes[:-1], U_mid, U_nodes[1:]], axis=1).reshape(-1, 2)
        Xs = np.stack([X[:-1], X[:-1] + d / 2, X[1:]], axis=1).ravel()
        lam = np.linalg.norm(tangents, axis=2).ravel()
        lam_inf = self.params.surface.lam_inf
        x = Xs + U[:, 0]
        on_axis = Xs <= 0   # the hoop stretch x / X -> lam there (regularity): J = lam^2
        J = self.params.geom.area_stretch(lam, np.where(on_axis, 1.0, Xs),
                                          np.where(on_axis, lam, x))
        return {"X": Xs, "x": x, "xi": U[:, 1], "u_rel": U[:, 0] - (lam_inf - 1) * Xs,
                "lam": lam, "J": J}

    def grid_lines(self, half: float = 0.3, n_lines: int = 13, n_samples: int = 201
                   ) -> dict[str, np.ndarray]:
        """Deformed images of the reference grid lines in [R-half, R+half] x [-2 half, 0], clipped
        to the substrate.

        Lines X = const and Y = const of the reference state, mapped by x = X + U(X): the view of
        fig:tangential (top row). Returns arrays of shape (2 n_lines, n_samples) for x and y.
        """
        X0, X1 = 1.0 - half, min(1.0 + half, self.params.geom.substrate_extent(self.params.width))
        Y0 = max(-2 * half, -self.params.depth)
        s = np.linspace(0.0, 1.0, n_samples)
        lines = [(np.full_like(s, X), Y0 + (0 - Y0) * s) for X in np.linspace(X0, X1, n_lines)]
        lines += [(X0 + (X1 - X0) * s, np.full_like(s, Y)) for Y in np.linspace(Y0, 0, n_lines)]
        XX = np.array([ln[0] for ln in lines])
        YY = np.array([ln[1] for ln in lines])
        U = np.asarray(self.gf.components[0](self.mesh(XX.ravel(), YY.ravel()))).reshape(
            *XX.shape, 2)
        return {"grid_X": XX, "grid_Y": YY, "grid_x": XX + U[..., 0], "grid_y": YY + U[..., 1]}

    def _gravity(self, q: dict[str, float], r: float, th: float, wet: dict[str, float]
                 ) -> dict[str, Any]:
        """The drop under gravity (bond > 0; docs/macro.md, Gravity): its shape at the converged
        (theta_L, r) from softwet.macro.drop, on the contact line at y_cl = the ridge tip;
        ``wet``: MacroModel.wet_integrals of the state.

        volume: the liquid above the contact-line level plus the depression below it (the
        cap's counterpart above); apex_height: y_cl + H; pressure: at the contact-line height;
        energy_LV: gamma_LV times the actual liquid-vapour area; energy_gravity: rho g int y dV
        over the liquid (y = 0 the undeformed surface). Profiles: the free surface drop_x,
        drop_y (plane: -r .. r; around an axis the meridian 0 .. r)."""
        shape = self.model.gravity.update(th, r, surface=True)
        y_cl, rho_g = q["ridge_height"], self.model.gravity.rho_g
        # int y dV: the part above the contact line, V (y_cl + H) - int z dV (z below the
        # apex), and below it int_y^y_cl y' dy' dA
        e_grav = rho_g * (shape.volume * (y_cl + shape.apex_height) - shape.z_moment
                          + wet["depth_moment"])
        drop_x, drop_y = shape.surface(y_cl)
        return {"volume": shape.volume + wet["depression"],
                "apex_height": y_cl + shape.apex_height, "pressure": shape.p_cl,
                "energy_LV": self.params.surface.gamma_LV * shape.lv_area,
                "energy_gravity": e_grav,
                "profiles": {"drop_x": drop_x, "drop_y": drop_y}}

    def result(self, seconds: float) -> MacroEquilibrium:
        q = self.contact_quantities()
        e = self.model.energy(self.gf)
        prm = self.params
        geom, s = prm.geom, prm.surface
        prof = self.profiles()
        ref_area = e["reference_area"]
        history = [r for st in self.newton_stats for r in st.residuals]
        # per surface segment (3 samples each; X = R carries both one-sided values)
        wet_seg = np.repeat(np.abs(prof["X"].reshape(-1, 3)[:, 1]) < 1.0, 3)
        check_admissible(s, q["theta_L_deg"], prof["J"][~wet_seg], f"ell_ec = {self.ell_ec:.4g}",
                         history, lam_wet=prof["J"][wet_seg])
        # first-order convergence in the element size: the last change estimates the error
        free = [st.theta_L_deg for st in self.levels if st.angle in ("mu", "prescribed")]
        err = abs(free[-1] - free[-2]) if len(free) >= 2 else float("nan")
        r, th = q["r"], math.radians(q["theta_L_deg"])
        # the drop: a circular cap on the chord between the ridge tips, plus the liquid between
        # the chord and the deformed wetted surface (exactly integrated, as under gravity)
        wet = self.model.wet_integrals(self.gf)
        volume = geom.cap_volume(r, th) + wet["depression"]
        e_LV = s.gamma_LV * geom.cap_surface(r, th)
        flat = self.model.flat_energy()
        grav = self._gravity(q, r, th, wet) if prm.bond > 0 else {}
        if grav:
            prof.update(grav.pop("profiles"))
            e_LV = grav.pop("energy_LV")
        scalars = {
            "theta_L_deg": q["theta_L_deg"], "theta_Y_inf_deg": prm.theta_Y_inf_deg,
            "theta_neumann_deg": q["theta_neumann_deg"], "r": r, "ell_ec": float(self.ell_ec),
            "ell_ec_over_r": q["ell_ec_over_r"], "ridge_height": q["ridge_height"],
            # the circular cap on the chord between the ridge tips (without gravity)
            "apex_height": q["ridge_height"] + float(geom.cap_height(0.0, r, th)),
            **{k: q[k] for k in ("lam_SL", "lam_SV", "mu_SL", "mu_SV", "Upsilon_SL",
                                 "Upsilon_SV", "phi_SL_deg", "phi_SV_deg")},
            "u_cl": float(np.interp(1.0, prof["X"], prof["u_rel"])),
            "neumann_residual": q["neumann_residual"],
            "energy": (e["elastic"] + e["surface_SL"] + e["surface_SV"] + e_LV
                       + grav.get("energy_gravity", 0.0) - flat),
            "volume": volume, "pressure": geom.laplace_pressure(s.gamma_LV, r, th),
            "lam_min": float(np.min(prof["lam"])), "lam_max": float(np.max(prof["lam"])),
            "converged": True, "admissible": True,
            "theta_L_error": err, "energy_elastic": e["elastic"],
            "energy_surface_SL": e["surface_SL"], "energy_surface_SV": e["surface_SV"],
            "energy_LV": e_LV, "substrate_area": e["area"],
            "substrate_area_change": (e["area"] - ref_area) / ref_area,
            "elements": self.mesh.ne, "dofs": self.model.fes.ndof,
            "h_min": min_element_size(self.mesh), "levels": len(self.levels) - 1,
            "seconds": seconds}
        scalars.update(grav)
        return MacroEquilibrium(params=prm, refine_opts=self.refine_opts, scalars=scalars,
                                energy_parts=e, levels=list(self.levels), profiles=prof,
                                grid=self.grid_lines(), _solver=self)


@dataclass
class MacroEquilibrium:
    """A converged neo-Hookean equilibrium (there is no unconverged result: failures raise).

    The scalar results (``scalars``, also as attributes: ``res.theta_L_deg``) carry the names
    of softwet.vocabulary, shared with the mesoscopic model.
    """

    params: MacroParams
    refine_opts: RefineOptions
    scalars: dict[str, Any]
    energy_parts: dict[str, float]
    levels: list[LevelStats]
    profiles: dict[str, np.ndarray]
    grid: dict[str, np.ndarray]
    warnings: list[str] = field(default_factory=list)
    _solver: MacroSolver | None = field(default=None, repr=False)

    def __getattr__(self, name: str) -> Any:
        scalars = self.__dict__.get("scalars", {})
        if name in scalars:
            return scalars[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def summary(self) -> dict[str, Any]:
        """The scalar results (JSON-ready), the warnings, the parameters and the level table."""
        return {**self.scalars, "warnings": self.warnings, "params": self.params.flat(),
                "level_stats": [asdict(s) for s in self.levels]}

    def to_xarray(self) -> xr.Dataset:
        """Surface profiles along the reference X, scalars, per-level statistics, grid lines."""
        from softwet.io.netcdf import result_dataset

        p = self.profiles
        length = {"units": "1", "dimension": "length"}
        data: dict[str, Any] = {
            "x": ("X", p["x"], {"long_name": "current position x = X + U_x", **length}),
            "xi": ("X", p["xi"], {"long_name": "vertical displacement xi", **length}),
            "u_rel": ("X", p["u_rel"], {"long_name": "u - (lam_inf - 1) X", **length}),
            "lam": ("X", p["lam"], {"long_name": "surface stretch lam (one-sided at nodes)"})}
        for f in ("elements", "dofs", "h_min", "newton_iterations", "seconds", "theta_L_deg",
                  "ridge_height", "lam_SL", "lam_SV"):
            data[f"level_{f}"] = ("level", np.array([getattr(s, f) for s in self.levels]))
        data["level_angle"] = ("level", np.array([s.angle for s in self.levels]))
        if "drop_x" in p:   # gravity: the drop's free surface (macro/drop.py)
            data["drop_x"] = ("drop_point", p["drop_x"], {"long_name": "free surface x", **length})
            data["drop_y"] = ("drop_point", p["drop_y"], {"long_name": "free surface height y",
                                                          **length})
        for k, v in self.grid.items():
            data[k] = (("grid_line", "grid_sample"), v)
        coords = {"X": ("X", p["X"], {"long_name": "reference position X", **length}),
                  "level": np.arange(len(self.levels))}
        extra = {f"refine_{k}": v for k, v in asdict(self.refine_opts).items()}
        if self.warnings:
            extra["warnings"] = "; ".join(self.warnings)
        return result_dataset("macro_equilibrium", "macro", self.scalars, self.params.flat(),
                              data=data, coords=coords, attrs=extra)

    def write_vtk(self, path: str) -> str:
        """Fields on the deformed mesh for ParaView (.vtu); returns the file written."""
        sol = self._solver
        if sol is None:
            raise ParameterError("vtk", str(path), "a result that holds its finite-element state",
                                 "a chain point, or a result whose refinement was limited, "
                                 "keeps only its profiles")
        u, p = sol.gf.components[0], sol.gf.components[1]
        F = ng.Id(2) + ng.Grad(u)
        base = str(path)[:-4] if str(path).endswith(".vtu") else str(path)
        sol.mesh.SetDeformation(u)
        try:
            ng.VTKOutput(sol.mesh, coefs=[u, p, ng.Det(F), ng.InnerProduct(F, F)],
                         names=["U", "p", "detF", "trFFt"], filename=base, subdivision=1,
                         legacy=False).Do()
        finally:
            sol.mesh.UnsetDeformation()
        return base + ".vtu"


def _options(refine_opts: RefineOptions | None, newton_opts: NewtonOptions | None):
    return refine_opts or RefineOptions(), newton_opts or NEWTON


def equilibrium(params: MacroParams | None = None, refine_opts: RefineOptions | None = None,
                newton_opts: NewtonOptions | None = None,
                on_level: Callable[[LevelStats], None] | None = None,
                on_start: Callable[[MacroSolver], None] | None = None,
                **changes: Any) -> MacroEquilibrium:
    """Neo-Hookean equilibrium at ``params`` (fields may be overridden by keyword).

    Example: ``equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)``. ``on_start(solver)`` sees
    the solver before the first level (e.g. for ``solver.planned_levels``), ``on_level`` each
    level's statistics.
    """
    params = (params or MacroParams()).with_(**changes) if changes else (params or MacroParams())
    ro, no = _options(refine_opts, newton_opts)
    t0 = time.perf_counter()
    solver = MacroSolver(params, ro, no)
    if on_start:
        on_start(solver)
    solver.run_levels(params.ell_ec, on_level)
    if solver.limited is not None:
        solver.limited.scalars["seconds"] = time.perf_counter() - t0
        return solver.limited
    return solver.result(time.perf_counter() - t0)


@dataclass
class MacroChain:
    """Equilibria along the stiffness, each warm-started from the previous one. ``lost_at``:
    where a chain run with ``until_lost`` found no equilibrium (None: every value converged),
    ``lost_reason`` why."""

    points: list[MacroEquilibrium]
    lost_at: float | None = None
    lost_reason: str = ""

    def to_xarray(self) -> xr.Dataset:
        """The chain by the one rule (softwet.io.netcdf.sequence_dataset): scalars on ``point``
        (``ell_ec`` among them); the profiles on (point, X) when all points share the mesh."""
        from softwet.io.netcdf import sequence_dataset

        rows = [dict(p.scalars, newton_iterations=p.levels[-1].newton_iterations)
                for p in self.points]
        data, coords = {}, {}
        if len({len(p.profiles["X"]) for p in self.points}) == 1:
            coords["X"] = self.points[0].profiles["X"]
            for f in ("x", "xi", "u_rel", "lam"):
                data[f] = (("point", "X"), np.array([p.profiles[f] for p in self.points]))
        ds = sequence_dataset("macro_chain", "macro", rows, self.points[0].params.flat(),
                              param="ell_ec", data=data, coords=coords)
        if self.lost_at is not None:
            ds.attrs.update(lost_at=self.lost_at, lost_reason=self.lost_reason)
        return ds


#: halvings of a failed step in log ell_ec before a chain with ``until_lost`` ends there
LOST_BISECTIONS = 6


def chain(params: MacroParams | None = None, ell_ec_values: Sequence[float] | None = None,
          refine_opts: RefineOptions | None = None, newton_opts: NewtonOptions | None = None,
          on_point: Callable[[MacroEquilibrium], None] | None = None, until_lost: bool = False,
          **changes: Any) -> MacroChain:
    """Equilibria at ``ell_ec_values``: adaptive levels at the first, warm starts after it
    (MacroSolver.step_to: a point stiffer than the mesh resolves gets more levels).

    A step that finds no equilibrium raises ConvergenceError, unless ``until_lost``: then each
    step is Newton from the last state, halved in log ell_ec (up to LOST_BISECTIONS times) where
    it fails (the intermediate values it converges at become points of the chain), so the
    chain follows the equilibrium as far as it gets and ends there, with ``lost_at`` the
    nearest value tried without one (e.g. where Neumann's triangle at the tip closes,
    Upsilon_SV - Upsilon_SL -> gamma_LV, and the liquid angle goes to zero)."""
    params = (params or MacroParams()).with_(**changes) if changes else (params or MacroParams())
    values = list(ell_ec_values if ell_ec_values is not None else np.geomspace(1e-3, 1e2, 11))
    ro, no = _options(refine_opts, newton_opts)
    ro = ro.for_mesh(len(values) > 1, params.prescribed_angle is not None)
    solver = MacroSolver(params.with_(ell_ec=values[0]), ro, no)
    points: list[MacroEquilibrium] = []

    def step(k: int, ell: float, t0: float) -> MacroEquilibrium:
        if k == 0:
            solver.run_levels(ell)
        else:   # until_lost: Newton only, the halving below is the continuation
            solver.levels = [solver.step_to(ell, fallbacks=not until_lost)]
        res = solver.result(time.perf_counter() - t0)
        res._solver = None                    # the state moves on; keep the result detached
        return res

    def record(res: MacroEquilibrium) -> None:
        points.append(res)
        if on_point:
            on_point(res)

    for k, ell in enumerate(values):
        if k == 0 or not until_lost:
            t0 = time.perf_counter()
            saved = (solver.gf.vec.FV().NumPy().copy(), solver.ell_ec, list(solver.converged))
            try:
                res = step(k, ell, t0)
            except InadmissibleError:  # the tangent may lead off the branch: the secant's way
                if k == 0 or saved[0].size != solver.gf.vec.size:
                    raise
                state, solver.ell_ec, solver.converged = saved
                solver.gf.vec.FV().NumPy()[:] = state
                solver.tangent = False
                try:
                    res = step(k, ell, t0)
                finally:
                    solver.tangent = True
            record(res)
            continue
        target, halvings, lost = ell, 0, ell
        while True:
            saved = (solver.gf.vec.FV().NumPy().copy(), solver.ell_ec, list(solver.converged))
            try:
                record(step(k, target, time.perf_counter()))
            except ConvergenceError as err:   # InadmissibleError too: theta_L <= 0
                state, solver.ell_ec, solver.converged = saved
                if abs(math.log(target / solver.ell_ec)) < abs(math.log(lost / solver.ell_ec)):
                    lost = target                # the failure nearest the last equilibrium
                if halvings == LOST_BISECTIONS or state.size != solver.gf.vec.size:
                    return MacroChain(points, lost_at=lost, lost_reason=str(err))
                solver.gf.vec.FV().NumPy()[:] = state
                target, halvings = math.sqrt(solver.ell_ec * target), halvings + 1
                continue
            if target == ell:
                break
            target = ell
    return MacroChain(points)
