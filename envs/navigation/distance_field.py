"""Obstacle-aware distance-to-goal field: the env's shaping potential and the planners' heuristic.

``distance_field(world, goal_xy, radius, resolution)`` is the length of the shortest path
to the goal for a disk of ``radius`` through free space, computed by Dijkstra's algorithm
(compiled, with the floats of ``scipy.sparse.csgraph.dijkstra``) on the 16-connected grid
(axis, diagonal and knight moves) of nodes whose clearance exceeds the radius; a move also
needs the nodes beside its segment free, so paths do not cut obstacle corners. The goal is
joined to the free corners of its grid cell by straight edges of their Euclidean length.
Between nodes the field is interpolated bilinearly; where a cell has blocked corners it falls back to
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

A goal's field is ``min over the free corners c of its cell of |goal - c| + d(c, node)``, the
grid distances ``d(c, .)`` being each corner's row of the graph's distances. The graph of a
(world, radius, resolution) is cached on the world (as a move mask per node). Where
:func:`precompute_distance_rows` has kept every row (about 0.2-0.6 s on a 10 m x 10 m world
at 0.2 m; the env does it at the first reset on a named layout, the vector env for named
layouts and from 128 envs), a field is a compiled minimum over four rows (about 10 us);
otherwise one Dijkstra run over the four corners at once (``_corner_lanes``, about a
quarter of the four rows' runs: a world drawn at each reset) gives the same floats. With
every row kept, a caller that reads a field only at a few points need not write it at all:
:func:`goal_corner_rows` gives a goal's four row slots and corner weights, and
:func:`corner_field_at_kernel` the field's value at a point from them, to the bit (the
vector env's step).

>>> from envs.navigation.worlds import make_world
>>> f = distance_field(make_world("empty"), (9.0, 5.0))
>>> round(f(1.0, 5.0), 6), f(20.0, 5.0)  # straight along a grid axis; outside the bounds
(8.0, inf)
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix

from envs.common.checks import check_positive
from envs.common.jit import njit
from envs.navigation.clearance import clearance_grid, clearance_grid_upto, grid_axes, kept_clearance_upto
from envs.navigation.worlds import World

__all__ = [
    "GRID_METRIC_FACTOR",
    "DistanceField",
    "distance_field",
    "distance_fields",
    "write_distance_fields",
    "field_shape",
    "field_at_kernel",
    "corner_field_at_kernel",
    "goal_corner_rows",
    "precompute_distance_rows",
]

#: Worst-case ratio of the 16-connected grid metric to the Euclidean one: halfway between
#: the two move directions farthest apart, (1, 0) and (2, 1), atan(1/2) = 26.6 degrees.
GRID_METRIC_FACTOR = 1.0 / math.cos(math.atan2(1, 2) / 2)

# (offset, nodes beside the segment that must be free too)
_MOVES = [
    ((1, 0), ()),
    ((0, 1), ()),
    ((1, 1), ((1, 0), (0, 1))),
    ((1, -1), ((1, 0), (0, -1))),
    ((2, 1), ((1, 0), (1, 1))),
    ((1, 2), ((0, 1), (1, 1))),
    ((2, -1), ((1, 0), (1, -1))),
    ((1, -2), ((0, -1), (1, -1))),
]


class DistanceField:
    """Grid of shortest free-space distances to ``goal`` for a disk of ``radius``.

    ``grid[iy, ix]`` is the distance at node ``origin + resolution * (ix, iy)``;
    ``field(x, y)`` interpolates it (vectorised; scalar in, float out).
    """

    def __init__(
        self,
        grid: np.ndarray,
        resolution: float,
        origin: tuple[float, float],
        goal: tuple[float, float],
        radius: float,
        bounds: tuple[float, float, float, float],
    ):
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
            out = (g[iy, ix] * (1 - tx) + g[iy, ix1] * tx) * (1 - ty) + (g[iy1, ix] * (1 - tx) + g[iy1, ix1] * tx) * ty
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
    if not _in_field_bounds(params, x, y):
        return np.inf
    ny, nx = g.shape
    ix, iy, ix1, iy1, tx, ty = _field_cell(params[0], params[1], params[2], ny, nx, x, y)
    return _interpolate(g[iy, ix], g[iy, ix1], g[iy1, ix], g[iy1, ix1], tx, ty, params[2])


@njit
def _in_field_bounds(params, x, y):
    return params[3] <= x <= params[5] and params[4] <= y <= params[6]


@njit
def _field_cell(ox, oy, res, ny, nx, x, y):
    """(ix, iy, ix1, iy1, tx, ty): the cell of ``(x, y)`` on an ``ny`` x ``nx`` node grid (clamped to
    the last) and the point's place in it, :func:`field_at_kernel`'s arithmetic."""
    fx = (x - ox) / res
    fy = (y - oy) / res
    ix = min(max(int(fx), 0), nx - 2) if nx > 1 else 0
    iy = min(max(int(fy), 0), ny - 2) if ny > 1 else 0
    tx, ty = fx - ix, fy - iy
    return ix, iy, min(ix + 1, nx - 1), min(iy + 1, ny - 1), tx, ty


@njit
def _interpolate(d00, d10, d01, d11, tx, ty, res):
    """The field from its cell's four corner values (:func:`field_at_kernel`)."""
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


