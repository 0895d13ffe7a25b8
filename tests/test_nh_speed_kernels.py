"""The fast paths of NHUnicycle's field and lidar against independent references.

``envs.navigation.distance_field.dijkstra_rows`` (bucket-queue Dijkstra) against ``scipy.sparse.csgraph.dijkstra``,
exactly; ``distance_fields`` against the minimum over scipy's corner rows, exactly (and written in
place into a table's rows); the vector env's batched start and goal draws against their numpy formulation
and the single env's conditions; the lidar's
culled, angle-picked, multiplied-out ray tests against the rays x edges reference
(``tests/reference_kernels.py``) at ray counts from 3 to ``MAX_RAYS``.
"""

import numpy as np
import pytest
import reference_kernels as ref
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from envs.navigation import distance_field as potential
from envs.navigation.clearance import clearance_grid, connected
from envs.navigation.collision import collision_checker
from envs.navigation.footprint import Footprint
from envs.navigation.lidar import lidar
from envs.navigation.nh_unicycle import CONNECT_RES, MIN_GOAL_DISTANCE
from envs.navigation.worlds import WORLDS, World, make_world
from envs.vector.nh_start_goal import draw_pairs

NAMED = sorted(k for k in WORLDS if k != "random")


@pytest.mark.parametrize("name", NAMED)
@pytest.mark.parametrize("radius, resolution", [(0.0, 0.2), (0.15, 0.1)])
def test_dijkstra_rows_equal_scipy(name, radius, resolution):
    w = make_world(name)
    xs, ys, free, graph = potential._grid_graph(w, radius, resolution)
    nodes = np.flatnonzero(free.ravel())[::97][:12].astype(np.int64)
    got = potential.dijkstra_rows(graph.indptr, graph.indices, graph.data, nodes)
    np.testing.assert_array_equal(got, dijkstra(graph, directed=True, indices=nodes))


@pytest.mark.parametrize("name", ["maze", "forest", "bugtrap"])
def test_distance_fields_are_the_minimum_over_corner_rows(name):
    w = make_world(name)
    xs, ys, free, graph = potential._grid_graph(w, 0.0, 0.2)
    ny, nx = free.shape
    goals = np.random.default_rng(3).uniform(0.05, 9.95, (8, 2))
    fields = potential.distance_fields(w, goals, 0.0, 0.2)
    for (gx, gy), f in zip(goals, fields):
        ix0, iy0 = min(int(gx / 0.2), nx - 2), min(int(gy / 0.2), ny - 2)
        best = np.full(nx * ny, np.inf)
        for iy in (iy0, iy0 + 1):
            for ix in (ix0, ix0 + 1):
                if free[iy, ix]:
                    row = dijkstra(graph, directed=True, indices=[iy * nx + ix])[0]
                    best = np.minimum(best, np.hypot(xs[ix] - gx, ys[iy] - gy) + row)
        np.testing.assert_array_equal(f.ravel(), best)


def test_fields_written_in_place_are_distance_fields():
    w = make_world("maze")
    goals = np.random.default_rng(6).uniform(0.5, 9.5, (4, 2))
    ny, nx = potential.field_shape(w, 0.1, 0.2)
    table = np.full((7, ny + 2, nx + 3), -1.0)  # wider than the world's grid: the rest stays
    rows = np.array([5, 0, 3, 6])
    assert potential.write_distance_fields(table, rows, w, goals, 0.1, 0.2) == (ny, nx)
    np.testing.assert_array_equal(table[rows, :ny, :nx], potential.distance_fields(w, goals, 0.1, 0.2))
    assert (table[[1, 2, 4]] == -1.0).all() and (table[:, ny:] == -1.0).all() and (table[:, :, nx:] == -1.0).all()
    with pytest.raises(ValueError, match="out"):
        potential.write_distance_fields(np.zeros((7, ny - 1, nx)), rows, w, goals, 0.1, 0.2)
    for bad in ([5, 0, 3], [5, 0, 3, 7], [5, 0, -1, 6]):
        with pytest.raises(ValueError, match="out_rows"):
            potential.write_distance_fields(table, bad, w, goals, 0.1, 0.2)


