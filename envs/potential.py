"""Obstacle-aware distance-to-goal field: the env's shaping potential and the planners' heuristic.

``distance_field(world, goal_xy, radius, resolution)`` is the length of the shortest path
to the goal for a disk of ``radius`` through free space, computed by Dijkstra's algorithm
(``scipy.sparse.csgraph``) on the 16-connected grid (axis, diagonal and knight moves) of
nodes whose clearance exceeds the radius; a move also needs the nodes beside its segment
free, so paths do not cut obstacle corners. The goal is joined to the free corners of its
grid cell by straight edges of their Euclidean length. Between nodes the field is
interpolated bilinearly; where a cell has blocked corners it falls back to
``min over free corners (D(node) + |p - node|)``; ``np.inf`` marks unreachable points and
points outside the bounds.

Accuracy (what a heuristic may assume):

- ``D(p) >= |p - goal|`` everywhere: a grid path is a polyline ending at the goal.
- ``D`` is an approximation, not a bound, of the true free-space distance: a 16-connected
  path is up to ``GRID_METRIC_FACTOR = 1 / cos(atan(1/2) / 2)`` (about 1.0275) times the
  straight line it follows, and each obstacle corner a path turns around costs up to a
  few resolutions more, because the nodes nearest the corner are blocked. Against exact
  visibility-graph distances of a point robot on the named worlds at 0.1 m (tests) the
  overestimate is at most about 6 % (0.85 m on the S corridor), the underestimate never
  more than a resolution. An A* that needs admissibility should use ``|p - goal|`` or
  scale the field down and report what that gives up.

The graph of a (world, radius, resolution) is cached on the world, and so are the grid
distances from each node a goal has used (one Dijkstra run the first time, a few ms on a
10 m x 10 m world at 0.1 m), so a new goal costs a minimum over four cached rows
(:func:`distance_fields` builds many at once, for the vector env's resets).

>>> from envs.worlds import make_world
>>> f = distance_field(make_world("empty"), (9.0, 5.0))
>>> round(f(1.0, 5.0), 6), f(20.0, 5.0)  # straight along a grid axis; outside the bounds
(8.0, inf)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .checks import check_positive
from .grid import clearance_grid
from .jit import njit
from .worlds import World

__all__ = ["GRID_METRIC_FACTOR", "DistanceField", "distance_field", "distance_fields", "field_at_kernel"]

#: Worst-case ratio of the 16-connected grid metric to the Euclidean one: halfway between
#: the two move directions farthest apart, (1, 0) and (2, 1), atan(1/2) = 26.6 degrees.
GRID_METRIC_FACTOR = 1.0 / math.cos(math.atan2(1, 2) / 2)

# (offset, nodes beside the segment that must be free too)
_MOVES = [
    ((1, 0), ()), ((0, 1), ()),
    ((1, 1), ((1, 0), (0, 1))), ((1, -1), ((1, 0), (0, -1))),
    ((2, 1), ((1, 0), (1, 1))), ((1, 2), ((0, 1), (1, 1))),
    ((2, -1), ((1, 0), (1, -1))), ((1, -2), ((0, -1), (1, -1))),
]


class DistanceField:
    """Grid of shortest free-space distances to ``goal`` for a disk of ``radius``.

    ``grid[iy, ix]`` is the distance at node ``origin + resolution * (ix, iy)``;
    ``field(x, y)`` interpolates it (vectorised; scalar in, float out).
    """

    def __init__(self, grid: np.ndarray, resolution: float, origin: tuple[float, float],
                 goal: tuple[float, float], radius: float, bounds: tuple[float, float, float, float]):
        self.grid = grid
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self.goal = (float(goal[0]), float(goal[1]))
        self.radius = float(radius)
        self.bounds = bounds
        self._params = np.array([*self.origin, self.resolution, *bounds], dtype=float)

    def __call__(self, x, y):
        if np.ndim(x) == 0 and np.ndim(y) == 0:
            return self.at(float(x), float(y))
        xa, ya = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        px, py = xa.ravel(), ya.ravel()
        g = self.grid
        ny, nx = g.shape
        fx = (px - self.origin[0]) / self.resolution
        fy = (py - self.origin[1]) / self.resolution
        ix = np.clip(fx.astype(np.int64), 0, max(nx - 2, 0))
        iy = np.clip(fy.astype(np.int64), 0, max(ny - 2, 0))
        tx, ty = fx - ix, fy - iy
        ix1, iy1 = np.minimum(ix + 1, nx - 1), np.minimum(iy + 1, ny - 1)
        with np.errstate(invalid="ignore"):  # inf * 0 where a corner is blocked: redone below
            out = ((g[iy, ix] * (1 - tx) + g[iy, ix1] * tx) * (1 - ty)
                   + (g[iy1, ix] * (1 - tx) + g[iy1, ix1] * tx) * ty)
        xmin, ymin, xmax, ymax = self.bounds
        inside = (px >= xmin) & (px <= xmax) & (py >= ymin) & (py <= ymax)
        out[~inside] = np.inf
        for i in np.flatnonzero(inside & ~np.isfinite(out)):  # cells with blocked corners
            out[i] = self.at(px[i], py[i])
        return out.reshape(xa.shape)

    def at(self, x: float, y: float) -> float:
        """The field at one point (plain floats in and out; a compiled call on the env's step path)."""
        return field_at_kernel(self.grid, self._params, float(x), float(y))


@njit
def field_at_kernel(g, params, x, y):
    """Bilinear where all four corners are reached, else the best free corner plus the distance
    to it; params = ox, oy, res, bounds."""
    ox, oy, res, xmin, ymin, xmax, ymax = params[0], params[1], params[2], params[3], params[4], params[5], params[6]
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        return np.inf
    ny, nx = g.shape
    fx = (x - ox) / res
    fy = (y - oy) / res
    ix = min(max(int(fx), 0), nx - 2) if nx > 1 else 0
    iy = min(max(int(fy), 0), ny - 2) if ny > 1 else 0
    tx, ty = fx - ix, fy - iy
    ix1, iy1 = min(ix + 1, nx - 1), min(iy + 1, ny - 1)
    d00, d10, d01, d11 = g[iy, ix], g[iy, ix1], g[iy1, ix], g[iy1, ix1]
    if d00 < np.inf and d10 < np.inf and d01 < np.inf and d11 < np.inf:
        return (d00 * (1 - tx) + d10 * tx) * (1 - ty) + (d01 * (1 - tx) + d11 * tx) * ty
    best = np.inf
    if d00 < np.inf:
        best = min(best, d00 + res * math.hypot(tx, ty))
    if d10 < np.inf:
        best = min(best, d10 + res * math.hypot(tx - 1, ty))
    if d01 < np.inf:
        best = min(best, d01 + res * math.hypot(tx, ty - 1))
    if d11 < np.inf:
        best = min(best, d11 + res * math.hypot(tx - 1, ty - 1))
    return best


def _grid_graph(world: World, radius: float, resolution: float):
    """(xs, ys, free mask, CSR graph of the 16-connected free nodes), cached on the world."""
    return world.cached(("distance_graph", float(radius), float(resolution)),
                        lambda: _build_grid_graph(world, radius, resolution))


def _build_grid_graph(world: World, radius: float, resolution: float):
    grid = clearance_grid(world, resolution)
    xs, ys, free = grid.xs, grid.ys, grid.values > radius
    ny, nx = free.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, wts = [], [], []
    # 16-connected neighbourhood: axis, diagonal and knight moves (half of them; the graph
    # is made symmetric below). A move also needs the nodes beside its segment free, so
    # that it cannot cut an obstacle's corner.
    for (dx, dy), beside in _MOVES:
        x0, x1 = max(0, -dx), nx - max(0, dx)
        y0, y1 = max(0, -dy), ny - max(0, dy)
        if x1 <= x0 or y1 <= y0:
            continue
        ok = free[y0:y1, x0:x1] & free[y0 + dy:y1 + dy, x0 + dx:x1 + dx]
        for bx, by in beside:
            ok &= free[y0 + by:y1 + by, x0 + bx:x1 + bx]
        rows.append(idx[y0:y1, x0:x1][ok])
        cols.append(idx[y0 + dy:y1 + dy, x0 + dx:x1 + dx][ok])
        wts.append(np.full(int(ok.sum()), resolution * math.hypot(dx, dy)))
    r = np.concatenate(rows + [np.zeros(0, int)])
    c = np.concatenate(cols + [np.zeros(0, int)])
    w = np.concatenate(wts + [np.zeros(0)])
    # CSR of the symmetric grid graph plus a virtual source node n (last row, 4 slots filled
    # per goal) and 4 isolated dummy nodes n+1..n+4 that absorb unused slots: a new goal
    # then only rewrites the last 4 entries instead of rebuilding the matrix.
    n = nx * ny
    g = csr_matrix((np.concatenate([w, w]), (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(n, n))
    g.sort_indices()
    graph = g
    return xs, ys, free, graph


def _node_rows(world: World, radius: float, resolution: float, nodes: np.ndarray) -> list[np.ndarray]:
    """Single-source grid distances from each node (n,) rows, cached on the world (Dijkstra on a miss)."""
    _, _, free, graph = _grid_graph(world, radius, resolution)
    rows = world.cached(("distance_rows", float(radius), float(resolution)), dict)
    missing = sorted({int(k) for k in nodes} - rows.keys())
    if missing:
        for k, row in zip(missing, dijkstra(graph, directed=True, indices=missing).reshape(len(missing), -1)):
            rows[k] = row
    return [rows[int(k)] for k in nodes]


def distance_fields(world: World, goals_xy: Any, radius: float = 0.0, resolution: float = 0.1) -> np.ndarray:
    """(M, ny, nx) node grids of :func:`distance_field` for M goals (M, 2) at once (checked by the caller).

    A goal's field is ``min over the free corners c of its cell of |goal - c| + d(c, node)``
    (a goal on a node gets 1e-12 for its own corner): the grid distances ``d(c, .)`` from
    each corner node are computed once per world and kept, so a field for a new goal costs
    four cached rows and a minimum (microseconds) instead of a Dijkstra run (a millisecond).
    """
    xs, ys, free, _ = _grid_graph(world, radius, resolution)
    g = np.asarray(goals_xy, dtype=float).reshape(-1, 2)
    ny, nx = free.shape
    xmin, ymin = world.bounds[:2]
    ix0 = np.minimum(((g[:, 0] - xmin) / resolution).astype(np.int64), max(nx - 2, 0))
    iy0 = np.minimum(((g[:, 1] - ymin) / resolution).astype(np.int64), max(ny - 2, 0))
    ix = np.stack([ix0, np.minimum(ix0 + 1, nx - 1)] * 2, axis=1)                 # (M, 4) corners
    iy = np.repeat(np.stack([iy0, np.minimum(iy0 + 1, ny - 1)], axis=1), 2, axis=1)
    ok = free[iy, ix]
    w = np.where(ok, np.maximum(np.hypot(xs[ix] - g[:, :1], ys[iy] - g[:, 1:]), 1e-12), np.inf)
    node = iy * nx + ix
    out = np.full((len(g), nx * ny), np.inf)
    used = np.flatnonzero(ok.any(axis=1))
    if used.size:
        uniq, inv = np.unique(np.where(ok, node, -1)[used], return_inverse=True)
        table = np.stack([np.full(nx * ny, np.inf)] + _node_rows(world, radius, resolution, uniq[uniq >= 0]))
        idx = inv.reshape(len(used), 4) + (0 if uniq[0] < 0 else 1)  # row 0: blocked corners
        out[used] = np.min(w[used][:, :, None] + table[idx], axis=1)
    return out.reshape(len(g), ny, nx)


def distance_field(world: World, goal_xy: Any, radius: float = 0.0, resolution: float = 0.1) -> DistanceField:
    """Shortest free-space distance to ``goal_xy`` for a disk of ``radius`` (see the module docstring)."""
    if not isinstance(world, World):
        raise ValueError(f"world: expected a World, got {type(world).__name__}")
    try:
        gx, gy = (float(v) for v in list(goal_xy)[:2])
    except (TypeError, ValueError):
        raise ValueError(f"goal_xy: expected (x, y), got {goal_xy!r}") from None
    if not (math.isfinite(gx) and math.isfinite(gy)):
        raise ValueError(f"goal_xy: must be finite, got {goal_xy!r}")
    if not world.in_bounds(gx, gy):
        raise ValueError(f"goal_xy: {(gx, gy)} is outside the bounds {world.bounds}")
    radius = check_positive(radius, "radius", allow_zero=True)
    resolution = check_positive(resolution, "resolution")
    grid = distance_fields(world, [(gx, gy)], radius, resolution)[0]
    xmin, ymin = world.bounds[:2]
    return DistanceField(grid, resolution, (xmin, ymin), (gx, gy), float(radius), world.bounds)