@njit
def _corner_value(rows, slots, w, i, n):
    # _corner_minimum's value at node n for goal i, the same sums and minima in the same order
    d = w[i, 0] + rows[slots[i, 0], n]
    d = min(d, w[i, 1] + rows[slots[i, 1], n])
    d = min(d, w[i, 2] + rows[slots[i, 2], n])
    return min(d, w[i, 3] + rows[slots[i, 3], n])


@njit
def corner_field_at_kernel(rows, slots, w, i, params, ny, nx, x, y):
    """:func:`field_at_kernel` of goal ``i``'s ``ny`` x ``nx`` field (parameters ``params[i]``) without the
    field: its four corner values read from the kept rows (``rows``, goal ``i``'s row slots
    ``slots[i]`` and corner weights ``w[i]`` from :func:`goal_corner_rows`), the floats
    :func:`write_distance_fields` would have written there (``_corner_minimum``), so the same answer
    to the bit (tests). ``slots[i, 0] < 0``: every corner blocked, the field inf everywhere. For the
    vector env, which then writes no field at a reset (``benchmarks.bench_vector_nh``: the writes,
    a minimum over four rows of 20 kB each a goal, were about a tenth of a step at 1024 envs)."""
    if not (params[i, 3] <= x <= params[i, 5] and params[i, 4] <= y <= params[i, 6]) or slots[i, 0] < 0:
        return np.inf
    ix, iy, ix1, iy1, tx, ty = _field_cell(params[i, 0], params[i, 1], params[i, 2], ny, nx, x, y)
    return _interpolate(
        _corner_value(rows, slots, w, i, iy * nx + ix),
        _corner_value(rows, slots, w, i, iy * nx + ix1),
        _corner_value(rows, slots, w, i, iy1 * nx + ix),
        _corner_value(rows, slots, w, i, iy1 * nx + ix1),
        tx,
        ty,
        params[i, 2],
    )


def _grid_free(world: World, radius: float, resolution: float):
    """(xs, ys, free mask) of the field's grid, cached on the world (what the rows need: no graph)."""

    def build():
        xs, ys = grid_axes(world, resolution)
        # Every other node of a kept grid twice as fine is this grid's node, to the bit (2 * 0.1
        # is 0.2 exactly): its values are the clearance here (up to its cap, which reaches the
        # radius). The env's collision checker keeps the 0.1 m grid, and computing the 0.2 m one
        # took 0.3 ms of a random world's reset.
        fine = kept_clearance_upto(world, resolution / 2, radius)
        if (
            fine is not None
            and 2 * len(xs) - 1 <= fine.nx
            and 2 * len(ys) - 1 <= fine.ny
            and np.array_equal(fine.xs[: 2 * len(xs) : 2], xs)
            and np.array_equal(fine.ys[: 2 * len(ys) : 2], ys)
        ):
            values = fine.values[: 2 * len(ys) : 2, : 2 * len(xs) : 2]
        else:
            values = clearance_grid_upto(world, resolution, radius).values
        free = values > radius  # exact up to the grid's cap
        free.flags.writeable = False
        return xs, ys, free

    return world.cached(("distance_free", float(radius), float(resolution)), build)


