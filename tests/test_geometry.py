"""Shared polygon geometry: validation, convex hulls and convex decomposition."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from envs.common.geometry import convex_decomposition, convex_hull, validate_polygon
from envs.orienting.parts import PARTS, random_part


@settings(max_examples=40)
@given(st.integers(0, 10_000))
def test_convex_pieces_tile_the_polygon(seed):
    poly = Polygon(random_part(np.random.default_rng(seed)))
    pieces = [Polygon(p) for p in convex_decomposition(np.asarray(poly.exterior.coords)[:-1])]
    assert sum(p.area for p in pieces) == pytest.approx(poly.area, rel=1e-9)
    for p in pieces:
        assert p.exterior.is_ccw
        assert p.convex_hull.area == pytest.approx(p.area, rel=1e-9)
        assert p.difference(poly).area < 1e-9 * poly.area


def test_convex_input_is_one_piece_and_L_a_few():
    assert len(convex_decomposition(PARTS["hexagon"])) == 1
    assert 2 <= len(convex_decomposition(PARTS["L"])) <= 3


def test_hull_drops_collinear_and_interior_points():
    pts = [(0, 0), (1, 0), (2, 0), (2, 2), (0, 2), (1, 1)]
    h = convex_hull(pts)
    assert len(h) == 4 and Polygon(h).exterior.is_ccw
    assert Polygon(h).area == pytest.approx(4.0)


def test_validate_polygon_orients_and_drops_repeats():
    cw = [(0, 0), (0, 1), (1, 1), (1, 1), (1, 0), (0, 0)]
    v = validate_polygon(cw)
    assert len(v) == 4 and Polygon(v).exterior.is_ccw


@pytest.mark.parametrize(
    "bad, match",
    [
        ([(0, 0), (1, 1), (1, 0), (0, 1)], "self-intersects"),
        ([(0, 0), (1, 1), (2, 2)], "zero area"),
        ([(0, 0), (1, 0)], "at least 3"),
        ([(0, 0), (1, np.nan), (1, 1)], "NaN"),
    ],
)
def test_validate_polygon_names_argument(bad, match):
    with pytest.raises(ValueError, match=f"thing: .*{match}"):
        validate_polygon(bad, "thing")


def _same_cycle(a, b):
    """``a`` and ``b`` the same rows in the same cyclic order."""
    if len(a) != len(b):
        return False
    starts = [i for i in range(len(b)) if (b[i] == a[0]).all()]
    return len(starts) == 1 and np.array_equal(np.roll(b, -starts[0], axis=0), a)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31))
def test_compiled_hull_is_shapelys_cycle(seed):
    # convex_hull_cycle: convex_hull's vertices in its cyclic order, on random parts, random
    # points, points on a coarse grid (collinear and repeated ones) and the named parts
    from envs.common.geometry import convex_hull_cycle

    rng = np.random.default_rng(seed)
    sets = [random_part(rng), rng.normal(size=(int(rng.integers(3, 30)), 2))]
    sets.append(rng.integers(0, 4, size=(int(rng.integers(4, 20)), 2)).astype(float) * 0.25)
    sets += list(PARTS.values()) if seed % 50 == 0 else []
    for pts in sets:
        try:
            want = convex_hull(pts)
        except ValueError:
            with pytest.raises(ValueError, match="collinear"):
                convex_hull_cycle(pts)
            continue
        assert _same_cycle(convex_hull_cycle(pts), want)
