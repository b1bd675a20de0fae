"""Start mesh of the reference substrate and mesh queries (sec:twomodels).

The substrate X in [-W/2, W/2] (or [0, W/2] for the mirror-symmetric half), Y in [-H, 0] is cut
into the rectangles of a tensor-product grid (``grid.py``: the paper's squares of side about
W / nx, or a grid graded in x for thin layers and wide substrates), each split into two
triangles with mirror-symmetric diagonals, so that the half and the full domain carry the same
elements. The contact lines X = +-R are vertices, named ``clR`` / ``clL`` (points), and the top
is split into ``wet`` (|X| < R) and ``dry``.
"""

from __future__ import annotations

import ngsolve as ng
import numpy as np
from netgen.meshing import Element0D, Element1D, Element2D, FaceDescriptor, MeshPoint, Pnt
from netgen.meshing import Mesh as NGMesh

from softwet.macro.grid import start_grid, uniform_nodes

BOUNDARIES = ("bottom", "side", "axis", "wet", "dry")


def structured_mesh(width: float, depth: float, nx: int, full_domain: bool, R: float = 1.0) -> ng.Mesh:
    """Triangulated squares of side ~ width / nx (the paper's start mesh)."""
    h = width / nx
    ys = np.linspace(-depth, 0.0, max(1, round(depth / h)) + 1)
    return tensor_mesh(uniform_nodes(R, width / 2, h), ys, full_domain, R)


def layer_mesh(extent: float, width: float, depth: float, nx: int, full_domain: bool,
               layer_elements: int, aspect: float, R: float = 1.0,
               far_field: float | None = None) -> ng.Mesh:
    """The start mesh of grid.start_grid: the paper's squares where they resolve the layer
    and the drop (identical to ``structured_mesh`` without ``far_field``), else the grid graded
    in x."""
    xr, ys = start_grid(extent, width, depth, nx, layer_elements, aspect, R, far_field)
    return tensor_mesh(xr, ys, full_domain, R)


def tensor_mesh(xr: np.ndarray, ys: np.ndarray, full_domain: bool, R: float = 1.0) -> ng.Mesh:
    """Triangulated rectangles of the grid xr (0..W/2, R a node) x ys (-H..0); see the module
    docstring for the names."""
    xs = np.concatenate([-xr[:0:-1], xr]) if full_domain else xr
    ny = len(ys) - 1
    m = NGMesh(dim=2)
    pid = {}
    for j, yy in enumerate(ys):
        for i, xx in enumerate(xs):
            pid[i, j] = m.Add(MeshPoint(Pnt(float(xx), float(yy), 0.0)))
    m.Add(FaceDescriptor(surfnr=1, domin=1, bc=1))
    m.SetMaterial(1, "substrate")
    i_axis = len(xr) - 1 if full_domain else 0
    for j in range(ny):
        for i in range(len(xs) - 1):
            a, b, c, d = pid[i, j], pid[i + 1, j], pid[i + 1, j + 1], pid[i, j + 1]
            right = i >= i_axis
            k = (i - i_axis) if right else (i_axis - 1 - i)
            if ((k + j) % 2 == 0) == right:
                m.Add(Element2D(1, [a, b, c]))
                m.Add(Element2D(1, [a, c, d]))
            else:
                m.Add(Element2D(1, [a, b, d]))
                m.Add(Element2D(1, [b, c, d]))
    idx = {name: k + 1 for k, name in enumerate(BOUNDARIES)}
    nxs = len(xs) - 1
    for i in range(nxs):
        m.Add(Element1D([pid[i, 0], pid[i + 1, 0]], index=idx["bottom"]))
        xm = 0.5 * (xs[i] + xs[i + 1])
        m.Add(Element1D([pid[i + 1, ny], pid[i, ny]], index=idx["wet" if abs(xm) < R else "dry"]))
    for j in range(ny):
        m.Add(Element1D([pid[nxs, j], pid[nxs, j + 1]], index=idx["side"]))
        m.Add(Element1D([pid[0, j + 1], pid[0, j]], index=idx["side" if full_domain else "axis"]))
    for name, k in idx.items():
        m.SetBCName(k - 1, name)
    cl = [("clR", R)] + ([("clL", -R)] if full_domain else [])
    for k, (name, X) in enumerate(cl, start=1):
        i = int(np.argmin(np.abs(xs - X)))
        m.Add(Element0D(pid[i, ny], index=k))
        m.SetCD2Name(k, name)
    return ng.Mesh(m)


def vertices(mesh: ng.Mesh) -> np.ndarray:
    """Vertex coordinates, shape (nv, 2) (netgen's array: no loop over the vertices)."""
    return np.asarray(mesh.ngmesh.Coordinates())[: mesh.nv, :2]


def element_vertices(mesh: ng.Mesh) -> np.ndarray:
    """Vertex numbers of the triangles, shape (ne, 3), in the order of mesh.Elements(VOL)."""
    return np.asarray(mesh.ngmesh.Elements2D().NumPy()["nodes"])[:, :3].astype(np.int64) - 1


def top_nodes(mesh: ng.Mesh) -> np.ndarray:
    """Sorted X of the vertices on the surface Y = 0."""
    v = vertices(mesh)
    return np.sort(v[np.abs(v[:, 1]) < 1e-13, 0])


def contact_neighbours(mesh: ng.Mesh, R: float = 1.0) -> tuple[float, float]:
    """Sizes of the surface segments just inside and just outside the contact line X = R."""
    top = top_nodes(mesh)
    k = int(np.argmin(np.abs(top - R)))
    return float(top[k] - top[k - 1]), float(top[k + 1] - top[k])


def element_sizes(mesh: ng.Mesh) -> np.ndarray:
    """Longest edge of each triangle, in element order."""
    v = vertices(mesh)[element_vertices(mesh)]
    return np.linalg.norm(v - np.roll(v, 1, axis=1), axis=2).max(axis=1)


def min_element_size(mesh: ng.Mesh) -> float:
    """Smallest longest-edge of the triangles."""
    return float(element_sizes(mesh).min())
