"""Unicycle kinematics: the discrete actions and the exact arc of a held control.

State ``(x, y, theta)``: the reference point (axle centre) and the heading. Controls
``(v, omega)``: forward speed and turn rate, held for ``dt``; the motion is the exact
circular arc of radius ``v / omega`` (a straight segment when ``omega = 0``). The chord of
an arc of turn ``a = omega dt`` has length ``v dt sinc(a / 2)`` and the direction
``theta + a / 2``, a form that stays exact as ``omega -> 0``.

>>> integrate((0.0, 0.0, 0.0), 2.0, 0.0, 0.5).tolist()
[1.0, 0.0, 0.0]
>>> action_velocities(Action.CCW, speed=2.0, turn_rate=1.5)
(0.0, 1.5)
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import Any

import numpy as np

from envs.common.angles import wrap_pi, wrap_pi_float
from envs.common.jit import njit

__all__ = [
    "Action",
    "ACTIONS",
    "INVERSE",
    "REVISIT_CELL",
    "action_masks_after",
    "pose_cell",
    "unicycle_masks",
    "action_velocities",
    "integrate",
    "integrate_pose",
    "arc_poses",
    "arc_poses_into",
    "arc_end",
]


class Action(IntEnum):
    """The discrete actions of ``NHUnicycle-v0`` and the planners, numbered exactly."""

    FWD = 0  #: v = +speed
    REV = 1  #: v = -speed
    CCW = 2  #: omega = +turn_rate
    CW = 3  #: omega = -turn_rate


#: The actions' names in their numbering: ("fwd", "rev", "ccw", "cw").
ACTIONS = tuple(a.name.lower() for a in Action)


#: The action that undoes each one, by number: fwd <-> rev, ccw <-> cw. Held for the same ``dt``
#: right after it, it retraces the arc back to the same pose (up to rounding).
INVERSE = np.array([Action.REV, Action.FWD, Action.CW, Action.CCW], dtype=np.int64)


def action_masks_after(previous) -> np.ndarray:
    """The discrete actions worth taking after ``previous`` (an action number, ``None`` or ``-1``
    at an episode's start; or an array of them, giving one row per entry): every action but the
    one that undoes it, which only returns to the pose of a step ago (a step wasted twice, the
    two-step loop of a deterministic policy). No shortest path contains such a pair.

    >>> action_masks_after(Action.FWD).tolist(), bool(action_masks_after(None).all())
    ([True, False, True, True], True)
    >>> action_masks_after(np.array([2, -1])).tolist()
    [[True, True, True, False], [True, True, True, True]]
    """
    prev = np.asarray(-1 if previous is None else previous, dtype=np.int64)
    out = np.ones(prev.shape + (len(Action),), dtype=bool)
    rows = np.flatnonzero(prev.reshape(-1) >= 0)
    flat = out.reshape(-1, len(Action))
    flat[rows, INVERSE[prev.reshape(-1)[rows]]] = False
    return out


#: The cells of ``pose_cell``: 10 cm x 10 cm x 5 deg, the cell size of the NHP planner's
#: visited-cell grid (``baselines.nhp.plan``'s ``xy_res`` and ``theta_res``; NHP anchors its grid
#: at the world's lower corner, this one at the origin: the same cells where the world's bounds
#: start at multiples of 0.1 m, as the named and random worlds' do).
REVISIT_CELL = (0.1, math.radians(5))


def pose_cell(x: float, y: float, theta: float) -> tuple[int, int, int]:
    """The ``REVISIT_CELL`` cell of a pose: ``(floor(x / 0.1), floor(y / 0.1), floor(theta / 5 deg))``
    with ``theta`` taken in ``[0, 2*pi)``.

    >>> pose_cell(0.25, -0.05, -math.radians(2))
    (2, -1, 71)
    """
    xy, th = REVISIT_CELL
    return math.floor(x / xy), math.floor(y / xy), math.floor((theta % (2 * math.pi)) / th) % round(2 * math.pi / th)


def unicycle_masks(previous, pose, controls, dt: float, motion_free=None, visited=None) -> np.ndarray:
    """``NHUnicycleEnv.action_masks()``: ``action_masks_after(previous)``; with ``motion_free``
    (``CollisionChecker.motion_free``) the colliding motions ruled out as well, the undoing one
    allowed again where it is the only free one; with ``visited`` (a set of ``pose_cell``
    cells) the moves into those cells too. ``controls[a]`` is action ``a``'s ``(v, omega)``. A
    rule that would leave no action is dropped (collisions before revisits).
    """
    masks = action_masks_after(previous)
    x, y, th = (float(p) for p in pose)
    if motion_free is not None:
        free = np.array([motion_free((x, y, th), v, om, dt) for v, om in controls])
        masks = masks & free if (masks & free).any() else (free if free.any() else masks)
    if visited is not None:
        fresh = masks.copy()
        for a in np.flatnonzero(masks):
            if pose_cell(*integrate_pose(x, y, th, *controls[a], dt)) in visited:
                fresh[a] = False
        if fresh.any():
            masks = fresh
    return masks


def action_velocities(action: int, speed: float, turn_rate: float) -> tuple[float, float]:
    """(v, omega) of a discrete action (an :class:`Action` or its number)."""
    try:
        a = Action(action)
    except ValueError:
        raise ValueError(f"action: must be 0 (fwd), 1 (rev), 2 (ccw) or 3 (cw), got {action!r}") from None
    if a is Action.FWD:
        return float(speed), 0.0
    if a is Action.REV:
        return -float(speed), 0.0
    if a is Action.CCW:
        return 0.0, float(turn_rate)
    return 0.0, -float(turn_rate)


def integrate_pose(x: float, y: float, theta: float, v: float, omega: float, dt: float) -> tuple[float, float, float]:
    """Scalar ``integrate`` on plain floats (the env's step path, where numpy's overhead dominates)."""
    a = float(omega) * float(dt)
    h = a / 2
    chord = float(v) * float(dt) * (math.sin(h) / h if abs(h) > 1e-9 else 1.0 - h * h / 6)
    th = float(theta)
    return (float(x) + chord * math.cos(th + h), float(y) + chord * math.sin(th + h), wrap_pi_float(th + a))


def integrate(pose: Any, v, omega, dt) -> np.ndarray:
    """The pose after holding ``(v, omega)`` for ``dt`` from ``pose``, exactly along the arc.

    Vectorised: ``pose`` (..., 3) broadcasts with ``v``, ``omega``, ``dt``. Theta is
    wrapped to (-pi, pi].
    """
    p = np.asarray(pose, dtype=float)
    if p.shape == (3,) and np.ndim(v) == 0 and np.ndim(omega) == 0 and np.ndim(dt) == 0:
        return np.array(integrate_pose(p[0], p[1], p[2], v, omega, dt))
    x, y, th = p[..., 0], p[..., 1], p[..., 2]
    a = np.asarray(omega, dtype=float) * dt
    chord = np.asarray(v, dtype=float) * dt * np.sinc(a / (2 * np.pi))  # np.sinc(x) = sin(pi x)/(pi x)
    mid = th + a / 2
    return np.stack(np.broadcast_arrays(x + chord * np.cos(mid), y + chord * np.sin(mid), wrap_pi(th + a)), axis=-1)


@njit
def arc_poses(p0, v, omega, dt, n):
    """(N, n + 1, 3) poses at ``t = i dt / n`` along the arcs from poses ``p0`` (N, 3).

    Theta is not wrapped (the collision sweep wants it continuous along the motion).
    """
    N = p0.shape[0]
    out = np.empty((N, n + 1, 3))
    for i in range(n + 1):
        t = dt * i / n
        a = omega * t
        h = a / 2
        chord = v * t * (math.sin(h) / h if abs(h) > 1e-9 else 1.0 - h * h / 6)
        for k in range(N):
            th = p0[k, 2]
            out[k, i, 0] = p0[k, 0] + chord * math.cos(th + h)
            out[k, i, 1] = p0[k, 1] + chord * math.sin(th + h)
            out[k, i, 2] = th + a
    return out


@njit
def arc_poses_into(out, k, x, y, th, v, omega, dt, n):
    """``arc_poses`` of the one pose ``(x, y, th)`` written into ``out[k, :n + 1]`` (the same arithmetic):
    the vector env's sweep, without an array a motion."""
    for i in range(n + 1):
        t = dt * i / n
        a = omega * t
        h = a / 2
        chord = v * t * (math.sin(h) / h if abs(h) > 1e-9 else 1.0 - h * h / 6)
        out[k, i, 0] = x + chord * math.cos(th + h)
        out[k, i, 1] = y + chord * math.sin(th + h)
        out[k, i, 2] = th + a


@njit
def arc_end(x, y, th, v, omega, dt):
    """``arc_poses(p0, v, omega, dt, 1)[0, 1]`` of the pose ``(x, y, th)`` as three floats, the same
    arithmetic (``t = dt * 1 / 1 = dt``) without the arrays (the vector env's step, per env)."""
    a = omega * dt
    h = a / 2
    chord = v * dt * (math.sin(h) / h if abs(h) > 1e-9 else 1.0 - h * h / 6)
    return x + chord * math.cos(th + h), y + chord * math.sin(th + h), th + a
