"""Physical units at the boundary: quantities in, the models' dimensionless groups out.

Both models compute in dimensionless units: lengths in units of the drop, R (the reference
contact-line half-width), tensions and energies per area in units of gamma_LV. A user with
measured numbers gives them with units (pint: ``Q_("3 kPa")`` or the string ``"3 kPa"``) and
they are converted ONCE, here, to the groups the models take (docs/units.md):

* ell_ec = gamma_LV / (G R) from a shear modulus G (eq:elasto_capillary_length; the neo-Hookean
  model, and the mesoscopic model's thin layer of depth ``layer_depth``), or
  ell_ec = sqrt(gamma_LV / kappa) / R from a Winkler stiffness kappa [N/m^3] (meso only);
* gamma_SL0, gamma_SV0, gamma_SL1, gamma_SV1 -> ratios to gamma_LV (gamma_LV itself -> 1);
* a density rho and gravity g (standard gravity by default) -> the Bond number
  Bo = rho g R^2 / gamma_LV;
* lengths (ell_ec, width, depth, h_a, layer_depth) -> units of R; the meso ``volume`` -> R^2
  (plane, an area) or R^3 (around an axis); angles (theta_Y0, prescribed_angle) -> degrees.

Plain numbers keep today's meaning (dimensionless). ``convert`` returns a ``Conversion``: the
dimensionless keywords (``params``, for ``softwet.meso.equilibrium(**params)`` /
``softwet.macro.equilibrium(**params)`` or ``MesoParams().with_(**params)``), the rows of the
mapping (``explain()``) and the SI scales of the results by their vocabulary ``dimension``
(``scales()``, used by ``softwet.io.netcdf.with_si``). Contradictory or incomplete inputs raise a
ParameterError naming the input.

pint loads on first use (``registry()``), so this module is light to import; ``ureg`` and ``Q_``
are served lazily (``softwet.ureg``, ``softwet.Q_``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

from softwet.errors import ParameterError
from softwet.parameters import param

#: the models and their unit-capable inputs: {name: dimension} (dimensions of DIMENSIONALITY).
#: These are the parameters of MesoParams / MacroParams / SurfaceEnergies that carry a physical
#: dimension (their help says [R] or [drop units]), plus the physical-only inputs of PHYSICAL_ONLY.
COMMON = {"gamma_LV": "tension", "gamma_SL0": "tension", "gamma_SV0": "tension",
          "gamma_SL1": "tension", "gamma_SV1": "tension", "theta_Y0": "angle",
          "ell_ec": "length", "radius": "length", "shear_modulus": "pressure",
          "density": "density", "gravity": "acceleration"}
INPUTS: dict[str, dict[str, str]] = {
    "meso": {**COMMON, "h_a": "length", "layer_depth": "length", "volume": "volume",
             "winkler_stiffness": "stiffness"},
    "macro": {**COMMON, "width": "length", "depth": "length", "prescribed_angle": "angle"},
}
#: every name that may carry units, in some model (the command line accepts a unit string there)
DIMENSIONS: dict[str, str] = {**INPUTS["meso"], **INPUTS["macro"]}
#: inputs that exist only with units (they set a scale or a group; a plain number means nothing)
PHYSICAL_ONLY = ("radius", "shear_modulus", "winkler_stiffness", "density", "gravity")
TENSIONS = ("gamma_LV", "gamma_SL0", "gamma_SV0", "gamma_SL1", "gamma_SV1")
LENGTHS = ("ell_ec", "width", "depth", "h_a", "layer_depth")
ANGLES = ("theta_Y0", "prescribed_angle")
#: pint dimensionality and an example of each dimension (for the error messages)
DIMENSIONALITY = {
    "length": ("[length]", "'50 um'"), "tension": ("[mass] / [time] ** 2", "'63 mN/m'"),
    "pressure": ("[mass] / [length] / [time] ** 2", "'3 kPa'"),
    "stiffness": ("[mass] / [length] ** 2 / [time] ** 2", "'3 kPa/um' (N/m^3)"),
    "density": ("[mass] / [length] ** 3", "'1260 kg/m^3'"),
    "acceleration": ("[length] / [time] ** 2", "'9.81 m/s^2'"),
    "angle": ("", "'21 deg'"),
}
STANDARD_GRAVITY = "9.80665 m/s^2"
#: the physical-only inputs that fix a parameter in its place (convert: ell_ec from a modulus or
#: a Winkler stiffness, bond from a density), so that a range of it may be given as them
FIXED_BY = {"ell_ec": ("shear_modulus", "winkler_stiffness"), "bond": ("density",)}


@cache
def registry() -> Any:
    """The package's one pint UnitRegistry (created on first use)."""
    import pint

    return pint.UnitRegistry()


