"""The search lattice of NHP (``baselines.nhp``): cells, successors, freedom proofs, estimates.

Everything the best-first loop of ``baselines.nhp`` asks about a node lives here, as
plain numbers and arrays on one :class:`Lattice` per query, so that the loop itself only
pushes, pops and books nodes (and can be compiled on its own):

- cells: the ``xy_res x xy_res x theta_res`` grid over Cspace whose cells are expanded
  once; ``Lattice.cell``;
- successors: one discrete action held for ``dt``. The actions are pure translations
  (``STEP[a]`` metres along the heading) or pure rotations (``TURN[a]`` radians), for
  which ``envs.kinematics.integrate``'s exact arc reduces to ``x + v dt cos(theta)`` /
  ``theta + omega dt`` (wrapped); the loop evaluates these closed forms inline and the
  tests check that ``integrate`` replays every plan to 1e-9;
- collision look-ups: cheap conservative proofs of freedom from the world's clearance
  grid at the footprint's disk cover (``free_translation``, ``free_rotation``), and a
  cheap proof of collision (``blocked_translation``: the inscribed disk overlaps an
  obstacle). A motion neither proves is left to the models' exact ``CollisionChecker``;
- estimates of the cost to go (``estimate``): the admissible ``euclid_estimate`` and the
  coarse cost-to-go field of ``coarse_cost_to_go`` (see ``baselines.nhp``'s docstring).

>>> from baselines.planning import geometry
>>> from envs.worlds import make_world
>>> lat = Lattice(geometry(make_world("empty"), None), (9.0, 9.0, 0.0), heuristic="euclidean")
>>> lat.STEP, lat.at_goal(9.1, 9.0, 0.1), lat.at_goal(9.5, 9.0, 0.0)
((0.2, -0.2, 0.0, 0.0), True, False)
"""

from __future__ import annotations

import math
from array import array

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from envs.angles import TWO_PI, wrap_pi, wrap_pi_float
from envs.kinematics import Action, action_velocities

__all__ = ["COARSE_RES", "COARSE_HEADINGS", "COARSE_DRIFT", "COARSE_DRIFT_COST", "FAR", "Lattice",
           "euclid_estimate", "coarse_graph", "coarse_cost_to_go"]

#: Node spacing (m) of the coarse lattice behind the potential heuristic.
COARSE_RES = 0.25
#: Headings of the coarse lattice (22.5 degree steps).
COARSE_HEADINGS = 16
#: A lattice heading also translates along this many neighbouring directions each side.
COARSE_DRIFT = 1
#: Relative extra duration of a drifting lattice step (off the heading's own direction).
COARSE_DRIFT_COST = 0.75
#: The estimate of unreached coarse states: explored last, never pruned.
FAR = 1e6
# Lattice nodes this many COARSE_RES beyond the goal tolerance count as goal nodes.
_GOAL_SLACK = 0.75
# Actions from this number on are turns (a plain int: compared on the hot path).
_FIRST_TURN = int(Action.CCW)


def euclid_estimate(dx, dy, th, last, goal_th, tol_pos, tol_th, speed, turn_rate, sp):
    """Admissible cost-to-go from a pose (see ``baselines.nhp``'s docstring, ``"euclidean"``).

    ``(dx, dy)``: the goal minus the position; ``last``: the last action (-1 for none).
    """
    d = math.hypot(dx, dy) - tol_pos
    h = 0.0
    need_t = d > 0.0
    if need_t:
        h = d / speed
    need_r = False
    if tol_th is not None:
        e = abs(wrap_pi_float(th - goal_th)) - tol_th
        if e > 0.0:
            h += e / turn_rate
            need_r = True
    if need_t and need_r:
        h += sp
    elif last >= 0 and ((need_t and last >= _FIRST_TURN) or (need_r and last < _FIRST_TURN)):
        h += sp
    return h


def coarse_graph(geo, speed, turn_rate, sp):
    """The coarse lattice's graph (goal-independent, so cached on the world).

    Returns ``(graph, ok, gx, gy)``: the undirected csr graph over
    ``(mode, heading, iy, ix)`` nodes, the usable-node mask and the node coordinates.
    """
    key = ("nhp_coarse_graph", geo.footprint.key, speed, turn_rate, sp, COARSE_RES, COARSE_HEADINGS,
           COARSE_DRIFT, COARSE_DRIFT_COST)
    return geo.world.cached(key, lambda: _build_coarse_graph(geo, speed, turn_rate, sp))


