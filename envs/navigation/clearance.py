"""Grid queries on a world: clearance of grid nodes, bounds between them, connectivity.

The clearance of a point is its distance to the nearest obstacle or bound wall (0 inside
either). :class:`ClearanceGrid` holds it at the nodes of a square grid over the bounds,
and bounds it anywhere else: clearance is 1-Lipschitz, so the nearest node's value minus
(plus) the distance to that node is a lower (upper) bound. The collision checker, the
env's start sampler, the connectivity test and the planners all read clearance through
this one look-up; ``clearance_grid`` caches one grid per resolution on the world, and
``clearance_grid_upto`` a cheaper one exact only up to a given clearance.

``free_mask`` and ``connected`` are built on it: the grid nodes where a disk fits, and a
conservative flood-fill connectivity test for a disk robot.

>>> from envs.navigation.worlds import make_world
>>> g = clearance_grid(make_world("empty"), 0.1)
>>> g.values.shape, round(g.lower_bound(5.0, 5.0), 6), g.lower_bound(-1.0, 5.0)
((101, 101), 5.0, -inf)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely

from envs.common.checks import check_positive
from envs.common.jit import njit
from envs.navigation.worlds import World

__all__ = [
    "grid_axes",
    "clearance",
    "grid_clearance",
    "ClearanceGrid",
    "clearance_grid",
    "clearance_grid_upto",
    "free_mask",
    "component_labels",
    "connected",
]


def grid_axes(world: World, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """Node coordinates (xs, ys) of the grid covering ``world.bounds`` with spacing ``resolution``."""
    resolution = check_positive(resolution, "resolution")
    xmin, ymin, xmax, ymax = world.bounds
    nx = int(np.floor(world.width / resolution + 1e-9)) + 1
    ny = int(np.floor(world.height / resolution + 1e-9)) + 1
    return xmin + resolution * np.arange(nx), ymin + resolution * np.arange(ny)


def clearance(world: World, points: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest obstacle or bound wall; 0 inside either.

    Points outside the bounds get 0 too. The distance to the nearest obstacle edge,
    zeroed inside an obstacle (shapely's prepared point-in-polygon test).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    xmin, ymin, xmax, ymax = world.bounds
    d = np.minimum.reduce([p[:, 0] - xmin, xmax - p[:, 0], p[:, 1] - ymin, ymax - p[:, 1]])
    d = np.maximum(d, 0.0)
    if world.obstacles:
        e = world.edges[4:]
        seg = np.ascontiguousarray(np.stack([e[:, 0, 0], e[:, 0, 1], e[:, 1, 0] - e[:, 0, 0], e[:, 1, 1] - e[:, 0, 1]]))
        de = _edge_distance_kernel(np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), seg)
        de[shapely.contains_xy(world.union, p[:, 0], p[:, 1])] = 0.0
        d = np.minimum(d, de)
    return d


@njit
def _seg_d2(px, py, ax, ay, ex, ey):
    # squared distance from (px, py) to the segment a -> a + e: the one formula every clearance
    # kernel uses, so that the grid's values and clearance()'s are the same floats
    e2 = ex * ex + ey * ey
    t = ((px - ax) * ex + (py - ay) * ey) / e2 if e2 > 0 else 0.0
    t = min(max(t, 0.0), 1.0)
    dx = px - ax - t * ex
    dy = py - ay - t * ey
    return dx * dx + dy * dy


@njit
def _edge_distance_kernel(px, py, seg):
    """Distance from each point to the nearest of the segments seg = (ax, ay, ex, ey) rows."""
    n = px.shape[0]
    m = seg.shape[1]
    out = np.empty(n)
    for i in range(n):
        best = np.inf
        for j in range(m):
            best = min(best, _seg_d2(px[i], py[i], seg[0, j], seg[1, j], seg[2, j], seg[3, j]))
        out[i] = math.sqrt(best)
    return out


# Nodes a side of a tile of _grid_clearance_kernel: the tiles share candidate lists, small
# enough that a node's nearest edges come first in its tile's list (8-16 about as fast on
# the 10 m random worlds, 12 the fastest at 80 m).
_TILE = 12
# Slack (m) on the bounds that let _grid_clearance_kernel skip an edge: far above the rounding
# of a distance (about 1e-13 m at 100 m coordinates), far below any distance that matters.
_SLACK = 1e-9


@njit
def _grid_clearance_kernel(xs, ys, seg, bounds, rings, cap):
    """``clearance`` at the nodes ``(xs[ix], ys[iy])``: ``(values (ny, nx), ambiguous (ny, nx), count)``.

    The same floats as ``clearance`` (the distance to an edge by ``_seg_d2``, the minimum
    over edges, the walls), found with branch and bound instead of every edge at every node:
    the edges are filed in buckets of ``_TILE`` x ``_TILE`` nodes; a tile collects the edges
    of the rings of buckets around it until a ring lies beyond the least upper bound of its
    nodes' distance (the centre's distance to an edge plus half the tile's diagonal), and a
    node walks them by their lower bound (the box distance to the tile), stopping at the
    first that lies beyond its best by ``_SLACK``. An edge never looked at is farther than
    the minimum, so the minimum is the same. The candidates' segments are copied side by
    side first (some 20% off the 10 m random worlds' grids against reading them strided).

    Inside an obstacle the value is 0. A node farther than ``_SLACK`` from every edge is
    inside when a ray from it crosses one polygon's boundary an odd number of times (exact
    there: no crossing is in doubt); nearer, ``ambiguous`` is set and the caller asks
    shapely's ``contains_xy`` on the union, as ``clearance`` does (the value is then the wall
    term or that distance, whichever is smaller, unless shapely says inside).

    With a finite ``cap`` the tiles' least upper bound starts at ``cap``, so an edge farther
    than ``cap`` from a tile is never looked at, and a node whose nearest edge lies beyond it
    takes the wall term alone: the same floats wherever the clearance is at most ``cap``, and
    a value above ``cap`` elsewhere (the candidates' minimum, if the node had any, is at least
    the whole minimum, which exceeds ``cap``; the inside test is exact there, the node being
    farther than ``cap`` from every edge).
    ``seg`` (4, m): the obstacles' edges (start, vector), obstacle ``q``'s ring
    ``rings[q]:rings[q + 1]``.
    """
    nx, ny = xs.shape[0], ys.shape[0]
    m = seg.shape[1]
    xmin, ymin, xmax, ymax = bounds[0], bounds[1], bounds[2], bounds[3]
    out = np.empty((ny, nx))
    amb = np.zeros((ny, nx), np.bool_)
    T = _TILE
    ntx, nty = (nx + T - 1) // T, (ny + T - 1) // T
    cw = (xs[1] - xs[0]) * T if nx > 1 else xmax - xmin + 1.0
    ch = (ys[1] - ys[0]) * T if ny > 1 else ymax - ymin + 1.0
    cs = min(cw, ch)
    # edge bounding boxes and their bucket ranges (clamped into the grid: only ever nearer)
    sb = np.empty((m, 4))
    sr = np.empty((m, 4), np.int64)
    count = np.zeros(ntx * nty + 1, np.int64)
    for j in range(m):
        ax, ay, ex, ey = seg[0, j], seg[1, j], seg[2, j], seg[3, j]
        sb[j, 0], sb[j, 2] = min(ax, ax + ex), max(ax, ax + ex)
        sb[j, 1], sb[j, 3] = min(ay, ay + ey), max(ay, ay + ey)
        sr[j, 0] = min(max(int(math.floor((sb[j, 0] - xs[0]) / cw)), 0), ntx - 1)
        sr[j, 2] = min(max(int(math.floor((sb[j, 2] - xs[0]) / cw)), 0), ntx - 1)
        sr[j, 1] = min(max(int(math.floor((sb[j, 1] - ys[0]) / ch)), 0), nty - 1)
        sr[j, 3] = min(max(int(math.floor((sb[j, 3] - ys[0]) / ch)), 0), nty - 1)
        for by in range(sr[j, 1], sr[j, 3] + 1):
            for bx in range(sr[j, 0], sr[j, 2] + 1):
                count[by * ntx + bx + 1] += 1
    for b in range(ntx * nty):
        count[b + 1] += count[b]
    fill = count[:-1].copy()
    members = np.empty(count[-1], np.int64)
    for j in range(m):
        for by in range(sr[j, 1], sr[j, 3] + 1):
            for bx in range(sr[j, 0], sr[j, 2] + 1):
                members[fill[by * ntx + bx]] = j
                fill[by * ntx + bx] += 1
    # polygon boxes, for the inside test
    P = rings.shape[0] - 1
    pb = np.empty((P, 4))
    for q in range(P):
        pb[q, 0] = pb[q, 1] = np.inf
        pb[q, 2] = pb[q, 3] = -np.inf
        for j in range(rings[q], rings[q + 1]):
            pb[q, 0], pb[q, 2] = min(pb[q, 0], sb[j, 0]), max(pb[q, 2], sb[j, 2])
            pb[q, 1], pb[q, 3] = min(pb[q, 1], sb[j, 1]), max(pb[q, 3], sb[j, 3])
    # the edges' end points for the crossing test: a ring's vertices, as World.edges has them
    ends = np.empty((m, 4))
    for j in range(m):
        ends[j, 0], ends[j, 1] = seg[0, j], seg[1, j]
    for q in range(P):  # an edge ends where the ring's next one starts (the last, at the first)
        for j in range(rings[q], rings[q + 1]):
            nj = j + 1 if j + 1 < rings[q + 1] else rings[q]
            ends[j, 2], ends[j, 3] = seg[0, nj], seg[1, nj]
    n_amb = 0
    stamp = np.full(m, -1, np.int64)
    cand = np.empty(m, np.int64)
    clb = np.empty(m)
    tpoly = np.empty(P, np.int64)
    cs4 = np.empty((m, 4))
    for ty in range(nty):
        j0, j1 = ty * T, min(ty * T + T, ny)
        for tx in range(ntx):
            i0, i1 = tx * T, min(tx * T + T, nx)
            tile = ty * ntx + tx
            rx0, rx1, ry0, ry1 = xs[i0], xs[i1 - 1], ys[j0], ys[j1 - 1]
            cx, cy = (rx0 + rx1) / 2, (ry0 + ry1) / 2
            half = math.hypot(rx1 - rx0, ry1 - ry0) / 2  # every node is this near the centre
            # rings of buckets until the next ring lies beyond the least upper bound
            nc, U, r = 0, cap, 0
            while True:
                for by in range(max(ty - r, 0), min(ty + r, nty - 1) + 1):
                    ring_row = by == ty - r or by == ty + r
                    for bx in range(max(tx - r, 0), min(tx + r, ntx - 1) + 1):
                        if not ring_row and bx != tx - r and bx != tx + r:
                            continue
                        b = by * ntx + bx
                        for e in range(count[b], count[b + 1]):
                            j = members[e]
                            if stamp[j] == tile:
                                continue
                            stamp[j] = tile
                            ub = _seg_d2(cx, cy, seg[0, j], seg[1, j], seg[2, j], seg[3, j])
                            U = min(U, math.sqrt(ub) + half)
                            dx = max(0.0, sb[j, 0] - rx1, rx0 - sb[j, 2])
                            dy = max(0.0, sb[j, 1] - ry1, ry0 - sb[j, 3])
                            cand[nc], clb[nc] = j, math.sqrt(dx * dx + dy * dy)
                            nc += 1
                if r * cs - _SLACK > U + _SLACK or (r >= ntx and r >= nty):
                    break
                r += 1
            # the candidates that can matter, nearest box first (insertion sort: a few dozen)
            k = 0
            for c in range(nc):
                if clb[c] - _SLACK <= U + _SLACK:
                    cand[k], clb[k] = cand[c], clb[c]
                    k += 1
            for c in range(1, k):
                jj, ll = cand[c], clb[c]
                d = c - 1
                while d >= 0 and clb[d] > ll:
                    cand[d + 1], clb[d + 1] = cand[d], clb[d]
                    d -= 1
                cand[d + 1], clb[d + 1] = jj, ll
            for c in range(k):  # the candidates' segments side by side, in their order
                j = cand[c]
                cs4[c, 0], cs4[c, 1], cs4[c, 2], cs4[c, 3] = seg[0, j], seg[1, j], seg[2, j], seg[3, j]
            npoly = 0
            for q in range(P):
                if pb[q, 0] <= rx1 and pb[q, 2] >= rx0 and pb[q, 1] <= ry1 and pb[q, 3] >= ry0:
                    tpoly[npoly] = q
                    npoly += 1
            for iy in range(j0, j1):
                py = ys[iy]
                for ix in range(i0, i1):
                    px = xs[ix]
                    best = np.inf
                    for c in range(k):
                        lb = clb[c] - _SLACK
                        if lb > 0.0 and lb * lb > best:
                            break
                        best = min(best, _seg_d2(px, py, cs4[c, 0], cs4[c, 1], cs4[c, 2], cs4[c, 3]))
                    de = math.sqrt(best)
                    if de > cap and de > _SLACK:  # (within _SLACK: exact, for the inside test below)
                        de = np.inf
                    dw = max(min(px - xmin, xmax - px, py - ymin, ymax - py), 0.0)
                    if de <= _SLACK:
                        amb[iy, ix] = True
                        n_amb += 1
                    else:
                        for c in range(npoly):
                            q = tpoly[c]
                            if px < pb[q, 0] or px > pb[q, 2] or py < pb[q, 1] or py > pb[q, 3]:
                                continue
                            odd = False
                            for j in range(rings[q], rings[q + 1]):
                                x1, y1, x2, y2 = ends[j, 0], ends[j, 1], ends[j, 2], ends[j, 3]
                                if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
                                    odd = not odd
                            if odd:
                                de = 0.0
                                break
                    out[iy, ix] = min(dw, de)
    return out, amb, n_amb


def grid_clearance(world: World, xs: np.ndarray, ys: np.ndarray, cap: float = math.inf) -> np.ndarray:
    """``clearance`` at the nodes of a grid, ``values[iy, ix]`` at ``(xs[ix], ys[iy])``: the same
    floats (tested), at a cost that grows with the nodes and the edges near them rather than
    their product (``benchmarks/bench_nhp.py --sizes``: the 40 m x 40 m world's 0.1 m grid took
    0.9 s edge by edge, the larger part of a first plan there).

    With a finite ``cap``: the same floats wherever the clearance is at most ``cap``, and some
    value above ``cap`` elsewhere, never looking at an edge farther than ``cap`` (0.2 ms
    instead of 0.45 ms on a 10 m x 10 m random world at 0.1 m with ``cap`` 0.6 m)."""
    xs = np.ascontiguousarray(xs, dtype=float)
    ys = np.ascontiguousarray(ys, dtype=float)
    if not world.obstacles or len(xs) < 2 or len(ys) < 2:
        gx, gy = np.meshgrid(xs, ys)
        return clearance(world, np.stack([gx.ravel(), gy.ravel()], axis=1)).reshape(gy.shape)
    e = world.edges[4:]  # each obstacle's ring of edges in turn
    seg = np.ascontiguousarray(np.stack([e[:, 0, 0], e[:, 0, 1], e[:, 1, 0] - e[:, 0, 0], e[:, 1, 1] - e[:, 0, 1]]))
    rings = np.cumsum([0] + [len(o) for o in world.obstacles]).astype(np.int64)
    values, amb, n_amb = _grid_clearance_kernel(xs, ys, seg, np.array(world.bounds, dtype=float), rings, float(cap))
    if n_amb:  # on an edge, to the float: shapely's answer, as clearance() has it
        iy, ix = np.nonzero(amb)
        inside = shapely.contains_xy(world.union, xs[ix], ys[iy])
        values[iy[inside], ix[inside]] = 0.0
    return values


class ClearanceGrid:
    """Clearance at the nodes ``(xs[ix], ys[iy])`` of a grid of spacing ``res``; bounds between.

    Attributes: ``xs``, ``ys``, ``values`` (``values[iy, ix]``, read-only), ``rows`` (the
    same as nested lists, which scalar loops index faster than the array; built once the
    grid has been read often enough to pay for them),
    ``res``, ``x0``, ``y0`` (the first node), ``nx``, ``ny``. A point is read at its
    nearest node (``int(f + 0.5)`` of its grid coordinate ``f``); a point more than half a
    cell outside the grid has no node and every bound there is ``-inf`` (it is outside
    the bounds, where nothing is free).

    A grid with a finite ``cap`` (:func:`clearance_grid_upto`) holds the clearance only where it
    is at most ``cap``, and a value above ``cap`` elsewhere: ``values > t`` is exact for every
    ``t <= cap``, and its lower bound reads ``min(value, cap)``, a true bound that decides
    ``lower_bound(x, y) > t`` as the exact grid's does for every ``t < cap - res``.
    """

    __slots__ = ("xs", "ys", "values", "_rows", "_reads", "res", "x0", "y0", "nx", "ny", "cap")

    def __init__(self, world: World, resolution: float, cap: float = math.inf):
        self.cap = float(cap)
        self.xs, self.ys = grid_axes(world, resolution)
        self.values = grid_clearance(world, self.xs, self.ys, self.cap)
        for arr in (self.xs, self.ys, self.values):
            arr.flags.writeable = False
        self.res = float(resolution)
        self.x0, self.y0 = float(self.xs[0]), float(self.ys[0])
        self.nx, self.ny = len(self.xs), len(self.ys)
        self._rows, self._reads = None, 0

    @property
    def rows(self) -> list[list[float]]:
        """``values`` as nested lists (built on first use)."""
        if self._rows is None:
            self._rows = self.values.tolist()
        return self._rows

    def _value(self, ix: int, iy: int) -> float:
        # A scalar read before ``rows`` exists. Building the lists costs about as much as a fifth
        # of the grid's nodes read from the array (0.3 ms on a 10 m x 10 m world at 0.1 m,
        # 40 ms at 80 m), so a grid read that often gets them, and one read a few times (a
        # random world drawn at each reset, a planner's start and goal checks) never does
        # (``benchmarks/bench_nh_unicycle.py``'s random-world resets).
        self._reads += 1
        if 5 * self._reads >= self.values.size:
            self._rows = self.values.tolist()
        return self.values.item(iy, ix)

    def lower_bound(self, x: float, y: float) -> float:
        """A lower bound on the clearance at (x, y): the nearest node's minus the distance to it."""
        fx, fy = (x - self.x0) / self.res, (y - self.y0) / self.res
        ix, iy = int(fx + 0.5), int(fy + 0.5)
        if fx < -0.5 or fy < -0.5 or ix >= self.nx or iy >= self.ny:
            return -math.inf
        rows = self._rows
        v = rows[iy][ix] if rows is not None else self._value(ix, iy)
        if v > self.cap:  # only known to exceed the cap
            v = self.cap
        return v - math.hypot(fx - ix, fy - iy) * self.res

    def upper_bound(self, x: float, y: float) -> float:
        """An upper bound on the clearance at (x, y): the nearest node's plus the distance to it."""
        fx, fy = (x - self.x0) / self.res, (y - self.y0) / self.res
        ix, iy = int(fx + 0.5), int(fy + 0.5)
        if fx < -0.5 or fy < -0.5 or ix >= self.nx or iy >= self.ny:
            return -math.inf
        rows = self._rows
        v = rows[iy][ix] if rows is not None else self._value(ix, iy)
        if v > self.cap:  # only known to exceed the cap
            return math.inf
        return v + math.hypot(fx - ix, fy - iy) * self.res

    def nearest_values(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Vectorised: the value of the nearest node (clamped into the grid) at each point."""
        ix = np.clip(np.rint((np.asarray(px) - self.x0) / self.res).astype(int), 0, self.nx - 1)
        iy = np.clip(np.rint((np.asarray(py) - self.y0) / self.res).astype(int), 0, self.ny - 1)
        return self.values[iy, ix]


def clearance_grid(world: World, resolution: float) -> ClearanceGrid:
    """The world's :class:`ClearanceGrid` at ``resolution`` (built once, then cached on the world).

    The planners, the vector envs and whatever reads the clearance itself ask for it (about
    0.45 ms on a 10 m x 10 m world at 0.1 m, 40 ms at 80 m x 80 m: ``grid_clearance``); the
    callers that only threshold it near the obstacles read :func:`clearance_grid_upto`.
    """
    resolution = check_positive(resolution, "resolution")
    return world.cached(("clearance", resolution), lambda: ClearanceGrid(world, resolution))


def clearance_grid_upto(world: World, resolution: float, level: float) -> ClearanceGrid:
    """A :class:`ClearanceGrid` of ``world`` at ``resolution`` exact wherever the clearance is at
    most ``level`` (``values > t`` exact for ``t <= level``; its ``cap`` says how far).

    The world's exact grid where it is kept, else the capped grid kept for this resolution if
    its cap reaches ``level``, else a new one capped at ``level`` (kept): for the callers that
    only threshold the clearance near the obstacles (a random world's reset: the connectivity
    labels, the field's free nodes, the collision checker's quick test), which then never look
    at an edge farther than the cap. Other callers ask :func:`clearance_grid`.
    """
    resolution = check_positive(resolution, "resolution")
    g = kept_clearance_upto(world, resolution, level)
    if g is None:
        g = ClearanceGrid(world, resolution, level)
        world.cached(("clearance_upto", resolution), dict)["grid"] = g  # the one with the largest cap
    return g


def kept_clearance_upto(world: World, resolution: float, level: float) -> ClearanceGrid | None:
    """The grid :func:`clearance_grid_upto` would return without building one, or None."""
    exact = world.kept(("clearance", resolution))
    if exact is not None:
        return exact
    g = world.kept(("clearance_upto", resolution), {}).get("grid")
    return g if g is not None and g.cap >= level else None


def free_mask(world: World, radius: float, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(xs, ys, M) with ``M[iy, ix]`` true where a disk of ``radius`` at the node is free."""
    radius = check_positive(radius, "radius", allow_zero=True)
    g = clearance_grid(world, resolution)
    return g.xs, g.ys, g.values > radius


@njit
def _label4(free):
    """``scipy.ndimage.label(free)[0]`` (4-connected, numbered from 1 in the raster order of each
    component's first node; 0 where not free), by a flood fill from each unlabelled node in turn:
    the same array (tested), in 0.05 ms where ndimage took 0.08 ms on a 10 m x 10 m world at
    0.1 m (``benchmarks/bench_nh_unicycle.py``'s random-world resets)."""
    ny, nx = free.shape
    f = free.ravel()
    lab = np.zeros(ny * nx, np.int32)
    stack = np.empty(ny * nx, np.int64)
    n = 0
    for s in range(ny * nx):
        if lab[s] != 0 or not f[s]:
            continue
        n += 1
        lab[s] = n
        top = 0
        stack[0] = s
        while top >= 0:
            c = stack[top]
            top -= 1
            ix = c % nx
            if c >= nx and lab[c - nx] == 0 and f[c - nx]:
                lab[c - nx] = n
                top += 1
                stack[top] = c - nx
            if c + nx < ny * nx and lab[c + nx] == 0 and f[c + nx]:
                lab[c + nx] = n
                top += 1
                stack[top] = c + nx
            if ix > 0 and lab[c - 1] == 0 and f[c - 1]:
                lab[c - 1] = n
                top += 1
                stack[top] = c - 1
            if ix + 1 < nx and lab[c + 1] == 0 and f[c + 1]:
                lab[c + 1] = n
                top += 1
                stack[top] = c + 1
    labels = lab.reshape(ny, nx)
    return labels


def component_labels(world: World, radius: float, resolution: float = 0.1) -> np.ndarray:
    """``labels[iy, ix]``: the 4-connected component (from 1; 0 blocked) of each clearance-grid node
    free for a disk of ``radius`` grown by half a cell, as :func:`connected` uses them (cached)."""
    grid = clearance_grid_upto(world, resolution, radius + resolution / 2)
    return world.cached(("labels", float(radius), grid.res), lambda: _label4(grid.values > radius + grid.res / 2))


def connected(
    world: World, radius: float, a_xy: Sequence[float], b_xy: Sequence[float], resolution: float = 0.1
) -> bool:
    """Conservative test that a disk of ``radius`` can move from ``a_xy`` to ``b_xy``.

    True guarantees a collision-free path (False may be a passage narrower than the grid
    resolves). Nodes count as free when their clearance exceeds ``radius + resolution/2``:
    then the disk is free on every segment between 4-adjacent free nodes (clearance is
    1-Lipschitz and each point of such a segment is within ``resolution/2`` of an end).
    Each end point is joined to its nearest node ``n`` when ``C(n) - |p - n| > radius``
    (then every point of the segment ``p -> n`` has clearance above the radius), and the
    two nodes must lie in the same 4-connected component. All from the world's cached
    clearance grid: no geometry queries.
    """
    radius = check_positive(radius, "radius", allow_zero=True)
    ax, ay = (float(v) for v in list(a_xy)[:2])
    bx, by = (float(v) for v in list(b_xy)[:2])
    if not math.isfinite(ax + ay + bx + by):
        raise ValueError("a_xy/b_xy: points must be finite")
    # lower_bound decides "> radius" as the exact grid's would below its cap less a cell
    grid = clearance_grid_upto(world, resolution, radius + 2 * resolution)
    labels = component_labels(world, radius, resolution)

    def label(x, y):
        if grid.lower_bound(x, y) <= radius:
            return 0
        return int(labels[int((y - grid.y0) / grid.res + 0.5), int((x - grid.x0) / grid.res + 0.5)])

    la, lb = label(ax, ay), label(bx, by)
    return bool(la != 0 and la == lb)
