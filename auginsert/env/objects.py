"""Procedural peg and hole objects: 2-D outlines -> exact convex collision pieces + visual meshes.

Geometry follows the authors' meshes (all lengths in metres in code, millimetres in the shape table):

* Object frame: origin at the body centre, local **+y is the insertion axis** pointing out of the
  object's working face (the peg tip, or the hole opening), the cross-section lies in local (x, z).
* Body: prism of the body outline, y in [-38, +38] mm (76 mm long).
* Peg: body + tip prism of the shape outline, y in [38, 60.8] mm (22.8 mm protrusion).
* Hole: solid back prism y in [-38, 11.4] mm + front prism of (body outline - hole outline),
  y in [11.4, 38] mm (26.6 mm deep). The hole outline is the peg outline offset outward by the
  clearance (4.75 mm per side, the paper's "5 mm tolerance"), mitred so corners stay sharp.

MuJoCo collides meshes through their convex hulls, so every collision geom is one **exact** convex
piece: the region is triangulated by shapely (constrained Delaunay) and adjacent triangles are merged
while their union stays convex (Hertel-Mehlhorn). A shape is data: a parametric entry or a list of
2-D points (mm) in :data:`SHAPES` or passed at runtime through :func:`shape_outline`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from functools import lru_cache

import numpy as np
import shapely
import trimesh
from shapely import affinity
from shapely.geometry import MultiPolygon, Point, Polygon, box

MM = 1e-3

BODY_LENGTH_M = 0.076
PEG_LENGTH_M = 0.0228
HOLE_DEPTH_M = 0.0266
CLEARANCE_M = 0.00475
CIRCLE_SEGMENTS = 24  # polygonal circles: 0.2 mm sagitta on the 17 mm peg, well inside the clearance

#: Built-in peg cross-sections in mm, in the object's (x, z) plane. ``type`` selects the generator;
#: ``points`` entries are used as they are. All fit the thin (45.6 mm) bodies with margin.
SHAPES: dict[str, dict] = {
    "arrow": {"type": "points", "points": [[-14, -4], [2, -4], [2, -12], [16, 0], [2, 12], [2, 4], [-14, 4]]},
    "circle": {"type": "circle", "radius": 17.3},
    "cross": {"type": "cross", "length": 34.0, "width": 11.0},
    "diamond": {"type": "regular", "sides": 4, "circumradius": 17.0, "rotation_deg": 0.0},
    "hexagon": {"type": "regular", "sides": 6, "circumradius": 16.5, "rotation_deg": 0.0},
    "key": {"type": "key", "head_radius": 8.6, "head_z": 8.0, "stem_half_width": 4.3, "bottom_z": -14.3},
    "line": {"type": "rectangle", "width": 37.0, "height": 12.4},
    "pentagon": {"type": "regular", "sides": 5, "circumradius": 17.0, "rotation_deg": 90.0},
    "u": {
        "type": "points",
        "points": [[-14, -12], [14, -12], [14, 14], [6, 14], [6, -2], [-6, -2], [-6, 14], [-14, 14]],
    },
}

#: Body cross-sections (mm). Octagonal: 70.2 mm across flats; thin = 60 % width (pegs only).
BODIES: dict[str, dict] = {
    "cube": {"type": "rectangle", "width": 76.0, "height": 76.0},
    "cylinder": {"type": "circle", "radius": 38.0},
    "octagonal": {"type": "regular", "sides": 8, "apothem": 35.1, "rotation_deg": 22.5},
}
THIN_SCALE = 0.6


def _regular(
    sides: int, rotation_deg: float, circumradius: float | None = None, apothem: float | None = None
) -> Polygon:
    if circumradius is None:
        circumradius = apothem / math.cos(math.pi / sides)
    angles = np.deg2rad(rotation_deg) + 2 * np.pi * np.arange(sides) / sides
    return Polygon(np.c_[circumradius * np.cos(angles), circumradius * np.sin(angles)])


def _outline_from_entry(entry: Mapping) -> Polygon:
    kind = entry["type"]
    if kind == "points":
        poly = Polygon(entry["points"])
    elif kind == "circle":
        poly = Point(0, 0).buffer(entry["radius"], quad_segs=CIRCLE_SEGMENTS // 4)
    elif kind == "rectangle":
        poly = box(-entry["width"] / 2, -entry["height"] / 2, entry["width"] / 2, entry["height"] / 2)
    elif kind == "cross":
        half_l, half_w = entry["length"] / 2, entry["width"] / 2
        poly = box(-half_l, -half_w, half_l, half_w).union(box(-half_w, -half_l, half_w, half_l))
    elif kind == "regular":
        poly = _regular(entry["sides"], entry.get("rotation_deg", 0.0), entry.get("circumradius"), entry.get("apothem"))
    elif kind == "key":
        head = Point(0, entry["head_z"]).buffer(entry["head_radius"], quad_segs=CIRCLE_SEGMENTS // 4)
        stem = box(-entry["stem_half_width"], entry["bottom_z"], entry["stem_half_width"], entry["head_z"])
        poly = head.union(stem)
    else:
        raise ValueError(f"unknown outline type {kind!r}; known: points, circle, rectangle, cross, regular, key")
    poly = shapely.normalize(poly.simplify(1e-6))
    if not poly.is_valid or poly.geom_type != "Polygon" or poly.area <= 0:
        raise ValueError(f"outline {dict(entry)} is not a single valid polygon")
    return poly


def shape_outline(shape: str | Mapping | Sequence[Sequence[float]]) -> Polygon:
    """Peg cross-section in metres, object (x, z) plane.

    Args:
        shape: a name in :data:`SHAPES`, an entry dict of the same form, or a sequence of (x, z)
            points; all in mm.
    """
    if isinstance(shape, str):
        entry = SHAPES[_known(shape, SHAPES, "shape")]
    elif isinstance(shape, Mapping):
        entry = shape
    else:
        entry = {"type": "points", "points": [list(p) for p in shape]}
    return affinity.scale(_outline_from_entry(entry), MM, MM, origin=(0, 0))


def body_outline(body: str) -> Polygon:
    """Body cross-section in metres; ``<name>-thin`` gives the 60 % peg variant."""
    name, thin = (body[: -len("-thin")], True) if body.endswith("-thin") else (body, False)
    poly = affinity.scale(_outline_from_entry(BODIES[_known(name, BODIES, "body")]), MM, MM, origin=(0, 0))
    return affinity.scale(poly, THIN_SCALE, THIN_SCALE, origin=(0, 0)) if thin else poly


def _known(name: str, table: Mapping, what: str) -> str:
    if name not in table:
        raise KeyError(f"unknown {what} {name!r}; known: {sorted(table)}")
    return name


def hole_outline(peg: Polygon, clearance_m: float = CLEARANCE_M) -> Polygon:
    """The peg outline offset outward by ``clearance_m`` per side (mitred corners)."""
    return peg.buffer(clearance_m, join_style="mitre", mitre_limit=2.0)


def convex_pieces(region: Polygon) -> list[Polygon]:
    """Exact partition of ``region`` into convex polygons.

    shapely triangulates it (constrained Delaunay); adjacent pieces are then merged while their
    union stays convex, always taking the merge that yields the largest piece first (few, large
    pieces mean few contacts per peg/hole touch).
    """
    pieces = [t for t in shapely.constrained_delaunay_triangles(region).geoms if t.area > 1e-12]
    while True:
        best = None
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                if best is not None and pieces[i].area + pieces[j].area <= best[0]:
                    continue
                union = _convex_union(pieces[i], pieces[j])
                if union is not None:
                    best = (union.area, i, j, union)
        if best is None:
            return pieces
        _, i, j, union = best
        pieces = [p for k, p in enumerate(pieces) if k not in (i, j)] + [union]


def _convex_union(a: Polygon, b: Polygon) -> Polygon | None:
    if a.intersection(b).length <= 1e-9:  # must share an edge, not only a vertex
        return None
    union = shapely.normalize(a.union(b).simplify(1e-9))
    if union.geom_type != "Polygon" or union.convex_hull.area - union.area > 1e-9 * union.area:
        return None
    return union


@dataclasses.dataclass(frozen=True)
class Prism:
    """A prism along the object's local y axis: a 2-D (x, z) outline extruded over [y0, y1] m."""

    outline: Polygon
    y0: float
    y1: float

    def vertices(self) -> np.ndarray:
        """(2n, 3) float64 corner points of a convex prism, object frame, metres."""
        xz = np.asarray(self.outline.exterior.coords)[:-1]
        n = len(xz)
        lo = np.c_[xz[:, 0], np.full(n, self.y0), xz[:, 1]]
        hi = np.c_[xz[:, 0], np.full(n, self.y1), xz[:, 1]]
        return np.vstack([lo, hi])