def __getattr__(name: str) -> Any:
    """``ureg`` and ``Q_`` load pint on first use."""
    if name == "ureg":
        return registry()
    if name == "Q_":
        return registry().Quantity
    raise AttributeError(f"module 'softwet.units' has no attribute {name!r}")


def is_quantity(value: Any) -> bool:
    """A pint Quantity (of any registry) without importing pint."""
    return hasattr(value, "magnitude") and hasattr(value, "units") and hasattr(value, "to")


def parse(name: str, value: Any) -> Any:
    """``value`` (a pint Quantity or a string such as '3 kPa') as a Quantity of ``registry()``;
    a ParameterError naming ``name`` if it does not parse."""
    ureg = registry()
    try:
        if is_quantity(value):  # another registry's quantity: rebuilt in ours
            return value if value._REGISTRY is ureg else ureg.Quantity(value.magnitude,
                                                                        str(value.units))
        return ureg.Quantity(str(value).strip())
    except Exception as err:  # pint raises UndefinedUnitError, TokenError, ... on bad text
        raise ParameterError(name, value, "a number or a quantity with units, such as "
                             + DIMENSIONALITY[DIMENSIONS.get(name, "length")][1],
                             f"pint cannot read it: {err}") from None


def looks_physical(value: Any) -> bool:
    """Whether a value carries units: a Quantity with units, or a string that is not a plain
    number ('3 kPa' but not '0.3')."""
    if is_quantity(value):
        return not value.unitless
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return True
    return False


@dataclass(frozen=True)
class PhysicalInputs:
    """The inputs that exist only with units (command-line options, the TOML table [units]):
    they set the scales R and the substrate's stiffness or the liquid's weight."""

    radius: str | None = param(None, "drop size R, the reference contact-line half-width, "
                               "with units (e.g. '50 um'): the unit of length", kind=str)
    shear_modulus: str | None = param(None, "shear modulus G of the substrate with units (e.g. "
                                      "'3 kPa'): ell_ec = gamma_LV / (G R) (meso: only with "
                                      "--layer-depth)", kind=str)
    winkler_stiffness: str | None = param(None, "Winkler stiffness kappa of the meso substrate "
                                          "in N/m^3 (e.g. '3 kPa/um'): ell_ec = "
                                          "sqrt(gamma_LV / kappa) / R", kind=str)
    density: str | None = param(None, "liquid density rho with units (e.g. '1260 kg/m^3'): "
                                "bond = rho g R^2 / gamma_LV", kind=str)
    gravity: str | None = param(None, "gravitational acceleration g with units [default: "
                                f"{STANDARD_GRAVITY} with --density]", kind=str)


@dataclass(frozen=True)
class Row:
    """One line of the mapping: the physical inputs, the group they become, its value."""

    inputs: str      # 'shear_modulus = 3 kPa, radius = 50 um'
    group: str       # 'ell_ec = gamma_LV / (G R)'
    name: str        # the dimensionless parameter set
    value: Any

    @property
    def source(self) -> str:
        """The input that fixes the group (the first one named)."""
        return self.inputs.split(" = ", 1)[0]


