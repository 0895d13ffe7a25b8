"""The unicycle's lidar: exact ray/segment intersections with the obstacles and the walls.

``lidar(world, pose, n_rays, max_range)`` casts ``n_rays`` rays from the reference point,
ray ``k`` at ``theta + 2 pi k / n_rays``, and returns the range to the nearest obstacle
edge or bound wall, capped at ``max_range``. Exact: ``p + t r = a + u e`` gives, with
``n = (e_y, -e_x)`` and ``J`` the quarter turn, ``t = (a - p).n / r.n`` and
``u = r.J(a - p) / r.n``; a hit needs ``t >= 0`` and ``0 <= u <= 1``.

The env's step runs it every time, so it is a compiled loop (``envs.common.jit``) over arrays
cached on the world (``lidar_tables``); ``lidar_kernel`` is public so that the env can
fuse it with the rest of its observation in one compiled call. It tests few ray/edge
pairs: rings out of range and edges out of range or facing away are culled; the others,
nearest first, meet only the rays inside the angle they subtend, and a ray already
shorter than an edge's distance skips it; the tests are multiplied out, so only a hit
divides. The ranges agree with the rays x edges reference (``tests/reference_kernels.py``)
to 1e-12 (tests). ``lidar_cells_kernel`` gives the same ranges to the bit from per-world
tables of candidate edges by cell and direction sector (``lidar_cell_tables``, about 40 ms
to build on the maze): a ray tests one or two edges. With many envs the vector env reads
``lidar_union_kernel``: each ray against its cell's ~10 edges in vectorised loops, the same ranges.

>>> from envs.navigation.worlds import World
>>> lidar(World((0, 0, 10, 10), []), (5.0, 5.0, 0.0), n_rays=4, max_range=20.0).tolist()
[5.0, 5.0, 5.0, 5.0]
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from envs.common.checks import check_int, check_positive
from envs.common.jit import njit
from envs.navigation.worlds import World

__all__ = [
    "lidar",
    "lidar_tables",
    "lidar_kernel",
    "lidar_cell_tables",
    "lidar_cells_kernel",
    "lidar_cell_unions",
    "lidar_union_kernel",
]


@njit
def _segment_table(e, starts):
    """``lidar_tables``' ``seg`` (8, M) from the edges ``e`` (M, 2, 2): starts and vectors, then
    the box of each edge's ring (its edges start at its vertices), so that a far or outside
    ring is skipped whole. Compiled: in numpy, a tenth of a random world's reset
    (``benchmarks/bench_nh_unicycle.py``)."""
    m = e.shape[0]
    seg = np.empty((8, m))
    for j in range(m):
        seg[0, j], seg[1, j] = e[j, 0, 0], e[j, 0, 1]
        seg[2, j], seg[3, j] = e[j, 1, 0] - e[j, 0, 0], e[j, 1, 1] - e[j, 0, 1]
    for r in range(starts.shape[0] - 1):
        x0 = y0 = np.inf
        x1 = y1 = -np.inf
        for j in range(starts[r], starts[r + 1]):
            x0, x1 = min(x0, e[j, 0, 0]), max(x1, e[j, 0, 0])
            y0, y1 = min(y0, e[j, 0, 1]), max(y1, e[j, 0, 1])
        for j in range(starts[r], starts[r + 1]):
            seg[4, j], seg[5, j], seg[6, j], seg[7, j] = x0, y0, x1, y1
    return seg


@functools.lru_cache(maxsize=16)
def _ray_directions(n_rays: int) -> np.ndarray:
    """(2, n_rays): the body-frame ray directions, the same for every world (read-only)."""
    phi = 2 * np.pi * np.arange(n_rays) / n_rays
    rays = np.ascontiguousarray(np.stack([np.cos(phi), np.sin(phi)]))
    rays.flags.writeable = False
    return rays


def lidar_tables(world: World, n_rays: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(seg, rays, starts)`` for :func:`lidar_kernel`, cached on the world per ray count.

    ``seg`` (8, M): edge starts and vectors (rows 0-3; the bound walls first, as polygon 0,
    then each obstacle's closed ring) and the bounding box of the edge's ring (rows 4-7);
    ``rays`` (2, n_rays): body-frame ray directions; ``starts``: the ring boundaries (edges
    ``starts[i]:starts[i + 1]`` close polygon ``i``).
    """

    def build():
        # packed into few arrays: numba's dispatch cost grows with the number of arguments
        starts = np.cumsum([0, 4] + [len(o) for o in world.obstacles]).astype(np.int64)
        return _segment_table(world.edges, starts), _ray_directions(n_rays), starts

    return world.cached(("lidar", n_rays), build)


