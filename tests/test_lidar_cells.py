"""The lidar's cell tables (``envs.navigation.lidar.lidar_cells_kernel``) give ``lidar_kernel``'s ranges to the bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

import envs  # noqa: F401
from envs.navigation.lidar import (
    lidar_cell_tables,
    lidar_cell_unions,
    lidar_cells_kernel,
    lidar_kernel,
    lidar_tables,
    lidar_union_kernel,
)
from envs.navigation.observations import vector_observation_kernel
from envs.navigation.worlds import World, make_world
from envs.vector.nh_unicycle import NHUnicycleVectorEnv


def _poses(world: World, rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform poses (some inside obstacles) and lattice poses with round headings, which put rays
    through vertices and along walls (the ties the kernel must replay in lidar_kernel's order)."""
    x0, y0, x1, y1 = world.bounds
    uni = rng.uniform((x0, y0, -4.0), (x1, y1, 4.0), size=(n, 3))
    gx, gy = np.meshgrid(np.arange(x0 + 0.5, x1, 0.5), np.arange(y0 + 0.5, y1, 0.5))
    lat = np.stack([gx.ravel(), gy.ravel(), rng.choice([0.0, math.pi / 4, math.pi / 2, -math.pi], gx.size)], axis=1)
    return np.concatenate([uni, lat])


@pytest.mark.parametrize("name", ["maze", "forest", "bugtrap", "corridor", "empty", "random"])
@pytest.mark.parametrize("n_rays, max_range", [(32, 4.0), (7, 2.5), (64, 20.0)])
def test_cell_lidar_equals_lidar_kernel_bit_for_bit(name, n_rays, max_range):
    rng = np.random.default_rng(n_rays)
    w = make_world(name, rng)
    seg, rays, starts = lidar_tables(w, n_rays)
    tables = lidar_cell_tables(w, max_range)
    for x, y, th in _poses(w, rng, 1500):
        a = lidar_kernel(x, y, th, seg, rays, max_range, starts)
        b = lidar_cells_kernel(x, y, th, seg, rays, max_range, starts, *tables)
        np.testing.assert_array_equal(a, b, err_msg=f"{name} pose {(x, y, th)}")
        c = _union(x, y, th, w, seg, rays, max_range, starts)
        np.testing.assert_array_equal(a, c, err_msg=f"{name} pose {(x, y, th)}")


def _union(x, y, th, world, seg, rays, max_range, starts):
    """``lidar_union_kernel``'s ranges, from the tables of one world stacked as the vector env stacks them."""
    tables = lidar_cell_tables(world, max_range) + lidar_cell_unions(world, max_range)
    out, work, hits = np.empty(rays.shape[1]), np.empty((4, rays.shape[1])), np.empty((4, 8))
    stacked = [t[None] for t in tables]
    return lidar_union_kernel(x, y, th, 0, seg[None], rays, max_range, starts[None], *stacked, out, work, hits)


def test_overlapping_walls_are_replayed_not_guessed():
    # two obstacles sharing a face: every ray onto it hits both at nearly the same range
    w = World(
        (0, 0, 10, 10),
        [
            [(4, 2), (6, 2), (6, 8), (4, 8)],
            [(6, 3), (7, 3), (7, 7), (6, 7)],
            [(6, 2.5), (6.5, 2.5), (6.5, 7.5), (6, 7.5)],
        ],
    )
    seg, rays, starts = lidar_tables(w, 128)
    tables = lidar_cell_tables(w, 6.0)
    for x, y in [(8.5, 5.0), (9.0, 4.2), (8.0, 6.1)]:
        for th in np.linspace(-math.pi, math.pi, 17):
            ref = lidar_kernel(x, y, th, seg, rays, 6.0, starts)
            np.testing.assert_array_equal(lidar_cells_kernel(x, y, th, seg, rays, 6.0, starts, *tables), ref)
            np.testing.assert_array_equal(_union(x, y, th, w, seg, rays, 6.0, starts), ref)


def test_tables_mark_obstacle_cells_and_keep_few_edges():
    w = make_world("maze")
    ok, cpar, offsets, entries, lbs = lidar_cell_tables(w, 4.0)
    nx, ny, S = int(cpar[4]), int(cpar[5]), int(cpar[3])
    assert ok.shape == (ny, nx) and len(offsets) == nx * ny * S + 1
    assert 0.5 < ok.mean() < 1.0  # the walls' cells are left to lidar_kernel
    assert len(entries) / (nx * ny * S) < 4  # a ray tests a few edges, not all 44
    lists = np.split(lbs, offsets[1:-1])
    assert all(np.all(np.diff(v) >= 0) for v in lists[:500])  # nearest first: the kernel stops early


def test_many_envs_use_the_tables_and_keep_the_single_env_observation():
    vec = NHUnicycleVectorEnv(num_envs=128, world="maze")
    assert vec._cells[0].any()  # 128 envs: the tables are built
    vec.action_space.seed(0)
    obs, _ = vec.reset(seed=0)
    w = make_world("maze")
    seg, rays, starts = lidar_tables(w, 32)
    diag = math.hypot(w.width, w.height)
    for _ in range(10):
        obs, *_, info = vec.step(vec.action_space.sample())
        for i in range(vec.num_envs):
            ref = vector_observation_kernel(*info["pose"][i], seg, rays, 4.0, starts, *info["goal"][i], diag)
            np.testing.assert_array_equal(obs[i], ref)
