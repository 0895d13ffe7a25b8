"""NHP: the nonholonomic planner, a best-first search over the unicycle's discrete actions.

The lecture's nonholonomic planner (after Barraquand and Latombe 1993): from the start
pose, expand a search tree whose edges hold one discrete action (0 fwd, 1 rev, 2 ccw,
3 cw) for ``dt``; a child is kept when its motion is collision-free (continuous: the
footprint touches nothing anywhere along the motion) and its cell of the
``xy_res x xy_res x theta_res`` grid over Cspace has not been expanded yet. Each node keeps
its exact pose, so a plan replays in ``NHUnicycle-v0``. The discrete actions are pure
translations or pure rotations, for which ``envs.unicycle.integrate``'s exact arc reduces
to ``x + v dt cos(theta)`` / ``theta + omega dt`` (wrapped); the search evaluates these
closed forms inline (a numpy call per child would cost more than the rest of the
expansion) and the tests check that ``integrate`` replays every plan to 1e-9. The cost of a path is its duration plus a penalty
per action change (``dt`` per step + ``switch_penalty`` per switch, in seconds), so the
planner prefers few reversals and few stop-and-turn manoeuvres.

Orderings (``heuristic=``):

- ``"none"``: cost so far only (uniform-cost / Dijkstra order, the lecture's ordering).
- ``"euclidean"``: cost + an admissible estimate: straight-line distance beyond the goal
  tolerance / speed, + the heading error beyond its tolerance / turn rate, + one
  ``switch_penalty`` when both a translation and a rotation remain (or the last action's
  kind differs from the only kind left).
- ``"potential"`` (default): cost + ``POTENTIAL_WEIGHT`` x the larger of that estimate
  and an obstacle-aware cost-to-go field that counts turns and switches. The field is the
  exact cost-to-go (``scipy.sparse.csgraph.dijkstra`` from the goal) on a coarse relaxed
  lattice: nodes ``COARSE_RES`` apart where the footprint's inscribed disk (optimistically)
  fits, ``COARSE_HEADINGS`` headings, and a mode (translating / turning); edges: a
  translation of two coarse cells along the heading either way (distance / speed; along
  a neighbouring lattice direction at ``1 + COARSE_DRIFT_COST`` times that, so straight
  lines between lattice directions need no turns), a heading step (angle / turn rate) in
  the turning mode, and a mode change (``switch_penalty``). Plain distance fields are not
  enough here, because turns and switch penalties dominate the cost (see
  ``benchmarks/bench_nhp.py``). The lattice quantises directions and the weight favours
  depth, so this ordering is informed but not admissible; the benchmark reports the cost
  it gives up against ``"none"`` (and the trade-off over ``POTENTIAL_WEIGHT``).

Collision checks: each motion is first tested against cheap conservative proofs of
freedom (the world's clearance grid at the footprint's disk cover, see
``baselines.planning``); a motion they cannot prove free is tested lazily, when its node
is popped, with the models' ``CollisionChecker`` (``motions_free`` in batches of the
pending motions of one action, ``motion_free`` for a few). So every motion of a returned
plan is free by the models' own test or by a proof at least as strict. A goal that even
the footprint's inscribed disk cannot reach (``baselines.visibility``) is refused at once.

Example::

    >>> from envs.worlds import make_world
    >>> from baselines import nhp
    >>> r = nhp.plan(make_world("maze"), (1, 1, 0), (9, 9, 0))
    >>> r.success, r.cost, len(r.actions)
"""

from __future__ import annotations

import heapq
import math
import time
from array import array

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from envs.checks import check_goal_tolerance
from envs.unicycle import action_velocities, wrap_angle
from envs.worlds import World, make_world


from .planning import PlanResult, budget_exhausted, check_pose, check_positive, geometry, plan_cost
from .visibility import VisibilityGraph

__all__ = ["HEURISTICS", "POTENTIAL_WEIGHT", "COARSE_RES", "COARSE_HEADINGS", "COARSE_DRIFT", "COARSE_DRIFT_COST",
           "plan", "NHPPolicy"]

