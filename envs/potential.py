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

The graph of a (world, radius, resolution) is cached on the world, so a new goal costs one
Dijkstra run (a few ms on a 10 m x 10 m world at 0.1 m).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .unicycle import HAVE_NUMBA, _njit
from .worlds import World, clearance_grid

__all__ = ["GRID_METRIC_FACTOR", "DistanceField", "distance_field"]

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
        self._rows = None  # nested lists for the pure-Python lookup, made on first use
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
        """The field at one point (plain floats in and out)."""
        if HAVE_NUMBA:
            return _at_kernel(self.grid, self._params, float(x), float(y))
        return self._at_python(float(x), float(y))

    def _at_python(self, x: float, y: float) -> float:
        # plain-float arithmetic: this is on the env's step path, where numpy's per-call
        # overhead on four numbers costs more than the arithmetic
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return math.inf
        if self._rows is None:
            self._rows = self.grid.tolist()  # indexing lists is several times faster than numpy scalars
        g = self._rows
        ny, nx = self.grid.shape
        fx = (x - self.origin[0]) / self.resolution
        fy = (y - self.origin[1]) / self.resolution
        ix = min(max(int(fx), 0), nx - 2) if nx > 1 else 0
        iy = min(max(int(fy), 0), ny - 2) if ny > 1 else 0
        tx, ty = fx - ix, fy - iy
        ix1, iy1 = min(ix + 1, nx - 1), min(iy + 1, ny - 1)
        r0, r1 = g[iy], g[iy1]
        d00, d10, d01, d11 = r0[ix], r0[ix1], r1[ix], r1[ix1]
        if d00 < math.inf and d10 < math.inf and d01 < math.inf and d11 < math.inf:
            return float((d00 * (1 - tx) + d10 * tx) * (1 - ty) + (d01 * (1 - tx) + d11 * tx) * ty)
        r = self.resolution
        best = math.inf
        for d, cx, cy in ((d00, 0, 0), (d10, 1, 0), (d01, 0, 1), (d11, 1, 1)):
            if d < math.inf:
                best = min(best, float(d) + r * math.hypot(tx - cx, ty - cy))
        return best


@_njit
def _at_kernel(g, params, x, y):
    """Compiled ``DistanceField._at_python`` (same arithmetic); params = ox, oy, res, bounds."""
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
    """Cached (xs, ys, free mask, CSR arrays of the 8-connected free graph)."""
    key = (float(radius), float(resolution))
    cache = world.__dict__.setdefault("_graph_cache", {})
    if key in cache:
        return cache[key]
    xs, ys, clear = clearance_grid(world, resolution)
    free = clear > radius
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
    nnz = g.nnz
    indptr = np.concatenate([g.indptr, [nnz + 4], np.full(4, nnz + 4)]).astype(np.int32)
    indices = np.concatenate([g.indices, np.arange(n + 1, n + 5)]).astype(np.int32)
    data = np.concatenate([g.data, np.ones(4)])
    graph = csr_matrix((data, indices, indptr), shape=(n + 5, n + 5))
    cache[key] = (xs, ys, free, graph)
    return cache[key]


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
    if not (isinstance(radius, (int, float, np.integer, np.floating)) and math.isfinite(radius) and radius >= 0):
        raise ValueError(f"radius: must be a non-negative finite number, got {radius!r}")
    if not (isinstance(resolution, (int, float, np.integer, np.floating)) and math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution: must be a positive finite number, got {resolution!r}")
    xs, ys, free, graph = _grid_graph(world, float(radius), float(resolution))
    ny, nx = free.shape
    n = nx * ny
    # the virtual source node n is joined to the free corners of the goal's cell
    xmin, ymin = world.bounds[:2]
    fx, fy = (gx - xmin) / resolution, (gy - ymin) / resolution
    ix0, iy0 = min(int(fx), max(nx - 2, 0)), min(int(fy), max(ny - 2, 0))
    slots_c = list(range(n + 1, n + 5))
    slots_w = [1.0] * 4
    k = 0
    for ix in sorted({ix0, min(ix0 + 1, nx - 1)}):
        for iy in sorted({iy0, min(iy0 + 1, ny - 1)}):
            if free[iy, ix]:
                slots_c[k] = iy * nx + ix
                # csgraph reads explicit zeros as missing edges: a goal on a node gets 1e-12
                slots_w[k] = max(math.hypot(xs[ix] - gx, ys[iy] - gy), 1e-12)
                k += 1
    grid = np.full((ny, nx), np.inf)
    if k:
        # rewrite the source row in place (kept sorted); the rest of the matrix is shared
        order = sorted(range(4), key=slots_c.__getitem__)
        graph.indices[-4:] = [slots_c[i] for i in order]
        graph.data[-4:] = [slots_w[i] for i in order]
        dist = dijkstra(graph, directed=True, indices=n)
        grid = dist[:n].reshape(ny, nx)
    return DistanceField(grid, resolution, (xmin, ymin), (gx, gy), float(radius), world.bounds)
