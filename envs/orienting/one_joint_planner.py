"""Short 1JOC plans under the model (``envs.orienting.one_joint``), with or without sensing.

The oracle of ``OneJointConveyor-v0`` (``baselines.one_joint`` is its face: policy, picture,
CLI). A plan is a list of joint motions ``("hold", phi)``, ``("push", phi)``, ``("drift",
None)`` that takes the part across the goal line at the goal pose ``(x, theta)`` (``theta`` up
to the part's symmetry) within the tolerance.

The building block is the *final segment*: a hold at a free catch angle ``phi*``, the push to the
fence angle that turns the part to the goal orientation, the drift. Along ``phi*`` the final
``x`` is piecewise continuous (the resting edge and the roll change at finitely many angles):
the search scans the catch range (48 angles), brackets every crossing of the goal's ``x`` where
the resting edge stays the same and bisects it, the smallest pivots first.

**From a sensed pose** (``sensing="pose"``), by growing number of motions: the final segment
from the start (3); else a first hold (on the catch grid of ``n_hold`` angles, or an angle where
the part lands flat), then after ``d`` *cycles* (a push on the grid of ``n_push`` fence angles and
a hold on the catch grid) the final segment (``2 d + 4`` motions) or a push on a 3-degree grid
and the final segment (``2 d + 5``). A cycle's resting states are kept in a beam of the 6
farthest from the joint (a catch moves the part at most ``1 / cos(catch_limit)`` farther from it,
so far goals need far rests). **Guarantee**: the plan is the shortest of these forms the beam
keeps (over all first holds); it is not a proof that no shorter plan exists over all angles.

**Without sensing** (``sensing="none"``): the part enters at an unknown orientation and an
unknown ``x`` in the entry interval. The first *orienting cycle* is a hold and the push to the
fence along the belt (``vertical_target``): after that push every pose of one class (an edge up
to the part's symmetry) has the same ``x`` (the com's distance from the resting edge, beside the
bar's line), so the position's uncertainty is gone and only the classes remain; later cycles
first turn the part away from the joint (a push on a 30-degree grid), then hold and push along
the belt again: a Goldberg-like reduction of classes by holds, each an angled push ``F_beta``.
Breadth-first over cycles, states deduplicated by their class set and side (the first path to
a class set is kept); once one class is left its *finishing plan* (the sensed-pose search from
the known ``x``, the same for every pose of the class) must take every pose of the belief to the
goal. **Guarantee**: the fewest cycles over the grids among the kept states, then the shortest
finishing plan of the forms above.

**Robustness**: every plan is first sought with margins (at most 11 motions): holds keep 3
degrees from the rolls' and edges' stability limits (no part balanced on a vertex) and their
pivots stick (each needs at most 85 % of the fence's friction; only a plan's first hold, and a
hold followed by the push along the belt, may slip: the quasi-static slip is where pymunk
parts from the model most), pushes keep
the wrench inside 80 % of the fence's friction and the pressure centre 10 % of the edge inside
it; physics reproduces such plans (``benchmarks/bench_one_joint.py``). Then without them (half a
degree from the knife edges only, at most 15 motions): the model's own plan (``plan.robust``
says which). Every plan is replayed with the whole model before it is returned.

>>> from envs.orienting.parts import PARTS
>>> from envs.orienting.one_joint import OneJointDevice, PartGeometry
>>> geom, dev = PartGeometry(PARTS["rectangle"]), OneJointDevice()
>>> p = plan(geom, dev, (2.5, 8.0, 0.4), (-2.0, 1.0), sensing="pose")
>>> p.success, [m for m, _ in p.motions][-1], len(p) >= 3
(True, 'drift', True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from envs.common.angles import TWO_PI, wrap_2pi_float, wrap_pi_float
from envs.common.checks import check_choice, check_int
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.one_joint import (
    Event,
    OneJointDevice,
    PartGeometry,
    Rest,
    at_goal,
    catch,
    drift,
    orientation_error,
    push,
    push_sense,
    rest_pose,
)
from envs.orienting.one_joint_belief import OneJointBelief

__all__ = [
    "OneJointPlan",
    "plan",
    "hold_grid",
    "push_grid",
    "play",
    "vertical_target",
    "is_vertical",
    "VERTICAL",
    "SENSING",
    "DEFAULT_TOLERANCE",
]

#: ``sensing`` choices.
SENSING = ("none", "pose")
#: The fence along the belt, pointing upstream: after a push there a class's ``x`` is known.
VERTICAL = math.pi / 2
#: The goal tolerance: 5 mm and 3 degrees.
DEFAULT_TOLERANCE = (0.005, math.radians(3.0))

_MARGIN = math.radians(3.0)
_TINY = math.radians(0.5)  # without robustness: clear of knife edges (a part balanced on a vertex)
_DEMAND = 0.85
_MU_FACTOR = 0.8
_EDGE_MARGIN = 0.1
_SCAN = 48  # scan points per catch range for the free last hold
_X_AIM = 0.25  # the final x is aimed within this share of the tolerance
_BEAM = 6  # resting states kept per cycle of a tail's search
_ROBUST_MOTIONS = 11  # the robust search looks for plans of at most this many motions
_PLAIN_MOTIONS = 15  # then the search without margins, for at most this many
_CYCLE_PUSHES = 12  # the turns that start an orienting cycle without sensing (every 30 degrees)


@dataclass
class OneJointPlan:
    """A plan: ``motions`` (``(mode, angle)``), ``success`` and ``reason``; for a sensed plan the
    model's ``events`` after each motion (``Event``), for a plan without sensing the
    ``beliefs`` after each; ``final_pose`` ``(x, theta)`` where the model says the part
    crosses the line (a sensed plan) and the goal it was made for."""

    motions: list
    success: bool
    reason: str = ""
    sensing: str = "pose"
    events: list = field(default_factory=list, repr=False)
    beliefs: list = field(default_factory=list, repr=False)
    final_pose: tuple | None = None
    goal: tuple | None = None
    robust: bool = False
    orienting: int = 0

    def __len__(self) -> int:
        return len(self.motions)


def hold_grid(dev: OneJointDevice, n_hold: int) -> list:
    """The catch-angle grid: ``n_hold`` angles across ``[-catch_limit, catch_limit]``."""
    t = np.linspace(-1.0, 1.0, n_hold) if n_hold > 1 else np.zeros(1)
    return [dev.catch_angle(float(x)) for x in t]


def vertical_target(geom: PartGeometry, rest: Rest) -> float:
    """The first angle with the bar along the belt (``pi/2`` or ``3 pi/2``) that a push from
    ``rest`` reaches: after it the part's ``x`` depends on its class only."""
    sense = push_sense(geom, rest)
    amount = (sense * (VERTICAL - rest.phi)) % math.pi
    return wrap_2pi_float(rest.phi + sense * amount)