HEURISTICS = ("none", "euclidean", "potential")
#: Weight on the cost-to-go field of ``heuristic="potential"`` (1: plain A* order).
POTENTIAL_WEIGHT = 1.2
#: Node spacing (m) of the coarse lattice behind the potential heuristic.
COARSE_RES = 0.25
#: Headings of the coarse lattice (22.5 degree steps).
COARSE_HEADINGS = 16
#: A lattice heading also translates along this many neighbouring directions each side.
COARSE_DRIFT = 1
#: Relative extra duration of a drifting lattice step (off the heading's own direction).
COARSE_DRIFT_COST = 0.75
# Unreached lattice states get this estimate: explored last, never pruned.
_FAR = 1e6
_TWO_PI = 2.0 * math.pi
# Lattice nodes this many COARSE_RES beyond the goal tolerance count as goal nodes.
_GOAL_SLACK = 0.75


# ----------------------------------------------------------------------------- arguments

def _check_args(world, footprint, xy_res, theta_res, dt, speed, turn_rate, switch_penalty, heuristic,
                goal_tolerance, max_expansions, time_limit):
    if not isinstance(world, World):
        world = make_world(world)
    xy_res = check_positive(xy_res, "xy_res")
    theta_res = check_positive(theta_res, "theta_res")
    dt = check_positive(dt, "dt")
    speed = check_positive(speed, "speed")
    turn_rate = check_positive(turn_rate, "turn_rate")
    switch_penalty = check_positive(switch_penalty, "switch_penalty", allow_zero=True)
    if heuristic not in HEURISTICS:
        raise ValueError(f"heuristic: must be one of {HEURISTICS}, got {heuristic!r}")
    tol = check_goal_tolerance(goal_tolerance)
    if isinstance(max_expansions, bool) or not isinstance(max_expansions, (int, np.integer)) or max_expansions < 1:
        raise ValueError(f"max_expansions: must be a positive integer, got {max_expansions!r}")
    if time_limit is not None:
        time_limit = check_positive(time_limit, "time_limit")
    return world, xy_res, theta_res, dt, speed, turn_rate, switch_penalty, tol, int(max_expansions), time_limit


# ----------------------------------------------------------------------------- heuristics

def _euclid_estimate(dx, dy, th, last, goal_th, tol_pos, tol_th, speed, turn_rate, sp):
    """Admissible cost-to-go from a pose (see the module docstring, ``"euclidean"``)."""
    d = math.hypot(dx, dy) - tol_pos
    h = 0.0
    need_t = d > 0.0
    if need_t:
        h = d / speed
    need_r = False
    if tol_th is not None:
        e = abs(math.pi - (math.pi - th + goal_th) % _TWO_PI) - tol_th
        if e > 0.0:
            h += e / turn_rate
            need_r = True
    if need_t and need_r:
        h += sp
    elif last >= 0 and ((need_t and last >= 2) or (need_r and last < 2)):
        h += sp
    return h


