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
from dataclasses import asdict, dataclass, field
from typing import Any

import ngsolve as ng
import numpy as np
import xarray as xr

from softwet.errors import ConvergenceError
from softwet.macro.mesh import contact_neighbours, min_element_size, structured_mesh, top_nodes
from softwet.macro.model import MacroModel
from softwet.macro.params import MacroParams, NewtonOptions, RefineOptions
from softwet.macro.refine import indicators, refine, symmetrise
from softwet.macro.solver import NewtonStats, newton

#: Softness at which Newton converges from the flat substrate on any start mesh; a failing
#: solve from the flat state is continued from here (in log ell_ec, either direction).
ELL_START = 0.1
#: eq:mueq needs a stretch jump at the contact line; an element of size d resists it with a
#: force ~ G d, so with an asymmetric Shuttleworth effect the mu condition has no discrete solution
#: until G d << gamma_LV. Coarser levels hold theta_L at Young's angle (they only build the mesh).
MU_RESOLVED = 0.1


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
    angle: str = "mu"          # how theta_L was fixed: "mu" (eq:mueq), "prescribed" or "held"


class MacroSolver:
    """Mesh, forms, state and the enriched space of the indicator, kept across levels and chains."""

    def __init__(self, params: MacroParams, refine_opts: RefineOptions,
                 newton_opts: NewtonOptions) -> None:
        refine_opts.check_resolution(params.width)
        self.params, self.refine_opts, self.newton_opts = params, refine_opts, newton_opts
        self.mesh = structured_mesh(params.width, params.depth, refine_opts.nx, params.full_domain)
        self.model = MacroModel(self.mesh, params)
        self.enriched = MacroModel(self.mesh, params, order=3)
        self.gf = ng.GridFunction(self.model.fes, autoupdate=True)
        self.gf3 = ng.GridFunction(self.enriched.fes, autoupdate=True)
        self.model.homogeneous_state(self.gf)
        self.ell_ec: float | None = None        # softness of the current converged state
        self.ell_ec_target = params.ell_ec      # softness the continuation steps solve at
        self.levels: list[LevelStats] = []
        self.newton_stats: list[NewtonStats] = []

    # -- solving -------------------------------------------------------------------------------
    def _newton(self, ell_ec: float) -> NewtonStats:
        self.model.G.Set(self.params.surface.gamma_LV / ell_ec)
        st = newton(self.model, self.gf, self.newton_opts, label=f" at ell_ec = {ell_ec:.4g}")
        self.newton_stats.append(st)
        self.ell_ec = ell_ec
        return st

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

    def solve(self, ell_ec: float) -> int:
        """Converge at ``ell_ec`` on the current mesh; returns the Newton iterations spent.

        Newton from the current state first. If it fails: continuation in log(ell_ec) from the
        last converged softness; from the flat substrate (or if that fails too), a homotopy
        that starts at ELL_START with the symmetric Shuttleworth effect (stretch continuous),
        ramps gamma_SV^1 to its value and then ell_ec to the target. Raises ConvergenceError
        when even the smallest step fails.
        """
        self.model.set_contact_segments(*contact_neighbours(self.mesh))
        s = self.params.surface
        backup = self.gf.vec.CreateVector()
        backup.data = self.gf.vec
        self.ell_ec_target = ell_ec
        try:
            return self._newton(ell_ec).iterations
        except ConvergenceError as err:
            first = err

        def set_ell(t: float) -> None:
            self.ell_ec_target = math.exp(t)

        if self.ell_ec is not None and self.ell_ec != ell_ec:
            self.gf.vec.data = backup
            try:
                return self._continue(set_ell, math.log(self.ell_ec), math.log(ell_ec),
                                      "log ell_ec")
            except ConvergenceError:
                pass
        # homotopy from the flat substrate
        self.model.G.Set(s.gamma_LV / ELL_START)
        self.model.homogeneous_state(self.gf)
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

    def choose_angle_mode(self, ell_ec: float, last: bool = True) -> str:
        """Switch eq:mueq on where the mesh can carry the stretch jump (see MU_RESOLVED)."""
        s = self.params.surface
        if self.params.prescribed_angle is not None:
            return "prescribed"
        d = max(contact_neighbours(self.mesh))
        resolved = s.gamma_SV1 == s.gamma_SL1 or s.gamma_LV / ell_ec * d <= MU_RESOLVED * s.gamma_LV
        if resolved or last:
            self.model.mu_active.Set(1.0)
            return "mu"
        self.model.mu_active.Set(0.0)
        self.model.theta0.Set(math.radians(self.params.theta_Y_inf))
        return "held"

    def refine(self) -> int:
        """One adaptive level: indicators on the enriched space, mark, bisect, prolongate."""
        eta = indicators(self.model, self.enriched, self.gf, self.gf3)
        if self.params.full_domain:
            eta = symmetrise(self.mesh, eta)
        return refine(self.mesh, eta, self.refine_opts.fraction)

    def run_levels(self, ell_ec: float, on_level: Callable[[LevelStats], None] | None = None) -> None:
        ro = self.refine_opts
        n_levels = ro.levels
        if ro.ell_resolution > 0:        # stiff substrates: resolve ell_ec at the contact line
            d0 = max(contact_neighbours(self.mesh))
            need = math.ceil(math.log2(d0 * ro.ell_resolution / ell_ec) - 1e-9)
            n_levels = min(max(n_levels, need), ro.max_levels)
        for level in range(n_levels + 1):
            if level:
                self.refine()
            t0 = time.perf_counter()
            angle = self.choose_angle_mode(ell_ec, last=level == n_levels)
            its = self.solve(ell_ec)
            q = self.contact_quantities()
            st = LevelStats(level, self.mesh.ne, self.model.fes.ndof, min_element_size(self.mesh),
                            its, time.perf_counter() - t0, q["theta_L_deg"], q["ridge_height"],
                            q["lam_SL"], q["lam_SV"], angle)
            self.levels.append(st)
            if on_level:
                on_level(st)

    # -- post-processing -------------------------------------------------------------------
    def contact_quantities(self) -> dict[str, float]:
        """theta_L, r, one-sided stretches, mu, tip directions and the Neumann residual."""
        s = self.params.surface
        n = self.model.numbers(self.gf)
        th = n["theta"]
        lam_i, lam_o = math.hypot(n["a_i"], n["b_i"]), math.hypot(n["a_o"], n["b_o"])
        U_SL, U_SV = float(s.Upsilon_SL(lam_i)), float(s.Upsilon_SV(lam_o))
        t_LV = np.array([-math.cos(th), math.sin(th)])
        t_SL = -np.array([n["a_i"], n["b_i"]]) / lam_i
        t_SV = np.array([n["a_o"], n["b_o"]]) / lam_o
        imbalance = s.gamma_LV * t_LV + U_SL * t_SL + U_SV * t_SV
        xi_tip = float(self.gf.components[0](self.mesh(1.0, 0.0))[1])
        return {"theta_L_deg": math.degrees(th), "r": n["r"], "ell_ec_over_r": self.ell_ec / n["r"],
                "ridge_height": xi_tip, "lam_SL": lam_i, "lam_SV": lam_o,
                "mu_SL": float(s.mu_SL(lam_i)), "mu_SV": float(s.mu_SV(lam_o)),
                "Upsilon_SL": U_SL, "Upsilon_SV": U_SV,
                "phi_SL_deg": math.degrees(math.atan2(n["b_i"], n["a_i"])),
                "phi_SV_deg": math.degrees(math.atan2(n["b_o"], n["a_o"])),
                "neumann_residual": float(np.linalg.norm(imbalance)) / s.gamma_LV}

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
        return {"X": Xs, "x": Xs + U[:, 0], "xi": U[:, 1], "u_rel": U[:, 0] - (lam_inf - 1) * Xs,
                "lam": lam}

    def grid_lines(self, half: float = 0.3, n_lines: int = 13, n_samples: int = 201
                   ) -> dict[str, np.ndarray]:
        """Deformed images of the reference grid lines in [R-half, R+half] x [-2 half, 0].

        Lines X = const and Y = const of the reference state, mapped by x = X + U(X): the view of
        fig:tangential (top row). Returns arrays of shape (2 n_lines, n_samples) for x and y.
        """
        X0, X1, Y0 = 1.0 - half, 1.0 + half, -2 * half
        s = np.linspace(0.0, 1.0, n_samples)
        lines = [(np.full_like(s, X), Y0 + (0 - Y0) * s) for X in np.linspace(X0, X1, n_lines)]
        lines += [(X0 + (X1 - X0) * s, np.full_like(s, Y)) for Y in np.linspace(Y0, 0, n_lines)]
        XX = np.array([ln[0] for ln in lines])
        YY = np.array([ln[1] for ln in lines])
        U = np.asarray(self.gf.components[0](self.mesh(XX.ravel(), YY.ravel()))).reshape(
            *XX.shape, 2)
        return {"grid_X": XX, "grid_Y": YY, "grid_x": XX + U[..., 0], "grid_y": YY + U[..., 1]}

    def result(self, seconds: float) -> MacroEquilibrium:
        q = self.contact_quantities()
        e = self.model.energy(self.gf)
        prm = self.params
        prof = self.profiles()
        ref_area = prm.width * prm.depth
        warn = []
        try:
            prm.surface.check_stretch(prof["lam"], "surface stretch")
        except ValueError as err:
            warn.append(str(err))
        for w in warn:
            warnings.warn(w, stacklevel=3)
        # first-order convergence in the element size: the last change estimates the error
        free = [st.theta_L_deg for st in self.levels if st.angle != "held"]
        err = abs(free[-1] - free[-2]) if len(free) >= 2 else float("nan")
        return MacroEquilibrium(
            params=prm, refine_opts=self.refine_opts, ell_ec=float(self.ell_ec), **q,
            theta_L_error=err,
            energy=e["elastic"] + e["surface_SL"] + e["surface_SV"], energy_parts=e,
            substrate_area=e["area"], substrate_area_change=(e["area"] - ref_area) / ref_area,
            levels=list(self.levels), profiles=prof, grid=self.grid_lines(), elements=self.mesh.ne,
            dofs=self.model.fes.ndof, h_min=min_element_size(self.mesh), seconds=seconds,
            warnings=warn, _solver=self)