def lidar(world: World, pose: Any, n_rays: int = 32, max_range: float = 4.0) -> np.ndarray:
    """Ranges (n_rays,) from the reference point to the nearest obstacle edge or wall (see the module docstring)."""
    n_rays = check_int(n_rays, "n_rays", minimum=1)
    max_range = check_positive(max_range, "max_range")
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    seg, rays, starts = lidar_tables(world, n_rays)
    return lidar_kernel(x, y, th, seg, rays, max_range, starts)


@njit
def lidar_kernel(x, y, th, seg, rays, max_range, starts):
    """seg (8, M): edge starts and vectors, then their ring's box; edges starts[i]:starts[i+1]
    close polygon i (the bound walls come first, as polygon 0)."""
    ax, ay, ex, ey = seg[0], seg[1], seg[2], seg[3]
    cphi, sphi = rays[0], rays[1]
    K = cphi.shape[0]
    M = ax.shape[0]
    # per-edge work once: cross(a - p, e), and culling of the edges no ray can hit first:
    # those beyond max_range, and obstacle edges facing away from p (a ray from outside a
    # closed polygon meets a facing edge first) unless p is inside that obstacle. The kept
    # edges are sorted by their distance from p, nearest first (insertion: there are few).
    scratch = np.empty((2, M))  # few allocations: each costs about as much as a ray test
    tn, near = scratch[0], scratch[1]
    keep = np.empty(M, dtype=np.int64)
    nk = 0
    r2 = max_range * max_range
    for o in range(starts.shape[0] - 1):
        inside = o == 0  # the bounds: p is inside, every wall edge faces it
        if o > 0 and starts[o] < starts[o + 1]:
            j0 = starts[o]
            gx = max(seg[4, j0] - x, 0.0, x - seg[6, j0])  # distance to the ring's box, by axis
            gy = max(seg[5, j0] - y, 0.0, y - seg[7, j0])
            if gx * gx + gy * gy > r2:  # every edge of the ring is out of range
                continue
            if gx == 0.0 and gy == 0.0:  # in the box: crossing-number point-in-polygon
                for j in range(starts[o], starts[o + 1]):
                    y0, y1 = ay[j], ay[j] + ey[j]
                    if (y0 > y) != (y1 > y):
                        if x < ax[j] + (y - y0) * ex[j] / ey[j]:
                            inside = not inside
        for j in range(starts[o], starts[o + 1]):
            wx = ax[j] - x
            wy = ay[j] - y
            c = wx * ey[j] - wy * ex[j]  # = -(p - a) . n, n = (e_y, -e_x) the outward normal
            if not inside and c >= 0.0:
                continue
            e2 = ex[j] * ex[j] + ey[j] * ey[j]
            t = -(wx * ex[j] + wy * ey[j]) / e2 if e2 > 0.0 else 0.0
            t = min(max(t, 0.0), 1.0)
            dx = wx + t * ex[j]
            dy = wy + t * ey[j]
            d2 = dx * dx + dy * dy
            if d2 > r2:
                continue
            i = nk
            while i > 0 and near[i - 1] > d2:
                tn[i], near[i], keep[i] = tn[i - 1], near[i - 1], keep[i - 1]
                i -= 1
            tn[i], near[i], keep[i] = c, d2, j
            nk += 1
    # each kept edge only meets the rays inside the angle it subtends from p (under a half
    # turn): those rays, widened by one on each side against the angle's error, are tested
    # with the same arithmetic as a test of every ray, so the ranges are the same to the
    # bit. Nearest edges first: a ray whose range already falls short of an edge's distance
    # from p (less a margin far above rounding) cannot end on it and is not tested.
    out = np.full(K, max_range)
    c = math.cos(th)
    s = math.sin(th)
    world_rays = np.empty((2, K))
    rx, ry = world_rays[0], world_rays[1]
    for k in range(K):
        rx[k] = c * cphi[k] - s * sphi[k]
        ry[k] = s * cphi[k] + c * sphi[k]
    step = 2.0 * math.pi / K
    for i in range(nk):
        j = keep[i]
        reach = math.sqrt(near[i]) - 1e-9
        if tn[i] == 0.0:  # p on the edge's line: every ray may meet it
            k0, count = 0, K
        else:
            # atan2 of both ends within 2e-5 rad (odd minimax polynomial of atan on [0, 1]) at
            # a fraction of libm's cost: the pick is widened by a ray on each side, far more
            # than the error (a ray is 2 pi / 4096 = 1.5e-3 rad at the most)
            a0 = a1 = 0.0
            for end in range(2):
                px, py = ax[j] + end * ex[j] - x, ay[j] + end * ey[j] - y
                qx, qy = abs(px), abs(py)
                hi = max(qx, qy)
                a = 0.0
                if hi > 0.0:
                    z = min(qx, qy) / hi
                    z2 = z * z
                    a = z * (
                        0.99997726
                        + z2
                        * (-0.33262347 + z2 * (0.19354346 + z2 * (-0.11643287 + z2 * (0.05265332 - z2 * 0.01172120))))
                    )
                    if qy > qx:
                        a = 0.5 * math.pi - a
                    if px < 0.0:
                        a = math.pi - a
                    if py < 0.0:
                        a = -a
                if end == 0:
                    a0 = a
                else:
                    a1 = a
            span = a1 - a0
            if span > math.pi:
                span -= 2.0 * math.pi
            elif span < -math.pi:
                span += 2.0 * math.pi
            lo = min(a0, a0 + span) - th
            k0 = (int(math.floor(lo / step)) - 1) % K
            count = min(K, int(abs(span) / step) + 4)
        wx, wy, vx, vy, tj = ax[j] - x, ay[j] - y, ex[j], ey[j], tn[i]
        for m in range(count):
            k = k0 + m  # one modulo per edge: an integer % costs a division per ray
            if k >= K:
                k -= K
            best = out[k]
            if best <= reach:
                continue
            # t = tj / denom and u = num / denom; 0 <= t < best and 0 <= u <= 1 are tested
            # multiplied out, so that only a hit pays a division
            denom = rx[k] * vy - ry[k] * vx
            num = wx * ry[k] - wy * rx[k]
            if denom > 0.0:
                if tj < 0.0 or tj >= best * denom or num < 0.0 or num > denom:
                    continue
            elif denom < 0.0:
                if tj > 0.0 or tj <= best * denom or num > 0.0 or num < denom:
                    continue
            else:
                continue
            out[k] = tj / denom
    return out


