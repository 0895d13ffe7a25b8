"""Worlds: validation, convex decomposition, named layouts, serialisation, grid queries."""

import pickle

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from envs.navigation.clearance import clearance, clearance_grid, connected, free_mask, grid_axes, grid_clearance
from envs.navigation.cspace import is_convex
from envs.navigation.worlds import (
    WORLDS,
    World,
    convex_decomposition,
    make_world,
    s_corridor_world,
    square_world,
    validate_polygon,
)


def signed_area(v):
    x, y = v[:, 0], v[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


@pytest.mark.parametrize(
    "bad, match",
    [
        ([(0, 0), (1, 1), (1, 0), (0, 1)], "not simple"),  # bow tie
        ([(0, 0), (1, 1), (2, 2)], "degenerate"),  # collinear
        ([(0, 0), (1, 0)], "at least 3"),
        ([(0, 0), (1, np.nan), (1, 1)], "finite"),
        ([[0, 0, 0], [1, 0, 0], [1, 1, 0]], "shape"),
    ],
)
def test_bad_obstacles_name_the_argument(bad, match):
    with pytest.raises(ValueError, match=rf"obstacles\[0\].*{match}"):
        World((0, 0, 5, 5), [bad])


@pytest.mark.parametrize("bounds", [(0, 0, 0, 1), (0, 0, 1), (0, 0, np.inf, 1), (2, 0, 1, 1), "abcd"])
def test_bad_bounds(bounds):
    with pytest.raises(ValueError, match="bounds"):
        World(bounds, [])


def test_polygons_are_made_ccw_and_closing_vertex_dropped():
    cw = [(0, 0), (0, 1), (1, 1), (1, 0), (0, 0)]
    v = validate_polygon(cw)
    assert len(v) == 4 and signed_area(v) == pytest.approx(1.0)


@st.composite
def star_polygons(draw):
    k = draw(st.integers(5, 12))
    radii = draw(st.lists(st.floats(0.3, 2.0), min_size=k, max_size=k))
    jitter = draw(st.lists(st.floats(-0.2, 0.2), min_size=k, max_size=k))
    a = 2 * np.pi * (np.arange(k) + np.array(jitter)) / k
    return np.stack([np.array(radii) * np.cos(a), np.array(radii) * np.sin(a)], axis=1)


@settings(max_examples=40, deadline=None)
@given(star_polygons())
def test_convex_decomposition_covers_polygon_exactly(v):
    v = validate_polygon(v)
    pieces = convex_decomposition(v)
    poly = Polygon(v)
    assert all(is_convex(p) for p in pieces)
    assert sum(Polygon(p).area for p in pieces) == pytest.approx(poly.area, rel=1e-9)  # no overlaps
    assert shapely.union_all([Polygon(p) for p in pieces]).symmetric_difference(poly).area < 1e-9 * poly.area


def test_convex_polygon_is_its_own_piece_and_u_shape_is_split_few():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert len(convex_decomposition(sq)) == 1
    u = make_world("bugtrap").obstacles[0]
    assert 2 <= len(convex_decomposition(u)) <= 4


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_named_worlds_build_and_round_trip(name):
    w = make_world(name, np.random.default_rng(1))
    assert w.bounds == (0.0, 0.0, 10.0, 10.0) and w.width == w.height == 10.0
    assert World.from_dict(w.to_dict()) == w
    assert pickle.loads(pickle.dumps(w)) == w
    # lidar edges: 4 walls + every obstacle edge
    assert len(w.edges) == 4 + sum(len(o) for o in w.obstacles)
    # every named world has one free region for the default robot's circumscribed disk
    from scipy import ndimage

    _, _, m = free_mask(w, 0.25, 0.1)
    assert ndimage.label(m)[1] == 1


def test_named_layouts_are_fixed_and_random_follows_the_seed():
    assert make_world("maze") == make_world("maze", np.random.default_rng(5))
    assert len(make_world("forest").obstacles) >= 15
    a = make_world("random", np.random.default_rng(3))
    b = make_world("random", np.random.default_rng(3))
    c = make_world("random", np.random.default_rng(4))
    assert a == b and a != c


def test_make_world_errors():
    with pytest.raises(ValueError, match="unknown world name"):
        make_world("nope")
    with pytest.raises(ValueError, match="world"):
        make_world(3)
    with pytest.raises(ValueError, match="unknown world dict keys"):
        make_world({"bounds": (0, 0, 1, 1), "obstacle": []})


def test_clearance_known_answers():
    w = World((0, 0, 10, 4), [[(4, 1), (6, 1), (6, 3), (4, 3)]])
    pts = np.array([[1, 2], [3, 2], [5, 2], [7, 0.5], [8, 3.5], [20, 2], [3, 0.5]])
    # walls and the square: distance to the nearest
    expect = [1.0, 1.0, 0.0, 0.5, 0.5, 0.0, min(0.5, np.hypot(1, 0.5))]
    np.testing.assert_allclose(clearance(w, pts), expect, atol=1e-12)


def test_connected():
    empty = make_world("empty")
    assert connected(empty, 0.25, (1, 1), (9, 9))
    wall = World((0, 0, 10, 10), [[(4.9, 0), (5.1, 0), (5.1, 10), (4.9, 10)]])
    assert not connected(wall, 0.25, (1, 1), (9, 9))
    assert connected(wall, 0.25, (1, 1), (1, 9))
    gap = World((0, 0, 10, 10), [[(4.9, 0), (5.1, 0), (5.1, 9.0), (4.9, 9.0)]])  # 1 m gap at the top
    assert connected(gap, 0.25, (1, 1), (9, 9))
    assert not connected(gap, 0.6, (1, 1), (9, 9))  # the disk is wider than the gap
    trap = make_world("bugtrap")
    assert connected(trap, 0.25, (5, 5), (5, 1))  # out through the opening
    assert not connected(trap, 0.25, (5, 3.3), (5, 1))  # a start inside the wall


def _grid_test_worlds():
    yield from (WORLDS[n](None) for n in ("empty", "corridor", "maze", "bugtrap", "forest"))
    yield from (WORLDS["random"](np.random.default_rng(s)) for s in range(12))
    yield from (s_corridor_world(s) for s in range(3))
    yield from (square_world(side, s) for side in (10, 20, 40) for s in range(2))
    # off-grid bounds, a non-convex obstacle, overlapping and touching ones, an edge on grid lines
    yield World((-3.0, 2.0, 7.3, 5.1), [[(0, 3), (2, 3), (2, 4.05), (0, 4.05)], [(1, 3.5), (3, 3.5), (3, 4.5)]])
    yield World((0, 0, 10, 10), [[(4, 1), (6, 1), (6, 3), (4, 3)], [(6, 1), (8, 1), (8, 3), (6, 3)]])


@pytest.mark.parametrize("resolution", [0.1, 0.2, 0.37])
def test_grid_clearance_is_clearance_to_the_bit(resolution):
    # branch and bound over nearby edges and the inside test give the floats of every edge at every node
    for w in _grid_test_worlds():
        xs, ys = grid_axes(w, resolution)
        gx, gy = np.meshgrid(xs, ys)
        want = clearance(w, np.stack([gx.ravel(), gy.ravel()], axis=1)).reshape(gy.shape)
        np.testing.assert_array_equal(grid_clearance(w, xs, ys), want)
        np.testing.assert_array_equal(clearance_grid(w, resolution).values, want)


def test_worlds_built_without_shapely_equal_the_geometry_layers():
    # strictly convex obstacles skip validate_polygon and convex_decomposition: the same arrays,
    # given either way round and from any vertex
    for i, w in enumerate(_grid_test_worlds()):
        raw = [np.roll(o, i, axis=0)[:: 1 if (i + k) % 2 else -1].copy() for k, o in enumerate(w.obstacles)]
        built = World(w.bounds, raw)
        want = [validate_polygon(r) for r in raw]
        assert len(built.obstacles) == len(want)
        for a, b in zip(built.obstacles, want):
            np.testing.assert_array_equal(a, b)
        pieces = [p for o in want for p in convex_decomposition(o)]
        assert len(pieces) == len(built.convex_pieces)
        for a, b in zip(pieces, built.convex_pieces):
            np.testing.assert_array_equal(a, b)
        if want:
            assert built.union.equals(shapely.union_all([Polygon(o) for o in want]))
    star = 5 + 2 * np.array([[np.cos(t), np.sin(t)] for t in np.arange(5) * 4 * np.pi / 5])  # turns one way, twice
    with pytest.raises(ValueError, match="not simple"):
        World((0, 0, 10, 10), [star])


def test_random_obstacles_are_the_numpy_formulations_draws():
    # scalar floats and rng.random() in place of numpy's tiny-array calls: the same vertices, the
    # same generator state after, and obstacles that World's own convexity check accepts as they are
    from reference_kernels import random_convex

    from envs.navigation.worlds import _random_convex, _strictly_convex

    for seed in range(300):
        ra, rb = np.random.default_rng(seed), np.random.default_rng(seed)
        for lo, hi in ((1.0, 9.0), (1.0, 39.0)):
            for _ in range(6):
                want, got = random_convex(ra, lo, hi), _random_convex(rb, lo, hi)
                np.testing.assert_array_equal(got, want)
                np.testing.assert_array_equal(_strictly_convex(got), got)
        assert ra.random() == rb.random()


def test_worlds_of_known_convex_obstacles_equal_the_checked_ones():
    # World._of_convex (the random families' worlds) builds what World() builds from the same draws
    for w in [WORLDS["random"](np.random.default_rng(s)) for s in range(20)] + [square_world(20, 1)]:
        checked = World(w.bounds, w.obstacles, name=w.name)
        for a, b in ((w.obstacles, checked.obstacles), (w.convex_pieces, checked.convex_pieces)):
            assert len(a) == len(b)
            for x, y in zip(a, b):
                np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(w.edges, checked.edges)
        assert w.bounds == checked.bounds
        np.testing.assert_array_equal(pickle.loads(pickle.dumps(w)).obstacles[0], w.obstacles[0])


def test_capped_grids_are_exact_up_to_their_cap():
    # a capped grid: the exact floats wherever the clearance is at most the cap, above it
    # elsewhere; its lower bound is a true bound that decides "> t" as the exact one for t < cap - res
    from envs.navigation.clearance import ClearanceGrid

    rng = np.random.default_rng(0)
    for w in _grid_test_worlds():
        exact = ClearanceGrid(w, 0.1)
        for cap in (0.0, 0.3, 0.6, 2.0):
            g = ClearanceGrid(w, 0.1, cap)
            low = exact.values <= cap
            np.testing.assert_array_equal(g.values[low], exact.values[low])
            assert (g.values[~low] > cap).all()
            for t in (0.0, 0.25, cap):
                if t <= cap:
                    np.testing.assert_array_equal(g.values > t, exact.values > t)
            x0, y0, x1, y1 = w.bounds
            for x, y in rng.uniform((x0 - 0.1, y0 - 0.1), (x1 + 0.1, y1 + 0.1), size=(200, 2)):
                lb = g.lower_bound(x, y)
                assert lb <= exact.lower_bound(x, y)
                for t in (0.0, 0.2, cap - 0.1 - 1e-9):
                    if t < cap - g.res:
                        assert (lb > t) == (exact.lower_bound(x, y) > t)


def test_clearance_grid_upto_reuses_what_the_world_keeps():
    from envs.navigation.clearance import clearance_grid_upto, component_labels

    w = WORLDS["random"](np.random.default_rng(4))
    g = clearance_grid_upto(w, 0.1, 0.6)
    assert g.cap == 0.6 and clearance_grid_upto(w, 0.1, 0.3) is g
    assert clearance_grid_upto(w, 0.1, 0.8).cap == 0.8
    exact = clearance_grid(w, 0.1)
    assert clearance_grid_upto(w, 0.1, 5.0) is exact and exact.cap == np.inf
    # the labels from a capped grid are those of the exact one (scipy's numbering)
    from scipy import ndimage

    w2 = WORLDS["random"](np.random.default_rng(5))
    clearance_grid_upto(w2, 0.1, 0.6)
    np.testing.assert_array_equal(component_labels(w2, 0.25), ndimage.label(clearance_grid(w2, 0.1).values > 0.3)[0])


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 40), st.integers(1, 40), st.floats(0.1, 0.9), st.integers(0, 2**31))
def test_flood_fill_labels_are_scipys(ny, nx, p, seed):
    from scipy import ndimage

    from envs.navigation.clearance import _label4

    m = np.random.default_rng(seed).random((ny, nx)) < p
    np.testing.assert_array_equal(_label4(m), ndimage.label(m)[0])
