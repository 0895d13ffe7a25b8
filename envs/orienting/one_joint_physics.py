"""The 1JOC in pymunk: OneJointConveyor-v0's ``physics="pymunk"``.

The same device as the model (``envs.orienting.one_joint``): the belt drags the part through
distributed support points and a fence turns about its joint. Built on
``envs.orienting.push_physics.PushSimulator``, as ``envs.orienting.fence_physics.FenceSimulator``
is: the part's body, its convex pieces and its friction support points (each a force-limited
``PivotJoint`` with ``max_bias = 0``, discretised Coulomb friction ``mu_table`` under uniform
pressure), and the clean solver state that makes every motion a pure function of its
arguments. The simulation runs in the belt's frame, where the belt is the still table of
``PushSimulator`` (Galilean invariance: no gravity in the plane) and the joint moves upstream at
``belt_speed``; the fence is a kinematic body, a segment of radius ``fence_radius`` and length
``fence_length`` with the joint at its middle, turning about the joint at ``turn_rate`` in a push
and still in a hold.

- ``catch(pose, phi)``: the part, drifting from ``pose``, is placed a small gap above the fence's
  face (the drift before is a translation on the belt, exact), then the belt carries it into
  the fence until it rests against it (its speed relative to the fence below ``1e-3`` of the
  belt's, an edge flush within 0.1 degree).
- ``push(state, phi_to, side)``: the fence turns from its angle to ``phi_to`` with the part
  against it.
- ``release(state)``: the fence swings away (the segment leaves the space) and the part comes
  to rest on the belt (it coasts ``u**2 / (2 mu_table g)`` from the fence's speed ``u``).

A motion's state is a ``SimState``: the part's world pose, its velocity (world) and the fence's
angle. ``benchmarks/bench_one_joint.py`` measures where whole plans end against the model.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

import pymunk

from envs.common.angles import wrap_2pi_float, wrap_pi_float
from envs.common.checks import check_positive
from envs.orienting.one_joint import OneJointDevice
from envs.orienting.push_physics import GRAVITY, PushSimulator

__all__ = ["SimState", "OneJointSimulator", "simulator_keywords"]

_GAP = 0.005  # the part starts this far (times r_max) above the fence's face
_REST_SPEED = 1e-3  # at rest against the fence: relative speed below this share of the belt's
_FLUSH = math.radians(0.1)
_QUIET = 20  # consecutive steps at rest that end a catch
_COAST_STEPS = 4000


@dataclass
class SimState:
    """The part's world pose ``(x, y, theta)``, its world velocity ``(vx, vy, omega)``, the
    fence's angle ``phi``, whether the part ``on_fence`` (and on which ``side``), the simulated
    ``seconds`` so far and whether every motion ended as planned (``settled``)."""

    pose: tuple
    velocity: tuple = (0.0, 0.0, 0.0)
    phi: float | None = None
    on_fence: bool = False
    side: int = 0
    seconds: float = 0.0
    settled: bool = True


def simulator_keywords() -> tuple:
    """The ``OneJointSimulator`` arguments an env's ``physics_kwargs`` may set."""
    params = inspect.signature(OneJointSimulator).parameters
    return tuple(k for k in params if k not in ("vertices", "com", "device"))