def _lattice(geo, speed, turn_rate, sp):
    """The coarse lattice's graph (goal-independent, so cached on the world's Geometry).

    Returns ``(graph, ok, gx, gy)``: the undirected csr graph over
    ``(mode, heading, iy, ix)`` nodes, the usable-node mask and the node coordinates.
    """
    key = ("nhp-lattice", speed, turn_rate, sp, COARSE_RES, COARSE_HEADINGS, COARSE_DRIFT, COARSE_DRIFT_COST)
    if key in geo.cache:
        return geo.cache[key]
    world = geo.world
    xmin, ymin, xmax, ymax = world.bounds
    rc, K = COARSE_RES, COARSE_HEADINGS
    ncx = int(math.floor((xmax - xmin) / rc + 1e-9)) + 1
    ncy = int(math.floor((ymax - ymin) / rc + 1e-9)) + 1
    r_in = geo.footprint.inscribed_radius
    C, fres = geo.clearance_array, geo.res

    def usable(px, py):
        # Optimistic: an upper bound on the clearance (nearest node's plus the distance) must
        # beat the inscribed radius less half a coarse cell, so narrow passages stay open.
        fx, fy = (px - xmin) / fres, (py - ymin) / fres
        ix = np.clip(np.rint(fx).astype(int), 0, C.shape[1] - 1)
        iy = np.clip(np.rint(fy).astype(int), 0, C.shape[0] - 1)
        inside = (px >= xmin) & (px <= xmax) & (py >= ymin) & (py <= ymax)
        return inside & (C[iy, ix] > max(0.0, r_in - rc / 2))

    gx, gy = np.meshgrid(xmin + rc * np.arange(ncx), ymin + rc * np.arange(ncy))
    ok = usable(gx, gy)                                    # (ncy, ncx)
    n_plane = ncx * ncy
    n_nodes = 2 * K * n_plane
    idx = np.arange(n_plane).reshape(ncy, ncx)

    rows, cols, ws = [], [], []
    samples = np.linspace(0.0, 1.0, 9)
    moves = []  # per direction j: the valid (src, dst) node pairs and the step's duration
    for j in range(K):
        a = _TWO_PI * j / K
        ox, oy = int(round(2 * math.cos(a))), int(round(2 * math.sin(a)))
        # edges (iy, ix) -> (iy + oy, ix + ox) inside the grid, both ends usable, samples usable
        y0, y1 = max(0, -oy), min(ncy, ncy - oy)
        x0, x1 = max(0, -ox), min(ncx, ncx - ox)
        good = ok[y0:y1, x0:x1] & ok[y0 + oy:y1 + oy, x0 + ox:x1 + ox]
        sx, sy = gx[y0:y1, x0:x1], gy[y0:y1, x0:x1]
        for t in samples[1:-1]:
            good &= usable(sx + t * ox * rc, sy + t * oy * rc)
        moves.append((idx[y0:y1, x0:x1][good], idx[y0 + oy:y1 + oy, x0 + ox:x1 + ox][good],
                      math.hypot(ox, oy) * rc / speed))
    for k in range(K):
        # Heading k translates along its own lattice direction and, as a relaxation that keeps
        # straight lines between lattice directions free of turns, along the neighbouring ones.
        for j in range(k - COARSE_DRIFT, k + COARSE_DRIFT + 1):
            src, dst, w = moves[j % K]
            rows.append(k * n_plane + src)  # mode 0 (translating)
            cols.append(k * n_plane + dst)
            ws.append(np.full(len(src), w * (1.0 + (COARSE_DRIFT_COST if j != k else 0.0))))
    okf = idx[ok]
    for k in range(K):  # turning in place (mode 1) and the mode switches
        rows.append((K + k) * n_plane + okf)
        cols.append((K + (k + 1) % K) * n_plane + okf)
        ws.append(np.full(len(okf), (_TWO_PI / K) / turn_rate))
        rows.append(k * n_plane + okf)
        cols.append((K + k) * n_plane + okf)
        ws.append(np.full(len(okf), max(sp, 1e-9)))  # an explicit zero would vanish from the matrix
    graph = coo_matrix((np.concatenate(ws), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n_nodes, n_nodes)).tocsr()

    geo.cache[key] = (graph, ok, gx, gy)
    return geo.cache[key]


def _cost_to_go_field(geo, goal, tol_pos, tol_th, speed, turn_rate, sp):
    """Cost-to-go of the coarse lattice, ``D[mode, k, iy, ix]`` (inf where the goal is not reached).

    At node ``(xmin + ix COARSE_RES, ymin + iy COARSE_RES)``, heading
    ``2 pi k / COARSE_HEADINGS``; ``mode`` 0: translating (or no action yet), 1: turning.
    The search interpolates it (see ``_FieldLookup``).
    """
    graph, ok, gx, gy = _lattice(geo, speed, turn_rate, sp)
    K = COARSE_HEADINGS
    rc = COARSE_RES
    ncy, ncx = ok.shape
    n_plane = ncx * ncy
    idx = np.arange(n_plane).reshape(ncy, ncx)
    # goal states: usable nodes near the goal position, headings near the goal heading
    d = np.hypot(gx - goal[0], gy - goal[1])
    near = ok & (d <= tol_pos + _GOAL_SLACK * rc)
    if not near.any():
        near = d == d[ok].min() if ok.any() else d == d.min()
    if tol_th is None:
        ks = np.arange(K)
    else:
        dk = np.abs(wrap_angle(_TWO_PI * np.arange(K) / K - goal[2]))
        ks = np.flatnonzero(dk <= tol_th + math.pi / K)
    plane = idx[near]
    goals = np.concatenate([(m * K + k) * n_plane + plane for m in (0, 1) for k in ks])
    dist = dijkstra(graph, directed=False, indices=goals, min_only=True)
    D = dist.reshape(2, K, ncy, ncx)

    return D