@dataclass(frozen=True)
class Conversion:
    """The result of ``convert``: dimensionless keywords, the mapping, the SI scales.

    ``params``: the keywords of the model (``softwet.<model>.equilibrium(**params)``), the
    converted ones and every other input unchanged; ``rows``: one per converted group;
    ``radius_m`` and ``gamma_LV_N_per_m``: the scales R [m] and gamma_LV [N/m] when given.
    """

    model: str
    geometry: str
    params: dict[str, Any]
    rows: tuple[Row, ...]
    radius_m: float | None = None
    gamma_LV_N_per_m: float | None = None

    @property
    def physical(self) -> bool:
        """Whether any input carried units."""
        return bool(self.rows)

    def scales(self) -> dict[str, tuple[float, str]]:
        """{vocabulary dimension: (SI value of the model's unit, CF units)} as far as R and
        gamma_LV are known: length R, tension gamma_LV, pressure gamma_LV / R, energy
        gamma_LV R (per unit length of the ridge, plane) or gamma_LV R^2 (around an axis),
        volume R^2 (plane, an area per unit length) or R^3. The units strings are read by
        UDUNITS (CF) and by pint alike."""
        R, g = self.radius_m, self.gamma_LV_N_per_m
        plane = self.geometry == "plane"
        out: dict[str, tuple[float, str]] = {}
        if R is not None:
            out["length"] = (R, "m")
            out["volume"] = (R**2, "m^2") if plane else (R**3, "m^3")
        if g is not None:
            out["tension"] = (g, "N/m")
        if R is not None and g is not None:
            out["pressure"] = (g / R, "Pa")
            out["energy"] = (g * R, "J/m") if plane else (g * R**2, "J")
        return out

    def explain(self) -> str:
        """The mapping as text: each physical input, its dimensionless group and value, then
        the SI scales of the results (``--explain-units``)."""
        if not self.rows:
            return "no input has units: every number is in the model's dimensionless units"
        lines = [f"physical inputs -> dimensionless groups ({self.model}, {self.geometry})"]
        w1 = max(len(r.inputs) for r in self.rows)
        w2 = max(len(r.group) for r in self.rows)
        for r in self.rows:
            v = "None" if r.value is None else format(r.value, ".10g")
            lines.append(f"  {r.inputs:<{w1}}  ->  {r.group:<{w2}}  {r.name} = {v}")
        scales = self.scales()
        if scales:
            lines.append("SI scales of the results (variables NAME_si in the NetCDF file):")
            what = {"length": "R", "tension": "gamma_LV", "pressure": "gamma_LV / R",
                    "energy": "gamma_LV R" + (" per unit length of the ridge"
                                              if self.geometry == "plane" else "^2"),
                    "volume": "R^2 per unit length of the ridge" if self.geometry == "plane"
                    else "R^3"}
            for dim, (v, u) in scales.items():
                lines.append(f"  {dim:<9} {what[dim]} = {v:.10g} {u}")
        return "\n".join(lines)

    def attrs(self) -> dict[str, Any]:
        """NetCDF attributes recording the scales (the inputs are in the parameter attributes)."""
        out: dict[str, Any] = {"units_explained": self.explain()}
        if self.radius_m is not None:
            out["si_radius_m"] = self.radius_m
        if self.gamma_LV_N_per_m is not None:
            out["si_gamma_LV_N_per_m"] = self.gamma_LV_N_per_m
        return out


def _ratio(a: Any, b: Any) -> float:
    """The dimensionless number a / b (pint reduces the units)."""
    return float((a / b).to("dimensionless").magnitude)


def _text(q: Any) -> str:
    """A quantity as short ASCII text ('50 um', '9.80665 m/s**2')."""
    return f"{q.magnitude:.10g} {format(q.units, '~C')}".replace("\u00b5", "u").strip()


def _show(name: str, raw: Any, q: Any) -> str:
    text = raw.strip() if isinstance(raw, str) else _text(q)
    return f"{name} = {text}"


