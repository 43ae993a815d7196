"""Common finite-element shapes meshed by gmsh's Python API, for YADE scripts and tests.

Each function meshes one shape, writes it as a gmsh MSH 4.1 file (ASCII) and returns the path;
the file's physical groups name the part (the volume or surface, ``name``) and the node sets
of its faces or edges, ready for :meth:`fracas.Scene.add_fe_mesh`::

    from fracas import mesh
    path = mesh.box("beam.msh", size=(1.0, 0.1, 0.1), h=0.02, order=2)
    scene.add_fe_mesh(path, {"block": dict(material=steel)})
    scene.fix("xmin")                       # the face x = x0, a node set of the file

    path = mesh.tube("missile.msh", radius=0.1, length=0.6, h=0.01)
    scene.add_fe_mesh(path, {"tube": dict(material=steel, thickness=2e-3)})
    scene.impose_velocity("top", (0.0, 0.0, -235.0))

Shapes (lengths in metres, ``h`` the target element size):

- :func:`box`: a rectangular block of tetrahedra (``order`` 1: T4, 2: T10), faces ``xmin``,
  ``xmax``, ``ymin``, ``ymax``, ``zmin``, ``zmax``;
- :func:`cylinder`: a circular cylinder of tetrahedra along z, faces ``bottom``, ``top``, ``side``;
- :func:`plate`: a rectangular plate in the plane z = z0, structured quadrangles (shell4) or
  triangles (shell3), edges ``xmin``, ``xmax``, ``ymin``, ``ymax``;
- :func:`tube`: the lateral surface of a cylinder along z, structured quadrangles or triangles,
  end rings ``bottom`` and ``top``.

gmsh comes from Debian (``python3-gmsh``) or PyPI (``gmsh``); importing this module does not
need it, calling a function does (an ``ImportError`` saying so).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from os import PathLike
from pathlib import Path
from typing import Iterator, Sequence, Union

__all__ = ["box", "cylinder", "plate", "tube"]

PathArg = Union[str, PathLike]


def _gmsh():
    try:
        import gmsh
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError(
            "fracas.mesh needs gmsh's Python API: apt install python3-gmsh, or pip install gmsh"
        ) from e
    return gmsh


def _positive(**values: float) -> None:
    for field, v in values.items():
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"mesh: {field} = {v!r}, expected a finite length > 0 [m]")


@contextmanager
def _model(name: str) -> Iterator:
    gmsh = _gmsh()
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.finalize()


def _write(gmsh, path: PathArg) -> Path:
    path = Path(path)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(str(path))
    return path


def _name(gmsh, dim: int, tags: Sequence[int], name: str) -> None:
    gmsh.model.setPhysicalName(dim, gmsh.model.addPhysicalGroup(dim, list(tags)), name)


def _order(order: int) -> None:
    if order not in (1, 2):
        raise ValueError(f"mesh: order = {order!r}, expected 1 (T4) or 2 (T10)")


def _solid(gmsh, path: PathArg, volume: int, faces: dict, h: float, order: int, name: str) -> Path:
    """Names the volume and its faces, meshes with size `h` at `order`, writes `path`."""
    gmsh.model.occ.synchronize()
    _name(gmsh, 3, [volume], name)
    for face, tags in faces.items():
        _name(gmsh, 2, tags, face)
    gmsh.option.setNumber("Mesh.MeshSizeMin", h)
    gmsh.option.setNumber("Mesh.MeshSizeMax", h)
    gmsh.model.mesh.generate(3)
    if order == 2:
        gmsh.model.mesh.setOrder(2)
    return _write(gmsh, path)


def box(
    path: PathArg,
    size: Sequence[float],
    h: float,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    order: int = 1,
    name: str = "block",
) -> Path:
    """A block ``size`` = (lx, ly, lz) from ``origin`` meshed in tetrahedra of size ``h``
    (``order`` 1: T4, 2: T10); node sets of the faces ``xmin`` … ``zmax``."""
    lx, ly, lz = (float(s) for s in size)
    _positive(**{"size[0]": lx, "size[1]": ly, "size[2]": lz, "h": h})
    _order(order)
    with _model(name) as gmsh:
        x0, y0, z0 = (float(o) for o in origin)
        vol = gmsh.model.occ.addBox(x0, y0, z0, lx, ly, lz)
        gmsh.model.occ.synchronize()
        lo, hi = (x0, y0, z0), (x0 + lx, y0 + ly, z0 + lz)
        tol = 1e-9 * max(lx, ly, lz)
        faces = {}
        for _, t in gmsh.model.getBoundary([(3, vol)], oriented=False):
            c = gmsh.model.occ.getCenterOfMass(2, t)
            for k, axis in enumerate("xyz"):
                if abs(c[k] - lo[k]) < tol:
                    faces[axis + "min"] = [t]
                elif abs(c[k] - hi[k]) < tol:
                    faces[axis + "max"] = [t]
        return _solid(gmsh, path, vol, dict(sorted(faces.items())), h, order, name)


def cylinder(
    path: PathArg,
    radius: float,
    length: float,
    h: float,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    order: int = 1,
    name: str = "cylinder",
) -> Path:
    """A circular cylinder of ``radius`` and ``length`` along z from ``origin`` (the centre of
    its bottom face) in tetrahedra of size ``h``; node sets ``bottom``, ``top``, ``side``."""
    _positive(radius=radius, length=length, h=h)
    _order(order)
    with _model(name) as gmsh:
        x0, y0, z0 = (float(o) for o in origin)
        vol = gmsh.model.occ.addCylinder(x0, y0, z0, 0.0, 0.0, float(length), float(radius))
        gmsh.model.occ.synchronize()
        tol = 1e-9 * max(radius, length)
        faces = {"bottom": [], "top": [], "side": []}
        for _, t in gmsh.model.getBoundary([(3, vol)], oriented=False):
            z = gmsh.model.occ.getCenterOfMass(2, t)[2]
            key = "bottom" if abs(z - z0) < tol else "top" if abs(z - z0 - length) < tol else "side"
            faces[key].append(t)
        return _solid(gmsh, path, vol, faces, h, order, name)


def _surface(gmsh, path: PathArg, surfaces: Sequence[int], edges: dict, quads: bool, name: str) -> Path:
    """Names the surfaces and edges, meshes them (structured: the curves are transfinite),
    quadrangles when ``quads``, writes ``path``."""
    gmsh.model.occ.synchronize()
    _name(gmsh, 2, surfaces, name)
    for edge, tags in edges.items():
        _name(gmsh, 1, tags, edge)
    for s in surfaces:
        gmsh.model.mesh.setTransfiniteSurface(s)
        if quads:
            gmsh.model.mesh.setRecombine(2, s)
    gmsh.model.mesh.generate(2)
    return _write(gmsh, path)


def _divisions(length: float, h: float) -> int:
    return max(1, round(length / h))


def plate(
    path: PathArg,
    size: Sequence[float],
    h: float,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    quads: bool = True,
    name: str = "plate",
) -> Path:
    """A rectangular plate ``size`` = (lx, ly) in the plane z = origin[2], a structured mesh of
    round(l/h) elements per side, quadrangles (shell4) or, with ``quads=False``, triangles
    (shell3); node sets of the edges ``xmin``, ``xmax``, ``ymin``, ``ymax``. The shell
    thickness is the part's (``add_fe_mesh``'s ``thickness``)."""
    lx, ly = (float(s) for s in size)
    _positive(**{"size[0]": lx, "size[1]": ly, "h": h})
    with _model(name) as gmsh:
        x0, y0, z0 = (float(o) for o in origin)
        s = gmsh.model.occ.addRectangle(x0, y0, z0, lx, ly)
        gmsh.model.occ.synchronize()
        edges = {}
        for _, c in gmsh.model.getBoundary([(2, s)], oriented=False):
            cx, cy, _ = gmsh.model.occ.getCenterOfMass(1, c)
            along_x = abs(cy - y0) < 1e-9 * ly or abs(cy - y0 - ly) < 1e-9 * ly
            n = _divisions(lx if along_x else ly, h)
            gmsh.model.mesh.setTransfiniteCurve(c, n + 1)
            if along_x:
                edges["ymin" if abs(cy - y0) < 1e-9 * ly else "ymax"] = [c]
            else:
                edges["xmin" if abs(cx - x0) < 1e-9 * lx else "xmax"] = [c]
        return _surface(gmsh, path, [s], dict(sorted(edges.items())), quads, name)


def tube(
    path: PathArg,
    radius: float,
    length: float,
    h: float,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    quads: bool = True,
    name: str = "tube",
) -> Path:
    """The lateral surface of a cylinder of ``radius`` and ``length`` along z from ``origin``
    (the centre of its bottom ring): a structured mesh of round(2πr/h) elements around and
    round(L/h) along, quadrangles (shell4) or triangles (shell3); node sets of the end rings
    ``bottom`` and ``top``. The shell thickness is the part's."""
    _positive(radius=radius, length=length, h=h)
    with _model(name) as gmsh:
        x0, y0, z0 = (float(o) for o in origin)
        around = max(3, _divisions(2.0 * math.pi * radius, h))
        ring = gmsh.model.occ.addCircle(x0, y0, z0, float(radius))
        out = gmsh.model.occ.extrude(
            [(1, ring)], 0.0, 0.0, float(length), numElements=[_divisions(length, h)], recombine=quads
        )
        gmsh.model.occ.synchronize()
        gmsh.model.mesh.setTransfiniteCurve(ring, around + 1)
        top = [t for d, t in out if d == 1 and t != ring]
        surfaces = [t for d, t in out if d == 2]
        _name(gmsh, 2, surfaces, name)
        _name(gmsh, 1, [ring], "bottom")
        _name(gmsh, 1, top[:1], "top")
        gmsh.model.mesh.generate(2)
        return _write(gmsh, path)