def is_vertical(phi: float) -> bool:
    return abs(wrap_pi_float(2.0 * (phi - VERTICAL))) < 1e-9


def push_grid(n_push: int) -> list:
    """The push grid: ``n_push`` fence angles ``2 pi j / n_push``."""
    return [TWO_PI * j / n_push for j in range(n_push)]


# --------------------------------------------------------------------------- scans


def _scan(geom: PartGeometry, dev: OneJointDevice, pose, phis, margin: float):
    """The geometric hold (no slip) at many catch angles from one pose: ``ok``, resting edge,
    ``s`` and side per angle (the plain cases only; ``catch`` decides the rest)."""
    phis = np.asarray(phis, dtype=float)
    x, y, th = pose
    ct, st = math.cos(th), math.sin(th)
    w = geom.hull @ np.array([[ct, st], [-st, ct]]) + (x, y)
    c, s_ = np.cos(phis), np.sin(phis)
    sg = np.where(c > 0, 1, -1)
    nux, nuy = -sg * s_, sg * c
    jx, rf = dev.joint_x, dev.fence_radius
    h = (w[None, :, 0] - jx) * nux[:, None] + w[None, :, 1] * nuy[:, None] - rf
    i = np.argmin(h, axis=1)
    hmin = h[np.arange(len(phis)), i]
    sc = (w[i, 0] - jx + rf * sg * s_) / c
    lo_s, hi_s = -dev.half_length + margin * geom.r_max, dev.half_length - margin * geom.r_max
    ok = (hmin >= 0.0) & (sc >= lo_s) & (sc <= hi_s)
    alpha = np.arctan2(nuy, nux)
    beta = np.mod(np.pi / 2 - alpha + np.pi, TWO_PI) - np.pi
    phi0 = alpha + np.pi - th
    nl = geom.normals
    n = geom.n
    v = i.copy()  # the first contact
    ang, lens = geom.vertex_angles, geom.lengths

    def wrap(a):
        return np.mod(a + np.pi, TWO_PI) - np.pi

    def stable(k, m):
        return (wrap(nl[k] + beta - ang[k]) > m) & (wrap(ang[(k + 1) % n] - nl[k] - beta) > m)

    fwd = wrap(phi0 + beta - ang[v]) > 0
    phi_start = phi0.copy()
    if margin > 0:
        ok &= np.abs(wrap(phi0 + beta - ang[v])) >= margin
    off = np.zeros(len(phis))
    lo_off, hi_off = off.copy(), off.copy()
    done = np.zeros(len(phis), bool)
    edge = np.full(len(phis), -1)
    last = np.zeros(len(phis))
    for _ in range(n + 1):
        todo = ~done
        if not todo.any():
            break
        f = todo & fwd
        st_f = f & stable(v, 0.0)
        edge = np.where(st_f, v, edge)
        last = np.where(st_f, off, last)
        done |= st_f
        mv = f & ~st_f
        off = np.where(mv, off + lens[v], off)
        v = np.where(mv, (v + 1) % n, v)
        b = todo & ~fwd
        j = (v - 1) % n
        st_b = b & stable(j, 0.0)
        edge = np.where(st_b, j, edge)
        last = np.where(st_b, off - lens[j], last)
        done |= st_b
        mb = b & ~st_b
        off = np.where(mb, off - lens[j], off)
        v = np.where(mb, j, v)
        lo_off, hi_off = np.minimum(lo_off, off), np.maximum(hi_off, off)
    ok &= done
    e = np.where(edge >= 0, edge, 0)
    lo_off = np.minimum(lo_off, last)
    hi_off = np.maximum(hi_off, last + lens[e])
    ok &= (sc + np.minimum(sg * lo_off, sg * hi_off) >= lo_s) & (sc + np.maximum(sg * lo_off, sg * hi_off) <= hi_s)
    if margin > 0:
        ok &= stable(e, margin)
    turn = np.abs(wrap(nl[e] - phi_start)) + 0.0 * last
    return ok, edge, sc + sg * last, sg, turn