def convert(model: str, geometry: str = "plane", **inputs: Any) -> Conversion:
    """Convert physical inputs to the dimensionless parameters of ``model`` ('meso' or
    'macro') in ``geometry`` ('plane' or 'axisymmetric').

    ``inputs``: any keyword of ``softwet.<model>.equilibrium``, those of ``INPUTS[model]`` as a
    pint Quantity or a string with units ('63 mN/m') or a plain number (dimensionless, as
    today), and the physical-only ``radius``, ``shear_modulus``, ``winkler_stiffness`` (meso),
    ``density``, ``gravity`` (PhysicalInputs). Raises ParameterError naming the input for a unit
    that does not parse, a wrong dimension, a quantity that needs a scale not given (a modulus
    without radius or without gamma_LV in units), a group given twice (ell_ec and a modulus,
    bond and a density, theta_Y0 and gamma_SV0), a modulus in the meso model without
    layer_depth and a Winkler stiffness with the units of a modulus.

    Example: ``convert("macro", gamma_LV="63 mN/m", shear_modulus="3 kPa", radius="50 um")``
    gives ``params == {"geometry": "plane", "gamma_LV": 1.0, "ell_ec": 0.42}`` (to round-off).
    """
    if model not in INPUTS:
        raise ParameterError("model", model, "'meso' or 'macro'")
    if geometry not in ("plane", "axisymmetric"):
        raise ParameterError("geometry", geometry, "'plane' or 'axisymmetric'")
    allowed = INPUTS[model]
    raw = dict(inputs)
    q: dict[str, Any] = {}        # the inputs with units, as Quantities
    plain: dict[str, Any] = {}    # everything else, passed on unchanged
    for name, value in raw.items():
        if name in DIMENSIONS and name not in allowed:
            if looks_physical(value) or name in PHYSICAL_ONLY:
                raise ParameterError(name, value, "an input of the "
                                     f"{'mesoscopic' if model == 'macro' else 'neo-Hookean'} "
                                     f"model only", _NOT_HERE.get((model, name), ""))
            plain[name] = value
        elif name in PHYSICAL_ONLY:
            if value is None:
                continue
            if not looks_physical(value):
                raise ParameterError(name, value, "a quantity with units, such as "
                                     + DIMENSIONALITY[allowed[name]][1],
                                     "a plain number has no meaning here")
            q[name] = parse(name, value)
        elif name in allowed and looks_physical(value):
            q[name] = parse(name, value)
        elif is_quantity(value):  # a unitless quantity: its number
            plain[name] = float(value.magnitude)
        else:
            plain[name] = value
    for name, value in q.items():
        _check_dimension(name, raw[name], value, allowed[name], geometry)

    ureg = registry()
    params = {**plain, "geometry": geometry}  # the models' keyword too (volumes, energies)
    rows: list[Row] = []
    gamma = q.get("gamma_LV")
    R = q.get("radius")

    def need(name: str, scale: str) -> None:
        if scale == "gamma_LV" and gamma is None:
            raise ParameterError(name, raw[name], "a quantity together with gamma_LV in units "
                                 "(e.g. gamma_LV = '63 mN/m')", "the tensions are measured "
                                 "in units of gamma_LV" + (f", given as the plain number "
                                 f"{plain['gamma_LV']!r}" if "gamma_LV" in plain else ""))
        if scale == "radius" and R is None:
            raise ParameterError(name, raw[name], "a quantity together with the drop size "
                                 "radius (e.g. radius = '50 um')", "the lengths are measured "
                                 "in units of R, the reference contact-line half-width")

    def both(name: str, other: str, group: str) -> None:
        if other in raw and raw[other] is not None:
            raise ParameterError(name, raw[name], f"not together with {other} = {raw[other]!r}",
                                 f"both fix {group}: give one")

    # tensions: ratios to gamma_LV (gamma_LV itself becomes the unit)
    for name in TENSIONS:
        if name in q:
            need(name, "gamma_LV")
            params[name] = 1.0 if name == "gamma_LV" else _ratio(q[name], gamma)
            rows.append(Row(_show(name, raw[name], q[name]), "the unit of tension" if
                            name == "gamma_LV" else f"{name} / gamma_LV", name, params[name]))
    if "gamma_SV0" in raw:  # gamma_SV^0 instead of Young's angle (SurfaceEnergies)
        both("gamma_SV0", "theta_Y0", "gamma_SV^0 (eq:Youngzero)")
        params["theta_Y0"] = None
    # lengths: in units of R
    for name in LENGTHS:
        if name in q:
            need(name, "radius")
            params[name] = _ratio(q[name], R)
            rows.append(Row(_show(name, raw[name], q[name]) + f", radius = {_text(R)}",
                            f"{name} / R", name, params[name]))
    if "volume" in q:
        need("volume", "radius")
        n = 2 if geometry == "plane" else 3
        params["volume"] = _ratio(q["volume"], R**n)
        rows.append(Row(_show("volume", raw["volume"], q["volume"]), f"volume / R^{n}",
                        "volume", params["volume"]))
    for name in ANGLES:
        if name in q:
            params[name] = float(q[name].to("degree").magnitude)
            rows.append(Row(_show(name, raw[name], q[name]), "in degrees", name, params[name]))
    # the substrate's stiffness: ell_ec (eq:elasto_capillary_length)
    if "shear_modulus" in q:
        both("shear_modulus", "ell_ec", "ell_ec")
        need("shear_modulus", "gamma_LV")
        need("shear_modulus", "radius")
        if model == "meso" and raw.get("layer_depth") is None:
            raise ParameterError("shear_modulus", raw["shear_modulus"], "a modulus together "
                                 "with layer_depth in the mesoscopic model", "its Winkler "
                                 "foundation has a stiffness kappa [N/m^3], not a modulus: give "
                                 "winkler_stiffness, or layer_depth for a thin layer of this "
                                 "modulus (docs/meso.md, Thin layers)")
        params["ell_ec"] = _ratio(gamma, q["shear_modulus"] * R)
        rows.append(Row(f"{_show('shear_modulus', raw['shear_modulus'], q['shear_modulus'])}, "
                        f"radius = {_text(R)}", "ell_ec = gamma_LV / (G R)", "ell_ec",
                        params["ell_ec"]))
    if "winkler_stiffness" in q:
        both("winkler_stiffness", "ell_ec", "ell_ec")
        both("winkler_stiffness", "shear_modulus", "ell_ec")
        both("winkler_stiffness", "layer_depth", "the Winkler stiffness (a layer's follows "
             "from shear_modulus and layer_depth)")
        need("winkler_stiffness", "gamma_LV")
        need("winkler_stiffness", "radius")
        kappa = q["winkler_stiffness"]
        params["ell_ec"] = math.sqrt(_ratio(gamma, kappa * R**2))
        rows.append(Row(f"{_show('winkler_stiffness', raw['winkler_stiffness'], kappa)}, "
                        f"radius = {_text(R)}", "ell_ec = sqrt(gamma_LV / kappa) / R", "ell_ec",
                        params["ell_ec"]))
    # the liquid's weight: the Bond number (MacroParams.bond, MesoParams.bond)
    if "gravity" in q and "density" not in q:
        raise ParameterError("gravity", raw["gravity"], "a quantity together with density",
                             "the Bond number rho g R^2 / gamma_LV needs the liquid's density")
    if "density" in q:
        both("density", "bond", "the Bond number")
        need("density", "gamma_LV")
        need("density", "radius")
        g = q.get("gravity", ureg.Quantity(STANDARD_GRAVITY))
        params["bond"] = _ratio(q["density"] * g * R**2, gamma)
        shown = _show("gravity", raw["gravity"], g) if "gravity" in q else f"gravity = {_text(g)}"
        rows.append(Row(f"{_show('density', raw['density'], q['density'])}, {shown}, "
                        f"radius = {_text(R)}", "bond = rho g R^2 / gamma_LV", "bond",
                        params["bond"]))
    if R is not None:
        rows.append(Row(_show("radius", raw["radius"], R), "the unit of length", "R", 1.0))
    return Conversion(model, geometry, params, tuple(rows),
                      None if R is None else float(R.to("m").magnitude),
                      None if gamma is None else float(gamma.to("N/m").magnitude))