# ---------------------------------------------------------------------------- cell tables
#: Cell size (m) and number of direction sectors of :func:`lidar_cell_tables`.
CELL_SIZE = 0.25
CELL_SECTORS = 64
# geometric slack of the tables (m, rad): far above rounding, far below any feature
_SLACK = 1e-6


def lidar_cell_tables(
    world: World, max_range: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(ok, cpar, offsets, entries, lbs)`` for :func:`lidar_cells_kernel`, cached on the world.

    The bounds are cut into cells of ``CELL_SIZE`` and the directions into ``CELL_SECTORS``
    sectors; ``entries[offsets[q]:offsets[q + 1]]`` (``q = (iy * nx + ix) * S + sector``) are
    the edges that a ray from a point of the cell, with a direction in the sector, can meet
    within ``max_range`` and that face some point of the cell (bound walls always), sorted
    by ``lbs``, their distance from the cell. ``ok[iy, ix]``: the cell is clear of every
    obstacle, so that a point in it is outside them all (the culling of back faces holds);
    ``cpar``: ``(x0, y0, cell, sectors, nx, ny)`` (``ok`` may be padded past ``nx``, ``ny``).
    """

    def build():
        import shapely

        x0, y0, x1, y1 = world.bounds
        nx = max(1, math.ceil((x1 - x0) / CELL_SIZE))
        ny = max(1, math.ceil((y1 - y0) / CELL_SIZE))
        gx, gy = np.meshgrid(x0 + CELL_SIZE * np.arange(nx), y0 + CELL_SIZE * np.arange(ny))
        boxes = shapely.box(gx - _SLACK, gy - _SLACK, gx + CELL_SIZE + _SLACK, gy + CELL_SIZE + _SLACK)
        ok = ~shapely.intersects(boxes, world.union) if world.obstacles else np.ones((ny, nx), dtype=bool)
        e = world.edges
        offsets, entries, lbs = _build_cells(
            e[:, 0, 0].copy(),
            e[:, 0, 1].copy(),
            e[:, 1, 0] - e[:, 0, 0],
            e[:, 1, 1] - e[:, 0, 1],
            4,
            x0,
            y0,
            CELL_SIZE,
            nx,
            ny,
            CELL_SECTORS,
            float(max_range),
        )
        # 32-bit (lbs a float32 ulp below: still lower bounds, the same early stops): half the memory
        return (
            ok,
            np.array([x0, y0, CELL_SIZE, CELL_SECTORS, nx, ny]),
            offsets.astype(np.int32),
            entries.astype(np.int32),
            np.nextafter(lbs.astype(np.float32), np.float32(-np.inf)),
        )

    return world.cached(("lidar_cells", float(max_range)), build)


@njit
def _segment_box_distance(ax, ay, bx, by, cx0, cy0, cx1, cy1):
    """Distance between segment ab and the box [cx0, cx1] x [cy0, cy1] (0 where they meet)."""
    ex, ey = bx - ax, by - ay
    # separating axes of a box and a segment: x, y and the segment's normal
    nx_, ny_ = ey, -ex
    pa = nx_ * ax + ny_ * ay
    lo = hi = nx_ * cx0 + ny_ * cy0
    for px, py in ((cx1, cy0), (cx0, cy1), (cx1, cy1)):
        v = nx_ * px + ny_ * py
        lo, hi = min(lo, v), max(hi, v)
    if not (max(ax, bx) < cx0 or min(ax, bx) > cx1 or max(ay, by) < cy0 or min(ay, by) > cy1 or pa < lo or pa > hi):
        return 0.0
    best = math.inf
    for px, py in ((ax, ay), (bx, by)):
        dx, dy = max(cx0 - px, 0.0, px - cx1), max(cy0 - py, 0.0, py - cy1)
        best = min(best, dx * dx + dy * dy)
    e2 = ex * ex + ey * ey
    for px, py in ((cx0, cy0), (cx1, cy0), (cx0, cy1), (cx1, cy1)):
        t = min(max(((px - ax) * ex + (py - ay) * ey) / e2, 0.0), 1.0) if e2 > 0.0 else 0.0
        dx, dy = ax + t * ex - px, ay + t * ey - py
        best = min(best, dx * dx + dy * dy)
    return math.sqrt(best)


@njit
def _build_cells(ax, ay, ex, ey, n_walls, x0, y0, h, nx, ny, S, max_range):
    M = ax.shape[0]
    cap = 1024
    entries = np.empty(cap, dtype=np.int64)
    lbs = np.empty(cap)
    offsets = np.zeros(nx * ny * S + 1, dtype=np.int64)
    n = 0
    w = 2.0 * math.pi / S
    half = 0.5 * w + _SLACK
    reach = (max_range + _SLACK) / math.cos(half)  # the sector's triangle holds its arc
    dist = np.empty(M)
    order = np.empty(M, dtype=np.int64)
    for iy in range(ny):
        for ix in range(nx):
            cx0, cy0 = x0 + ix * h - _SLACK, y0 + iy * h - _SLACK
            cx1, cy1 = cx0 + h + 2 * _SLACK, cy0 + h + 2 * _SLACK
            m = 0
            for j in range(M):
                d = _segment_box_distance(ax[j], ay[j], ax[j] + ex[j], ay[j] + ey[j], cx0, cy0, cx1, cy1)
                if d > max_range + _SLACK:
                    continue
                if j >= n_walls:  # a face turned away from the whole cell is culled at run time
                    back = True
                    for px, py in ((cx0, cy0), (cx1, cy0), (cx0, cy1), (cx1, cy1)):
                        if (ax[j] - px) * ey[j] - (ay[j] - py) * ex[j] <= _SLACK:
                            back = False
                    if back:
                        continue
                k = m  # insertion by distance: the run-time loop stops at the first too far
                while k > 0 and dist[k - 1] > d:
                    dist[k], order[k] = dist[k - 1], order[k - 1]
                    k -= 1
                dist[k], order[k] = d, j
                m += 1
            for sec in range(S):
                a0, a1 = sec * w - _SLACK, (sec + 1) * w + _SLACK
                d0x, d0y = reach * math.cos(a0), reach * math.sin(a0)
                d1x, d1y = reach * math.cos(a1), reach * math.sin(a1)
                q = (iy * nx + ix) * S + sec
                for i in range(m):
                    j = order[i]
                    bx, by = ax[j] + ex[j], ay[j] + ey[j]
                    # separating axes of the convex sweep (cell + sector triangle) and the edge
                    hit = True
                    for nxa, nya in (
                        (1.0, 0.0),
                        (0.0, 1.0),
                        (-d0y, d0x),
                        (-d1y, d1x),
                        (-(d1y - d0y), d1x - d0x),
                        (-ey[j], ex[j]),
                    ):
                        c0, c1 = nxa * cx0 + nya * cy0, nxa * cx1 + nya * cy1
                        c2, c3 = nxa * cx0 + nya * cy1, nxa * cx1 + nya * cy0
                        t1, t2 = nxa * d0x + nya * d0y, nxa * d1x + nya * d1y
                        lo = min(c0, c1, c2, c3) + min(0.0, t1, t2)
                        hi = max(c0, c1, c2, c3) + max(0.0, t1, t2)
                        pa, pb = nxa * ax[j] + nya * ay[j], nxa * bx + nya * by
                        sl = _SLACK * (abs(nxa) + abs(nya))
                        if max(pa, pb) < lo - sl or min(pa, pb) > hi + sl:
                            hit = False
                            break
                    if not hit:
                        continue
                    if n == cap:
                        cap *= 2
                        entries = np.concatenate((entries, np.empty(cap - n, dtype=np.int64)))
                        lbs = np.concatenate((lbs, np.empty(cap - n)))
                    entries[n], lbs[n] = j, dist[i] - _SLACK
                    n += 1
                offsets[q + 1] = n
    return offsets, entries[:n].copy(), lbs[:n].copy()


@njit
def _edge_distance2(x, y, ax, ay, ex, ey):
    """``lidar_kernel``'s squared distance from (x, y) to an edge (its sort key), the same arithmetic."""
    wx, wy = ax - x, ay - y
    e2 = ex * ex + ey * ey
    t = -(wx * ex + wy * ey) / e2 if e2 > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    dx, dy = wx + t * ex, wy + t * ey
    return dx * dx + dy * dy


@njit
def lidar_cells_kernel(x, y, th, seg, rays, max_range, starts, ok, cpar, offsets, entries, lbs, out=None, hits=None):
    """:func:`lidar_kernel`'s ranges, to the bit, from the cell tables of :func:`lidar_cell_tables`;
    written into ``out`` (K,), with the scratch ``hits`` (4, 8), where given. Each ray is
    :func:`_cell_ray`'s, on the tables seen as the one world of a stack.

    Each ray tests only its cell and sector's edges, nearest first, with ``lidar_kernel``'s
    arithmetic. Its answer is the smallest hit, except among hits within a rounding margin
    of each other (overlapping collinear walls, a ray through a vertex): there the order of
    its tests decides the last bit, so those hits are replayed in its order (distance from
    the point, then edge index) through its multiplied-out comparison. Where a hit lies
    near ``max_range`` or just outside the margin, or the point's cell is not clear of
    obstacles (the culling of back faces could differ), ``lidar_kernel`` itself answers."""
    if out is None:
        out = np.empty(rays.shape[1])
    if hits is None:  # the hits near the smallest (t, edge); those replayed (edge, sort key)
        hits = np.empty((4, 8))
    nx, ny = int(cpar[4]), int(cpar[5])
    fx, fy = (x - cpar[0]) / cpar[2], (y - cpar[1]) / cpar[2]
    if not (fx >= 0.0 and fy >= 0.0 and fx < nx and fy < ny) or not ok[int(fy), int(fx)]:
        out[:] = lidar_kernel(x, y, th, seg, rays, max_range, starts)
        return out
    S = int(cpar[3])
    base = (int(fy) * nx + int(fx)) * S
    base_end = base + S
    # the tables as one world's of the stacked ones _cell_ray reads (the vector env's layout)
    seg1 = np.ascontiguousarray(seg).reshape((1,) + seg.shape)
    offsets1 = np.ascontiguousarray(offsets).reshape((1, offsets.shape[0]))
    entries1 = np.ascontiguousarray(entries).reshape((1, entries.shape[0]))
    lbs1 = np.ascontiguousarray(lbs).reshape((1, lbs.shape[0]))
    cphi, sphi = rays[0], rays[1]
    K = cphi.shape[0]
    n_walls = starts[1]
    eps = 1e-9 * (1.0 + max_range)
    c, s = math.cos(th), math.sin(th)
    # ray k's sector: floor(th / w + k S / K) mod S, with one modulo a pose (the sectors'
    # slack covers the rounding)
    thw = th * S / (2.0 * math.pi)
    s0 = math.floor(thw)
    frac, sk = thw - s0, S / K
    base += int(s0) % S
    for k in range(K):
        rx = c * cphi[k] - s * sphi[k]
        ry = s * cphi[k] + c * sphi[k]
        q = base + int(frac + k * sk)
        if q >= base_end:
            q -= S
        r = _cell_ray(x, y, rx, ry, q, 0, seg1, max_range, n_walls, offsets1, entries1, lbs1, eps, hits)
        if r < 0.0:
            out[:] = lidar_kernel(x, y, th, seg, rays, max_range, starts)
            return out
        out[k] = r
    return out


def lidar_cell_unions(world: World, max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """``(uoff, uent)`` for :func:`lidar_union_kernel`, cached on the world: ``uent[uoff[c]:uoff[c + 1]]``
    (int32) are the edges of cell ``c``'s lists in :func:`lidar_cell_tables` over all its sectors,
    each once, in index order (about 10 a cell on the maze, 64 bytes: one or two cache lines
    a pose, where the sector lists spread a pose's rays over ~20)."""

    def build():
        _, cpar, offsets, entries, _ = lidar_cell_tables(world, max_range)
        S = int(cpar[3])
        cells = (len(offsets) - 1) // S
        uoff = np.zeros(cells + 1, dtype=np.int64)
        parts = []
        for c in range(cells):
            u = np.unique(entries[offsets[c * S] : offsets[(c + 1) * S]])
            parts.append(u)
            uoff[c + 1] = uoff[c] + len(u)
        uent = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int32)
        return uoff.astype(np.int32), uent.astype(np.int32)

    return world.cached(("lidar_unions", float(max_range)), build)


@njit
def _cell_ray(x, y, rx, ry, q, w, seg, max_range, n_walls, offsets, entries, lbs, eps, hits):
    """:func:`lidar_cells_kernel`'s work for one ray ``(rx, ry)`` from its list ``q`` in the stacked tables of
    world ``w`` (indexed in place: a view costs numba a reference count), or -1.0 where
    ``lidar_kernel`` itself must answer; ``hits`` (4, 8) its scratch."""
    best, nh = max_range, 0
    for i in range(offsets[w, q], offsets[w, q + 1]):
        if lbs[w, i] > best + 2.0 * eps:
            break
        j = entries[w, i]
        wx, wy = seg[w, 0, j] - x, seg[w, 1, j] - y
        ex, ey = seg[w, 2, j], seg[w, 3, j]
        tj = wx * ey - wy * ex
        if j >= n_walls and tj >= 0.0:
            continue
        denom = rx * ey - ry * ex
        num = wx * ry - wy * rx
        if denom > 0.0:
            if tj < 0.0 or num < 0.0 or num > denom:
                continue
        elif denom < 0.0:
            if tj > 0.0 or num > 0.0 or num < denom:
                continue
        else:
            continue
        t = tj / denom
        if t <= best + 2.0 * eps:
            if nh == hits.shape[1]:
                return -1.0
            hits[0, nh], hits[1, nh] = t, j
            nh += 1
            best = min(best, t)
    if nh == 0:
        return max_range
    if max_range - best <= 2.0 * eps:
        return -1.0
    if nh == 1:
        return best
    m = 0  # the hits within eps of the smallest, in lidar_kernel's order
    for i in range(nh):
        if hits[0, i] <= best + eps:
            j = int(hits[1, i])
            d = _edge_distance2(x, y, seg[w, 0, j], seg[w, 1, j], seg[w, 2, j], seg[w, 3, j])
            p = m
            while p > 0 and (hits[3, p - 1] > d or (hits[3, p - 1] == d and hits[2, p - 1] > j)):
                hits[2, p], hits[3, p] = hits[2, p - 1], hits[3, p - 1]
                p -= 1
            hits[2, p], hits[3, p] = j, d
            m += 1
        elif hits[0, i] <= best + 2.0 * eps:
            return -1.0
    best = max_range
    for i in range(m):
        j = int(hits[2, i])
        wx, wy = seg[w, 0, j] - x, seg[w, 1, j] - y
        tj = wx * seg[w, 3, j] - wy * seg[w, 2, j]
        denom = rx * seg[w, 3, j] - ry * seg[w, 2, j]
        if i == 0 or (tj < best * denom if denom > 0.0 else tj > best * denom):
            best = tj / denom
    return best


@njit
def lidar_union_kernel(
    x, y, th, w, seg, rays, max_range, starts, ok, cpar, offsets, entries, lbs, uoff, uent, out, work, hits
):
    """:func:`lidar_cells_kernel`'s ranges (so :func:`lidar_kernel`'s, to the bit) of world ``w`` of stacked
    tables (``seg``, ``starts``, the cell tables and :func:`lidar_cell_unions`, each with a leading
    world axis, as the vector env keeps them) into ``out`` (K,), with the scratch ``work`` (4, K)
    and ``hits`` (4, 8): every ray is tested against every edge of the point's cell, in loops
    over the rays that the compiler vectorises.

    A superset of a ray's sector list changes nothing where the nearest hit stands clear: the
    extra edges' hits are real hits of ``lidar_kernel``'s too, so never nearer than its answer.
    Each ray keeps its two smallest hits; a ray whose smallest lies more than the cell kernel's
    margin ``2 eps`` below the next one and below ``max_range`` takes it (``tj / denom``, the
    same division), one without a hit within ``max_range + 2 eps`` takes ``max_range``, and the
    others (ties at vertices, hits near ``max_range``) go through the cell kernel's own per-ray
    replay of their sector list (``_cell_ray``). Why (``benchmarks.bench_vector_nh``, 1024 envs on
    the maze): the sector lists spread a pose's reads over ~20 cache lines of 2.5 MB of tables
    (missed beside the envs' fields) and their loops of 0-8 entries mispredicted; the tables are
    indexed in place, since each view of a slot cost numba a reference count (11 a pose). On one
    thread the observations of a step went from about 1.4 ms to 1.05 ms (1024 poses alone: the
    sector kernel 0.95 ms, this one 0.63 ms; a view-taking draft of it 0.74 ms)."""
    nx, ny = int(cpar[w, 4]), int(cpar[w, 5])
    fx, fy = (x - cpar[w, 0]) / cpar[w, 2], (y - cpar[w, 1]) / cpar[w, 2]
    if not (fx >= 0.0 and fy >= 0.0 and fx < nx and fy < ny) or not ok[w, int(fy), int(fx)]:
        out[:] = lidar_kernel(x, y, th, seg[w], rays, max_range, starts[w])
        return out
    cell = int(fy) * nx + int(fx)
    K = rays.shape[1]
    n_walls = starts[w, 1]
    eps = 1e-9 * (1.0 + max_range)
    c, s = math.cos(th), math.sin(th)
    for k in range(K):  # rows: ray x, ray y, smallest hit, second smallest
        work[0, k] = c * rays[0, k] - s * rays[1, k]
        work[1, k] = s * rays[0, k] + c * rays[1, k]
        work[2, k] = np.inf
        work[3, k] = np.inf
    for i in range(uoff[w, cell], uoff[w, cell + 1]):
        j = uent[w, i]
        wx, wy = seg[w, 0, j] - x, seg[w, 1, j] - y
        ex, ey = seg[w, 2, j], seg[w, 3, j]
        tj = wx * ey - wy * ex
        if j >= n_walls and tj >= 0.0:  # a back face (the point is outside every obstacle)
            continue
        # the cell kernel's tests of t >= 0 and 0 <= u <= 1, multiplied out, with the sign of
        # tj (one for every ray) taken out of the loop
        if tj < 0.0:
            for k in range(K):
                denom = work[0, k] * ey - work[1, k] * ex
                num = wx * work[1, k] - wy * work[0, k]
                t = tj / denom if (denom < 0.0) & (num <= 0.0) & (num >= denom) else np.inf
                work[3, k] = min(work[3, k], max(work[2, k], t))
                work[2, k] = min(work[2, k], t)
        elif tj > 0.0:
            for k in range(K):
                denom = work[0, k] * ey - work[1, k] * ex
                num = wx * work[1, k] - wy * work[0, k]
                t = tj / denom if (denom > 0.0) & (num >= 0.0) & (num <= denom) else np.inf
                work[3, k] = min(work[3, k], max(work[2, k], t))
                work[2, k] = min(work[2, k], t)
        else:
            for k in range(K):
                denom = work[0, k] * ey - work[1, k] * ex
                num = wx * work[1, k] - wy * work[0, k]
                hit = ((denom > 0.0) & (num >= 0.0) & (num <= denom)) | ((denom < 0.0) & (num <= 0.0) & (num >= denom))
                t = tj / denom if hit else np.inf
                work[3, k] = min(work[3, k], max(work[2, k], t))
                work[2, k] = min(work[2, k], t)
    hi, gap = max_range + 2.0 * eps, 2.0 * eps
    hard = 0
    for k in range(K):
        a, b = work[2, k], work[3, k]
        clear = (max_range - a > gap) & (b > a + gap)
        out[k] = a if clear else max_range
        hard += ~clear & (a <= hi)
    if hard:  # ties and hits near max_range: the cell kernel's replay, ray by ray
        S = int(cpar[w, 3])
        base = cell * S
        base_end = base + S
        thw = th * S / (2.0 * math.pi)  # lidar_cells_kernel's sectors, the same arithmetic
        s0 = math.floor(thw)
        frac, sk = thw - s0, S / K
        base += int(s0) % S
        for k in range(K):
            a, b = work[2, k], work[3, k]
            if a <= hi and not ((max_range - a > gap) & (b > a + gap)):
                q = base + int(frac + k * sk)
                if q >= base_end:
                    q -= S
                rx, ry = work[0, k], work[1, k]
                r = _cell_ray(x, y, rx, ry, q, w, seg, max_range, n_walls, offsets, entries, lbs, eps, hits)
                if r < 0.0:
                    out[:] = lidar_kernel(x, y, th, seg[w], rays, max_range, starts[w])
                    return out
                out[k] = r
    return out