def _build_coarse_graph(geo, speed, turn_rate, sp):
    xmin, ymin, xmax, ymax = geo.world.bounds
    rc, K = COARSE_RES, COARSE_HEADINGS
    ncx = int(math.floor((xmax - xmin) / rc + 1e-9)) + 1
    ncy = int(math.floor((ymax - ymin) / rc + 1e-9)) + 1
    floor = max(0.0, geo.footprint.inscribed_radius - rc / 2)

    def usable(px, py):
        # Optimistic: the nearest node's clearance must beat the inscribed radius less half
        # a coarse cell, so narrow passages stay open.
        inside = (px >= xmin) & (px <= xmax) & (py >= ymin) & (py <= ymax)
        return inside & (geo.clearance.nearest_values(px, py) > floor)

    gx, gy = np.meshgrid(xmin + rc * np.arange(ncx), ymin + rc * np.arange(ncy))
    ok = usable(gx, gy)                                    # (ncy, ncx)
    n_plane = ncx * ncy
    idx = np.arange(n_plane).reshape(ncy, ncx)
    rows, cols, ws = [], [], []
    samples = np.linspace(0.0, 1.0, 9)
    moves = []  # per direction j: the valid (src, dst) node pairs and the step's duration
    for j in range(K):
        a = TWO_PI * j / K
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
        ws.append(np.full(len(okf), (TWO_PI / K) / turn_rate))
        rows.append(k * n_plane + okf)
        cols.append((K + k) * n_plane + okf)
        ws.append(np.full(len(okf), max(sp, 1e-9)))  # an explicit zero would vanish from the matrix
    n_nodes = 2 * K * n_plane
    graph = coo_matrix((np.concatenate(ws), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n_nodes, n_nodes)).tocsr()
    return graph, ok, gx, gy


def coarse_cost_to_go(geo, goal, tol_pos, tol_th, speed, turn_rate, sp):
    """Cost-to-go of the coarse lattice, ``D[mode, k, iy, ix]`` (inf where the goal is not reached).

    At node ``(xmin + ix COARSE_RES, ymin + iy COARSE_RES)``, heading
    ``2 pi k / COARSE_HEADINGS``; ``mode`` 0: translating (or no action yet), 1: turning.
    """
    graph, ok, gx, gy = coarse_graph(geo, speed, turn_rate, sp)
    K = COARSE_HEADINGS
    ncy, ncx = ok.shape
    n_plane = ncx * ncy
    idx = np.arange(n_plane).reshape(ncy, ncx)
    # goal states: usable nodes near the goal position, headings near the goal heading
    d = np.hypot(gx - goal[0], gy - goal[1])
    near = ok & (d <= tol_pos + _GOAL_SLACK * COARSE_RES)
    if not near.any():
        near = d == d[ok].min() if ok.any() else d == d.min()
    if tol_th is None:
        ks = np.arange(K)
    else:
        ks = np.flatnonzero(np.abs(wrap_pi(TWO_PI * np.arange(K) / K - goal[2])) <= tol_th + math.pi / K)
    plane = idx[near]
    goals = np.concatenate([(m * K + k) * n_plane + plane for m in (0, 1) for k in ks])
    dist = dijkstra(graph, directed=False, indices=goals, min_only=True)
    return dist.reshape(2, K, ncy, ncx)


def _resample(D, xy_res, nx, ny):
    """``D`` (2, K, ncy, ncx) at the centres of the search's cells (2, K, ny, nx), bilinear.

    Separable interpolation matrices; unreached nodes get zero weight, so values near walls
    come from the reachable side; cells with no reached neighbour get ``FAR``.
    """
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
    return np.where(den > 1e-9, num / np.maximum(den, 1e-12), FAR)