@dataclasses.dataclass(frozen=True)
class ObjectGeometry:
    """Everything MuJoCo needs for one object.

    Attributes:
        collision: convex prisms (one collision mesh each).
        visual_vertices: (V, 3) float64 visual mesh vertices, object frame, metres.
        visual_faces: (F, 3) int32 triangles, counter-clockwise seen from outside.
    """

    collision: tuple[Prism, ...]
    visual_vertices: np.ndarray
    visual_faces: np.ndarray


def _visual_mesh(sections: Sequence[tuple[Polygon | MultiPolygon, float, float]]) -> tuple[np.ndarray, np.ndarray]:
    meshes = []
    for region, y0, y1 in sections:
        m = trimesh.creation.extrude_polygon(region, height=y1 - y0)
        v = np.asarray(m.vertices)
        # trimesh extrudes 2-D (u, v) along w; our frame is (x=u, y=w+y0, z=v): an axis swap is a
        # reflection, so flip the winding to keep faces outward.
        meshes.append((np.c_[v[:, 0], v[:, 2] + y0, v[:, 1]], np.asarray(m.faces)[:, ::-1]))
    verts, faces, offset = [], [], 0
    for v, f in meshes:
        verts.append(v)
        faces.append(f + offset)
        offset += len(v)
    return np.vstack(verts), np.vstack(faces).astype(np.int32)


