"""The 1JOC, "one joint over conveyor": a fence turning about one fixed vertical axis over a belt.

Akella, Huang, Lynch and Mason, "Parts feeding on a conveyor with a one joint robot",
*Algorithmica* 26 (2000) (WAFR 1996; Akella's thesis CMU-RI-TR-96-38). A belt runs at constant
speed; one fence turns about a fixed joint above it. By alternately pushing the part with the
fence and letting it drift on the belt, the one joint controls all three planar freedoms of
the part: it takes a polygonal part from any initial pose upstream to a goal pose, position and
orientation, at a line downstream. This module is the model (OneJointConveyor-v0, the planner
``envs.orienting.one_joint_planner`` and the oracle ``baselines.one_joint`` read it).

What the paper states and this module takes from it: the device (one revolute joint above a
belt of constant speed, a flat fence), the alternation of pushes and drifts, the goal as a pose
``(x, theta)`` at which the part crosses a line downstream, a planner from a sensed pose and a
variation without sensing. What is derived here from the same quasi-static mechanics (uniform
pressure, Coulomb friction on the belt and at the fence, the part's inertia neglected), as the
paper's own equations could not be consulted: the three primitives below, their conditions,
and the fence as a bar through the joint (a part that drifts past the joint's line is caught
on the bar's other half).

The frame. The belt moves along world ``-y`` at ``belt_speed``, across ``x`` in
``[-belt_width / 2, belt_width / 2]``; the joint ``J`` is at ``(joint_x, 0)``. The fence is a
bar of half thickness ``fence_radius`` and length ``fence_length`` with the joint at its middle;
``phi`` is the direction of ``u = (cos phi, sin phi)`` along it, ``s`` the signed distance from
the joint along ``u``. A part at rest against the fence lies on one face: ``side = +1`` on the
side of ``u_perp = (-sin phi, cos phi)``, ``-1`` on the other; its hull edge ``edge`` (``h_k ->
h_k+1`` about the com, CCW) lies flush on that face with vertex ``h_k`` at ``s`` (``Rest``). The
uniform pressure is discretised by the 16 support points of ``envs.orienting.friction_support``
(the simulator's: the model and physics then share the friction's discretisation).

The primitives (one joint motion each):

- **hold** ``phi``: the joint turns to ``phi`` (away from a part it held, which it releases) and
  holds there; the part drifts on the belt into the fence. ``phi`` is a *catch angle*: the
  fence's upstream normal inside the friction cone about the belt's motion relative to it
  (``|phi| <= atan(mu_fence) - catch_margin``). Relative to the fence the belt carries the part
  along ``+y`` (Galilean: the fence is a pusher moving along ``+y`` on a still table, at angle
  ``psi`` from its inward normal ``n``), inside the friction cone, so the part turns as under a
  push whose force is ``n`` turned by ``beta = psi`` (the angled push of
  ``envs.orienting.transfer.push_function``; Mason's voting theorem; Lynch and Mason 1996). The
  first vertex to touch pivots and the part rolls over its hull's vertices until an edge
  stable under ``beta`` lies flush (the force line through the com meets it); the fence then
  holds it at rest while the belt slides beneath it (jamming; Peshkin and Sanderson 1988). Where
  each pivot lands along the fence is the quasi-static pivot's (``pivot_slide``): the pivot
  sticks while the contact force it needs lies inside the friction cone, else slips along the
  fence with the force on the cone's edge.
- **push** ``phi``: the joint turns to ``phi`` in the sense that presses the fence into the part
  (counter-clockwise when ``side * s > 0`` at the contact's middle, ``push_sense``), at
  ``turn_rate``; the part turns with the fence about the joint, its pose relative to the fence
  fixed, while the push is *stable* (Lynch and Mason, "Stable pushing", IJRR 1996, with the
  belt): relative to the belt the part turns about ``C = J - (v / omega) x_hat``, the belt's
  friction opposes that motion point by point, and the fence must supply the opposite wrench
  through its line contact (a positive normal force, ``|tangential| <= mu_fence * normal``, the
  centre of normal pressure inside the edge). Checked every degree of the turn; turning slowly
  it is the jam condition of a hold.
- **drift**: the joint turns away and the part drifts with the belt, unchanged, across the goal
  line, where its pose ``(x, theta)`` is read.

*Fumbles*, motions the model cannot follow: a hold whose fence would cut the part or sweep
through it on its way, whose end meets the part before its face does, or off whose end the part
rolls; a push that slips or carries the part off the belt; a drift into the joint's hub. A part
that a hold's fence does not meet at all drifts past it to the goal line (a *miss*).

>>> from envs.orienting.parts import PARTS
>>> geom, dev = PartGeometry(PARTS["rectangle"]), OneJointDevice()
>>> ev = catch(geom, dev, (2.5, 8.0, 0.3), 0.0)      # a hold at 0: the bar across the belt
>>> ev.kind, ev.rest.side, round(rest_pose(geom, dev, ev.rest)[2], 6)   # at rest on a long edge
('rest', 1, 0.0)
>>> push(geom, dev, ev.rest, math.pi / 2).kind       # turned upstream with the fence
'rest'
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from shapely.geometry import Polygon

from envs.common.angles import TWO_PI, wrap_2pi_float, wrap_pi_float
from envs.common.checks import check_positive
from envs.common.geometry import convex_hull
from envs.orienting.friction_support import support_points
from envs.orienting.parts import validate_part
from envs.orienting.transfer import push_function

__all__ = [
    "OneJointDevice",
    "PartGeometry",
    "Rest",
    "Event",
    "catch",
    "settle",
    "swing_clear",
    "push_sense",
    "catch_frame",
    "pivot_slide",
    "push",
    "push_amount",
    "push_stability",
    "rest_pose",
    "drift",
    "hull_at",
    "at_goal",
    "orientation_error",
    "MODES",
]

#: The joint's motions.
MODES = ("hold", "push", "drift")
# friction support points of the model's uniform pressure
_N_SUPPORT = 16
# a push is checked at least every this many radians of the turn
_PUSH_STEP = math.radians(1.0)


@dataclass(frozen=True)
class OneJointDevice:
    """The belt, the joint and the fence (lengths in the part's units, read as metres).

    Attributes:
        fence_length: the bar's length, the joint at its middle (> 0).
        belt_width: the belt spans ``x`` in ``[-belt_width / 2, belt_width / 2]`` (> 0).
        joint_x: the joint's ``x`` (on the belt); its ``y`` is 0.
        mu_fence: part-fence friction (> 0: a frictionless fence cannot hold a part).
        belt_speed: m/s (> 0).
        turn_rate: the joint's rate during a push, rad/s (> 0).
        fence_radius: the fence plate's half thickness (>= 0).
        catch_margin: catch angles stay this far (radians) inside the friction limit ``atan(mu_fence)``.
        entry: the interval of ``x`` in which parts enter upstream (``sensing="none"``: unknown in it).
        entry_y: where parts enter (above the fence's reach); the goal line is at ``-entry_y``.
    """

    fence_length: float = 12.0
    belt_width: float = 14.0
    joint_x: float = 0.0
    mu_fence: float = 1.0
    belt_speed: float = 0.02
    turn_rate: float = 0.02
    fence_radius: float = 0.01
    catch_margin: float = math.radians(2.0)
    entry: tuple = (2.0, 3.0)
    entry_y: float = 8.0

    def __post_init__(self):
        for name in ("fence_length", "belt_width", "mu_fence", "belt_speed", "turn_rate", "entry_y"):
            check_positive(getattr(self, name), name)
        check_positive(self.fence_radius, "fence_radius", allow_zero=True)
        check_positive(self.catch_margin, "catch_margin", allow_zero=True)
        if not (isinstance(self.joint_x, (int, float)) and math.isfinite(self.joint_x)):
            raise ValueError(f"joint_x: expected a finite number, got {self.joint_x!r}")
        if abs(self.joint_x) >= self.belt_width / 2:
            raise ValueError(f"joint_x: must lie on the belt (|joint_x| < belt_width / 2), got {self.joint_x!r}")
        if self.catch_margin >= math.atan(self.mu_fence):
            raise ValueError(
                f"mu_fence: {self.mu_fence!r} leaves no catch angle (atan(mu_fence) <= catch_margin "
                f"= {self.catch_margin!r})"
            )
        try:
            lo, hi = (float(x) for x in self.entry)
        except (TypeError, ValueError):
            raise ValueError(f"entry: expected an interval (lo, hi) of x, got {self.entry!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"entry: expected finite lo <= hi, got {self.entry!r}")
        if not (-self.belt_width / 2 < lo and hi < self.belt_width / 2):
            raise ValueError(f"entry: must lie on the belt, got {self.entry!r}")
        object.__setattr__(self, "entry", (lo, hi))

    @property
    def catch_limit(self) -> float:
        """The largest ``|tan|``-angle of a catch: ``atan(mu_fence) - catch_margin``."""
        return math.atan(self.mu_fence) - self.catch_margin

    @property
    def lever(self) -> float:
        """``belt_speed / turn_rate``: how far from the joint the belt-frame centre of a push lies."""
        return self.belt_speed / self.turn_rate

    @property
    def half_length(self) -> float:
        return self.fence_length / 2

    def catch_angle(self, t: float) -> float:
        """The catch angle at ``t`` in ``[-1, 1]``: ``catch_limit * t`` (in ``[0, 2*pi)``)."""
        return wrap_2pi_float(self.catch_limit * t)

    def is_catch_angle(self, phi: float) -> bool:
        return abs(wrap_pi_float(2.0 * phi) / 2.0) <= self.catch_limit + 1e-12

    def goal_line(self) -> float:
        return -self.entry_y


@dataclass(frozen=True)
class Rest:
    """The part at rest against the fence: fence angle ``phi``, face ``side`` (+1: the
    ``(-sin phi, cos phi)`` side), hull ``edge`` flush, its first vertex at ``s`` along the fence."""

    phi: float
    side: int
    edge: int
    s: float


@dataclass(frozen=True)
class Event:
    """What a motion did: ``kind`` ``"rest"`` (on the fence, ``rest``), ``"free"`` (drifting at
    ``pose``; only a drift's outcome), ``"miss"`` (the part drifted past the fence to the goal
    line at ``pose``) or ``"fumble"`` (the model cannot follow it: ``reason``). A catch also says
    how far its pivots slipped along the fence (``slide``), the largest share of the fence's
    friction a pivot needed (``demand``: above 1 it slipped) and how many pivots it took."""

    kind: str
    rest: Rest | None = None
    pose: tuple | None = None
    reason: str = ""
    slide: float = 0.0
    demand: float = 0.0
    pivots: int = 0


def _rot(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s], [s, c]])


class PartGeometry:
    """A part's hull about its com and what the primitives read from it.

    ``hull`` (CCW, com at the origin), per edge ``k`` (``hull[k] -> hull[k+1]``): ``lengths``,
    outward ``normals`` (angles, lifted increasing from ``normals[0]`` in ``[0, 2*pi)``);
    ``vertex_angles`` (of ``hull[k]``); ``support`` and ``weights``: the uniform pressure's points;
    ``period``: the symmetry period of the push function; ``shift``: hull indices per period.
    """

    def __init__(self, vertices, com=None):
        v, c = validate_part(vertices, com)
        self.vertices, self.com = v, c
        hull = convex_hull(v - c)
        n = len(hull)
        e = np.roll(hull, -1, axis=0) - hull
        nrm = np.arctan2(-e[:, 0], e[:, 1])  # outward normal of a CCW edge: e turned by -90 deg
        # start the hull at the edge whose normal is the smallest in [0, 2 pi), then lift
        nrm2 = np.mod(nrm, TWO_PI)
        k0 = int(np.argmin(nrm2))
        hull, e, nrm2 = np.roll(hull, -k0, axis=0), np.roll(e, -k0, axis=0), np.roll(nrm2, -k0)
        lifted = nrm2.copy()
        for i in range(1, n):
            while lifted[i] <= lifted[i - 1]:
                lifted[i] += TWO_PI
        self.hull = hull
        self.n = n
        self.lengths = np.hypot(e[:, 0], e[:, 1])
        self.normals = lifted
        self.vertex_angles = np.arctan2(hull[:, 1], hull[:, 0])
        self.r_max = float(np.hypot(hull[:, 0], hull[:, 1]).max())
        self._hull_list = hull.tolist()
        self._len_list = self.lengths.tolist()
        self._nrm_list = [float(x) for x in lifted]
        self._ang_list = [float(x) for x in self.vertex_angles]
        poly = Polygon(v - c)
        self.area = float(poly.area)
        self.support, self.weights = support_points(poly, _N_SUPPORT, np.zeros(2))
        F = push_function(v, c)
        self.period = float(F.period)
        m = int(round(TWO_PI / self.period))
        self.shift = n // m if n % m == 0 else n
        self._transfers = {0.0: F}

    # --------------------------------------------------------------- the hull's indices

    def canonical(self, k: int) -> int:
        """The smallest hull index equivalent to edge ``k`` under the part's symmetry."""
        return int(k) % self.shift

    def support_vertex(self, phi: float) -> int:
        """The hull vertex supporting the part-frame direction ``phi`` (its normal cone holds it)."""
        nl = self._nrm_list
        p = (phi - nl[0]) % TWO_PI + nl[0]
        import bisect

        return bisect.bisect_right(nl, p) % self.n

    def stable(self, k: int, beta: float, margin: float = 0.0) -> bool:
        """Edge ``k`` is stable against a force turned by ``beta`` from its inward normal: the
        force line through the com meets the edge (``margin`` radians inside its ends)."""
        a, b = self._ang_list[k], self._ang_list[(k + 1) % self.n]
        nk = self._nrm_list[k]
        return wrap_pi_float(nk + beta - a) > margin and wrap_pi_float(b - nk - beta) > margin

    def roll(self, phi0: float, beta: float, vertex: int | None = None):
        """The catch's pivots from contact normal ``phi0`` (part frame) under ``beta``: ``(edge,
        pivots, last)``: the hull edge that comes to rest; per pivot ``(vertex, phi_from,
        phi_to, offset)``, the part-frame contact normal it turns through and its geometric
        offset along the face (in units of ``side * u``) from the first; ``last``, the offset of
        the resting edge's first vertex. None when no edge is stable (the part keeps turning).
        ``vertex``: the first contact (default: the vertex supporting ``phi0``; where an edge
        lands flat either of its vertices is, and the rest is the same)."""
        i = self.support_vertex(phi0) if vertex is None else int(vertex)  # the first contact
        n, L, ang, nrm = self.n, self._len_list, self._ang_list, self._nrm_list
        forward = wrap_pi_float(phi0 + beta - ang[i]) > 0.0
        pivots, off, phi = [], 0.0, phi0
        for _ in range(n + 1):
            if forward:
                nk = phi + wrap_2pi_float(nrm[i] - phi)  # the next edge normal above phi
                pivots.append((i, phi, nk, off))
                if self.stable(i, beta):
                    return i, pivots, off
                off += L[i]
                i, phi = (i + 1) % n, nk
            else:
                j = (i - 1) % n
                nk = phi - wrap_2pi_float(phi - nrm[j])  # the next edge normal below phi
                pivots.append((i, phi, nk, off))
                if self.stable(j, beta):
                    return j, pivots, off - L[j]
                off -= L[j]
                i, phi = j, nk
        return None

    def transfer(self, beta: float):
        """The push function ``F_beta`` (cached by ``beta``)."""
        F = self._transfers.get(beta)
        if F is None:
            if len(self._transfers) > 256:
                self._transfers = {0.0: self._transfers[0.0]}
            F = push_function(self.vertices, self.com, beta=beta)
            self._transfers[beta] = F
        return F

    @cached_property
    def orbit(self) -> np.ndarray:
        """For each hull edge, its canonical index."""
        return np.arange(self.n) % self.shift


# --------------------------------------------------------------------------- poses


def rest_pose(geom: PartGeometry, dev: OneJointDevice, rest: Rest) -> tuple:
    """The world pose ``(x, y, theta)`` (com, orientation in ``[0, 2*pi)``) of a part at rest."""
    c, s_ = math.cos(rest.phi), math.sin(rest.phi)
    sg = rest.side
    e = geom.hull[(rest.edge + 1) % geom.n] - geom.hull[rest.edge]
    theta = math.atan2(sg * s_, sg * c) - math.atan2(e[1], e[0])
    hx, hy = geom._hull_list[rest.edge]
    ct, st = math.cos(theta), math.sin(theta)
    px = dev.joint_x + rest.s * c - dev.fence_radius * sg * s_
    py = rest.s * s_ + dev.fence_radius * sg * c
    return px - (ct * hx - st * hy), py - (st * hx + ct * hy), wrap_2pi_float(theta)


def hull_at(geom: PartGeometry, pose) -> np.ndarray:
    """The hull's world vertices at ``pose = (x, y, theta)``."""
    x, y, t = pose
    return geom.hull @ _rot(t).T + (x, y)


def orientation_error(geom: PartGeometry, theta: float, goal_theta: float) -> float:
    """``|theta - goal_theta|`` modulo the part's symmetry period (radians)."""
    d = (theta - goal_theta) % geom.period
    return min(d, geom.period - d)


def at_goal(geom: PartGeometry, pose, goal, tolerance) -> bool:
    """The pose crosses the line at ``goal = (x, theta)`` within ``tolerance = (dx, dtheta)``."""
    return abs(pose[0] - goal[0]) <= tolerance[0] and orientation_error(geom, pose[2], goal[1]) <= tolerance[1]


# --------------------------------------------------------------------------- a pivot's slip

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(10)


def _pivot_terms(q, w, om, vt, u, n):
    """For the part turning at ``om`` about its pivot (at the origin), the pivot sliding at
    ``vt`` along ``u``, the belt moving at unit speed along ``-y``: the contact's normal and
    tangential force ``a``, ``b`` and the friction's moment about the pivot ``M``, each with its
    derivatives in ``om`` and ``vt``. ``q``: (nodes, points, 2) support points about the pivot."""
    qx, qy = q[..., 0], q[..., 1]
    vx = vt[:, None] * u[0] - om[:, None] * qy
    vy = vt[:, None] * u[1] + om[:, None] * qx + 1.0
    r = np.maximum(np.hypot(vx, vy), 1e-12)
    tx, ty = vx / r, vy / r

    def dt(dx, dy):
        proj = tx * dx + ty * dy
        return (dx - tx * proj) / r, (dy - ty * proj) / r

    out = []
    for gx, gy in ((tx, ty), dt(-qy, qx), dt(np.full_like(qx, u[0]), np.full_like(qx, u[1]))):
        out.append(
            (
                (w * (gx * n[0] + gy * n[1])).sum(-1),
                (w * (gx * u[0] + gy * u[1])).sum(-1),
                -(w * (qx * gy - qy * gx)).sum(-1),
            )
        )
    return out  # [(a, b, M), (a_om, b_om, M_om), (a_vt, b_vt, M_vt)]


def _pivot_rates(q, w, u, n, mu, stop=None):
    """Slip along the fence per radian of the part's turn (``vt / om``) and the friction the
    pivot needs (``|b| / (mu a)`` when it sticks) at each node of ``q``: the quasi-static
    pivot, sticking where the contact force it needs lies inside the friction cone, else sliding
    with the force on the cone's edge."""
    N = q.shape[0]
    big = 1e3 / max(float(np.abs(q).max()), 1e-9)
    lo, hi = np.full(N, -big), np.full(N, big)
    om, vt = np.zeros(N), np.zeros(N)
    for _ in range(60):  # the moment about the pivot falls with om: Newton inside a bracket
        (a, b, M), (_, _, M_om), _ = _pivot_terms(q, w, om, vt, u, n)
        if np.all(np.abs(M) < 1e-11):
            break
        lo, hi = np.where(M > 0, om, lo), np.where(M > 0, hi, om)
        step = om - M / np.where(M_om < -1e-15, M_om, -1e-15)
        om = np.where((step <= lo) | (step >= hi), (lo + hi) / 2, step)
    with np.errstate(divide="ignore", invalid="ignore"):
        demand = np.where(a > 0, np.abs(b) / (mu * a), np.inf)
    rate = np.zeros(N)
    idx = np.flatnonzero(demand > 1.0)
    if stop is not None and demand.max() > stop:
        return np.full(N, np.nan), demand
    if len(idx):
        qq, sgn, o = q[idx], -np.sign(b[idx]), om[idx].copy()
        m = np.full(len(idx), 0.05)  # the slip's speed, along sgn * u
        for _ in range(60):
            (a2, b2, M2), (a_o, b_o, M_o), (a_v, b_v, M_v) = _pivot_terms(qq, w, o, sgn * m, u, n)
            r1, r2 = M2, b2 + mu * sgn * a2
            if np.all((np.abs(r1) < 1e-11) & (np.abs(r2) < 1e-11)):
                break
            j11, j12, j21, j22 = M_o, sgn * M_v, b_o + mu * sgn * a_o, sgn * (b_v + mu * sgn * a_v)
            det = j11 * j22 - j12 * j21
            det = np.where(np.abs(det) < 1e-300, 1e-300, det)
            with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
                do, dm = (r1 * j22 - r2 * j12) / det, (j11 * r2 - j21 * r1) / det
                lam = np.where(m - dm <= 0.0, 0.5 * m / np.maximum(dm, 1e-300), 1.0)
            o, m = o - lam * do, m - lam * dm
        rate[idx] = sgn * m / o
    return rate, demand


def pivot_slide(
    geom: PartGeometry, vertex: int, u, n, mu: float, alpha: float, phi_from: float, phi_to: float, stop=None
):
    """How far (along the fence's direction ``u``) the pivot ``vertex`` slips while the part's
    part-frame contact normal turns from ``phi_from`` to ``phi_to`` against a still fence of
    inward normal ``n`` (``alpha`` its angle), and the most friction it needs (``demand``, the
    share of ``mu``; above 1 it slips). The quasi-static pivot (derived): the part moves by a turn
    ``om`` about the pivot and a slip ``vt`` along the fence, the belt's friction (uniform
    pressure) balanced by a contact force at the pivot with no moment about it; sticking while
    that force lies in the friction cone, sliding with it on the cone's edge otherwise. 10-point
    Gauss-Legendre over the turn. ``stop``: where the demand exceeds it, the slip is not solved
    (returned as NaN)."""
    key = (
        vertex,
        round(float(u[0]), 12),
        round(float(u[1]), 12),
        round(alpha, 12),
        round(phi_from, 12),
        round(phi_to, 12),
    )
    memo = geom.__dict__.setdefault("_slides", {})
    hit = memo.get(key)
    if hit is not None and not (math.isnan(hit[0]) and (stop is None or hit[1] <= stop)):
        return hit
    if len(memo) > 4096:
        memo.clear()
    phis = (phi_from + phi_to) / 2 + (phi_to - phi_from) / 2 * _NODES
    th = alpha + math.pi - phis
    ct, st = np.cos(th), np.sin(th)
    p = geom.support - geom.hull[vertex]
    q = np.stack(
        [
            ct[:, None] * p[None, :, 0] - st[:, None] * p[None, :, 1],
            st[:, None] * p[None, :, 0] + ct[:, None] * p[None, :, 1],
        ],
        -1,
    )
    rate, demand = _pivot_rates(q, geom.weights, np.asarray(u, float), np.asarray(n, float), mu, stop)
    # d theta = -d phi
    out = (float(-(phi_to - phi_from) / 2 * (_WEIGHTS * rate).sum()), float(demand.max()))
    memo[key] = out
    return out


# --------------------------------------------------------------------------- hold


def _lower_boundary(w: np.ndarray, x: float) -> float | None:
    """The lowest ``y`` of the convex polygon ``w`` (CCW) on the vertical line at ``x``, or None."""
    xs = w[:, 0]
    if x < xs.min() or x > xs.max():
        return None
    best = math.inf
    m = len(w)
    for i in range(m):
        (x1, y1), (x2, y2) = w[i], w[(i + 1) % m]
        if (x1 - x) * (x2 - x) <= 0.0:
            if x1 == x2:
                best = min(best, y1, y2)
            else:
                best = min(best, y1 + (y2 - y1) * (x - x1) / (x2 - x1))
    return best


def _segment_hits_part(w: np.ndarray, p0, p1, radius: float) -> bool:
    from shapely.geometry import LineString

    return Polygon(w).distance(LineString([tuple(p0), tuple(p1)])) <= radius


def catch_frame(dev: OneJointDevice, phi: float):
    """A catch angle's ``(cos, sin, side, n_up, alpha, beta)``: the part's face (``side``), the
    fence's upstream normal, its angle and the contact force's turn from it."""
    c, s_ = math.cos(phi), math.sin(phi)
    sg = 1 if c > 0 else -1
    n_up = (-sg * s_, sg * c)
    alpha = math.atan2(n_up[1], n_up[0])
    beta = wrap_pi_float(math.pi / 2 - alpha)
    return c, s_, sg, n_up, alpha, beta


def swing_clear(geom: PartGeometry, dev: OneJointDevice, pose, phi_from: float, phi_to: float, sense: int) -> bool:
    """The bar turning from ``phi_from`` to ``phi_to`` in ``sense`` (+1 counter-clockwise) keeps off
    the part at ``pose`` (checked every 5 degrees from 1 degree on)."""
    amount = wrap_2pi_float(sense * (phi_to - phi_from))
    if amount < math.radians(1.0):
        return True
    poly = Polygon(hull_at(geom, pose))
    from shapely.geometry import LineString

    jx, h, rf = dev.joint_x, dev.half_length, dev.fence_radius
    n = max(2, int(math.ceil(amount / math.radians(5.0))) + 1)
    for a in np.linspace(math.radians(1.0), amount, n):
        p = phi_from + sense * a
        c, s_ = math.cos(p), math.sin(p)
        if poly.distance(LineString([(jx - h * c, -h * s_), (jx + h * c, h * s_)])) <= rf:
            return False
    return True


def catch(
    geom: PartGeometry,
    dev: OneJointDevice,
    pose,
    phi: float,
    margin: float = 0.0,
    slides: bool = True,
    released: Rest | None = None,
    max_demand: float | None = None,
) -> Event:
    """A hold at catch angle ``phi`` meets the part drifting from ``pose = (x, y, theta)``.

    ``released``: the part was at rest on the bar there (``pose`` is its rest pose): the bar turns
    away from it to ``phi`` (and must not sweep through it). ``margin`` (planner's robustness,
    radians; 0 for the model itself): the resting edge's stability and the roll's direction hold
    that far from their limits, and every contact stays ``margin * r_max`` inside the bar's ends.
    ``slides=False`` skips the quasi-static slip of the pivots (``pivot_slide``): the geometric
    roll, exact where every pivot sticks. ``max_demand``: a fumble as soon as a pivot needs more
    than that share of the fence's friction (the slip itself is then not computed)."""
    x, y, theta = (float(p) for p in pose)
    c, s_, sg, n_up, alpha, beta = catch_frame(dev, phi)
    w = hull_at(geom, (x, y, theta))
    jx, h, rf = dev.joint_x, dev.half_length, dev.fence_radius
    ends = ((jx - h * c, -h * s_), (jx + h * c, h * s_))
    if released is not None and not swing_clear(geom, dev, pose, released.phi, phi, -push_sense(geom, released)):
        return Event("fumble", reason="the fence would sweep through the part on its way")
    height = (w[:, 0] - jx) * n_up[0] + w[:, 1] * n_up[1] - rf  # above the face, along n_up
    i = int(np.argmin(height))
    if height[i] < 0.0:  # the part is (partly) below the face's line
        if height.max() < 0.0:
            return Event("miss", pose=(x, y, theta), reason="the part is downstream of the fence")
        if _segment_hits_part(w, ends[0], ends[1], rf):
            return Event("fumble", reason="the fence would cut the part")
        for ex, ey in ends:
            lo = _lower_boundary(w, ex)
            if lo is not None and lo > ey:
                return Event("fumble", reason="an end of the fence meets the part's side")
        return Event("miss", pose=(x, y, theta), reason="the part drifts past the fence")
    sc = (w[i, 0] - jx + rf * sg * s_) / c  # the first vertex lands here along the bar
    t_v = height[i] / n_up[1]  # belt travel until it touches
    for ex, ey in ends:
        lo = _lower_boundary(w, ex)
        if lo is not None and lo > ey - rf and lo - ey - rf < t_v - 1e-12:
            return Event("fumble", reason="an end of the fence meets the part's side first")
    lim = h - margin * geom.r_max
    if not -lim <= sc <= lim:
        for ex, ey in ends:
            lo = _lower_boundary(w, ex)
            if lo is not None and lo > ey:
                return Event("fumble", reason="an end of the fence meets the part's side")
        return Event("miss", pose=(x, y, theta), reason="the part drifts past the fence's end")
    phi0 = alpha + math.pi - theta
    if margin > 0.0 and abs(wrap_pi_float(phi0 + beta - geom._ang_list[i])) < margin:
        return Event("fumble", reason="the first contact is too near an unstable pivot")
    rolled = geom.roll(phi0, beta, i)
    if rolled is None:
        return Event("fumble", reason="no edge is stable against the fence: the part keeps turning")
    edge, pivots, last = rolled
    if margin > 0.0 and not geom.stable(edge, beta, margin):
        return Event("fumble", reason="the resting edge is too near its stability limit")
    u = (c, s_)
    slide, demand = 0.0, 0.0
    s_all = []
    for vertex, ph_from, ph_to, off in pivots:
        s_all.append(sc + sg * off + slide)
        if slides and ph_to != ph_from:
            d, dem = pivot_slide(geom, vertex, u, n_up, dev.mu_fence, alpha, ph_from, ph_to, max_demand)
            if max_demand is not None and dem > max_demand:
                return Event("fumble", reason="the pivot would slip", demand=dem)
            slide += d
            demand = max(demand, dem)
    s_a = sc + sg * last + slide
    s_b = s_a + sg * geom._len_list[edge]
    for sv in s_all + [s_a, s_b]:
        if not -lim <= sv <= lim:
            return Event("fumble", reason="the part rolls past an end of the fence")
    rest = Rest(wrap_2pi_float(phi), sg, edge, s_a)
    if not _on_belt(geom, dev, rest_pose(geom, dev, rest)):
        return Event("fumble", reason="the part leaves the belt")
    return Event("rest", rest=rest, slide=slide, demand=demand, pivots=len(pivots))


def settle(geom: PartGeometry, dev: OneJointDevice, rest: Rest) -> Event:
    """A hold at the angle where the part already rests: the fence stops there. At a catch angle
    with the edge stable against the belt's push the part stays; otherwise it is released and
    caught again as it tips (a fumble where the angle is no catch angle)."""
    if not dev.is_catch_angle(rest.phi) or rest.side != catch_frame(dev, rest.phi)[2]:
        return Event("fumble", reason="the fence stops where it cannot hold the part")
    beta = catch_frame(dev, rest.phi)[5]
    if geom.stable(rest.edge, beta):
        return Event("rest", rest=rest)
    x, y, th = rest_pose(geom, dev, rest)
    k = rest.edge
    tip = 1e-7 if wrap_pi_float(geom._nrm_list[k] + beta - geom._ang_list[k]) < 0 else -1e-7
    return catch(geom, dev, (x, y + 1e-7, th + tip), rest.phi)


# --------------------------------------------------------------------------- push


def push_sense(geom: PartGeometry, rest: Rest) -> int:
    """The sense (+1 counter-clockwise) in which the bar presses into the part at ``rest``: the
    face at the contact edge's middle ``s_m`` moves along ``side * u_perp`` when ``s_m * side > 0``."""
    mid = rest.s + rest.side * 0.5 * geom._len_list[rest.edge]
    return 1 if mid * rest.side > 0 else -1


def push_amount(geom: PartGeometry, rest: Rest, phi_target: float) -> float:
    """How far (radians, in ``[0, 2*pi)``) the joint turns from ``rest.phi`` to ``phi_target`` in
    the sense that presses the fence into the part."""
    return wrap_2pi_float(push_sense(geom, rest) * (phi_target - rest.phi))


def push_stability(
    geom: PartGeometry, dev: OneJointDevice, rest: Rest, phis, mu_factor: float = 1.0, edge_margin: float = 0.0
) -> np.ndarray:
    """Whether the part at rest pose ``rest`` (its fence angle replaced by each of ``phis``) is
    stably pushed there: the wrench the fence must supply against the belt's friction, for the
    part turning with the fence at ``side * turn_rate`` about the joint, lies in the line
    contact's friction cone (``mu_fence * mu_factor``, the centre of normal pressure
    ``edge_margin * edge length`` inside the edge)."""
    phis = np.asarray(phis, dtype=float)
    sg = rest.side
    eps = push_sense(geom, rest)
    k = rest.edge
    cph, sph = np.cos(phis), np.sin(phis)
    e = geom.hull[(k + 1) % geom.n] - geom.hull[k]
    theta = np.arctan2(sg * sph, sg * cph) - math.atan2(e[1], e[0])
    ct, st = np.cos(theta), np.sin(theta)
    hx, hy = geom.hull[k]
    rf = dev.fence_radius
    px = rest.s * cph - rf * sg * sph  # vertex k relative to the joint
    py = rest.s * sph + rf * sg * cph
    cx = px - (ct * hx - st * hy)
    cy = py - (st * hx + ct * hy)
    P = geom.support
    qx = cx[:, None] + ct[:, None] * P[None, :, 0] - st[:, None] * P[None, :, 1]
    qy = cy[:, None] + st[:, None] * P[None, :, 0] + ct[:, None] * P[None, :, 1]
    # relative to the belt the part turns about C = J - (v / omega) x_hat, omega = eps * turn_rate
    lam = eps * dev.lever
    dx, dy = qx + lam, qy
    r = np.hypot(dx, dy)
    r = np.where(r < 1e-12, 1e-12, r)
    tx, ty = -eps * dy / r, eps * dx / r  # the direction of the part's motion relative to the belt
    wts = geom.weights[None, :]
    fx, fy = (wts * tx).sum(1), (wts * ty).sum(1)
    mj = (wts * (qx * ty - qy * tx)).sum(1)  # moment about the joint
    npx, npy = -sg * sph, sg * cph  # into the part
    fn = fx * npx + fy * npy
    ft = fx * cph + fy * sph
    mu = dev.mu_fence * mu_factor
    length = float(geom.lengths[k])
    s1, s2 = sorted((rest.s, rest.s + sg * length))
    m = edge_margin * length
    with np.errstate(divide="ignore", invalid="ignore"):
        centre = (sg * mj + rf * ft) / fn
    return (fn > 1e-12) & (np.abs(ft) <= mu * fn) & (centre >= s1 + m) & (centre <= s2 - m)


def _on_belt(geom: PartGeometry, dev: OneJointDevice, pose) -> bool:
    w = hull_at(geom, pose)
    half = dev.belt_width / 2
    return bool(w[:, 0].min() >= -half and w[:, 0].max() <= half)


def _sweep(geom: PartGeometry, rest: Rest, amount: float) -> np.ndarray:
    n = max(2, int(math.ceil(amount / _PUSH_STEP)) + 1)
    return rest.phi + push_sense(geom, rest) * np.linspace(0.0, amount, n)


def push(
    geom: PartGeometry,
    dev: OneJointDevice,
    rest: Rest | None,
    phi_target: float,
    mu_factor: float = 1.0,
    edge_margin: float = 0.0,
) -> Event:
    """A push to ``phi_target`` of the part at ``rest`` (None: no part on the fence, the joint
    turns freely and nothing happens to the part: ``Event("free")``)."""
    if rest is None:
        return Event("free")
    amount = push_amount(geom, rest, phi_target)
    if amount == 0.0:
        return Event("rest", rest=rest)
    phis = _sweep(geom, rest, amount)
    ok = push_stability(geom, dev, rest, phis, mu_factor, edge_margin)
    if not ok.all():
        j = int(np.argmin(ok))
        return Event("fumble", reason=f"the part slips on the fence at {math.degrees(phis[j]) % 360:.1f} deg")
    for p in phis[:: max(1, len(phis) // 12)].tolist() + [float(phis[-1])]:
        if not _on_belt(geom, dev, rest_pose(geom, dev, replace(rest, phi=p))):
            return Event("fumble", reason="the push carries the part off the belt")
    return Event("rest", rest=replace(rest, phi=wrap_2pi_float(phi_target)))


# --------------------------------------------------------------------------- drift


def drift(geom: PartGeometry, dev: OneJointDevice, pose) -> Event:
    """The part leaves ``pose`` and drifts to the goal line: ``Event("free", pose=...)``, or a
    fumble where it drifts into the joint's hub."""
    w = hull_at(geom, pose)
    lo = _lower_boundary(w, dev.joint_x)
    if lo is not None and lo > -dev.fence_radius:
        return Event("fumble", reason="the part drifts into the joint")
    return Event("free", pose=tuple(float(p) for p in pose))