def _final_x(geom: PartGeometry, dev: OneJointDevice, phis, edge, s, sg, goal_theta: float):
    """For resting states ``(phis, sg, edge, s)``: per symmetry copy ``j`` of the goal
    orientation, the push amount that reaches it and the ``x`` the part then crosses at."""
    k = np.where(edge >= 0, edge, 0)
    c, s_ = np.cos(phis), np.sin(phis)
    e = np.roll(geom.hull, -1, axis=0) - geom.hull
    th = np.arctan2(sg * s_, sg * c) - np.arctan2(e[k, 1], e[k, 0])
    hx, hy = geom.hull[k, 0], geom.hull[k, 1]
    rf = dev.fence_radius
    px, py = s * c - rf * sg * s_, s * s_ + rf * sg * c
    cx = px - (np.cos(th) * hx - np.sin(th) * hy)
    cy = py - (np.sin(th) * hx + np.cos(th) * hy)
    eps = np.where((s + sg * 0.5 * geom.lengths[k]) * sg > 0, 1, -1)  # the push sense
    m = int(round(TWO_PI / geom.period))
    amounts, xs = [], []
    for j in range(m):
        target = goal_theta + j * geom.period
        amount = np.mod(eps * (target - th), TWO_PI)
        rot = eps * amount
        xs.append(dev.joint_x + np.cos(rot) * cx - np.sin(rot) * cy)
        amounts.append(amount)
    return np.array(amounts), np.array(xs), th


def _robust_catch(geom, dev, pose, phi, robust: bool, released=None) -> Event:
    if not robust:
        return catch(geom, dev, pose, phi, margin=_TINY, released=released)
    # robust holds stick: a slipping pivot's quasi-static slip is where physics parts from the model
    return catch(geom, dev, pose, phi, margin=_MARGIN, released=released, max_demand=_DEMAND)


def _robust_push(geom, dev, rest, phi, robust: bool) -> Event:
    if robust:
        return push(geom, dev, rest, phi, mu_factor=_MU_FACTOR, edge_margin=_EDGE_MARGIN)
    return push(geom, dev, rest, phi)


def _roots(geom, dev, pose, phis, gx, gth, margin):
    """Brackets ``(turn, phi_a, phi_b, j)`` of the final ``x`` crossing ``gx`` along ``phis`` (one
    catch range, in order), per symmetry copy ``j`` of the goal orientation, the resting edge
    the same at both ends; ``turn``: how far the part pivots at the hold."""
    ok, edge, s, sg, turn = _scan(geom, dev, pose, phis, margin)
    if not ok.any():
        return []
    _, xs, _ = _final_x(geom, dev, phis, edge, s, sg, gth)
    d = xs - gx
    out = []
    for j in range(len(xs)):
        for a in range(len(phis) - 1):
            if ok[a] and ok[a + 1] and edge[a] == edge[a + 1] and (d[j, a] == 0.0 or d[j, a] * d[j, a + 1] < 0.0):
                out.append((float(max(turn[a], turn[a + 1])), float(phis[a]), float(phis[a + 1]), j))
    return out


