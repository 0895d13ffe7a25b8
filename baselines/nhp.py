"""NHP: the nonholonomic planner, a best-first search over the unicycle's discrete actions.

The lecture's nonholonomic planner (after Barraquand and Latombe 1993): from the start
pose, expand a search tree whose edges hold one discrete action (``envs.kinematics.Action``:
FWD, REV, CCW, CW) for ``dt``; a child is kept when its motion is collision-free (continuous: the
footprint touches nothing anywhere along the motion) and its cell of the
``xy_res x xy_res x theta_res`` grid over Cspace has not been expanded yet. Each node keeps
its exact pose, so a plan replays in ``NHUnicycle-v0``. The discrete actions are pure
translations or pure rotations, for which ``envs.kinematics.integrate``'s exact arc reduces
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

The lattice (cells, successors, collision look-ups, estimates) is ``baselines.nhp_lattice``;
this module holds the search loop, which only pushes, pops and books nodes.

>>> from envs.worlds import make_world
>>> r = plan(make_world("maze"), (1, 1, 0), (9, 9, 0))
>>> r.success, round(r.cost, 2), len(r.actions)
(True, 15.7, 97)
"""

from __future__ import annotations

import heapq
import math
import time

import numpy as np

from envs.angles import wrap_pi_float
from envs.checks import check_positive
from envs.kinematics import Action

from .nhp_lattice import COARSE_DRIFT, COARSE_DRIFT_COST, COARSE_HEADINGS, COARSE_RES, Lattice
from .planning import Budget, PlanResult, check_plan_args, geometry, plan_cost, start_and_goal
from .visibility import VisibilityGraph

__all__ = ["HEURISTICS", "POTENTIAL_WEIGHT", "COARSE_RES", "COARSE_HEADINGS", "COARSE_DRIFT", "COARSE_DRIFT_COST",
           "plan", "NHPPolicy"]

HEURISTICS = ("none", "euclidean", "potential")
#: Weight on the cost-to-go field of ``heuristic="potential"`` (1: plain A* order).
POTENTIAL_WEIGHT = 1.2
# lazy-check states of a node: its motion is proven free, waits for the exact check, collides
_FREE, _PENDING, _COLLIDES = 0, 1, 2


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
    world, xy_res, dt, speed, turn_rate, sp, tol, max_expansions, time_limit = check_plan_args(
        world, xy_res, dt, speed, turn_rate, switch_penalty, goal_tolerance, max_expansions, time_limit)
    theta_res = check_positive(theta_res, "theta_res")
    if not isinstance(heuristic, str) or heuristic not in HEURISTICS:
        raise ValueError(f"heuristic: must be one of {HEURISTICS}, got {heuristic!r}")
    geo = geometry(world, footprint)
    start, goal = start_and_goal(geo, start, goal, tol[1])

    def result(success, actions, poses, expansions, reason="", **info):
        cost = plan_cost(actions, dt, sp) if success else math.inf
        return PlanResult(success, actions, poses, cost, expansions, time.perf_counter() - t0, reason, info)

    lattice = Lattice(geo, goal, xy_res=xy_res, theta_res=theta_res, dt=dt, speed=speed, turn_rate=turn_rate,
                      switch_penalty=sp, tol=tol, heuristic=heuristic, weight=POTENTIAL_WEIGHT)
    if lattice.at_goal(*start):
        return result(True, [], start[None], 0)
    # A goal the footprint's inscribed disk cannot reach is unreachable (the visibility graph
    # is built on a superset of the disk's free space, so "disconnected" is a proof).
    r_in = geo.footprint.inscribed_radius
    try:
        bound, _ = world.cached(("visibility", r_in), lambda: VisibilityGraph(world, r_in)).shortest_path(
            start[:2], goal[:2])
    except ValueError:
        bound = 0.0
    if bound == math.inf:
        return result(False, [], np.zeros((0, 3)), 0,
                      "goal unreachable: no path exists even for the footprint's inscribed disk")
    lattice.build_field(geo)
    found, nodes, budget, exact_checks = _search(lattice, geo.checker, start, Budget(max_expansions, time_limit, t0))
    info = {"exact_checks": exact_checks, "generated": len(nodes[0]), "lower_bound_m": bound}
    if found < 0:
        reason = budget.reason or "open list exhausted: the goal is unreachable at this resolution"
        return result(False, [], np.zeros((0, 3)), budget.expansions, reason, **info)
    X, Y, TH, PAR, ACT = nodes
    actions, poses = [], []
    n = found
    while n >= 0:
        poses.append((X[n], Y[n], TH[n]))
        if PAR[n] >= 0:
            actions.append(ACT[n])
        n = PAR[n]
    return result(True, actions[::-1], poses[::-1], budget.expansions, **info)