@functools.lru_cache(maxsize=8)
def _move_table(resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """The 16 moves of the field's graph, ``(dx, dy, b1x, b1y, b2x, b2y, n_beside)`` rows, and
    their lengths: ``_MOVES`` and their reverses, whose nodes beside are the same nodes seen
    from the other end; the lengths are ``_build_grid_graph``'s floats."""
    rows, lengths = [], []
    for (dx, dy), beside in _MOVES:
        w = resolution * math.hypot(dx, dy)
        for sign in (1, -1):
            b = [(bx, by) if sign == 1 else (bx - dx, by - dy) for bx, by in beside] + [(0, 0)] * (2 - len(beside))
            rows.append((sign * dx, sign * dy, *b[0], *b[1], len(beside)))
            lengths.append(w)
    out = np.array(rows, dtype=np.int64), np.array(lengths)
    for arr in out:  # shared by every caller
        arr.flags.writeable = False
    return out


@njit
def _framed(free, moves):
    """``(F, W, off)``: ``free`` flattened into a copy framed by two blocked nodes (row width
    ``W``), and each move's three nodes (its end, the two beside its segment) as flat offsets in
    it, so that a move's nodes need no bounds test."""
    ny, nx = free.shape
    W = nx + 4
    F = np.zeros((ny + 4) * W, np.bool_)
    for iy in range(ny):
        for ix in range(nx):
            F[(iy + 2) * W + ix + 2] = free[iy, ix]
    n_moves = moves.shape[0]
    off = np.empty((n_moves, 3), np.int64)
    for m in range(n_moves):
        off[m, 0] = moves[m, 1] * W + moves[m, 0]
        # no node beside: the move's own end again
        off[m, 1] = moves[m, 3] * W + moves[m, 2] if moves[m, 6] > 0 else off[m, 0]
        off[m, 2] = moves[m, 5] * W + moves[m, 4] if moves[m, 6] > 0 else off[m, 0]
    return F, W, off


@njit
def _move_masks(free, moves):
    """``mask[node]``: bit ``m`` set where move ``m`` of ``_move_table`` is an edge of the graph
    (both ends and the nodes beside its segment free): the graph of ``_build_grid_graph`` in
    two bytes a node (a CSR graph's arrays cost more to fill than a run over the four corners
    of a goal reads them, on a world drawn at each reset). On a copy of the mask framed by two
    blocked nodes, so that a move's nodes are fixed flat offsets away with no bounds to test."""
    ny, nx = free.shape
    F, W, off = _framed(free, moves)
    n_moves = moves.shape[0]
    mask = np.zeros(nx * ny, np.uint16)
    for iy in range(ny):
        for ix in range(nx):
            u = (iy + 2) * W + ix + 2
            if not F[u]:
                continue
            bits = 0
            for m in range(n_moves):
                if F[u + off[m, 0]] and F[u + off[m, 1]] and F[u + off[m, 2]]:
                    bits |= 1 << m
            mask[iy * nx + ix] = bits
    return mask


@njit
def _grid_csr(free, moves, lengths):
    """``(indptr, indices, data)``: the CSR graph of ``_build_grid_graph`` (the same edges and
    lengths; a node's edges in move order), built in one pass over a copy of the mask framed
    by two blocked nodes, so that a move's nodes are fixed flat offsets away with no bounds to
    test, for the rows of ``precompute_distance_rows`` (scipy's construction took about as
    long as two rows)."""
    ny, nx = free.shape
    F, W, off = _framed(free, moves)
    n_moves = moves.shape[0]
    n = nx * ny
    indptr = np.zeros(n + 1, np.int64)
    indices = np.empty(n_moves * n, np.int64)
    data = np.empty(n_moves * n)
    e = 0
    for iy in range(ny):
        for ix in range(nx):
            u = (iy + 2) * W + ix + 2
            if F[u]:
                for m in range(n_moves):
                    if F[u + off[m, 0]] and F[u + off[m, 1]] and F[u + off[m, 2]]:
                        indices[e] = (iy + moves[m, 1]) * nx + ix + moves[m, 0]
                        data[e] = lengths[m]
                        e += 1
            indptr[iy * nx + ix + 1] = e
    return indptr, indices[:e].copy(), data[:e].copy()


def _grid_graph(world: World, radius: float, resolution: float):
    """(xs, ys, free mask, CSR graph of the 16-connected free nodes), cached on the world."""
    return world.cached(
        ("distance_graph", float(radius), float(resolution)), lambda: _build_grid_graph(world, radius, resolution)
    )


def field_shape(world: World, radius: float = 0.0, resolution: float = 0.1) -> tuple[int, int]:
    """``(ny, nx)``: the node grid of ``world``'s distance fields at ``resolution``."""
    return _grid_free(world, radius, resolution)[2].shape


def _grid_moves(world: World, radius: float, resolution: float):
    """``(mask, delta, lengths)`` of the field's graph, cached on the world: ``_move_masks``, each
    move's flat offset and its length."""

    def build():
        _, _, free = _grid_free(world, radius, resolution)
        moves, lengths = _move_table(resolution)
        return _move_masks(free, moves), moves[:, 1] * free.shape[1] + moves[:, 0], lengths

    return world.cached(("distance_masks", float(radius), float(resolution)), build)


def _build_grid_graph(world: World, radius: float, resolution: float):
    # scipy's construction of the graph that _grid_csr builds (the tests' reference)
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
        ok = free[y0:y1, x0:x1] & free[y0 + dy : y1 + dy, x0 + dx : x1 + dx]
        for bx, by in beside:
            ok &= free[y0 + by : y1 + by, x0 + bx : x1 + bx]
        rows.append(idx[y0:y1, x0:x1][ok])
        cols.append(idx[y0 + dy : y1 + dy, x0 + dx : x1 + dx][ok])
        wts.append(np.full(int(ok.sum()), resolution * math.hypot(dx, dy)))
    r = np.concatenate(rows + [np.zeros(0, int)])
    c = np.concatenate(cols + [np.zeros(0, int)])
    w = np.concatenate(wts + [np.zeros(0)])
    n = nx * ny
    graph = csr_matrix((np.concatenate([w, w]), (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(n, n))
    return xs, ys, free, graph


class _RowStore:
    """The grid distances from the nodes goals have used: row ``slot[k]`` of ``rows`` is node k's
    (``-1``: not computed yet); ``rows`` doubles when full, so a world keeps only what it used."""

    def __init__(self, n: int):
        self.slot = np.full(n, -1, dtype=np.int64)
        self.rows = np.empty((0, n))
        self.count = 0
        self.full = False  # every free node's row is stored

    def has(self, nodes: np.ndarray) -> bool:
        """Whether the rows of ``nodes`` are all stored."""
        return bool((self.slot[nodes] >= 0).all())

    def ensure(self, graph, nodes: np.ndarray) -> None:
        """Compute (one Dijkstra run each, ``dijkstra_rows`` on the CSR arrays ``graph``) the rows of
        ``nodes`` not stored yet."""
        missing = np.unique(nodes[self.slot[nodes] < 0])
        if missing.size == 0:
            return
        need = self.count + missing.size
        if need > len(self.rows):
            grown = np.empty((max(need, 2 * len(self.rows), 16), self.rows.shape[1]))
            grown[: self.count] = self.rows[: self.count]
            self.rows = grown
        self.rows[self.count : need] = dijkstra_rows(*graph, missing)
        self.slot[missing] = np.arange(self.count, need)
        self.count = need


def precompute_distance_rows(world: World, radius: float = 0.0, resolution: float = 0.1) -> None:
    """Compute now the grid distances from every free node (one Dijkstra run each, kept on the
    world): for callers that will need most of them soon, such as a vector env with many envs.
    A goal whose four corners have rows then costs a minimum over them (``_corner_minimum``)."""
    store = _row_store(world, radius, resolution)
    if not store.full:
        _, _, free = _grid_free(world, radius, resolution)
        moves, lengths = _move_table(resolution)
        store.ensure(_grid_csr(free, moves, lengths), np.flatnonzero(free.ravel()))
        store.full = True


def _row_store(world: World, radius: float, resolution: float) -> _RowStore:
    _, _, free = _grid_free(world, radius, resolution)
    return world.cached(("distance_rows", float(radius), float(resolution)), lambda: _RowStore(free.size))


@njit
def _goal_corners(g, xs, ys, free, xmin, ymin, resolution):
    """(node (M, 4), w (M, 4)): the corner nodes of each goal's cell and the goal's distance to
    them (inf where the corner is blocked); the cell clamped to the grid's last."""
    ny, nx = free.shape
    node = np.empty((g.shape[0], 4), dtype=np.int64)
    w = np.empty((g.shape[0], 4))
    for m in range(g.shape[0]):
        ix0 = min(np.int64((g[m, 0] - xmin) / resolution), max(nx - 2, 0))
        iy0 = min(np.int64((g[m, 1] - ymin) / resolution), max(ny - 2, 0))
        for k in range(4):
            ix = min(ix0 + (k & 1), nx - 1)
            iy = min(iy0 + (k >> 1), ny - 1)
            node[m, k] = iy * nx + ix
            w[m, k] = np.hypot(xs[ix] - g[m, 0], ys[iy] - g[m, 1]) if free[iy, ix] else np.inf
    return node, w


# A corner's run stops at a node where another corner's sum is this much smaller (m): far
# above the rounding of a sum along a path (about 1e-13 m), far below any distance that matters.
_DOMINATED = 1e-9


@njit
def _corner_lanes(mask, delta, lengths, node, w, out, out_rows, ny, nx):
    """:func:`_corner_minimum` without the rows: for each goal, one Dijkstra run of all four
    corners at once, a node settled per corner in the order of ``w[k] + d_k``, and a corner's
    run not continued from a node where another corner's settled sum is smaller by
    ``_DOMINATED``: from there on the other corner's path is shorter to the float (both add
    the same lengths, and rounding keeps their order up to far less than the margin), so the
    minimum over corners is the same at every node, to the bit (tests), while each node is
    settled about once instead of four times. Each corner's distances are those of its row
    wherever they can be the minimum (``dijkstra_rows``: the least left-to-right sum from the
    corner, whatever the order of settling), and the field is their minimum plus ``w[k]`` as in
    ``_corner_minimum``. For a goal whose rows are not kept: a world drawn at each reset
    (0.9 ms of four full runs a reset on ``benchmarks/bench_nh_unicycle.py``'s random worlds),
    a named world's first goals (which used to compute and keep up to four rows each)."""
    n = nx * ny
    width, longest = lengths.min() / 2.0, lengths.max()
    dist = np.empty((4, n))
    done = np.empty((4, n), np.bool_)
    best = np.empty(n)
    # an entry per improvement: at most one per edge and corner, and the sources
    cap = 4 * (delta.shape[0] * n + 1)
    nxt = np.empty(cap, np.int64)
    who = np.empty(cap, np.int64)
    for m in range(node.shape[0]):
        o = out[out_rows[m]]
        w_lo, w_hi = np.inf, -np.inf
        for k in range(4):
            if w[m, k] < np.inf:
                w_lo, w_hi = min(w_lo, w[m, k]), max(w_hi, w[m, k])
        if w_lo == np.inf:
            o[:ny, :nx] = np.inf
            continue
        nb = int(math.ceil((longest + (w_hi - w_lo)) / width)) + 2
        head = np.full(nb, -1, np.int64)
        dist[:] = np.inf
        done[:] = False
        best[:] = np.inf
        used, pending = 0, 0
        for k in range(4):
            if w[m, k] < np.inf:
                s = node[m, k]
                dist[k, s] = 0.0
                t = int((w[m, k] - w_lo) / width) % nb
                who[used], nxt[used] = k * n + s, head[t]
                head[t] = used
                used += 1
                pending += 1
        b = 0
        while pending:
            slot = b % nb
            e = head[slot]
            head[slot] = -1
            while e >= 0:
                ku = who[e]
                e = nxt[e]
                pending -= 1
                k = ku // n
                u = ku - k * n
                if done[k, u]:
                    continue
                done[k, u] = True
                du = dist[k, u]
                key = w[m, k] + du
                if key > best[u] + _DOMINATED:
                    continue
                best[u] = min(best[u], key)
                bits = np.int64(mask[u])
                j = 0
                while bits:
                    if bits & 1:
                        v = u + delta[j]
                        nd = du + lengths[j]
                        if nd < dist[k, v]:
                            dist[k, v] = nd
                            t = int((w[m, k] + nd - w_lo) / width) % nb
                            who[used], nxt[used] = k * n + v, head[t]
                            head[t] = used
                            used += 1
                            pending += 1
                    bits >>= 1
                    j += 1
            b += 1
        for iy in range(ny):
            for ix in range(nx):
                u = iy * nx + ix
                d = np.inf
                for k in range(4):
                    if w[m, k] < np.inf:
                        d = min(d, w[m, k] + dist[k, u])
                o[iy, ix] = d


@njit
def _corner_minimum(rows, slot, node, w, out, out_rows, ny, nx):
    """out[out_rows[m], :ny, :nx] = min over the free corners k of w[m, k] + rows[slot[node[m, k]]]
    (inf w: blocked), written in place: a field is about 20 kB, and building it apart and
    copying it into a caller's table cost as much again. One pass per field, the corners'
    sums taken in order k = 0..3 in registers (the floats of a running minimum over passes:
    ``inf + row`` is inf, so a blocked corner, read through a free corner's row, never wins);
    five passes over the field cost twice as long (``benchmarks.bench_vector``'s resets)."""
    slots = np.empty((node.shape[0], 4), np.int64)
    _corner_slots(node, w, slot, slots)
    for m in range(node.shape[0]):
        o = out[out_rows[m]]
        if slots[m, 0] < 0:  # every corner blocked
            o[:ny, :nx] = np.inf
            continue
        w0, w1, w2, w3 = w[m, 0], w[m, 1], w[m, 2], w[m, 3]
        r0, r1, r2, r3 = rows[slots[m, 0]], rows[slots[m, 1]], rows[slots[m, 2]], rows[slots[m, 3]]
        for iy in range(ny):
            for ix in range(nx):
                n = iy * nx + ix
                d = w0 + r0[n]
                d = min(d, w1 + r1[n])
                d = min(d, w2 + r2[n])
                o[iy, ix] = min(d, w3 + r3[n])


@njit
def dijkstra_rows(indptr, indices, data, sources):
    """(len(sources), n) single-source shortest distances on a CSR graph with positive weights.

    Dial's bucket queue instead of a heap: with buckets half the lightest edge wide, a
    relaxation from a node lands at least one bucket later, so every node of the current
    bucket is final and the buckets are a ring of ``ceil(2 w_max / w_min) + 2``. Each distance is
    the least left-to-right sum over paths whatever the order of settling, so the floats
    are ``scipy.sparse.csgraph.dijkstra``'s (tests), at a fraction of its cost on these grids."""
    n = indptr.shape[0] - 1
    out = np.full((sources.shape[0], n), np.inf)
    if data.shape[0] == 0:
        for r in range(sources.shape[0]):
            out[r, sources[r]] = 0.0
        return out
    width = data.min() / 2.0
    nb = int(math.ceil(data.max() / width)) + 2
    head = np.empty(nb, dtype=np.int64)
    # an edge relaxes at most once (when its tail settles): one entry per edge, plus the source
    nxt = np.empty(data.shape[0] + 1, dtype=np.int64)
    who = np.empty(data.shape[0] + 1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    for r in range(sources.shape[0]):
        dist = out[r]
        done[:] = False
        head[:] = -1
        s = sources[r]
        dist[s] = 0.0
        who[0], nxt[0], head[0], used, pending = s, -1, 0, 1, 1
        b = 0
        while pending:
            slot = b % nb
            e = head[slot]
            head[slot] = -1
            while e >= 0:
                u = who[e]
                e = nxt[e]
                pending -= 1
                if done[u]:
                    continue
                done[u] = True
                du = dist[u]
                for q in range(indptr[u], indptr[u + 1]):
                    v = indices[q]
                    nd = du + data[q]
                    if nd < dist[v]:
                        dist[v] = nd
                        t = int(nd / width) % nb
                        who[used], nxt[used] = v, head[t]
                        head[t] = used
                        used += 1
                        pending += 1
            b += 1
    return out


def distance_fields(world: World, goals_xy: Any, radius: float = 0.0, resolution: float = 0.1) -> np.ndarray:
    """(M, ny, nx) node grids of :func:`distance_field` for M goals (M, 2) at once (checked by the caller).

    A goal's field is ``min over the free corners c of its cell of |goal - c| + d(c, node)``
    (Dijkstra's answer from a source joined to those corners, in one association): a compiled
    minimum over four kept rows (about 10 us at 51 x 51 nodes) where
    :func:`precompute_distance_rows` has kept them, else one run over the four corners.
    """
    g = np.asarray(goals_xy, dtype=float).reshape(-1, 2)
    out = np.empty((len(g), *field_shape(world, radius, resolution)))
    _write_fields(out, np.arange(len(g)), world, g, radius, resolution)
    return out


def write_distance_fields(
    out: np.ndarray, out_rows: np.ndarray, world: World, goals_xy: Any, radius: float = 0.0, resolution: float = 0.1
) -> tuple[int, int]:
    """:func:`distance_fields` written in place: goal ``m``'s field into ``out[out_rows[m], :ny, :nx]``
    (``out`` a float64 array (E, >= ny, >= nx), e.g. a vector env's table of every env's field);
    returns ``(ny, nx)``."""
    ny, nx = field_shape(world, radius, resolution)
    g = np.asarray(goals_xy, dtype=float).reshape(-1, 2)
    if out.ndim != 3 or out.shape[1] < ny or out.shape[2] < nx or out.dtype != np.float64:
        raise ValueError(f"out: expected a float64 array (E, >= {ny}, >= {nx}), got {out.dtype} {out.shape}")
    rows = np.asarray(out_rows, dtype=np.int64)
    if rows.shape != (len(g),) or (len(rows) and not (0 <= rows.min() and rows.max() < out.shape[0])):
        raise ValueError(f"out_rows: expected {len(g)} row indices of out (0 .. {out.shape[0] - 1}), got {out_rows!r}")
    return _write_fields(out, rows, world, g, radius, resolution)


def _write_fields(out, rows, world, g, radius, resolution) -> tuple[int, int]:
    # write_distance_fields past its checks
    xs, ys, free = _grid_free(world, radius, resolution)
    ny, nx = free.shape
    xmin, ymin = world.bounds[:2]
    node, w = _goal_corners(g, xs, ys, free, float(xmin), float(ymin), float(resolution))
    store = world.kept(("distance_rows", float(radius), float(resolution)))
    if store is not None and store.has(node[w < np.inf]):
        _corner_minimum(store.rows, store.slot, node, w, out, rows, ny, nx)
    else:  # the same floats, from one run over the four corners instead of their four rows
        _corner_lanes(*_grid_moves(world, radius, resolution), node, w, out, rows, ny, nx)
    return ny, nx


@njit
def _corner_slots(node, w, slot, out):
    # the rows _corner_minimum reads for each goal (a blocked corner through a free corner's row)
    for m in range(node.shape[0]):
        free = -1
        for k in range(4):
            if w[m, k] < np.inf:
                free = k
        for k in range(4):
            out[m, k] = -1 if free < 0 else slot[node[m, k if w[m, k] < np.inf else free]]


def goal_corner_rows(
    world: World, goals_xy: Any, radius: float = 0.0, resolution: float = 0.1
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(rows, slots (M, 4), w (M, 4))`` of M goals (M, 2) where :func:`precompute_distance_rows` has
    kept every row, else None: what :func:`corner_field_at_kernel` reads instead of the fields of
    :func:`write_distance_fields` (the field of goal ``m`` at node ``n`` is the minimum over ``k`` of
    ``w[m, k] + rows[slots[m, k], n]``; ``slots[m] = -1``: no free corner). ``rows`` is the world's
    own table, complete, so it no longer changes."""
    store = world.kept(("distance_rows", float(radius), float(resolution)))
    if store is None or not store.full:
        return None
    xs, ys, free = _grid_free(world, radius, resolution)
    xmin, ymin = world.bounds[:2]
    g = np.asarray(goals_xy, dtype=float).reshape(-1, 2)
    node, w = _goal_corners(g, xs, ys, free, float(xmin), float(ymin), float(resolution))
    slots = np.empty((len(g), 4), dtype=np.int64)
    _corner_slots(node, w, store.slot, slots)
    return store.rows, slots, w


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