def _refine(geom, dev, pose, p0, p1, j, gx, gth, margin):
    """The catch angle in ``[p0, p1]`` (one lift) where the final ``x`` is ``gx``, by bisection."""

    def f(phi):
        ok, edge, s, sg, _ = _scan(geom, dev, pose, [phi], margin)
        if not ok[0]:
            return None
        return float(_final_x(geom, dev, np.array([phi]), edge, s, sg, gth)[1][j, 0] - gx)

    a, b = p0, p0 + wrap_pi_float(p1 - p0)  # one lift (the right range straddles 0)
    fa = f(a)
    if fa is None or f(b) is None:
        return None
    for _ in range(32):
        m = 0.5 * (a + b)
        fm = f(m)
        if fm is None:
            return None
        if (fm < 0) == (fa < 0):
            a, fa = m, fm
        else:
            b = m
    return wrap_2pi_float(0.5 * (a + b))


def _ranges(dev):
    t = np.linspace(-1.0, 1.0, _SCAN)
    return [np.array([dev.catch_angle(float(x)) for x in t])]


def _finish(geom, dev, pose, goal, tol, robust, grid_holds=None, grid_pushes=None, budget=12, released=None):
    """The final segment from a part drifting from ``pose``: ``([(hold, phi*), (push, phi_f),
    (drift, None)], events, final pose)`` or None. Continuous: ``phi*`` solves the goal's ``x``,
    the smallest pivots tried first. ``grid_holds``/``grid_pushes``: both on the grids (the
    env's discrete actions), the goal met within the tolerance."""
    gx, gth = goal
    margin = _MARGIN if robust else _TINY
    if grid_holds is not None:
        phis = np.asarray(grid_holds, float)
        ok, edge, s, sg, turn = _scan(geom, dev, pose, phis, margin)
        cands = []
        for j in np.flatnonzero(ok):
            rest = Rest(float(phis[j]), int(sg[j]), int(edge[j]), float(s[j]))
            for pf in grid_pushes:
                x, y, th = rest_pose(geom, dev, Rest(pf, rest.side, rest.edge, rest.s))
                if abs(x - gx) <= tol[0] and orientation_error(geom, th, gth) <= tol[1]:
                    cands.append((float(turn[j]), float(phis[j]), pf))
        for _, phi, pf in sorted(cands)[:budget]:
            got = _check_final(geom, dev, pose, phi, pf, goal, tol, robust, None, released)
            if got is not None:
                return got
        return None
    cands = []
    for phis in _ranges(dev):
        cands += _roots(geom, dev, pose, phis, gx, gth, margin)
    for _, p0, p1, j in sorted(cands)[:budget]:
        phi = _refine(geom, dev, pose, p0, p1, j, gx, gth, margin)
        if phi is not None and (got := _check_final(geom, dev, pose, phi, None, goal, tol, robust, j, released)):
            return got
    return None


def _check_final(geom, dev, pose, phi, pf, goal, tol, robust, j=None, released=None):
    """The final segment verified with the whole model: the hold (sticking when ``robust``),
    the push (``pf``, or the one to the goal's symmetry copy ``j``), the drift at the goal."""
    ev = _robust_catch(geom, dev, pose, phi, robust, released)
    if ev.kind != "rest":
        return None
    if pf is None:
        th = rest_pose(geom, dev, ev.rest)[2]
        target = goal[1] + j * geom.period
        eps = push_sense(geom, ev.rest)
        pf = wrap_2pi_float(ev.rest.phi + eps * wrap_2pi_float(eps * (target - th)))
    ep = _robust_push(geom, dev, ev.rest, pf, robust)
    if ep.kind != "rest":
        return None
    final = rest_pose(geom, dev, ep.rest)
    aim = (tol[0] * _X_AIM, tol[1] * _X_AIM) if j is not None and robust else tol
    if not at_goal(geom, final, goal, aim):
        return None
    ed = drift(geom, dev, final)
    if ed.kind != "free":
        return None
    return [("hold", float(ev.rest.phi)), ("push", float(pf)), ("drift", None)], [ev, ep, ed], final


