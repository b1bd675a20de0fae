"""Node coordinates of the neo-Hookean start mesh (numpy only: no NGSolve, so that the
parameter checks can use it without loading it; sec:twomodels, issue 14).

The start mesh is a tensor-product grid: x nodes on [0, W/2] (the half domain; the full domain
mirrors them), y nodes on [-H, 0], every rectangle cut into two triangles (``mesh.py``).

* The paper's substrate (``uniform``): squares of side h = W / nx, the contact line X = R a node.
  It is kept, node for node, wherever it resolves the layer and the drop.
* A thin layer (fewer than ``layer_elements`` squares across the depth H) or a substrate wider
  than the paper's 8R (squares larger than 8R / nx at the drop) gets a grid graded in x
  (``graded``): ``layer_elements`` uniform rows across H (at least), elements at the contact
  line of length h_cl = min(h, 8R / nx, aspect H / layer_elements) (so no longer than
  ``aspect`` times their height there), growing by ``GROWTH`` per element away from it, up to
  the far-field W / nx or ``FAR_ASPECT`` times their height, whichever is shorter. A thin
  incompressible layer deforms only within a few H of the contact line (its compliance
  H^3 k^2 / (3G) vanishes for long waves, macro/linear.py), so the far field can be coarse;
  the refinement (``refine.py``) resolves the rest.
* Around an axis the paper's squares are kept near the axis and the surface only and coarsen
  in the far field (``coarsened``, AXISYMMETRIC_FAR_FIELD).
"""

from __future__ import annotations

import math

import numpy as np

#: the paper's substrate width (8R, 48 elements): wider substrates keep its element size 8R / nx
#: at the drop and coarsen away from it
REFERENCE_WIDTH = 8.0
#: ratio of neighbouring element lengths in x on a graded start grid: a mild, common grading
#: (neighbouring elements of similar size, so that the P2 interpolation error does not jump
#: between columns); not tuned: the refinement adds what the indicator asks for anyway
GROWTH = 1.25
#: longest start elements anywhere, in units of their height: the far field of a thin layer
#: coarsens to W / nx only up to this aspect ratio (at 1e-5 R with no bound, aspect 3e4,
#: Newton failed on the first level; docs/macro.md, Thin layers)
FAR_ASPECT = 32.0
#: most start elements (triangles, whole substrate) a thin layer may need, 5x the paper's 2304
#: (1e-4 R on 8R needs 10048 and converges); beyond it the depth is refused instead of
#: building a mesh that cannot be solved in reasonable time
MAX_START_ELEMENTS = 12000
#: around an axis the paper's squares are kept within this distance of the axis and of the
#: surface (in R), and coarsen beyond it by GROWTH per element up to FAR_FIELD_SIZE times their
#: side: the cylinder r in [0, 8R] is twice as wide as the plane half domain, and its far field
#: deforms less (a surface load's displacement decays as 1/r around an axis, as log r in the
#: plane). Measured: theta_L and the ridge height unchanged to 1e-7 deg and 3e-10 R at 13
#: levels, 40 % of the start dofs (docs/macro.md, Axisymmetric drops)
AXISYMMETRIC_FAR_FIELD = 3.0
FAR_FIELD_SIZE = 3.0


def uniform_nodes(R: float, half_width: float, h: float) -> np.ndarray:
    """Nodes 0..half_width, uniform on [0, R] and on [R, W/2], with R a node (the paper's)."""
    n1 = max(1, round(R / h))
    n2 = max(1, round((half_width - R) / h))
    return np.concatenate([np.linspace(0, R, n1 + 1), np.linspace(R, half_width, n2 + 1)[1:]])


def _graded_parts(length: float, h_cl: float, h_far: float,
                  growth: float) -> tuple[list[float], int, float]:
    """(growing sizes, number and size of the far elements) of ``graded_sizes``; O(log) work,
    so that counting the elements of a very thin layer builds no array."""
    geo: list[float] = []
    total, s = 0.0, min(h_cl, h_far)
    while s < h_far and total + s < length:
        geo.append(s)
        total += s
        s *= growth
    if s >= h_far and length - total > 0.5 * h_far:
        n = max(1, round((length - total) / h_far))
        return geo, n, (length - total) / n
    s = min(s, h_far)             # covers the length: the whole sequence scaled down
    return [g * length / (total + s) for g in [*geo, s]], 0, 0.0


def graded_sizes(length: float, h_cl: float, h_far: float, growth: float = GROWTH) -> np.ndarray:
    """Element lengths from the contact line outwards over ``length``: h_cl growing by
    ``growth`` per element up to h_far, so that they fill ``length`` exactly.

    The elements at the contact line are never longer than planned (its aspect ratio is the
    bound that matters): if the growth reaches h_far, the far elements take up the misfit
    (as many as bring them nearest to h_far: within 2/3 and 4/3 of it, or 1/2 and 3/2 for a
    single one); otherwise the growing sequence that first covers ``length`` is scaled down.
    """
    geo, n, far = _graded_parts(length, h_cl, h_far, growth)
    return np.array(geo + [far] * n)