@pytest.mark.parametrize(
    "footprint", [Footprint(radius=0.2), Footprint(vertices=[(-0.35, -0.2), (0.3, -0.2), (0.3, 0.25), (-0.35, 0.2)])]
)
@pytest.mark.parametrize("name", ["maze", "bugtrap", "random"])
def test_drawn_pairs_are_valid_and_the_reference_draws(name, footprint):
    """Starts and goals drawn in batches: free for the footprint, >= 3 m apart, joined in the
    conservative grid; the given ones kept. The draws skip the footprint test where the
    clearance bound exceeds R + CONNECT_RES / 2; every pose they draw is checked here, and
    they are the numbers of the numpy formulation that tests every candidate."""
    w = make_world(name, np.random.default_rng(7))
    checker = collision_checker(w, footprint)
    k = 60
    S, G = draw_pairs(w, checker, [None] * k, [None] * k, np.random.default_rng(8))
    fixed_s, fixed_g = S[0], G[1]
    S2, G2 = draw_pairs(
        w, checker, [fixed_s] * 10 + [None] * 10, [None] * 10 + [fixed_g] * 10, np.random.default_rng(9)
    )
    np.testing.assert_array_equal(S2[:10], np.tile(fixed_s, (10, 1)))
    np.testing.assert_array_equal(G2[10:], np.tile(fixed_g, (10, 1)))
    for s, g in zip(np.vstack([S, S2]), np.vstack([G, G2])):
        assert checker.pose_free(s) and checker.pose_free(g)
        assert np.hypot(*(g[:2] - s[:2])) >= MIN_GOAL_DISTANCE
        assert connected(w, checker.R, s[:2], g[:2], CONNECT_RES)
        assert -np.pi <= s[2] <= np.pi and -np.pi <= g[2] <= np.pi
    # the numbers of the numpy formulation (every candidate footprint-tested), and the
    # generator left in the same state
    for st, gl, seed in (([None] * k, [None] * k, 8), ([fixed_s] * 10 + [None] * 10, [None] * 10 + [fixed_g] * 10, 9)):
        r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
        got, want = draw_pairs(w, checker, st, gl, r1), ref.draw_pairs(w, checker, st, gl, r2)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
        assert r1.random() == r2.random()


def test_precomputed_rows_give_the_same_fields():
    w = make_world("forest")
    goals = np.random.default_rng(4).uniform(0.5, 9.5, (5, 2))
    before = potential.distance_fields(w, goals, 0.1, 0.2)
    potential.precompute_distance_rows(w, 0.1, 0.2)
    np.testing.assert_array_equal(potential.distance_fields(w, goals, 0.1, 0.2), before)


@pytest.mark.parametrize("n_rays", [3, 32, 357, 4096])
@pytest.mark.parametrize("name", ["maze", "forest", "random"])
def test_lidar_matches_reference_at_any_ray_count(name, n_rays):
    w = make_world(name, np.random.default_rng(5))
    rng = np.random.default_rng(n_rays)
    for q in np.column_stack([rng.uniform(0, 10, (25, 2)), rng.uniform(-np.pi, np.pi, 25)]):
        np.testing.assert_allclose(lidar(w, q, n_rays, 4.0), ref.lidar(w, *q, n_rays, 4.0), atol=1e-12)
    # on an edge's line, just beyond its start: every ray is tested against it
    a, b = w.edges[5]
    x, y = a - 0.05 * (b - a) / np.linalg.norm(b - a)
    np.testing.assert_allclose(lidar(w, (x, y, 0.3), n_rays, 4.0), ref.lidar(w, x, y, 0.3, n_rays, 4.0), atol=1e-12)


@pytest.mark.parametrize("name", NAMED + ["random"])
@pytest.mark.parametrize("radius, resolution", [(0.0, 0.2), (0.15, 0.1)])
def test_compiled_graph_is_scipys(name, radius, resolution):
    w = World.from_dict(make_world(name, np.random.default_rng(2)).to_dict())
    graph = potential._build_grid_graph(w, radius, resolution)[3]
    _, _, free = potential._grid_free(w, radius, resolution)
    indptr, indices, data = potential._grid_csr(free, *potential._move_table(resolution))
    mine = csr_matrix((data, indices, indptr), shape=graph.shape)
    assert (mine != graph).nnz == 0 and np.array_equal(np.sort(mine.data), np.sort(graph.data))


@pytest.mark.parametrize("name", ["maze", "forest", "random", "corridor"])
@pytest.mark.parametrize("radius, resolution", [(0.0, 0.2), (0.1, 0.2), (0.15, 0.1)])
def test_one_run_over_the_corners_is_the_minimum_over_their_rows(name, radius, resolution):
    # _corner_lanes (no rows kept) against _corner_minimum over every row, to the bit, with goals on
    # the bounds, at the grid's last cell and in obstacles
    w = World.from_dict(make_world(name, np.random.default_rng(4)).to_dict())
    goals = np.random.default_rng(9).uniform(0.0, 10.0, (30, 2))
    goals[:3] = [(0.0, 0.0), (10.0, 10.0), (10.0 - 1e-9, 3.3)]
    lanes = potential.distance_fields(w, goals, radius, resolution)
    assert w.kept(("distance_rows", radius, resolution)) is None
    potential.precompute_distance_rows(w, radius, resolution)
    np.testing.assert_array_equal(potential.distance_fields(w, goals, radius, resolution), lanes)


