"""Parameters of the macroscopic neo-Hookean model (sec:twomodels, eq:Echi, eq:work)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from softwet.errors import ParameterError
from softwet.parameters import check, param
from softwet.physics import GEOMETRIES, Geometry, SurfaceEnergies, geometry
from softwet.solvers import NewtonOptions

#: the default Newton options of the neo-Hookean model (Euclidean norm of the FE residual)
NEWTON = NewtonOptions(tol=1e-10, max_iter=25, min_damping=1.0 / 64)


@dataclass(frozen=True)
class MacroParams:
    """Physical and geometric parameters of the neo-Hookean drop problem.

    Lengths are in units of R, the Lagrangian (reference) contact-line position; the contact lines
    sit at X = +-R = +-1 of the reference substrate X in [-width/2, width/2], Y in [-depth, 0].
    ``ell_ec = gamma_LV / G`` (eq:elasto_capillary_length), so G = gamma_LV / ell_ec.
    ``prescribed_angle`` (deg) replaces the no-pinning condition mu_SV = mu_SL (eq:mueq) by a
    fixed liquid angle: for verification and for constant surface energies, where mu = 0.
    """

    surface: SurfaceEnergies = field(default_factory=SurfaceEnergies)
    ell_ec: float = param(0.1, "elastocapillary length gamma_LV / G [R]", lo=1e-4, hi=1e4,
                          why="the range where the model is tested")
    width: float = param(8.0, "width of the reference substrate [R] (axisymmetric: its radius); "
                         "the contact lines sit at X = +-R", lo=2.5, hi=256,
                         why="the substrate must reach beyond the contact lines X = +-R")
    depth: float = param(8.0, "depth of the reference substrate [R] (a thin layer gets a start "
                         "mesh scaled to it; how thin: docs/macro.md, Thin layers)", lo=0,
                         hi=256, lo_open=True)
    full_domain: bool = param(False, "solve on the whole substrate (default: half domain, "
                              "mirror symmetry)")
    prescribed_angle: float | None = param(
        None, "fix the liquid angle [deg] instead of mu_SV = mu_SL (eq:mueq); needed with "
        "constant surface energies", lo=0, hi=180, lo_open=True, hi_open=True)
    geometry: str = param("plane", "geometry of the drop", choices=tuple(GEOMETRIES))
    bond: float = param(0.0, "Bond number rho g R^2 / gamma_LV of the drop (0: no gravity); its "
                        "free surface solves Young-Laplace with hydrostatic pressure "
                        "(docs/macro.md, Gravity)", lo=0, hi=100,
                        why="the drop-shape solver (macro/drop.py) is tested up to r / l_c = 10")
    poisson: float = param(0.5, "Poisson ratio nu of the substrate (1/2: incompressible, the "
                           "paper's model; below: a compressible neo-Hookean solid, "
                           "docs/macro.md, Compressible substrates)", lo=0, hi=0.5,
                           why="nu < 0 (auxetic) is not modelled; nu > 1/2 is unstable")

    def __post_init__(self) -> None:
        check(self)
        if self.bond > 0 and self.full_domain:
            raise ParameterError("full_domain", True, "False when bond > 0", "the drop under "
                                 "gravity is solved on the mirror-symmetric half only "
                                 "(docs/macro.md, Gravity)")
        if self.full_domain and not self.geom.mirrored:
            raise ParameterError("full_domain", True, "False for the geometry "
                                 f"{self.geometry!r}", "its domain is bounded by the axis")
        if self.geometry != "plane":
            self.surface.check_stretch(self.J_inf, "lam_inf^2 (the area prestretch)")
        if (self.prescribed_angle is None and self.surface.gamma_SL1 == 0
                and self.surface.gamma_SV1 == 0):
            raise ParameterError("prescribed_angle", None, "an angle in degrees",
                                 "with constant surface energies mu vanishes and eq:mueq "
                                 "cannot fix theta_L")

    @property
    def geom(self) -> Geometry:
        """The Geometry object (softwet.physics.geometry)."""
        return geometry(self.geometry)

    @property
    def G(self) -> float:
        """Shear modulus gamma_LV / ell_ec."""
        return self.surface.gamma_LV / self.ell_ec

    @property
    def J_inf(self) -> float:
        """Area stretch of the prestretched surface (lam_inf in the plane, lam_inf^2 around an
        axis): the argument of the surface energies far away (eq:rheology with lam -> J)."""
        return self.geom.prestretch(self.surface.lam_inf)[0]

    @property
    def theta_Y_inf_deg(self) -> float:
        """Young's angle (deg) at the prestretch: the rigid limit (claims.md item 1)."""
        return float(self.surface.theta_Y(self.J_inf))

    def with_(self, **changes: Any) -> MacroParams:
        """A copy with fields changed; SurfaceEnergies fields may be given directly."""
        sfields = {k: changes.pop(k) for k in list(changes)
                   if k in SurfaceEnergies.__dataclass_fields__}
        surface = changes.pop("surface", self.surface)
        if sfields:
            surface = surface.with_(**sfields)
        return replace(self, surface=surface, **changes)

    def flat(self) -> dict[str, Any]:
        """Flat dict of all parameters (for NetCDF attributes and JSON)."""
        s = self.surface
        return {"gamma_LV": s.gamma_LV, "gamma_SL0": s.gamma_SL0, "gamma_SL1": s.gamma_SL1,
                "gamma_SV0": s.gamma_SV0_value, "gamma_SV1": s.gamma_SV1,
                "theta_Y0": s.theta_Y0_deg, "lam_inf": s.lam_inf, "ell_ec": self.ell_ec,
                "G": self.G, "width": self.width, "depth": self.depth,
                "full_domain": self.full_domain, "prescribed_angle": self.prescribed_angle,
                "geometry": self.geometry, "bond": self.bond, "poisson": self.poisson}