def _chain(geom, dev, rest: Rest, goal, tol, robust, grid=None, budget=24):
    """From a part at rest: a push (to a fence angle on a 2-degree grid), then the final
    segment: ``motions`` or None. ``grid = (holds, pushes)``: every angle on the grids."""
    gx, gth = goal
    margin = _MARGIN if robust else _TINY
    if grid is not None:
        holds, pushes = grid
        for p in pushes:
            ep = _robust_push(geom, dev, rest, p, robust)
            if ep.kind != "rest":
                continue
            got = _finish(geom, dev, rest_pose(geom, dev, ep.rest), goal, tol, robust, holds, pushes, released=ep.rest)
            if got is not None:
                return [("push", float(p))] + got[0]
        return None
    cands = []
    eps = push_sense(geom, rest)
    for a in np.radians(np.arange(3.0, 358.0, 3.0)):
        r = Rest(wrap_2pi_float(rest.phi + eps * float(a)), rest.side, rest.edge, rest.s)
        pose = rest_pose(geom, dev, r)
        for phis in _ranges(dev):
            cands += [(t, r.phi, p0, p1, j, pose) for t, p0, p1, j in _roots(geom, dev, pose, phis, gx, gth, margin)]
    cands.sort(key=lambda c: c[0])
    tried = 0
    pushed = {}
    for _, p, p0, p1, j, pose in cands:
        if tried >= budget:
            break
        if p not in pushed:
            pushed[p] = _robust_push(geom, dev, rest, p, robust).kind == "rest"
        if not pushed[p]:
            continue
        tried += 1
        phi = _refine(geom, dev, pose, p0, p1, j, gx, gth, margin)
        released = Rest(p, rest.side, rest.edge, rest.s)
        if phi is not None and (got := _check_final(geom, dev, pose, phi, None, goal, tol, robust, j, released)):
            return [("push", float(p))] + got[0]
    return None


def _flat_holds(geom: PartGeometry, dev: OneJointDevice, theta: float) -> list:
    """The catch angles at which a part at orientation ``theta`` lands flat on an edge (no
    pivot), in either range."""
    out = []
    for nk in geom._nrm_list:
        phi = theta + nk + math.pi / 2  # the edge's outward normal (theta + nk) along -n_up
        if abs(wrap_pi_float(phi)) <= dev.catch_limit:
            out.append(wrap_2pi_float(phi))
    return out


def _anchors(geom, dev, pose, holds, robust, released=None, flats=True):
    """Holds from ``pose`` (the grid's, and the flat-landing angles with ``flats``): ``(motions,
    rest)``."""
    out = []
    for h in list(holds) + (_flat_holds(geom, dev, pose[2]) if flats else []):
        if released is not None and abs(wrap_pi_float(h - released.phi)) < 1e-9:
            continue
        ev = _robust_catch(geom, dev, pose, h, robust, released)
        if ev.kind == "rest":
            out.append(([("hold", float(h))], ev.rest))
    return out


def _verify(geom, dev, start, motions, goal, tol, robust, start_rest=None, soft_first=False, first_margin=_MARGIN):
    """Replay ``motions`` with the whole model (holds sticking when ``robust``, except one
    followed by a push along the belt, and the first with ``soft_first``): the events, or None
    where the plan fails."""
    events, rest, pose = [], start_rest, start
    for i, (mode, angle) in enumerate(motions):
        if mode == "hold":
            soft = (i == 0 and soft_first) or (
                i + 1 < len(motions) and motions[i + 1][0] == "push" and is_vertical(motions[i + 1][1])
            )
            if soft and robust:
                ev = catch(geom, dev, pose, angle, margin=first_margin if i == 0 else _MARGIN, released=rest)
            else:
                ev = _robust_catch(geom, dev, pose, angle, robust, rest)
        elif mode == "push":
            ev = _robust_push(geom, dev, rest, angle, robust)
        else:
            ev = drift(geom, dev, pose)
            if ev.kind != "free" or not at_goal(geom, ev.pose, goal, tol):
                return None
            events.append(ev)
            return events
        if ev.kind != "rest":
            return None
        events.append(ev)
        rest = ev.rest
        pose = rest_pose(geom, dev, rest)
    return None


# --------------------------------------------------------------------------- the searches