class _FieldLookup:
    """The coarse cost-to-go at a search cell: bilinear in (x, y), linear in heading.

    The spatial part is resampled once at the centres of the search's ``xy_res`` cells
    (separable interpolation matrices; unreached nodes get zero weight, so values near
    walls come from the reachable side), the heading part is interpolated per query.
    """

    def __init__(self, geo, goal, tol_pos, tol_th, speed, turn_rate, sp, xy_res, nx, ny):
        D = _cost_to_go_field(geo, goal, tol_pos, tol_th, speed, turn_rate, sp)
        _, K, ncy, ncx = D.shape

        def weights(n_fine, n_coarse):
            u = (np.arange(n_fine) + 0.5) * xy_res / COARSE_RES
            i0 = np.clip(np.floor(u).astype(int), 0, n_coarse - 2)
            f = np.clip(u - i0, 0.0, 1.0)
            W = np.zeros((n_fine, n_coarse))
            W[np.arange(n_fine), i0] = 1.0 - f
            W[np.arange(n_fine), i0 + 1] += f
            return W

        Wx, Wy = weights(nx, ncx), weights(ny, ncy)
        reached = np.isfinite(D)
        num = Wy @ (np.where(reached, D, 0.0) @ Wx.T)
        den = Wy @ (reached @ Wx.T)
        T = np.where(den > 1e-9, num / np.maximum(den, 1e-12), _FAR)  # (2, K, ny, nx)
        self.T = array("d", T.ravel().tobytes())  # python floats on indexing, no copy loop
        self.plane = nx * ny

    def __call__(self, th, mode, ixy):
        K = COARSE_HEADINGS
        q = (th % _TWO_PI) * (K / _TWO_PI)
        k0 = int(q)
        fk = q - k0
        k0 %= K
        base = mode * K
        a = self.T[(base + k0) * self.plane + ixy]
        b = self.T[(base + (k0 + 1) % K) * self.plane + ixy]
        if a >= _FAR or b >= _FAR:
            return a if b >= _FAR else b
        return a + fk * (b - a)


# ----------------------------------------------------------------------------- search