@dataclass(frozen=True)
class RefineOptions:
    """Adaptive refinement (sec:twomodels): start mesh, number of levels and marking.

    ``nx`` elements across the width (48 on 8R in the paper); each level halves the smallest
    elements, so 13 levels reach about 2R x 1e-5 at the contact lines. Elements whose residual
    indicator exceeds ``fraction`` times the largest are refined; with ``goal = "theta_L"``, those
    whose dual-weighted share of the error in theta_L exceeds ``goal_fraction`` times the
    largest (refine.goal_weights; on levels that hold the angle, the energy indicator).
    ``goal = "auto"`` (the default) is "theta_L" for a mesh that serves one equilibrium whose
    angle is computed, and "energy" (the paper's residual-based indicator) for a mesh kept
    across stiffnesses (``chain``) or with a prescribed angle (``for_mesh``).
    ``min_element``, if given, is the element size (units of R) the user needs; too few levels
    for it is an error.

    theta_L converges to first order in the contact-line element size d, with an error of about
    6 d / ell_ec degrees (measured, docs/macro.md), so stiff substrates get extra levels until
    d <= ell_ec / ``ell_resolution``, up to ``max_levels``.

    On the coarse levels where theta_L is held at Young's angle (the mesh cannot carry the
    stretch jump yet, MU_RESOLVED in macro/equilibria.py), the indicator marks the elements
    at the contact line, where the point force sits; ``pre_refine`` bisects those directly
    while the next level holds the angle too, and the first solve is on the last held level
    (the same meshes: tests/macro/test_model.py).

    ``grade`` > 0 replaces the uniform start mesh by one graded towards the contact lines: the
    same W / nx elements at the contact lines, growing linearly with the distance from them to
    the far-field W / nx_far. It pays where few levels are solved (the far field of the uniform
    mesh is re-solved on every level: docs/benchmarks.md, Nutils); the default stays uniform,
    the mesh of the paper's levels and of docs/macro.md's convergence tables.

    A layer with fewer than ``layer_elements`` squares W / nx across its depth, or a substrate
    wider than 8R, starts from a tensor grid graded in x instead (macro/grid.py: that many
    rows, contact-line elements at most ``aspect`` times their height); the paper's 8R x 8R
    keeps its squares, node for node (docs/macro.md, Thin layers).
    """

    levels: int = param(13, "adaptive refinement levels after the start mesh (each halves the "
                        "smallest elements)", lo=0, hi=30)
    fraction: float = param(0.15, "refine the elements whose indicator exceeds FRACTION times "
                            "the largest", lo=0, hi=1, lo_open=True, hi_open=True)
    goal: str = param("auto", "what the indicator estimates: the error in the energy norm, "
                      "or that in theta_L (dual-weighted; docs/macro.md, Refinement for "
                      "theta_L); auto: theta_L for one equilibrium, energy for a chain or a "
                      "prescribed angle", choices=("auto", "energy", "theta_L"))
    goal_fraction: float = param(0.03, "with the goal theta_L: refine the elements whose estimated "
                                 "share of the error in theta_L exceeds GOAL_FRACTION times the "
                                 "largest", lo=0, hi=1, lo_open=True, hi_open=True)
    nx: int = param(48, "start-mesh elements across the width", lo=4, hi=2000)
    min_element: float | None = param(None, "element size [R] the levels must reach (too few "
                                      "levels is an error)", lo=0, lo_open=True)
    ell_resolution: float = param(500.0, "add levels (up to --max-levels) until the "
                                  "contact-line elements are ell_ec / ELL_RESOLUTION (0: "
                                  "exactly --levels)", lo=0)
    max_levels: int = param(18, "most levels the ell_ec resolution may add", lo=0, hi=30)
    grade: float = param(0.0, "grade the start mesh towards the contact lines: from NX_FAR "
                         "elements across the width, bisect until every element is at most "
                         "max(W / NX, GRADE x its distance to the contact line) (0: the uniform "
                         "W / NX mesh)", lo=0, hi=2)
    nx_far: int = param(8, "start-mesh elements across the width far from the contact lines, "
                        "when GRADE > 0", lo=2, hi=2000)
    pre_refine: bool = param(True, "bisect the contact-line elements of the coarse levels that "
                             "hold the angle and are followed by such a level, without solving "
                             "on them (they only build the mesh; off: solve and mark by the "
                             "indicator, which selects the same elements)")
    layer_elements: int = param(2, "start-mesh elements across the depth at least: a thinner "
                                "layer (or a substrate wider than 8R) gets a start mesh graded "
                                "in x (docs/macro.md, Thin layers)", lo=1, hi=64)
    aspect: float = param(4.0, "longest start-mesh elements at the contact line of a thin layer, "
                          "in units of their height (depth / LAYER_ELEMENTS)", lo=1, hi=64)

    def __post_init__(self) -> None:
        check(self)
        if self.max_levels < self.levels:
            raise ParameterError("max_levels", self.max_levels,
                                 f"an integer >= levels = {self.levels}")

    def for_mesh(self, kept: bool, prescribed_angle: bool) -> RefineOptions:
        """These options with ``goal`` "auto" made concrete for a mesh that is ``kept`` across
        stiffnesses (a chain) or not, with a prescribed angle or not; an explicit "theta_L"
        where theta_L cannot be its goal is an error."""
        if self.goal == "auto":
            return replace(self, goal="energy" if kept or prescribed_angle else "theta_L")
        if self.goal == "theta_L" and prescribed_angle:
            raise ParameterError("goal", self.goal, "'energy' or 'auto' where the angle is "
                                 "prescribed", "theta_L is then not computed")
        if self.goal == "theta_L" and kept:
            raise ParameterError("goal", self.goal, "'energy' or 'auto' in a chain", "a chain "
                                 "refines its mesh at the first point and keeps it: a mesh "
                                 "aimed at theta_L there misses it at the other stiffnesses "
                                 "(docs/macro.md, Solver)")
        return self

    def check_resolution(self, width: float, depth: float | None = None,
                         extent: float | None = None, full_domain: bool = False,
                         far_field: float | None = None) -> None:
        """Refuse a level count that cannot reach ``min_element`` from the start mesh's
        contact-line elements, a layer too thin for a start mesh of at most
        grid.MAX_START_ELEMENTS triangles, and ``grade`` on a thin or wide substrate (its start
        mesh is graded already). ``extent``: the mesh's full extent (default ``width``; twice
        the radius around an axis); ``depth`` None: the paper's uniform squares."""
        from softwet.macro import grid

        h0 = width / self.nx
        if depth is not None:
            extent = width if extent is None else extent
            uniform = grid.is_uniform(width, depth, self.nx, self.layer_elements, self.aspect)
            if self.grade > 0 and not uniform:
                raise ParameterError("grade", self.grade, "0 for this substrate",
                                     f"depth {depth:g} R and width {width:g} R get a start mesh "
                                     "graded in x already (thin layer or wider than "
                                     f"{grid.REFERENCE_WIDTH:g} R)")
            n = grid.start_elements(extent, width, depth, self.nx, self.layer_elements,
                                    self.aspect, full_domain, far_field=far_field)
            if n > grid.MAX_START_ELEMENTS:
                d_min = grid.min_depth(extent, width, self.nx, self.layer_elements, self.aspect,
                                       full_domain)
                raise ParameterError("depth", depth, f"depth >= {d_min:.3g} R at width "
                                     f"{width:g} R",
                                     f"its start mesh would need {n} elements (at most "
                                     f"{grid.MAX_START_ELEMENTS}: a narrower substrate, fewer "
                                     "--layer-elements or a larger --aspect allow thinner "
                                     "layers)")
            h0 = grid.contact_element(width, depth, self.nx, self.layer_elements, self.aspect)
        if self.min_element is None:
            return
        need = max(0, math.ceil(math.log2(h0 / self.min_element) - 1e-9))
        if self.levels < need:
            raise ParameterError("levels", self.levels, f"levels >= {need}",
                                 f"elements of {self.min_element:g} R from {h0:.3g} R start "
                                 "elements need that many halvings")