def plan(
    geom: PartGeometry,
    dev: OneJointDevice,
    start,
    goal,
    tolerance=DEFAULT_TOLERANCE,
    sensing: str = "pose",
    n_hold: int = 8,
    n_push: int = 24,
    max_motions: int = MAX_PUSHES,
    robust: bool = True,
    discrete: bool = False,
) -> OneJointPlan:
    """The shortest plan (see the module docstring). ``start``: the part's pose ``(x, y,
    theta)`` upstream (``sensing="pose"``; ignored without sensing, where the part is anywhere
    in ``dev.entry``); ``goal``: ``(x, theta)``; ``discrete``: every motion on the grids (the
    env's discrete actions), the goal met within ``tolerance``."""
    sensing = check_choice(sensing, "sensing", SENSING)
    n_hold = check_int(n_hold, "n_hold", minimum=1)
    n_push = check_int(n_push, "n_push", minimum=4)
    max_motions = check_int(max_motions, "max_motions", minimum=2)
    goal = (float(goal[0]), float(goal[1]))
    holds, pushes = hold_grid(dev, n_hold), push_grid(n_push)
    finals = (holds, pushes) if discrete else (None, None)
    tiers = (
        [(True, min(max_motions, _ROBUST_MOTIONS)), (False, min(max_motions, _PLAIN_MOTIONS))]
        if robust
        else [(False, min(max_motions, _PLAIN_MOTIONS))]
    )
    out = None
    for rob, most in tiers:
        if sensing == "pose":
            out = _plan_pose(
                geom, dev, tuple(float(p) for p in start), goal, tolerance, holds, pushes, most, rob, finals
            )
        else:
            out = _plan_none(geom, dev, goal, tolerance, holds, pushes, most, rob, finals)
        if out.success:
            out.robust = rob
            return out
    return out


class _Tail:
    """The tail of a plan from a part at rest with a known pose, by levels of *cycles* (a push
    on the grid and a hold on the grid, sticking), ``beam`` resting states per level, those
    farthest from the joint (a part reaches farther goals from farther out: each catch moves it
    at most ``1 / cos(catch_limit)`` farther). ``at(d, chain)``: the final segment after ``d``
    cycles (``2 d + 3`` motions), or a push and the final segment (``2 d + 4``)."""

    def __init__(self, ctx, rest: Rest, beam: int = _BEAM):
        self.ctx, self.beam = ctx, beam
        self.levels = [[([], rest)]]

    def _level(self, d: int) -> list:
        geom, dev, _, _, robust, holds, pushes, _ = self.ctx
        margin = _MARGIN if robust else _TINY
        hold_arr = np.asarray(holds, float)
        while len(self.levels) <= d:
            kids = {}
            for m, r in self.levels[-1]:
                for p in pushes:
                    ep = _robust_push(geom, dev, r, p, robust)
                    if ep.kind != "rest":
                        continue
                    pose = rest_pose(geom, dev, ep.rest)
                    ok = _scan(geom, dev, pose, hold_arr, margin)[0]
                    for k in np.flatnonzero(ok):
                        ev = _robust_catch(geom, dev, pose, float(hold_arr[k]), robust, ep.rest)
                        if ev.kind != "rest":
                            continue
                        x, y, _ = rest_pose(geom, dev, ev.rest)
                        key = (geom.canonical(ev.rest.edge), round(ev.rest.s, 3))
                        rho = math.hypot(x - dev.joint_x, y)
                        if key not in kids or kids[key][0] < rho:
                            kids[key] = (rho, m + [("push", float(p)), ("hold", float(hold_arr[k]))], ev.rest)
            self.levels.append([(m, r) for _, m, r in sorted(kids.values(), key=lambda c: -c[0])[: self.beam]])
        return self.levels[d]

    def at(self, d: int, chain: bool):
        geom, dev, goal, tol, robust, _, _, grid = self.ctx
        finals = grid if grid is not None else (None, None)
        for m, r in self._level(d):
            if chain:
                t = _chain(geom, dev, r, goal, tol, robust, grid)
                if t is not None:
                    return m + t
            else:
                got = _finish(geom, dev, rest_pose(geom, dev, r), goal, tol, robust, *finals, released=r)
                if got is not None:
                    return m + got[0]
        return None


def _deepening(tails, start_len: int, max_motions: int, accept):
    """``tails``: ``(prefix motions, _Tail)``; plans by growing length from ``start_len`` (the
    prefix's length plus ``2 d + 3`` or ``2 d + 4``); the first that ``accept`` takes."""
    for total in range(start_len, max_motions + 1):
        for prefix, tail in tails:
            extra = total - len(prefix) - 3
            if extra < 0:
                continue
            d, chain = divmod(extra, 2)
            m = tail.at(d, bool(chain))
            if m is not None and (p := accept(prefix + m)) is not None:
                return p
    return None


