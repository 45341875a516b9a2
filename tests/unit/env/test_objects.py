"""Procedural peg/hole geometry: outlines, clearance, exact convex decomposition (no MuJoCo)."""

import itertools

import numpy as np
import pytest
from shapely.geometry import Polygon

from auginsert.env import objects

BODIES = ["cube", "cylinder", "octagonal"]
PEG_BODIES = BODIES + [f"{b}-thin" for b in BODIES]


@pytest.mark.parametrize("shape", sorted(objects.SHAPES))
def test_hole_is_peg_offset_by_clearance(shape):
    peg = objects.shape_outline(shape)
    hole = objects.hole_outline(peg)
    assert hole.contains(peg)
    # every point of the peg boundary is at least the clearance away from the hole boundary
    assert hole.exterior.distance(peg) == pytest.approx(objects.CLEARANCE_M, abs=1e-6)


@pytest.mark.parametrize("shape", sorted(objects.SHAPES))
def test_peg_tip_extent_is_like_the_authors(shape):
    minx, miny, maxx, maxy = objects.shape_outline(shape).bounds
    assert 0.006 <= max(maxx - minx, maxy - miny) / 2 <= 0.021  # the authors' shapes: tips within +-6-20 mm


@pytest.mark.parametrize(("shape", "body"), itertools.product(sorted(objects.SHAPES), BODIES))
def test_convex_pieces_partition_the_hole_face_exactly(shape, body):
    region = objects.body_outline(body).difference(objects.hole_outline(objects.shape_outline(shape)))
    pieces = objects.convex_pieces(region)
    assert sum(p.area for p in pieces) == pytest.approx(region.area, rel=1e-9)
    from shapely import union_all

    union = union_all(pieces)
    assert union.symmetric_difference(region).area < 1e-9 * region.area
    for p in pieces:
        assert p.convex_hull.area - p.area <= 1e-9 * p.area


@pytest.mark.parametrize(("shape", "peg_body"), itertools.product(sorted(objects.SHAPES), PEG_BODIES))
def test_every_peg_fits_every_hole(shape, peg_body):
    peg = objects.peg_geometry(shape, peg_body)
    tip = peg.collision[1:]
    assert all(p.y0 == pytest.approx(objects.BODY_LENGTH_M / 2) for p in tip)
    assert tip[0].y1 - tip[0].y0 == pytest.approx(objects.PEG_LENGTH_M)
    for hole_body in BODIES:
        hole = objects.hole_geometry(shape, hole_body)
        depth = hole.collision[1].y1 - hole.collision[1].y0
        assert depth == pytest.approx(objects.HOLE_DEPTH_M)
        assert depth > objects.PEG_LENGTH_M


def test_thin_pegs_are_sixty_percent_of_the_body():
    full, thin = objects.body_outline("cube"), objects.body_outline("cube-thin")
    assert np.ptp(np.array(thin.exterior.coords)[:, 0]) == pytest.approx(0.6 * 0.076)
    assert thin.area == pytest.approx(0.36 * full.area)
    assert np.ptp(np.array(objects.body_outline("octagonal").exterior.coords)[:, 0]) == pytest.approx(0.0702)


def test_visual_mesh_is_closed_and_outward():
    import trimesh

    geom = objects.peg_geometry("key", "cube")
    mesh = trimesh.Trimesh(geom.visual_vertices, geom.visual_faces)
    assert mesh.volume > 0  # outward normals give a positive signed volume
    assert mesh.volume == pytest.approx(0.076**3 + objects.shape_outline("key").area * 0.0228, rel=1e-6)


def test_a_new_shape_is_data():
    entry = {"type": "points", "points": [[-10, -10], [10, -10], [0, 12]]}
    peg = objects.shape_outline(entry)
    assert isinstance(peg, Polygon) and peg.area == pytest.approx(0.02 * 0.022 / 2)
    assert len(objects.convex_pieces(peg)) == 1


def test_bad_shapes_are_rejected_with_names():
    with pytest.raises(KeyError, match="unknown shape 'star'.*known"):
        objects.shape_outline("star")
    with pytest.raises(ValueError, match="unknown outline type"):
        objects.shape_outline({"type": "blob"})
    with pytest.raises(ValueError, match="not a single valid polygon"):
        objects.shape_outline({"type": "points", "points": [[0, 0], [10, 10], [10, 0], [0, 10]]})
    with pytest.raises(ValueError, match="thin bodies exist only for pegs"):
        objects.hole_geometry("key", "cube-thin")
