"""The fast paths of NHUnicycle's field and lidar against independent references.

``envs.potential.dijkstra_rows`` (bucket-queue Dijkstra) against ``scipy.sparse.csgraph.dijkstra``,
exactly; ``distance_fields`` against the minimum over scipy's corner rows, exactly; the lidar's
culled, angle-picked, multiplied-out ray tests against the rays x edges reference
(``tests/reference_kernels.py``) at ray counts from 3 to ``MAX_RAYS``.
"""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

import reference_kernels as ref
from envs import potential
from envs.lidar import lidar
from envs.worlds import WORLDS, make_world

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