class _Finishers:
    """The finishing plans from the part turned along the belt (``is_vertical``): per class
    ``(edge, side)`` the part's ``x`` is known there whatever its position along the fence, so
    its finishing plan (``_search_from_rest`` after a first, sticking hold) depends on the class
    only; found once and kept (``None``: none within the motions left)."""

    def __init__(self, geom, dev, goal, tol, holds, pushes, robust, grid, max_motions):
        self.geom, self.dev, self.goal, self.tol = geom, dev, goal, tol
        self.holds, self.pushes, self.robust, self.grid = holds, pushes, robust, grid
        self.max_motions = max_motions
        self.table = {}

    def get(self, rest: Rest):
        key = (self.geom.canonical(rest.edge), rest.side)
        if key not in self.table:
            self.table[key] = self._search(rest)
        return self.table[key]

    def _search(self, rest: Rest):
        geom, dev, robust = self.geom, self.dev, self.robust
        pose = rest_pose(geom, dev, rest)
        finals = self.grid if self.grid is not None else (None, None)
        got = _finish(geom, dev, pose, self.goal, self.tol, robust, *finals, released=rest)
        if got is not None:
            return got[0]
        ctx = (geom, dev, self.goal, self.tol, robust, self.holds, self.pushes, self.grid)
        anchors = _anchors(geom, dev, pose, self.holds, robust, rest, flats=self.grid is None)
        tails = [(m, _Tail(ctx, r)) for m, r in anchors]
        return _deepening(tails, 4, self.max_motions, lambda m: m)


_FINISHERS: dict = {}


def _finishers(geom, dev, goal, tol, holds, pushes, robust, grid, max_motions) -> _Finishers:
    key = (
        id(geom),
        dev,
        goal,
        tuple(tol),
        tuple(holds),
        tuple(pushes),
        robust,
        None if grid is None else (tuple(grid[0]), tuple(grid[1])),
        max_motions,
    )
    f = _FINISHERS.get(key)
    if f is None or f.geom is not geom:
        if len(_FINISHERS) > 64:
            _FINISHERS.clear()
        f = _FINISHERS[key] = _Finishers(geom, dev, goal, tol, holds, pushes, robust, grid, max_motions)
    return f


def _plan_pose(geom, dev, start, goal, tol, holds, pushes, max_motions, robust, finals):
    """From the sensed start: the final segment directly (3 motions), else a first hold (the
    grid's and the flat-landing angles; its pivot may slip: the model's slip is predicted) and
    a ``_Tail``, by growing length over all first holds (sticking ones first); each plan is
    replayed with the whole model before it is returned."""
    grid = finals if finals[0] is not None else None

    def accept(motions):
        if len(motions) > max_motions:
            return None
        events = _verify(geom, dev, start, motions, goal, tol, robust, soft_first=True)
        if events is None and robust:  # the first hold may be one without a margin
            events = _verify(geom, dev, start, motions, goal, tol, robust, soft_first=True, first_margin=0.0)
        if events is None:
            return None
        fp = events[-1].pose
        return OneJointPlan(motions, True, "", "pose", events, [], (fp[0], fp[2]), goal)

    got = _finish(geom, dev, start, goal, tol, robust, *finals)
    if got is not None and (p := accept(got[0])) is not None:
        return p
    firsts = []
    for margin in (_MARGIN, 0.0) if robust else (_TINY, 0.0):
        # a start balanced on a vertex (the belt's push through the com and the first contact)
        # has no hold with a margin: the model's own choice of side is then taken
        for h in list(holds) + (_flat_holds(geom, dev, start[2]) if grid is None else []):
            ev = catch(geom, dev, start, h, margin=margin)
            if ev.kind == "rest":
                firsts.append((ev.demand > _DEMAND, ev.demand, float(h), ev.rest))
        if firsts:
            break
    firsts.sort(key=lambda f: f[:2])
    ctx = (geom, dev, goal, tol, robust, holds, pushes, grid)
    tails = [([("hold", h)], _Tail(ctx, r)) for _, _, h, r in firsts]
    p = _deepening(tails, 4, max_motions, accept)
    if p is not None:
        return p
    why = f"no plan of at most {max_motions} motions of the planner's forms reaches the goal"
    return OneJointPlan([], False, why, "pose", goal=goal)


def _belief_cycle(geom, dev, belief: OneJointBelief, h: float, robust: bool):
    """A hold at ``h`` then a push to ``VERTICAL`` for every pose of ``belief`` (robustly
    feasible for all of them), or None."""
    if not belief.is_prior:
        for _, r in belief.rests("ends"):  # every pose must come to rest
            ev = catch(geom, dev, rest_pose(geom, dev, r), h, margin=_MARGIN if robust else _TINY, released=r)
            if ev.kind != "rest":
                return None
    b1 = belief.hold(geom, dev, h)
    if not b1.sets or not _on_fence(geom, dev, b1, robust):
        return None
    targets = {vertical_target(geom, r) for _, r in b1.rests("three")}
    if len(targets) != 1:  # the poses would turn different ways
        return None
    v = targets.pop()
    for _, r in b1.rests("three"):
        ep = _robust_push(geom, dev, r, v, robust)
        if ep.kind != "rest":
            return None
    return b1, b1.push(v), v