@dataclass
class MacroEquilibrium:
    """A converged neo-Hookean equilibrium (there is no unconverged result: failures raise)."""

    params: MacroParams
    refine_opts: RefineOptions
    ell_ec: float
    theta_L_deg: float
    theta_L_error: float
    r: float
    ell_ec_over_r: float
    ridge_height: float
    lam_SL: float
    lam_SV: float
    mu_SL: float
    mu_SV: float
    Upsilon_SL: float
    Upsilon_SV: float
    phi_SL_deg: float
    phi_SV_deg: float
    neumann_residual: float
    energy: float
    energy_parts: dict[str, float]
    substrate_area: float
    substrate_area_change: float
    levels: list[LevelStats]
    profiles: dict[str, np.ndarray]
    grid: dict[str, np.ndarray]
    elements: int
    dofs: int
    h_min: float
    seconds: float
    warnings: list[str] = field(default_factory=list)
    _solver: MacroSolver | None = field(default=None, repr=False)

    @property
    def converged(self) -> bool:
        return True

    @property
    def admissible(self) -> bool:
        return not self.warnings

    def summary(self) -> dict[str, Any]:
        """Scalars for JSON output (the parameters included)."""
        keys = ("theta_L_deg", "theta_L_error", "r", "ell_ec_over_r", "ridge_height", "lam_SL",
                "lam_SV", "mu_SL", "mu_SV", "Upsilon_SL", "Upsilon_SV", "phi_SL_deg", "phi_SV_deg",
                "neumann_residual", "energy", "substrate_area", "substrate_area_change",
                "elements", "dofs", "h_min", "seconds")
        out = {k: getattr(self, k) for k in keys}
        out.update(ell_ec=self.ell_ec, levels=len(self.levels) - 1, converged=True,
                   admissible=self.admissible, warnings=self.warnings,
                   theta_Y_inf=self.params.theta_Y_inf, parameters=self.params.flat(),
                   level_stats=[asdict(s) for s in self.levels])
        return out

    def to_xarray(self) -> xr.Dataset:
        """Surface profiles along the reference X, scalars and per-level statistics."""
        from softwet.io.netcdf import netcdf_attrs
        p = self.profiles
        ds = xr.Dataset(
            {"x": ("X", p["x"], {"long_name": "current position x = X + U_x"}),
             "xi": ("X", p["xi"], {"long_name": "vertical displacement xi"}),
             "u_rel": ("X", p["u_rel"], {"long_name": "u - (lam_inf - 1) X"}),
             "lam": ("X", p["lam"], {"long_name": "surface stretch lam (one-sided at nodes)"})},
            coords={"X": ("X", p["X"], {"long_name": "reference position X"})})
        for f in ("elements", "dofs", "h_min", "newton_iterations", "seconds", "theta_L_deg",
                  "ridge_height", "lam_SL", "lam_SV"):
            ds[f"level_{f}"] = ("level", np.array([getattr(s, f) for s in self.levels]))
        ds = ds.assign_coords(level=np.arange(len(self.levels)))
        for k, v in self.grid.items():
            ds[k] = (("grid_line", "grid_sample"), v)
        scal = {k: v for k, v in self.summary().items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)}
        ds.attrs.update(netcdf_attrs({**scal, **self.params.flat(), "model": "neo-Hookean"}))
        return ds

    def write_vtk(self, path: str) -> str:
        """Fields on the deformed mesh for ParaView (.vtu); returns the file written."""
        sol = self._solver
        if sol is None:
            raise RuntimeError("this result no longer holds its finite-element state")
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
    return refine_opts or RefineOptions(), newton_opts or NewtonOptions()