def coarsened(nodes: np.ndarray, keep: float, h: float) -> np.ndarray:
    """Increasing ``nodes`` from 0: those up to ``keep`` as they are, beyond it elements from
    h growing by GROWTH to FAR_FIELD_SIZE h (graded_sizes), up to the last node exactly."""
    end = float(nodes[-1])
    inner = nodes[nodes <= keep * (1 + 1e-12)]
    start = float(inner[-1])
    if end - start <= FAR_FIELD_SIZE * h:
        return nodes
    outer = start + np.cumsum(graded_sizes(end - start, h, FAR_FIELD_SIZE * h))
    outer[-1] = end
    return np.concatenate([inner, outer])


def graded_nodes(R: float, half_width: float, h_cl: float, h_far: float) -> np.ndarray:
    """Nodes 0..half_width with R a node, h_cl at R growing towards both ends (graded_sizes)."""
    inner = R - np.concatenate([[0.0], np.cumsum(graded_sizes(R, h_cl, h_far))])
    outer = R + np.concatenate([[0.0], np.cumsum(graded_sizes(half_width - R, h_cl, h_far))])
    inner[-1], outer[-1] = 0.0, half_width        # the ends exactly, not up to round-off
    return np.concatenate([inner[::-1], outer[1:]])


def contact_element(width: float, depth: float, nx: int, layer_elements: int,
                    aspect: float) -> float:
    """Length h_cl of the start elements at the contact line (see the module docstring)."""
    h = width / nx
    return min(h, REFERENCE_WIDTH / nx, aspect * depth / layer_elements)


def is_uniform(width: float, depth: float, nx: int, layer_elements: int, aspect: float) -> bool:
    """Whether the paper's uniform squares resolve this substrate (then they are kept)."""
    h = width / nx
    return (contact_element(width, depth, nx, layer_elements, aspect) == h
            and max(1, round(depth / h)) >= layer_elements)


def _plan(width: float, depth: float, nx: int, layer_elements: int,
          aspect: float) -> tuple[bool, float, float, int]:
    """(uniform, h_cl, h_far, rows) of the start grid (see the module docstring)."""
    h = width / nx
    if is_uniform(width, depth, nx, layer_elements, aspect):
        return True, h, h, max(1, round(depth / h))
    h_cl = contact_element(width, depth, nx, layer_elements, aspect)
    ny = max(layer_elements, round(depth / h_cl))
    return False, h_cl, max(h_cl, min(h, FAR_ASPECT * depth / ny)), ny


def start_grid(extent: float, width: float, depth: float, nx: int, layer_elements: int,
               aspect: float, R: float = 1.0, far_field: float | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """x nodes on [0, extent / 2] and y nodes on [-depth, 0] of the start mesh.

    ``extent`` is the full extent of the mesh (the plane's width, twice the radius around an
    axis), ``width`` the substrate parameter whose nx elements set h = width / nx.
    ``far_field``: the paper's squares are coarsened beyond this distance from the axis and
    the surface (``coarsened``; around an axis AXISYMMETRIC_FAR_FIELD).
    """
    uniform, h_cl, h_far, ny = _plan(width, depth, nx, layer_elements, aspect)
    ys = np.linspace(-depth, 0.0, ny + 1)
    if not uniform:
        return graded_nodes(R, extent / 2, h_cl, h_far), ys
    xr = uniform_nodes(R, extent / 2, h_cl)
    if far_field is not None:
        xr = coarsened(xr, far_field, h_cl)
        ys = -coarsened(-ys[::-1], far_field, h_cl)[::-1]
    return xr, ys


def start_elements(extent: float, width: float, depth: float, nx: int, layer_elements: int,
                   aspect: float, full_domain: bool, R: float = 1.0,
                   far_field: float | None = None) -> int:
    """Number of triangles of the start mesh (counted; a uniform grid, small, is built)."""
    uniform, h_cl, h_far, ny = _plan(width, depth, nx, layer_elements, aspect)
    if uniform:
        xr, ys = start_grid(extent, width, depth, nx, layer_elements, aspect, R, far_field)
        columns, ny = len(xr) - 1, len(ys) - 1
    else:
        columns = sum(len(g) + n for g, n, _ in (_graded_parts(length, h_cl, h_far, GROWTH)
                                                 for length in (R, extent / 2 - R)))
    return 2 * columns * ny * (2 if full_domain else 1)


def min_depth(extent: float, width: float, nx: int, layer_elements: int, aspect: float,
              full_domain: bool, max_elements: int = MAX_START_ELEMENTS) -> float:
    """Smallest depth whose start mesh has at most ``max_elements`` triangles (bisection in
    log depth; the count falls with the depth's growth, up to the rounding of the rows)."""
    def fits(d: float) -> bool:
        return start_elements(extent, width, d, nx, layer_elements, aspect,
                              full_domain) <= max_elements

    lo, hi = 1e-9, max(width, 1.0)
    if fits(lo):
        return lo
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if fits(mid) else (mid, hi)
    return hi
