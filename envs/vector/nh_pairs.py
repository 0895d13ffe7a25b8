"""Batched start and goal draws of NHUnicycle-v0's vector env, by the single env's law.

``draw_pairs`` draws what each env lacks: a start uniform over the free poses with room for
the circumscribed disk, then a goal uniform over those at least 3 m away in the start's
component of the conservative grid (``envs.grid.component_labels``), the start redrawn
after about 100 failed partners, as ``NHUnicycleEnv.reset`` does one pose at a time. Each
round tests 32 uniform candidates per env together; an env needing both takes its start
from the first good candidate and its goal from the good ones after it (independent draws,
so the same law in one round instead of two).
"""

from __future__ import annotations

import math

import numpy as np

from ..grid import component_labels
from ..jit import njit
from ..nh_unicycle import CONNECT_RES, MIN_GOAL_DISTANCE
from ..worlds import World

__all__ = ["draw_pairs"]


@njit
def _label_kernel(p, values, x0, y0, res, labels, R):
    """(component label, clearance lower bound) of each pose: the nearest node's, 0 where blocked."""
    n = p.shape[0]
    ny, nx = values.shape
    lab = np.zeros(n, dtype=labels.dtype)
    lb = np.empty(n)
    for i in range(n):
        fx, fy = (p[i, 0] - x0) / res, (p[i, 1] - y0) / res
        ix = min(max(int(fx + 0.5), 0), nx - 1)
        iy = min(max(int(fy + 0.5), 0), ny - 1)
        lb[i] = values[iy, ix] - math.hypot(fx - ix, fy - iy) * res
        if fx >= -0.5 and fy >= -0.5 and lb[i] > R:
            lab[i] = labels[iy, ix]
    return lab, lb


def draw_pairs(world: World, checker, starts: list, goals: list,
               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal poses (M, 3) in ``world``: the given ones (None: draw), the others drawn
    from ``rng`` as ``NHUnicycleEnv`` draws them (see the module docstring)."""
    m = len(starts)
    S = np.array([np.zeros(3) if s is None else s for s in starts])
    G = np.array([np.zeros(3) if g is None else g for g in goals])
    have_s = np.array([s is not None for s in starts])
    have_g = np.array([g is not None for g in goals])
    R = checker.R
    labels = component_labels(world, R, CONNECT_RES)
    grid = checker.grid

    def label(p):
        lab, lb = _label_kernel(np.ascontiguousarray(p.reshape(-1, 3)), grid.values, grid.x0, grid.y0, grid.res,
                                labels, R)
        return lab.reshape(p.shape[:-1]), lb.reshape(p.shape[:-1])

    drawn = np.zeros(m, dtype=bool)  # starts drawn here (redrawn when no partner turns up)
    tries = np.zeros(m, dtype=np.int64)
    need = R + CONNECT_RES / 2
    xmin, ymin, xmax, ymax = world.bounds
    lo, hi = (xmin, ymin, -math.pi), (xmax, ymax, math.pi)
    for _ in range(200):
        todo = np.flatnonzero(~(have_s & have_g))
        if todo.size == 0:
            return S, G
        k = 32
        cand = rng.uniform(lo, hi, size=(todo.size, k, 3))
        lab, lb = label(cand)
        good = lb > need
        flat = good.reshape(-1)  # a view: the footprint test only where the clearance test passed
        flat[flat] = checker.poses_free(cand.reshape(-1, 3)[flat])
        first = np.argmax(good, axis=1)
        # an env missing both draws its start first, as the single env does, and its goal
        # from the candidates after the start's (independent draws: the same law, one
        # round of batched work fewer)
        new = ~have_s[todo] & ~have_g[todo] & good.any(axis=1)
        fresh = todo[new]
        S[fresh], have_s[fresh], drawn[fresh], tries[fresh] = cand[new, first[new]], True, True, -1
        # the partner of a fixed pose: open, 3 m away, in the fixed pose's component
        part = np.flatnonzero(have_s[todo] != have_g[todo])
        if part.size:
            rows = todo[part]
            fixed = np.where(have_s[rows, None], S[rows], G[rows])
            flab, _ = label(fixed)
            c = cand[part]
            ok = good[part] & (lab[part] == flab[:, None]) & (flab[:, None] > 0) & (
                np.hypot(c[..., 0] - fixed[:, None, 0], c[..., 1] - fixed[:, None, 1]) >= MIN_GOAL_DISTANCE)
            ok &= ~new[part, None] | (np.arange(k) > first[part, None])
            hit = ok.any(axis=1)
            p = c[np.arange(len(part)), np.argmax(ok, axis=1)]
            for have, arr, sel in ((have_g, G, have_s[rows] & hit), (have_s, S, have_g[rows] & hit)):
                arr[rows[sel]] = p[sel]
                have[rows[sel]] = True
            tries[rows] += 1
            stuck = rows[~hit & drawn[rows] & (tries[rows] >= 3)]  # the single env's 100 partner tries
            have_s[stuck] = drawn[stuck] = False
    raise ValueError(f"world: found no connected start and goal {MIN_GOAL_DISTANCE} m apart "
                     f"for this footprint in {world!r}")