def equilibrium(params: MacroParams | None = None, refine_opts: RefineOptions | None = None,
                newton_opts: NewtonOptions | None = None,
                on_level: Callable[[LevelStats], None] | None = None,
                **changes: Any) -> MacroEquilibrium:
    """Neo-Hookean equilibrium at ``params`` (fields may be overridden by keyword).

    Example: ``equilibrium(ell_ec=0.1, gamma_SV1=1.0, lam_inf=1.2)``.
    """
    params = (params or MacroParams()).with_(**changes) if changes else (params or MacroParams())
    ro, no = _options(refine_opts, newton_opts)
    t0 = time.perf_counter()
    solver = MacroSolver(params, ro, no)
    solver.run_levels(params.ell_ec, on_level)
    return solver.result(time.perf_counter() - t0)


@dataclass
class MacroChain:
    """Equilibria along the stiffness, each warm-started from the previous one."""

    points: list[MacroEquilibrium]

    def to_xarray(self) -> xr.Dataset:
        from softwet.io.netcdf import netcdf_attrs
        keys = ("theta_L_deg", "r", "ell_ec_over_r", "ridge_height", "lam_SL", "lam_SV", "mu_SL",
                "mu_SV", "neumann_residual", "energy", "substrate_area_change", "elements", "dofs",
                "seconds")
        ell = np.array([p.ell_ec for p in self.points])
        ds = xr.Dataset({k: ("ell_ec", np.array([getattr(p, k) for p in self.points]))
                         for k in keys}, coords={"ell_ec": ell})
        ds["newton_iterations"] = ("ell_ec", [p.levels[-1].newton_iterations for p in self.points])
        if len({len(p.profiles["X"]) for p in self.points}) == 1:
            ds = ds.assign_coords(X=self.points[0].profiles["X"])
            for f in ("x", "xi", "u_rel", "lam"):
                ds[f] = (("ell_ec", "X"), np.array([p.profiles[f] for p in self.points]))
        ds.attrs.update(netcdf_attrs({**self.points[0].params.flat(), "model": "neo-Hookean"}))
        return ds


