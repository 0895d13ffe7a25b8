"""The unicycle's lidar: exact ray/segment intersections with the obstacles and the walls.

``lidar(world, pose, n_rays, max_range)`` casts ``n_rays`` rays from the reference point,
ray ``k`` at ``theta + 2 pi k / n_rays``, and returns the range to the nearest obstacle
edge or bound wall, capped at ``max_range``. Exact: ``p + t r = a + u e`` gives, with
``n = (e_y, -e_x)`` and ``J`` the quarter turn, ``t = (a - p).n / r.n`` and
``u = r.J(a - p) / r.n``; a hit needs ``t >= 0`` and ``0 <= u <= 1``.

The env's step runs it every time, so it is a compiled loop (``envs.jit``) over arrays
cached on the world (``lidar_tables``); ``lidar_kernel`` is public so that the env can
fuse it with the rest of its observation in one compiled call.

>>> from envs.worlds import World
>>> lidar(World((0, 0, 10, 10), []), (5.0, 5.0, 0.0), n_rays=4, max_range=20.0).tolist()
[5.0, 5.0, 5.0, 5.0]
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .checks import check_int, check_positive
from .jit import njit
from .worlds import World

__all__ = ["lidar", "lidar_tables", "lidar_kernel"]


def lidar_tables(world: World, n_rays: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(seg, rays, starts)`` for :func:`lidar_kernel`, cached on the world per ray count.

    ``seg`` (4, M): edge starts and vectors (the bound walls first, as polygon 0, then each
    obstacle's closed ring); ``rays`` (2, n_rays): body-frame ray directions; ``starts``:
    the ring boundaries (edges ``starts[i]:starts[i + 1]`` close polygon ``i``).
    """
    def build():
        e = world.edges
        d = e[:, 1] - e[:, 0]
        phi = 2 * np.pi * np.arange(n_rays) / n_rays
        # packed into few arrays: numba's dispatch cost grows with the number of arguments
        starts = np.cumsum([0, 4] + [len(o) for o in world.obstacles]).astype(np.int64)
        return (np.ascontiguousarray(np.stack([e[:, 0, 0], e[:, 0, 1], d[:, 0], d[:, 1]])),
                np.ascontiguousarray(np.stack([np.cos(phi), np.sin(phi)])), starts)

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
    """seg (4, M): edge starts and vectors; edges starts[i]:starts[i+1] close polygon i
    (the bound walls come first, as polygon 0)."""
    ax, ay, ex, ey = seg[0], seg[1], seg[2], seg[3]
    cphi, sphi = rays[0], rays[1]
    K = cphi.shape[0]
    M = ax.shape[0]
    # per-edge work once: cross(a - p, e), and culling of the edges no ray can hit first:
    # those beyond max_range, and obstacle edges facing away from p (a ray from outside a
    # closed polygon meets a facing edge first) unless p is inside that obstacle
    tn = np.empty(M)
    keep = np.empty(M, dtype=np.int64)
    nk = 0
    r2 = max_range * max_range
    for o in range(starts.shape[0] - 1):
        inside = o == 0  # the bounds: p is inside, every wall edge faces it
        if o > 0:
            for j in range(starts[o], starts[o + 1]):  # crossing-number point-in-polygon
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
            if dx * dx + dy * dy > r2:
                continue
            tn[nk] = c
            keep[nk] = j
            nk += 1
    out = np.empty(K)
    c = math.cos(th)
    s = math.sin(th)
    for k in range(K):
        rx = c * cphi[k] - s * sphi[k]
        ry = s * cphi[k] + c * sphi[k]
        best = max_range
        for i in range(nk):
            j = keep[i]
            denom = rx * ey[j] - ry * ex[j]
            if denom == 0.0:
                continue
            t = tn[i] / denom
            if t < 0.0 or t >= best:
                continue
            u = ((ax[j] - x) * ry - (ay[j] - y) * rx) / denom
            if u >= 0.0 and u <= 1.0:
                best = t
        out[k] = best
    return out