def plan(world, start, goal, footprint=None, xy_res=0.1, theta_res=math.radians(5), dt=0.1, speed=2.0,
         turn_rate=math.pi / 2, switch_penalty=1.0, heuristic="potential",
         goal_tolerance=(0.2, math.radians(15)), max_expansions=2_000_000, time_limit=None) -> PlanResult:
    """Plan a discrete-action path from ``start`` to ``goal`` (see the module docstring).

    Args:
        world: an ``envs.worlds.World`` (or a name / dict for ``make_world``).
        start, goal: poses ``(x, y, theta)``; ``goal`` may be ``(x, y)`` when the heading
            tolerance is None. ``ValueError`` if NaN, out of bounds or in collision.
        footprint: as the env's ``footprint`` kwarg (None: the default rectangle).
        xy_res, theta_res: the visited-cell grid (m, rad).
        dt, speed, turn_rate: the env's step and action scales.
        switch_penalty: seconds added per action change.
        heuristic: "none", "euclidean" or "potential".
        goal_tolerance: ``(position m, heading rad or None)``, as the env's.
        max_expansions, time_limit: budget (expanded nodes; seconds or None).

    Returns:
        :class:`~baselines.planning.PlanResult`; ``success=False`` with a ``reason`` when the
        goal is unreachable or the budget runs out.
    """
    t0 = time.perf_counter()
    (world, xy_res, theta_res, dt, speed, turn_rate, sp, (tol_pos, tol_th), max_expansions,
     time_limit) = _check_args(world, footprint, xy_res, theta_res, dt, speed, turn_rate, switch_penalty,
                               heuristic, goal_tolerance, max_expansions, time_limit)
    geo = geometry(world, footprint)
    checker = geo.checker
    start = check_pose(start, "start", world, checker)
    goal = check_pose(goal, "goal", world, checker, need_heading=tol_th is not None)
    gx, gy, gth = float(goal[0]), float(goal[1]), float(goal[2])
    # an inner margin so that the env's own test (same floats, <=) agrees at the boundary
    tol_pos_in = tol_pos - 1e-9
    tol_th_in = None if tol_th is None else tol_th - 1e-9

    def result(success, actions, poses, expansions, reason="", **info):
        cost = plan_cost(actions, dt, sp) if success else math.inf
        return PlanResult(success, actions, poses, cost, expansions, time.perf_counter() - t0, reason, info)

    def at_goal(x, y, th):
        if math.hypot(x - gx, y - gy) > tol_pos_in:
            return False
        return tol_th_in is None or abs(math.pi - (math.pi - th + gth) % _TWO_PI) <= tol_th_in

    if at_goal(*start):
        return result(True, [], start[None], 0)

    # A goal the footprint's inscribed disk cannot reach is unreachable (the visibility graph
    # is built on a superset of the disk's free space, so "disconnected" is a proof).
    r_in = geo.footprint.inscribed_radius
    try:
        vkey = ("visibility", r_in)
        if vkey not in geo.cache:
            geo.cache[vkey] = VisibilityGraph(world, r_in)
        bound, _ = geo.cache[vkey].shortest_path(start[:2], goal[:2])
    except ValueError:
        bound = 0.0
    if bound == math.inf:
        return result(False, [], np.zeros((0, 3)), 0,
                      "goal unreachable: no path exists even for the footprint's inscribed disk")

    xmin, ymin, xmax, ymax = world.bounds
    nx = max(1, int(math.ceil((xmax - xmin) / xy_res - 1e-9)))
    ny = max(1, int(math.ceil((ymax - ymin) / xy_res - 1e-9)))
    nth = max(1, int(math.ceil(_TWO_PI / theta_res - 1e-9)))
    inv_xy, inv_th = 1.0 / xy_res, 1.0 / theta_res

    use_field = heuristic == "potential"
    use_euclid = heuristic != "none"
    field = _FieldLookup(geo, goal, tol_pos, tol_th, speed, turn_rate, sp, xy_res, nx, ny) if use_field else None
    weight = POTENTIAL_WEIGHT if use_field else 1.0
    plane, layer = nx * ny, nth * nx * ny

    # -- motion primitives and the conservative freedom proofs (see baselines.planning)
    L = speed * dt
    dth = turn_rate * dt
    vel = [action_velocities(a, speed, turn_rate) for a in range(4)]
    C, cres, cnx, cny = geo.clearance, geo.res, geo.nx, geo.ny
    inv_c = 1.0 / cres
    rho = geo.disk_radius
    discs = geo.disk_centres
    need_t = rho + L / 4 + 1e-9                 # samples at 1/4 and 3/4 of each disk's path
    need_r = rho + geo.disk_reach * dth / 2 + 1e-9  # the arc's midpoint, half an arc away

    R = geo.footprint.circumscribed_radius
    far_t, far_r = R + L + 1e-9, R + 1e-9

    def clear(px, py):
        fx, fy = (px - xmin) * inv_c, (py - ymin) * inv_c
        ix, iy = int(fx + 0.5), int(fy + 0.5)
        if fx < -0.5 or fy < -0.5 or ix >= cnx or iy >= cny:
            return -math.inf
        return C[iy][ix] - math.hypot(fx - ix, fy - iy) * cres

    def free_translation(x, y, c, s, sgn):
        for ox, oy in discs:
            cx, cy = x + c * ox - s * oy, y + s * ox + c * oy
            ddx, ddy = sgn * L * c, sgn * L * s
            if clear(cx + 0.25 * ddx, cy + 0.25 * ddy) <= need_t or clear(cx + 0.75 * ddx, cy + 0.75 * ddy) <= need_t:
                return False
        return True

    def free_rotation(x, y, thm):
        c, s = math.cos(thm), math.sin(thm)
        for ox, oy in discs:
            if clear(x + c * ox - s * oy, y + s * ox + c * oy) <= need_r:
                return False
        return True

    def blocked_translation(x, y):
        # the inscribed disk at the end overlaps an obstacle: an upper bound on the clearance
        fx, fy = (x - xmin) * inv_c, (y - ymin) * inv_c
        ix, iy = int(fx + 0.5), int(fy + 0.5)
        if fx < -0.5 or fy < -0.5 or ix >= cnx or iy >= cny:
            return True
        return C[iy][ix] + math.hypot(fx - ix, fy - iy) * cres < r_in - 1e-9

    def cell(x, y, th):
        ix = min(max(int((x - xmin) * inv_xy), 0), nx - 1)
        iy = min(max(int((y - ymin) * inv_xy), 0), ny - 1)
        ib = int((th + math.pi) * inv_th) % nth
        return ib * plane + iy * nx + ix

    def estimate(x, y, th, last, key):
        h = _euclid_estimate(gx - x, gy - y, th, last, gth, tol_pos, tol_th, speed, turn_rate, sp) if use_euclid else 0.0
        if use_field:
            hf = field(th, 1 if last >= 2 else 0, key % plane)
            if hf > h:
                h = hf
        return weight * h

    # -- the search: nodes in parallel lists, a binary heap of (f, tie, node)
    X, Y, TH, PAR, ACT, G, LAZY = [], [], [], [], [], [], []
    closed = bytearray(layer)
    best = {}
    heap = []
    push = heapq.heappush
    pop = heapq.heappop
    k0 = cell(*start)
    X.append(float(start[0])); Y.append(float(start[1])); TH.append(float(start[2]))
    PAR.append(-1); ACT.append(-1); G.append(0.0); LAZY.append(0)  # 0 free, 1 pending, 2 collides
    pending = [[], [], [], []]
    heap.append((estimate(X[0], Y[0], TH[0], -1, k0), 0, 0))
    best[k0] = 0.0
    keys = [k0]
    expansions = 0
    exact_checks = 0
    tie = 1
    reason = "open list exhausted: the goal is unreachable at this resolution"
    found = -1
    while heap:
        _, _, n = pop(heap)
        key = keys[n]
        if closed[key]:
            continue
        if LAZY[n]:
            if LAZY[n] == 1:
                # Settle every pending motion of this action at once: the models' batched
                # check costs a fraction of a single call per motion.
                batch = [m for m in pending[ACT[n]] if LAZY[m] == 1 and not closed[keys[m]]]
                pending[ACT[n]] = []
                if n not in batch:
                    batch.append(n)
                v, om = vel[ACT[n]]
                if len(batch) < 4:  # a batched call has a fixed cost of a few single ones
                    batch = [n]
                    ok = [checker.motion_free((X[PAR[n]], Y[PAR[n]], TH[PAR[n]]), v, om, dt)]
                else:
                    parents = [PAR[m] for m in batch]
                    ok = checker.motions_free(np.array([(X[p], Y[p], TH[p]) for p in parents]), v, om,
                                              dt).tolist()
                exact_checks += len(batch)
                for m, free in zip(batch, ok):
                    LAZY[m] = 0 if free else 2
            if LAZY[n] == 2:
                continue
        closed[key] = 1
        x, y, th, g, last = X[n], Y[n], TH[n], G[n], ACT[n]
        if at_goal(x, y, th):
            found = n
            break
        expansions += 1
        stop = budget_exhausted(expansions, max_expansions, time_limit, t0)
        if stop:
            reason = stop
            break
        c, s = math.cos(th), math.sin(th)
        # One look-up settles most motions far from everything: the footprint stays within
        # R of (x, y) while turning and within R + L while translating.
        cl0 = clear(x, y)
        all_free, turns_free = cl0 > far_t, cl0 > far_r
        for a in (0, 1, 2, 3):
            if a < 2:
                sgn = 1.0 if a == 0 else -1.0
                nx_, ny_, nth_ = x + (sgn * L) * c, y + (sgn * L) * s, th
            else:
                sgn = 1.0 if a == 2 else -1.0
                nx_, ny_ = x, y
                nth_ = math.pi - (math.pi - (th + sgn * dth)) % _TWO_PI
            ix = int((nx_ - xmin) * inv_xy)
            iy = int((ny_ - ymin) * inv_xy)
            key2 = (int((nth_ + math.pi) * inv_th) % nth) * plane + \
                (iy if iy < ny else ny - 1) * nx + (ix if ix < nx else nx - 1)
            if ix < 0 or iy < 0 or closed[key2]:
                continue
            g2 = g + dt + (sp if (last >= 0 and a != last) else 0.0)
            if g2 >= best.get(key2, math.inf):
                continue
            if a < 2:
                sure = all_free or free_translation(x, y, c, s, sgn)
                if not sure and blocked_translation(nx_, ny_):
                    continue
            else:
                sure = turns_free or free_rotation(x, y, th + sgn * dth / 2)
            if sure:
                best[key2] = g2  # lazily checked nodes do not block cheaper ones
            X.append(nx_); Y.append(ny_); TH.append(nth_)
            PAR.append(n); ACT.append(a); G.append(g2); LAZY.append(0 if sure else 1)
            if not sure:
                pending[a].append(len(X) - 1)
            keys.append(key2)
            push(heap, (g2 + estimate(nx_, ny_, nth_, a, key2), tie, len(X) - 1))
            tie += 1

    info = {"exact_checks": exact_checks, "generated": len(X), "lower_bound_m": bound}
    if found < 0:
        return result(False, [], np.zeros((0, 3)), expansions, reason, **info)
    actions, poses = [], []
    n = found
    while n >= 0:
        poses.append((X[n], Y[n], TH[n]))
        if PAR[n] >= 0:
            actions.append(ACT[n])
        n = PAR[n]
    return result(True, actions[::-1], poses[::-1], expansions, **info)