class Lattice:
    """The search space of one NHP query (see the module docstring).

    Arguments as ``baselines.nhp.plan``'s (``geo``: the world's ``baselines.planning.Geometry``,
    ``goal``: a checked (3,) pose, ``tol``: ``(position, heading or None)``, ``weight``:
    the factor on the estimate). Attributes are plain floats, tuples indexed by action
    number (``STEP``, ``TURN``, ``IS_TURN``) and flat arrays (``field``: the cost-to-go
    at ``(mode * K + heading) * plane + iy * nx + ix``).
    """

    def __init__(self, geo, goal, xy_res=0.1, theta_res=math.radians(5), dt=0.1, speed=2.0,
                 turn_rate=math.pi / 2, switch_penalty=1.0, tol=(0.2, math.radians(15)), heuristic="potential",
                 weight=1.0):
        world = geo.world
        self.x0, self.y0, xmax, ymax = world.bounds
        self.nx = max(1, int(math.ceil((xmax - self.x0) / xy_res - 1e-9)))
        self.ny = max(1, int(math.ceil((ymax - self.y0) / xy_res - 1e-9)))
        self.nth = max(1, int(math.ceil(TWO_PI / theta_res - 1e-9)))
        self.inv_xy, self.inv_th = 1.0 / xy_res, 1.0 / theta_res
        self.plane = self.nx * self.ny
        self.n_cells = self.nth * self.plane
        self.dt, self.sp = dt, switch_penalty
        # successors, by action number
        L, dth = speed * dt, turn_rate * dt
        self.VEL = tuple(action_velocities(a, speed, turn_rate) for a in Action)
        self.STEP = tuple(v * dt for v, _ in self.VEL)
        self.TURN = tuple(om * dt for _, om in self.VEL)
        self.IS_TURN = tuple(om != 0.0 for _, om in self.VEL)
        # freedom proofs (see baselines.planning): disks of radius rho cover the footprint
        self.grid = geo.clearance
        self.discs = geo.disk_centres
        self.L = L
        self.need_t = geo.disk_radius + L / 4 + 1e-9                   # samples at 1/4 and 3/4 of each disk's path
        self.need_r = geo.disk_radius + geo.disk_reach * dth / 2 + 1e-9  # the arc's midpoint, half an arc away
        R = geo.footprint.circumscribed_radius
        self.far_t, self.far_r = R + L + 1e-9, R + 1e-9                # the footprint stays within these
        self.r_in = geo.footprint.inscribed_radius
        # the goal: an inner margin so that the env's own test (same floats, <=) agrees at the boundary
        self.goal = (float(goal[0]), float(goal[1]), float(goal[2]))
        self.tol_pos, self.tol_th = tol
        self.tol_pos_in = self.tol_pos - 1e-9
        self.tol_th_in = None if self.tol_th is None else self.tol_th - 1e-9
        self.speed, self.turn_rate = speed, turn_rate
        self.use_euclid = heuristic != "none"
        self.use_field = heuristic == "potential"
        self.weight = weight if self.use_field else 1.0
        self.xy_res = xy_res
        self.field = array("d")

    def build_field(self, geo):
        """Compute the coarse cost-to-go field of ``heuristic="potential"`` (a Dijkstra run; before searching)."""
        if self.use_field and not self.field:
            D = coarse_cost_to_go(geo, self.goal, self.tol_pos, self.tol_th, self.speed, self.turn_rate, self.sp)
            T = _resample(D, self.xy_res, self.nx, self.ny)
            self.field = array("d", T.ravel().tobytes())  # python floats on indexing, no copy loop

    def cell(self, x, y, th):
        """The cell index of a pose (positions clamped into the grid)."""
        ix = min(max(int((x - self.x0) * self.inv_xy), 0), self.nx - 1)
        iy = min(max(int((y - self.y0) * self.inv_xy), 0), self.ny - 1)
        ib = int((th + math.pi) * self.inv_th) % self.nth
        return ib * self.plane + iy * self.nx + ix

    def child_cell(self, x, y, th):
        """The cell of a successor, or -1 when it lies below the grid's lower bounds."""
        ix = int((x - self.x0) * self.inv_xy)
        iy = int((y - self.y0) * self.inv_xy)
        if ix < 0 or iy < 0:
            return -1
        nx, ny = self.nx, self.ny
        return (int((th + math.pi) * self.inv_th) % self.nth) * self.plane + \
            (iy if iy < ny else ny - 1) * nx + (ix if ix < nx else nx - 1)

    def at_goal(self, x, y, th):
        gx, gy, gth = self.goal
        if math.hypot(x - gx, y - gy) > self.tol_pos_in:
            return False
        return self.tol_th_in is None or abs(wrap_pi_float(th - gth)) <= self.tol_th_in

    def free_translation(self, x, y, c, s, sgn):
        """Proof that translating by ``sgn * L`` along heading ``(c, s)`` is free."""
        lb, need = self.grid.lower_bound, self.need_t
        ddx, ddy = sgn * self.L * c, sgn * self.L * s
        for ox, oy in self.discs:
            cx, cy = x + c * ox - s * oy, y + s * ox + c * oy
            if lb(cx + 0.25 * ddx, cy + 0.25 * ddy) <= need or lb(cx + 0.75 * ddx, cy + 0.75 * ddy) <= need:
                return False
        return True

    def free_rotation(self, x, y, thm):
        """Proof that a turn step whose midpoint heading is ``thm`` is free."""
        c, s = math.cos(thm), math.sin(thm)
        lb, need = self.grid.lower_bound, self.need_r
        for ox, oy in self.discs:
            if lb(x + c * ox - s * oy, y + s * ox + c * oy) <= need:
                return False
        return True

    def blocked_translation(self, x, y):
        """Proof that a translation ending at (x, y) collides: the inscribed disk there overlaps an obstacle."""
        return self.grid.upper_bound(x, y) < self.r_in - 1e-9

    def estimate(self, x, y, th, last, key):
        """The weighted estimate of the cost to go from a node of cell ``key`` reached by action ``last``."""
        h = 0.0
        if self.use_euclid:
            gx, gy, gth = self.goal
            h = euclid_estimate(gx - x, gy - y, th, last, gth, self.tol_pos, self.tol_th, self.speed,
                                self.turn_rate, self.sp)
        if self.use_field:
            hf = self._field_at(th, 1 if last >= _FIRST_TURN else 0, key % self.plane)
            if hf > h:
                h = hf
        return self.weight * h

    def _field_at(self, th, mode, ixy):
        """The coarse cost-to-go at a search cell: linear in heading between lattice headings."""
        K = COARSE_HEADINGS
        q = (th % TWO_PI) * (K / TWO_PI)
        k0 = int(q)
        fk = q - k0
        k0 %= K
        base = mode * K
        T, plane = self.field, self.plane
        a = T[(base + k0) * plane + ixy]
        b = T[(base + (k0 + 1) % K) * plane + ixy]
        if a >= FAR or b >= FAR:
            return a if b >= FAR else b
        return a + fk * (b - a)