def _search(lat: Lattice, checker, start, budget: Budget):
    """Best-first search over ``lat`` from ``start``: (goal node or -1, node lists, budget, exact checks).

    Nodes live in parallel lists (pose, parent, action, cost so far, lazy-check state); the
    open list is a binary heap of ``(f, tie, node)``. A child whose motion no cheap proof
    settles is pushed as pending and checked exactly when popped, together with every
    other pending motion of its action (the models' batched check costs a fraction of a
    single call per motion).
    """
    X, Y, TH, PAR, ACT, G, LAZY = [], [], [], [], [], [], []
    closed = bytearray(lat.n_cells)
    best = {}
    heap = []
    push, pop = heapq.heappush, heapq.heappop
    STEP, TURN, IS_TURN, VEL = lat.STEP, lat.TURN, lat.IS_TURN, lat.VEL
    n_actions = len(STEP)
    dt, sp = lat.dt, lat.sp
    lb = lat.grid.lower_bound
    far_t, far_r = lat.far_t, lat.far_r
    estimate, at_goal = lat.estimate, lat.at_goal
    informed = lat.use_euclid  # uniform-cost order: no estimate to compute
    # the cell arithmetic of Lattice.child_cell, inline: it runs for every child
    x0, y0, inv_xy, inv_th, nth, plane, nx, ny = lat.x0, lat.y0, lat.inv_xy, lat.inv_th, lat.nth, lat.plane, \
        lat.nx, lat.ny
    pi = math.pi
    free_translation, free_rotation, blocked_translation = lat.free_translation, lat.free_rotation, \
        lat.blocked_translation
    k0 = lat.cell(*start)
    X.append(float(start[0])); Y.append(float(start[1])); TH.append(float(start[2]))
    PAR.append(-1); ACT.append(-1); G.append(0.0); LAZY.append(_FREE)
    pending = [[] for _ in range(n_actions)]
    heap.append((estimate(X[0], Y[0], TH[0], -1, k0), 0, 0))
    best[k0] = 0.0
    keys = [k0]
    exact_checks = 0
    tie = 1
    found = -1
    while heap:
        _, _, n = pop(heap)
        key = keys[n]
        if closed[key]:
            continue
        if LAZY[n]:
            if LAZY[n] == _PENDING:
                batch = [m for m in pending[ACT[n]] if LAZY[m] == _PENDING and not closed[keys[m]]]
                pending[ACT[n]] = []
                if n not in batch:
                    batch.append(n)
                v, om = VEL[ACT[n]]
                if len(batch) < 4:  # a batched call has a fixed cost of a few single ones
                    batch = [n]
                    ok = [checker.motion_free((X[PAR[n]], Y[PAR[n]], TH[PAR[n]]), v, om, dt)]
                else:
                    parents = [PAR[m] for m in batch]
                    ok = checker.motions_free(np.array([(X[p], Y[p], TH[p]) for p in parents]), v, om,
                                              dt).tolist()
                exact_checks += len(batch)
                for m, free in zip(batch, ok):
                    LAZY[m] = _FREE if free else _COLLIDES
            if LAZY[n] == _COLLIDES:
                continue
        closed[key] = 1
        x, y, th, g, last = X[n], Y[n], TH[n], G[n], ACT[n]
        if at_goal(x, y, th):
            found = n
            break
        if budget.spent():
            break
        c, s = math.cos(th), math.sin(th)
        # One look-up settles most motions far from everything: the footprint stays within
        # R of (x, y) while turning and within R + L while translating.
        cl0 = lb(x, y)
        all_free, turns_free = cl0 > far_t, cl0 > far_r
        for a in range(n_actions):
            if IS_TURN[a]:
                nx_, ny_, nth_ = x, y, wrap_pi_float(th + TURN[a])
            else:
                nx_, ny_, nth_ = x + STEP[a] * c, y + STEP[a] * s, th
            ix = int((nx_ - x0) * inv_xy)
            iy = int((ny_ - y0) * inv_xy)
            if ix < 0 or iy < 0:
                continue
            key2 = (int((nth_ + pi) * inv_th) % nth) * plane + (iy if iy < ny else ny - 1) * nx + \
                (ix if ix < nx else nx - 1)
            if closed[key2]:
                continue
            g2 = g + dt + (sp if (last >= 0 and a != last) else 0.0)
            if g2 >= best.get(key2, math.inf):
                continue
            if IS_TURN[a]:
                sure = turns_free or free_rotation(x, y, th + TURN[a] / 2)
            else:
                sure = all_free or free_translation(x, y, c, s, 1.0 if STEP[a] > 0 else -1.0)
                if not sure and blocked_translation(nx_, ny_):
                    continue
            if sure:
                best[key2] = g2  # lazily checked nodes do not block cheaper ones
            X.append(nx_); Y.append(ny_); TH.append(nth_)
            PAR.append(n); ACT.append(a); G.append(g2); LAZY.append(_FREE if sure else _PENDING)
            if not sure:
                pending[a].append(len(X) - 1)
            keys.append(key2)
            push(heap, (g2 + estimate(nx_, ny_, nth_, a, key2) if informed else g2, tie, len(X) - 1))
            tie += 1
    return found, (X, Y, TH, PAR, ACT), budget, exact_checks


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

    #: The planner called as ``planner(world, pose, goal, **kwargs)``; a subclass for another
    #: planner with the same signature only sets this.
    planner = staticmethod(plan)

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
            self.last_result = self.planner(u.world, pose, goal, **kwargs)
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
                   abs(wrap_pi_float(float(pose[2] - self._poses[self._i, 2]))) < 1e-6)
        if not on_plan:
            self._plan(pose, goal)
        if not self._actions:
            return int(Action.CCW)
        a = self._actions[self._i]
        self._i += 1
        return int(a)

    def predict(self, obs=None, state=None, episode_start=None, deterministic=True):
        if episode_start is not None and np.any(episode_start):
            self._actions, self._i = [], 0
        return self.act(obs, None), None