# ----------------------------------------------------------------------------- policy

class NHPPolicy:
    """Oracle policy for ``NHUnicycle-v0``: plans with :func:`plan` at reset, plays the plan.

    ``NHPPolicy(env, **plan_kwargs)`` (env possibly wrapped; only ``env.unwrapped``'s public
    ``world``, ``footprint``, ``speed``, ``turn_rate``, ``dt``, ``goal_tolerance``, ``pose``
    and ``goal`` are read). ``reset(obs, info)`` plans from ``info["pose"]`` to
    ``info["goal"]``; ``act(obs, info)`` returns the next planned action and re-plans when
    ``info["pose"]`` is not the planned pose (e.g. after a manual step); ``predict`` is the
    SB3-style call and reads the pose from the env. When no plan exists it turns in place
    (ccw), the action least likely to collide. ``last_result`` holds the latest PlanResult.
    """

    def __init__(self, env, **plan_kwargs):
        self.env = env
        self.plan_kwargs = plan_kwargs
        self.last_result: PlanResult | None = None
        self._actions: list[int] = []
        self._poses: np.ndarray = np.zeros((0, 3))
        self._i = 0
        self._last_info: dict | None = None

    def _plan(self, pose, goal) -> None:
        u = self.env.unwrapped
        kwargs = dict(footprint=u.footprint, dt=u.dt, speed=u.speed, turn_rate=u.turn_rate,
                      goal_tolerance=tuple(u.goal_tolerance))
        kwargs.update(self.plan_kwargs)
        try:
            self.last_result = plan(u.world, pose, goal, **kwargs)
        except ValueError as exc:  # e.g. a pose in contact: no plan from here
            self.last_result = PlanResult(False, [], np.zeros((0, 3)), math.inf, 0, 0.0, str(exc))
        self._actions = self.last_result.actions.tolist() if self.last_result.success else []
        self._poses = self.last_result.poses
        self._i = 0

    def reset(self, obs=None, info=None) -> None:
        info = info if info is not None else {}
        u = self.env.unwrapped
        pose = np.asarray(info.get("pose", u.pose), dtype=float)
        goal = np.asarray(info.get("goal", u.goal), dtype=float)
        self._last_info = info
        self._plan(pose, goal)

    def act(self, obs=None, info=None) -> int:
        u = self.env.unwrapped
        info = info if info is not None else {}
        self._last_info = info
        pose = np.asarray(info.get("pose", u.pose), dtype=float)
        goal = np.asarray(info.get("goal", u.goal), dtype=float)
        on_plan = (self._i < len(self._actions) and
                   np.allclose(pose[:2], self._poses[self._i, :2], atol=1e-6) and
                   abs(float(wrap_angle(pose[2] - self._poses[self._i, 2]))) < 1e-6)
        if not on_plan:
            self._plan(pose, goal)
        if not self._actions:
            return 2
        a = self._actions[self._i]
        self._i += 1
        return int(a)

    def predict(self, obs=None, state=None, episode_start=None, deterministic=True):
        if episode_start is not None and np.any(episode_start):
            self._actions, self._i = [], 0
        return self.act(obs, None), None