def chain(params: MacroParams | None = None, ell_ec_values: Sequence[float] | None = None,
          refine_opts: RefineOptions | None = None, newton_opts: NewtonOptions | None = None,
          on_point: Callable[[MacroEquilibrium], None] | None = None,
          **changes: Any) -> MacroChain:
    """Equilibria at ``ell_ec_values``: adaptive levels at the first, warm starts after it.

    A point stiffer than the mesh resolves (RefineOptions.ell_resolution) gets more levels.
    """
    params = (params or MacroParams()).with_(**changes) if changes else (params or MacroParams())
    values = list(ell_ec_values if ell_ec_values is not None else np.geomspace(1e-3, 1e2, 11))
    ro, no = _options(refine_opts, newton_opts)
    solver = MacroSolver(params.with_(ell_ec=values[0]), ro, no)
    points = []
    for k, ell in enumerate(values):
        t0 = time.perf_counter()
        if k == 0:
            solver.run_levels(ell)
        else:
            solver.levels = []
            angle = solver.choose_angle_mode(ell)
            its = solver.solve(ell)
            # a chain towards stiffer substrates refines on until ell_ec is resolved again
            extra = 0
            while (ro.ell_resolution > 0 and extra + ro.levels < ro.max_levels
                   and max(contact_neighbours(solver.mesh)) * ro.ell_resolution > ell):
                solver.refine()
                its += solver.solve(ell)
                extra += 1
            q = solver.contact_quantities()
            solver.levels.append(LevelStats(ro.levels, solver.mesh.ne, solver.model.fes.ndof,
                                            min_element_size(solver.mesh), its,
                                            time.perf_counter() - t0, q["theta_L_deg"],
                                            q["ridge_height"], q["lam_SL"], q["lam_SV"],
                                            angle))
        solver.params = solver.params.with_(ell_ec=ell)
        res = solver.result(time.perf_counter() - t0)
        res._solver = None                    # the state moves on; keep the result detached
        points.append(res)
        if on_point:
            on_point(res)
    return MacroChain(points)