def _on_fence(geom, dev, belief: OneJointBelief, robust: bool) -> bool:
    """Every pose's resting edge lies on the fence (``5 %`` of ``r_max`` inside its ends when robust)."""
    m = 0.05 * geom.r_max if robust else 0.0
    for p in belief.sets:
        for s in (p.lo, p.hi):
            a, b = sorted((s, s + belief.side * float(geom.lengths[p.edge])))
            if a < -dev.half_length + m or b > dev.half_length - m:
                return False
    return True


def _plan_none(geom, dev, goal, tol, holds, pushes, max_motions, robust, finals):
    """Cycles (a hold, the push upstream) by breadth, from the prior, until one class is left
    whose finishing plan works from every pose of the belief."""
    grid = finals if finals[0] is not None else None
    fin = _finishers(geom, dev, goal, tol, holds, pushes, robust, grid, max_motions)
    level = [(OneJointBelief.prior(dev), [], [])]
    seen = set()
    turns = push_grid(_CYCLE_PUSHES)
    while level and len(level[0][1]) + 5 <= max_motions:
        nxt, done = [], []
        for belief, motions, beliefs in level:
            # after the first hold a cycle first turns the part away from the joint's line
            starts = [(belief, [], [])]
            if not belief.is_prior:
                starts = []
                for p in turns:
                    if abs(wrap_pi_float(p - belief.phi)) < 1e-9:
                        continue
                    ok = all(_robust_push(geom, dev, r, p, robust).kind == "rest" for _, r in belief.rests("three"))
                    if ok:
                        b0 = belief.push(p)
                        starts.append((b0, [("push", float(p))], [b0]))
            for b0, m0, bl0 in starts:
                for h in holds:
                    if not b0.is_prior and abs(wrap_pi_float(h - b0.phi)) < 1e-9:
                        continue
                    got = _belief_cycle(geom, dev, b0, h, robust)
                    if got is None:
                        continue
                    b1, b2, v = got
                    key = (b2.side, tuple(sorted({p.edge for p in b2.sets})))
                    if key in seen:
                        continue
                    seen.add(key)
                    m2 = motions + m0 + [("hold", float(h)), ("push", v)]
                    if len(m2) > max_motions:
                        continue
                    if b2.n_classes() == 1:
                        tail = fin.get(b2.rests("ends")[0][1])
                        if tail is not None and len(m2) + len(tail) <= max_motions:
                            bl = _replay_belief(geom, dev, b2, tail, goal, tol, robust)
                            if bl is not None:
                                done.append((len(m2) + len(tail), m2 + tail, beliefs + bl0 + [b1, b2] + bl, len(m2)))
                                continue
                    nxt.append((b2, m2, beliefs + bl0 + [b1, b2]))
        if done:
            _, motions, beliefs, orienting = min(done, key=lambda d: d[0])
            return OneJointPlan(motions, True, "", "none", [], beliefs, None, goal, orienting=orienting)
        level = nxt
    why = f"no plan of at most {max_motions} motions orients and positions the part without sensing"
    return OneJointPlan([], False, why, "none", goal=goal)


def _replay_belief(geom, dev, belief: OneJointBelief, tail, goal, tol, robust):
    """The finishing ``tail`` from every end of the belief's sets (each must reach the goal):
    the beliefs after each motion, or None."""
    for _, r in belief.rests("ends"):
        start = rest_pose(geom, dev, r)
        if _verify(geom, dev, start, tail, goal, tol, robust, start_rest=r) is None:
            return None
    out, b = [], belief
    for mode, angle in tail:
        if mode == "hold":
            b = b.hold(geom, dev, angle)
        elif mode == "push":
            b = b.push(angle)
        out.append(b)
    return out


# --------------------------------------------------------------------------- playing a plan


def play(geom: PartGeometry, dev: OneJointDevice, start, motions) -> list:
    """The model's events along ``motions`` from the pose ``start`` (stops at the first that
    is not a rest)."""
    out, rest, pose = [], None, tuple(start)
    for mode, angle in motions:
        if mode == "hold":
            ev = catch(geom, dev, pose, angle, released=rest)
        elif mode == "push":
            ev = push(geom, dev, rest, angle)
            if ev.kind == "free":
                out.append(ev)
                continue
        else:
            ev = drift(geom, dev, pose)
        out.append(ev)
        if ev.kind != "rest":
            break
        rest = ev.rest
        pose = rest_pose(geom, dev, rest)
    return out
