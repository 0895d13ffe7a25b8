"""The 1JOC's belief without sensing: the poses still possible, as sets along the fence.

A part that enters at an unknown orientation and at an unknown ``x`` in the entry interval is,
after the first hold, at rest on one of the fence's stable edges: finitely many *classes*
(an edge up to the part's symmetry), each at an interval of positions ``s`` along the fence.
Every motion maps each class to a class: a push turns the fence with all of them (their
positions along the fence stay); a hold releases them and catches them again, each class at a
known orientation, so its new position is an affine image of its old one (the first contact's
``s`` is linear in ``x``, and the roll, its pivots and their slip depend on the orientation only).
So the belief stays a finite set of ``(edge, side, [s_lo, s_hi])`` on one fence angle
(``OneJointBelief``); before the first hold it is the prior (``entry`` interval, any orientation).

The first hold from the prior is found exactly on the geometry: the contact normal's circle is
cut where the first vertex changes (edge normals) and where the roll's direction changes
(unstable points of ``F_beta``); on each piece the first vertex, the roll and the resting edge
are fixed and ``s`` ranges over an interval (the first vertex's ``x`` offset is a sinusoid in the
orientation: its range comes from the piece's ends and extrema), widened by the pivot's slip
between the piece's ends (``envs.orienting.one_joint.pivot_slide``). Later holds map each
class's interval by its two ends (and its middle, where an end does not come to rest). The
belief does not condition on the episode going on: a class that would have fumbled stays.

>>> from envs.orienting.parts import PARTS
>>> from envs.orienting.one_joint import OneJointDevice, PartGeometry
>>> geom, dev = PartGeometry(PARTS["square"]), OneJointDevice()
>>> b = OneJointBelief.prior(dev).hold(geom, dev, 0.0)
>>> len(b.sets), b.n_classes()          # the square rests on an edge: one class (mod 90 deg)
(1, 1)
>>> b = b.push(math.pi / 2)             # turned upstream: the x of every pose is the same
>>> lo, hi = b.x_ranges(geom, dev)[0][1:]
>>> round(hi - lo, 9)
0.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from envs.common.angles import TWO_PI, wrap_2pi_float, wrap_pi_float
from envs.orienting.one_joint import (
    OneJointDevice,
    PartGeometry,
    Rest,
    catch,
    catch_frame,
    pivot_slide,
    rest_pose,
)

__all__ = ["PoseSet", "OneJointBelief"]

# intervals are widened by this much (part units) against the slip integrals' rounding
_PAD = 1e-4


@dataclass(frozen=True)
class PoseSet:
    """One class: the part at rest on hull ``edge`` (canonical under the symmetry), its first
    vertex anywhere in ``[lo, hi]`` along the fence."""

    edge: int
    lo: float
    hi: float


@dataclass(frozen=True)
class OneJointBelief:
    """The poses still possible: the prior (``phi`` None: upstream, ``x`` in ``entry``, any
    orientation) or ``sets`` at rest on the fence at angle ``phi``, on face ``side``."""

    phi: float | None
    side: int
    sets: tuple
    entry: tuple

    @classmethod
    def prior(cls, dev: OneJointDevice) -> OneJointBelief:
        return cls(None, 0, (), tuple(dev.entry))

    @classmethod
    def point(cls, rest: Rest, geom: PartGeometry) -> OneJointBelief:
        return cls(rest.phi, rest.side, (PoseSet(geom.canonical(rest.edge), rest.s, rest.s),), ())

    @property
    def is_prior(self) -> bool:
        return self.phi is None

    def n_classes(self) -> int:
        return len({p.edge for p in self.sets})

    def rests(self, which: str = "ends"):
        """``(set index, Rest)`` at each set's ends (``"ends"``) or also its middle (``"three"``)."""
        out = []
        for j, p in enumerate(self.sets):
            ss = [p.lo, p.hi] if which == "ends" else [p.lo, 0.5 * (p.lo + p.hi), p.hi]
            if p.lo == p.hi:
                ss = [p.lo]
            out += [(j, Rest(self.phi, self.side, p.edge, s)) for s in ss]
        return out

    # ------------------------------------------------------------------ motions

    def push(self, phi: float) -> OneJointBelief:
        """Every pose turns with the fence to ``phi``; positions along the fence stay."""
        if self.is_prior:
            return self
        return replace(self, phi=wrap_2pi_float(phi))

    def hold(self, geom: PartGeometry, dev: OneJointDevice, phi: float) -> OneJointBelief:
        """Every pose is released and caught by the fence at catch angle ``phi``."""
        if self.is_prior:
            return _prior_catch(geom, dev, self.entry, phi)
        out = []
        for p in self.sets:
            ss = [p.lo, p.hi] if p.lo != p.hi else [p.lo]
            got = []
            for s in ss:
                r = Rest(self.phi, self.side, p.edge, s)
                ev = catch(geom, dev, rest_pose(geom, dev, r), phi, released=r)
                if ev.kind == "rest":
                    got.append(ev.rest)
            if len(got) < len(ss):  # an end fumbles or misses: try inside
                for s in np.linspace(p.lo, p.hi, 7)[1:-1]:
                    r = Rest(self.phi, self.side, p.edge, float(s))
                    ev = catch(geom, dev, rest_pose(geom, dev, r), phi, released=r)
                    if ev.kind == "rest":
                        got.append(ev.rest)
            by_edge = {}
            for r in got:
                by_edge.setdefault(geom.canonical(r.edge), []).append(r.s)
            for k, svals in by_edge.items():
                out.append(PoseSet(k, min(svals), max(svals)))
        return OneJointBelief(wrap_2pi_float(phi), catch_frame(dev, phi)[2], _merge(out), ())

    # ------------------------------------------------------------------ views

    def orientations(self, geom: PartGeometry, dev: OneJointDevice) -> list:
        """The world orientations still possible (one per class, in ``[0, 2*pi)``); the prior: None."""
        if self.is_prior:
            return None
        seen = {}
        for p in self.sets:
            th = rest_pose(geom, dev, Rest(self.phi, self.side, p.edge, p.lo))[2]
            seen.setdefault(p.edge, th)
        return sorted(seen.values())

    def x_ranges(self, geom: PartGeometry, dev: OneJointDevice) -> list:
        """``(theta, x_lo, x_hi)`` of each set's com; the prior: ``[(None, *entry)]``."""
        if self.is_prior:
            return [(None, *self.entry)]
        out = []
        for p in self.sets:
            a = rest_pose(geom, dev, Rest(self.phi, self.side, p.edge, p.lo))
            b = rest_pose(geom, dev, Rest(self.phi, self.side, p.edge, p.hi))
            out.append((a[2], min(a[0], b[0]), max(a[0], b[0])))
        return out

    def contains(self, geom: PartGeometry, dev: OneJointDevice, rest: Rest, tol: float = 1e-6) -> bool:
        """Whether the pose ``rest`` is one of the belief's (the prior contains every pose)."""
        if self.is_prior:
            return True
        if abs(wrap_pi_float(rest.phi - self.phi)) > 1e-9 or rest.side != self.side:
            return False
        k = geom.canonical(rest.edge)
        return any(p.edge == k and p.lo - tol <= rest.s <= p.hi + tol for p in self.sets)