class OneJointSimulator(PushSimulator):
    """The 1JOC for one part (see the module docstring).

    Arguments:
        vertices, com: the part.
        device: the ``OneJointDevice`` (belt, joint, fence, speeds).
        mu_table: part-belt Coulomb friction (> 0).
        n_support: friction support points (>= 1).
        part_density: mass per unit area (> 0).
        max_motion_time: simulated seconds a catch may take before it counts as unsettled
            (default: the time to ride ``8 r_max + fence_length`` at the belt's speed).
    """

    def __init__(
        self, vertices, com=None, device=None, mu_table=0.5, n_support=16, part_density=1.0, max_motion_time=None
    ):
        dev = OneJointDevice() if device is None else device
        if not isinstance(dev, OneJointDevice):
            raise ValueError(f"device: expected a OneJointDevice, got {type(dev).__name__}")
        self.device = dev
        super().__init__(
            vertices,
            com,
            mode="push",
            mu_table=mu_table,
            mu_pusher=dev.mu_fence,
            n_support=n_support,
            pusher_speed=dev.belt_speed,
            pusher_width=4.0 * self._width(vertices, com),
            part_density=part_density,
        )
        jaw = self._jaws[0]
        old = self._shapes[-1]
        self._space.remove(old)
        h = dev.half_length
        seg = pymunk.Segment(jaw, (-h, 0.0), (h, 0.0), max(dev.fence_radius, 1e-4))
        seg.friction = dev.mu_fence
        seg.elasticity = 0.0
        self._space.add(seg)
        self._shapes[-1] = seg
        self._fence_shape = seg
        v = dev.belt_speed
        # the step: the belt or the fence moves the part at most 1/100 r_max per step, and the
        # table removes at most 1.25x the speed per step (PushSimulator's rule)
        fastest = max(v, dev.turn_rate * (dev.half_length + self._r_max) + v)
        self.dt = min(0.01 * self._r_max / fastest, 1.25 * v / (self.mu_table * GRAVITY))
        self.max_motion_time = (
            (8.0 * self._r_max + dev.fence_length) / v
            if max_motion_time is None
            else check_positive(max_motion_time, "max_motion_time")
        )

    @staticmethod
    def _width(vertices, com) -> float:
        from envs.common.geometry import convex_hull
        from envs.orienting.parts import validate_part

        v, c = validate_part(vertices, com)
        h = convex_hull(v - c)
        d = h[:, None, :] - h[None, :, :]
        return float(math.sqrt(float((d**2).sum(-1).max())))

    # ------------------------------------------------------------------ set-up of one motion

    def _start(self, state: SimState, phi: float, fence: bool):
        """A clean solver with the part at ``state`` (world = belt frame at t = 0) and the fence
        at ``phi`` (in the space when ``fence``)."""
        self._reset_solver()
        space, body = self._space, self._body
        x, y, th = state.pose
        v = self.device.belt_speed
        body.position, body.angle = (x, y), th
        vx, vy, om = state.velocity
        body.velocity, body.angular_velocity = (vx, vy + v), om  # belt frame
        for slider, p in self._sliders:
            slider.position = body.local_to_world(p)
            slider.velocity = body.velocity_at_local_point(p)
        jaw = self._jaws[0]
        jaw.position, jaw.angle = (self.device.joint_x, 0.0), phi
        jaw.velocity, jaw.angular_velocity = (0.0, v), 0.0
        shapes = self._shapes if fence else self._shapes[:-1]
        space.add(*shapes)
        return fence

    def _world(self, t: float) -> tuple:
        b = self._body
        v = self.device.belt_speed
        pose = (float(b.position.x), float(b.position.y - v * t), wrap_2pi_float(float(b.angle)))
        vel = (float(b.velocity.x), float(b.velocity.y - v), float(b.angular_velocity))
        return pose, vel

    def _finish(self, fence: bool):
        if not fence:
            self._space.add(self._fence_shape)  # every motion starts with all shapes in the space

    # ------------------------------------------------------------------ the motions

    def gap_pose(self, pose, phi: float) -> tuple:
        """``pose`` moved down the belt until the part is ``_GAP * r_max`` above the face of a
        fence at catch angle ``phi`` (a translation with the belt: exact)."""
        x, y, th = pose
        c, s = math.cos(phi), math.sin(phi)
        sg = 1 if c > 0 else -1
        nx, ny = -sg * s, sg * c
        ct, st = math.cos(th), math.sin(th)
        jx, rf = self.device.joint_x, self.device.fence_radius
        h = min((x + ct * hx - st * hy - jx) * nx + (y + st * hx + ct * hy) * ny for hx, hy in self._hull.tolist())
        drop = (h - rf - _GAP * self._r_max) / ny
        return (x, y - max(drop, 0.0), th)

    def catch(self, state: SimState, phi: float) -> SimState:
        """A hold at ``phi``: the part drifting with the belt from ``state.pose`` meets the fence
        (a part on the fence is released first)."""
        if state.on_fence:
            state = self.release(state)
        v0 = self.device.belt_speed
        start = SimState(self.gap_pose(state.pose, phi), (0.0, -v0, 0.0), phi, False, 0, state.seconds)
        self._start(start, phi, True)
        space, body = self._space, self._body
        v, dt = self.device.belt_speed, self.dt
        t, quiet, settled = 0.0, 0, False
        jaw = self._jaws[0]
        normals = self._normals
        while t < self.max_motion_time:
            space.step(dt)
            t += dt
            rel = (body.velocity.x - jaw.velocity.x, body.velocity.y - jaw.velocity.y)
            moving = math.hypot(*rel) > _REST_SPEED * v or abs(body.angular_velocity) * self._r_max > _REST_SPEED * v
            if moving:
                quiet = 0
                continue
            # an edge flush with the fence (its outward normal along -n of the face)
            c = math.cos(phi)
            sg = 1 if c > 0 else -1
            a = math.atan2(-sg * c, sg * math.sin(phi))  # the face's outward direction, -n_up
            flush = min(abs(wrap_pi_float(a - body.angle - nrm)) for nrm in normals)
            quiet = quiet + 1 if flush < _FLUSH else 0
            if quiet >= _QUIET:
                settled = True
                break
        pose, _ = self._world(t)
        c = math.cos(phi)
        return SimState(
            pose, (0.0, 0.0, 0.0), phi, True, 1 if c > 0 else -1, state.seconds + t, state.settled and settled
        )

    def push_sense(self, state: SimState) -> int:
        """The sense (+1 counter-clockwise) that presses the bar into the part: the com's side of
        the bar times the half it lies over."""
        x, y, _ = state.pose
        c, s = math.cos(state.phi), math.sin(state.phi)
        along = (x - self.device.joint_x) * c + y * s
        across = -(x - self.device.joint_x) * s + y * c
        return 1 if along * across > 0 else -1

    def push(self, state: SimState, phi_to: float) -> SimState:
        """The fence turns from ``state.phi`` to ``phi_to`` in the sense that presses it into the
        part, at the device's turn rate."""
        sg = self.push_sense(state)
        amount = wrap_2pi_float(sg * (phi_to - state.phi))
        if amount == 0.0:
            return state
        self._start(state, state.phi, True)
        space = self._space
        jaw = self._jaws[0]
        om = sg * self.device.turn_rate
        jaw.angular_velocity = om
        total = amount / self.device.turn_rate
        n = max(1, int(math.ceil(total / self.dt)))
        h = total / n
        for _ in range(n):
            space.step(h)
        jaw.angle = state.phi + sg * amount  # land exactly (rounding of the steps)
        pose, vel = self._world(total)
        return SimState(pose, vel, wrap_2pi_float(phi_to), True, state.side, state.seconds + total, state.settled)

    def release(self, state: SimState) -> SimState:
        """The fence swings away: the part coasts to rest on the belt."""
        if not state.on_fence:
            return state
        self._start(state, state.phi, False)
        space, body = self._space, self._body
        v, dt = self.device.belt_speed, self.dt
        t = 0.0
        for _ in range(_COAST_STEPS):
            space.step(dt)
            t += dt
            if body.velocity.length < 1e-6 * v and abs(body.angular_velocity) < 1e-6 * v / self._r_max:
                break
        pose, _ = self._world(t)
        self._finish(False)
        return SimState(pose, (0.0, 0.0, 0.0), state.phi, False, 0, state.seconds + t, state.settled)