#: why an input belongs to the other model
_NOT_HERE = {
    ("macro", "winkler_stiffness"): "the neo-Hookean substrate has a shear modulus: give "
                                    "shear_modulus",
    ("macro", "h_a"): "", ("macro", "layer_depth"): "the neo-Hookean substrate's depth is depth",
    ("macro", "volume"): "the neo-Hookean drop is fixed by its contact line at R",
    ("meso", "width"): "", ("meso", "depth"): "a thin meso layer is layer_depth",
    ("meso", "prescribed_angle"): "",
}


def _check_dimension(name: str, given: Any, value: Any, dim: str, geometry: str) -> None:
    """Refuse a quantity of the wrong dimension, naming it (``given`` as the user wrote it),
    what it should be and an example."""
    ureg = registry()
    if dim == "angle":
        ok = value.dimensionless
    elif dim == "volume":
        n = 2 if geometry == "plane" else 3
        ok = value.dimensionality == ureg.Quantity(1, f"m^{n}").dimensionality
        if not ok:
            raise ParameterError(name, given, f"a {'area' if n == 2 else 'volume'} "
                                 f"(e.g. '{'2000 um^2' if n == 2 else '1e5 um^3'}')",
                                 f"the liquid {'area' if n == 2 else 'volume'} of a "
                                 f"{geometry} drop")
        return
    else:
        ok = value.dimensionality == ureg.get_dimensionality(DIMENSIONALITY[dim][0])
    if ok:
        return
    why = f"{_text(value)} has the dimension {value.dimensionality}"
    if dim == "stiffness" and value.dimensionality == ureg.get_dimensionality(
            DIMENSIONALITY["pressure"][0]):
        why = (f"{_text(value)} has the units of a modulus; the Winkler stiffness kappa is a "
               "pressure per length (N/m^3, Pa/m); for a modulus give shear_modulus with "
               "layer_depth")
    noun = {"stiffness": "Winkler stiffness"}.get(dim, dim)
    raise ParameterError(name, given, f"a {noun} (e.g. {DIMENSIONALITY[dim][1]})", why)