def test_field_mask_reads_the_finer_grid():
    # the 0.2 m field's free nodes from every other node of a kept 0.1 m grid, as from its own grid
    for seed in range(10):
        w = make_world("random", np.random.default_rng(seed))
        clearance_grid(w, 0.1)
        got = potential._grid_free(w, 0.05, 0.2)[2]
        np.testing.assert_array_equal(got, clearance_grid(World.from_dict(w.to_dict()), 0.2).values > 0.05)


@pytest.mark.parametrize("name", ["maze", "forest", "random", "corridor"])
@pytest.mark.parametrize("radius", [0.0, 0.15])
def test_field_read_from_the_kept_rows_is_the_written_fields(name, radius):
    # corner_field_at_kernel (four corner values from the rows) against field_at_kernel on the field
    # write_distance_fields writes, to the bit: goals on the bounds, at the last cell, in obstacles;
    # points anywhere, outside the bounds, on the nodes and the last cell's edge
    w = World.from_dict(make_world(name, np.random.default_rng(4)).to_dict())
    rng = np.random.default_rng(11)
    goals = rng.uniform(0.0, 10.0, (40, 2))
    goals[:3] = [(0.0, 0.0), (10.0, 10.0), (10.0 - 1e-9, 3.3)]
    assert potential.goal_corner_rows(w, goals, radius, 0.2) is None  # no rows kept yet
    potential.precompute_distance_rows(w, radius, 0.2)
    rows, slots, weights = potential.goal_corner_rows(w, goals, radius, 0.2)
    assert slots.shape == weights.shape == (40, 4) and rows is potential.goal_corner_rows(w, goals[:1], radius, 0.2)[0]
    fields = potential.distance_fields(w, goals, radius, 0.2)
    ny, nx = fields.shape[1:]
    params = np.tile(np.array([*w.bounds[:2], 0.2, *w.bounds]), (40, 1))
    pts = np.vstack([rng.uniform(-0.5, 10.5, (60, 2)), [(0.0, 0.0), (10.0, 10.0), (0.2 * 7, 0.2 * 9), (10.0, 4.1)]])
    for i, f in enumerate(fields):
        for x, y in pts:
            want = potential.field_at_kernel(f, params[i], x, y)
            assert potential.corner_field_at_kernel(rows, slots, weights, i, params, ny, nx, x, y) == want
    blocked = np.flatnonzero(~np.isfinite(weights).any(axis=1))
    assert (slots[blocked] == -1).all() and (slots[np.setdiff1d(np.arange(40), blocked)] >= 0).all()


@pytest.mark.parametrize(
    "footprint", [Footprint(radius=0.25), Footprint(vertices=[(-0.35, -0.2), (0.3, -0.2), (0.3, 0.25), (-0.35, 0.2)])]
)
def test_one_motion_in_scratch_is_swept_free(footprint):
    # swept_motion_free with its scratch (larger than the motion needs) and arc_poses_into against
    # swept_free on arc_poses: the vector env's sweep, without its arrays
    from envs.navigation.collision import sweep_substeps, swept_free, swept_motion_free
    from envs.navigation.kinematics import arc_poses, arc_poses_into

    w = make_world("maze")
    cc = collision_checker(w, footprint)
    tabs = cc.kernel_tables()
    F, KA = tabs[1].shape[:2]
    rng = np.random.default_rng(2)
    poses = np.column_stack([rng.uniform(0.3, 9.7, (300, 2)), rng.uniform(-np.pi, np.pi, 300)])
    J = 12
    buf, W, U = np.empty((2, J, 3)), np.empty((J, F, KA, 2)), np.empty((J, F, KA, 2))
    S, axes = np.empty((2 * KA, 2)), np.empty((3 * KA, 2))
    seen = set()
    for p, v, om in zip(poses, rng.uniform(-2.0, 2.0, 300), rng.choice([0.0, 1.5, -1.5, 20.0], 300)):
        n, delta = sweep_substeps(v, om, 0.1, cc.R, footprint.is_disk, cc.margin)
        want_poses = arc_poses(p[None], v, om, 0.1, n)
        arc_poses_into(buf, 1, *p, v, om, 0.1, n)
        np.testing.assert_array_equal(buf[1, : n + 1], want_poses[0])
        got = swept_motion_free(buf, 1, n + 1, delta, *tabs, W, U, S, axes)
        assert got == swept_free(want_poses, delta, *tabs)[0]
        seen.add(bool(got))
    assert seen == {True, False}