def _merge(sets) -> tuple:
    """Sets of one edge whose intervals overlap, merged; sorted by edge then position."""
    out = []
    for p in sorted(sets, key=lambda p: (p.edge, p.lo)):
        if out and out[-1].edge == p.edge and p.lo <= out[-1].hi + 1e-9:
            out[-1] = PoseSet(p.edge, out[-1].lo, max(out[-1].hi, p.hi))
        else:
            out.append(p)
    return tuple(out)


def _x_offset_range(h, t0: float, t1: float) -> tuple:
    """Range of ``(R(theta) h)_x = |h| cos(theta + angle(h))`` for theta in ``[t0, t1]``."""
    r, a = math.hypot(h[0], h[1]), math.atan2(h[1], h[0])
    vals = [r * math.cos(t0 + a), r * math.cos(t1 + a)]
    k0 = math.ceil((t0 + a) / math.pi)
    k1 = math.floor((t1 + a) / math.pi)
    for k in range(k0, k1 + 1):
        vals.append(r * math.cos(k * math.pi))
    return min(vals), max(vals)


def _prior_catch(geom: PartGeometry, dev: OneJointDevice, entry, phi: float) -> OneJointBelief:
    """The first hold, from the prior (see the module docstring)."""
    c, s_, sg, n_up, alpha, beta = catch_frame(dev, phi)
    jx, rf = dev.joint_x, dev.fence_radius
    nl = geom._nrm_list
    # breakpoints of the contact normal phi0 in [nl[0], nl[0] + 2 pi)
    cuts = [x for x in nl]
    for k in range(geom.n):
        cuts.append(nl[0] + wrap_2pi_float(geom._ang_list[k] - beta - nl[0]))
    cuts = sorted(set(cuts)) + [nl[0] + TWO_PI]
    out = []
    x_lo, x_hi = entry
    for a0, a1 in zip(cuts[:-1], cuts[1:]):
        if a1 - a0 < 1e-9:
            continue
        eps = 1e-7 * (a1 - a0)
        mid = 0.5 * (a0 + a1)
        rolled = geom.roll(mid, beta)
        if rolled is None:
            continue
        edge, pivots, last = rolled
        i0 = pivots[0][0]
        # theta = alpha + pi - phi0: the piece of orientations
        t_hi, t_lo = alpha + math.pi - (a0 + eps), alpha + math.pi - (a1 - eps)
        lo_off, hi_off = _x_offset_range(geom._hull_list[i0], t_lo, t_hi)
        s_lo = (x_lo + lo_off - jx + rf * sg * s_) / c
        s_hi = (x_hi + hi_off - jx + rf * sg * s_) / c
        s_lo, s_hi = min(s_lo, s_hi), max(s_lo, s_hi)
        # the slip: the first pivot's from either end of the piece, the others' once
        slips = []
        for start in (a0 + eps, a1 - eps):
            d = 0.0
            for j, (vertex, ph_from, ph_to, _) in enumerate(pivots):
                f = start if j == 0 else ph_from
                if ph_to != f:
                    d += pivot_slide(geom, vertex, (c, s_), n_up, dev.mu_fence, alpha, f, ph_to)[0]
            slips.append(d)
        base = sg * last
        lo = s_lo + base + min(slips) - _PAD
        hi = s_hi + base + max(slips) + _PAD
        out.append(PoseSet(geom.canonical(edge), lo, hi))
    return OneJointBelief(wrap_2pi_float(phi), sg, _merge(out), ())