def convert_value(model: str, geometry: str, name: str, value: Any, **inputs: Any) -> float:
    """The dimensionless value of the parameter ``name`` given as ``value``: a plain number (as
    it is), a quantity of the parameter's own dimension ('5 um' for ell_ec), or one of an input
    that fixes it in its place (FIXED_BY: ell_ec as '3 kPa' or '1 kPa/um', bond as
    '1260 kg/m^3'), converted with the scales of ``inputs`` (radius, gamma_LV, ...; as for
    ``convert``, whose rules and errors apply). For the start and stop of a branch or chain."""
    if not looks_physical(value):
        return float(value.magnitude if is_quantity(value) else value)
    q = parse(name, value)
    allowed = INPUTS[model] if model in INPUTS else {}
    sources = [s for s in (name, *FIXED_BY.get(name, ())) if s in allowed]
    for source in sources:
        try:
            _check_dimension(source, value, q, allowed[source], geometry)
        except ParameterError:
            continue
        others = {k: v for k, v in inputs.items() if k not in (name, *FIXED_BY.get(name, ()))}
        return float(convert(model, geometry, **others, **{source: value}).params[name])
    kinds = " or ".join(f"{source} (e.g. {DIMENSIONALITY[allowed[source]][1]})"
                        if allowed[source] in DIMENSIONALITY else source for source in sources)
    raise ParameterError(name, value, f"a plain number or a quantity of {kinds}" if sources
                         else "a plain number", f"{_text(q)} has the dimension "
                         f"{q.dimensionality}")


def to_dimensionless(model: str, geometry: str = "plane", **inputs: Any
                     ) -> tuple[dict[str, Any], str]:
    """``(params, explanation)``: the dimensionless keywords of ``model`` and the mapping as text
    (``convert(...).params`` and ``convert(...).explain()``).

    ``softwet.meso.equilibrium(**to_dimensionless("meso", gamma_LV="63 mN/m",
    winkler_stiffness="1 kPa/um", radius="50 um", lam_inf=1.2)[0])``.
    """
    conv = convert(model, geometry, **inputs)
    return conv.params, conv.explain()