ShapeSpec = str | tuple[tuple[float, float], ...]  # a name in SHAPES, or (x, z) points in mm


@lru_cache(maxsize=64)
def peg_geometry(shape: ShapeSpec, body: str) -> ObjectGeometry:
    """Peg = body prism + shape tip, object frame (tip toward local +y)."""
    half = BODY_LENGTH_M / 2
    body_poly, tip = body_outline(body), shape_outline(shape)
    if not body_poly.contains(tip):
        raise ValueError(f"peg shape {shape!r} does not fit inside body {body!r}")
    prisms = [Prism(body_poly, -half, half)] + [Prism(p, half, half + PEG_LENGTH_M) for p in convex_pieces(tip)]
    verts, faces = _visual_mesh([(body_poly, -half, half), (tip, half, half + PEG_LENGTH_M)])
    return ObjectGeometry(tuple(prisms), verts, faces)


@lru_cache(maxsize=64)
def hole_geometry(
    shape: ShapeSpec, body: str, clearance_m: float = CLEARANCE_M, mirror_x: bool = True
) -> ObjectGeometry:
    """Hole object = solid back + (body - hole outline) front section, opening toward local +y.

    ``mirror_x``: the hole object faces the peg, so a peg outline point (x, z) lands at (-x, z) in
    the hole's frame (see ``constants.HOLE_FRAME``).
    """
    if body.endswith("-thin"):
        raise ValueError(f"thin bodies exist only for pegs (got hole body {body!r})")
    half = BODY_LENGTH_M / 2
    y_floor = half - HOLE_DEPTH_M
    body_poly = body_outline(body)
    peg = shape_outline(shape)
    hole = hole_outline(affinity.scale(peg, -1.0, 1.0, origin=(0, 0)) if mirror_x else peg, clearance_m)
    if not body_poly.buffer(-0.002).contains(hole):
        raise ValueError(f"hole for shape {shape!r} leaves less than 2 mm of wall in body {body!r}")
    front = body_poly.difference(hole)
    prisms = [Prism(body_poly, -half, y_floor)] + [Prism(p, y_floor, half) for p in convex_pieces(front)]
    verts, faces = _visual_mesh([(body_poly, -half, y_floor), (front, y_floor, half)])
    return ObjectGeometry(tuple(prisms), verts, faces)
