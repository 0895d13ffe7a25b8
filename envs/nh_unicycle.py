"""NHUnicycle-v0: drive a nonholonomic unicycle to a goal pose among polygon obstacles.

## Description
A planar robot with state ``(x, y, theta)`` (reference point = axle centre, heading
``theta``) moves like a unicycle: it can drive forward or backward along its heading and
turn, but never slide sideways. The world is a rectangle whose bounds are walls, with
simple polygon obstacles (``envs.worlds``). The robot has a polygon or disk footprint;
collisions are checked continuously along each motion (``envs.unicycle.CollisionChecker``,
built on the Cspace transform of ``envs.cspace``), so a step that would pass through a thin
wall is a collision. This is the setting of the nonholonomic path planner (NHP) of the
Cspace lecture; its oracle is ``baselines.nhp``.

## Action Space
``action_type="discrete"`` (default): ``Discrete(4)``, numbered exactly

| Num | Action | Control                  |
|-----|--------|--------------------------|
| 0   | fwd    | v = +speed, omega = 0    |
| 1   | rev    | v = -speed, omega = 0    |
| 2   | ccw    | v = 0, omega = +turn_rate |
| 3   | cw     | v = 0, omega = -turn_rate |

``action_type="continuous"``: ``Box(-1, 1, (2,), float32)``, ``(v, omega) = (a[0] * speed,
a[1] * turn_rate)``. Either control is held for ``dt`` and integrated exactly along the arc.
An action outside the action space raises ``ValueError``.

## Observation Space
``Box(float32)`` of shape ``(n_rays + 5,)``, all entries bounded:

| Index            | Observation                                                    | Min | Max |
|------------------|----------------------------------------------------------------|-----|-----|
| 0 .. n_rays-1    | lidar range / max_range; ray k at theta + 2 pi k / n_rays from the reference point to the nearest obstacle edge or wall, capped at max_range | 0 | 1 |
| n_rays           | Euclidean distance to the goal / the world's diagonal          | 0   | 1   |
| n_rays + 1, + 2  | cos, sin of the goal's bearing in the robot frame               | -1  | 1   |
| n_rays + 3, + 4  | cos, sin of the heading error (goal theta - theta)              | -1  | 1   |

The heading-error entries are present even when ``goal_tolerance[1]`` is None.

## Rewards
Potential-based shaping (Ng, Harada and Russell 1999) on the obstacle-aware distance to
the goal ``D`` of ``envs.potential.distance_field`` (the same field the best-first planner
uses), with potential ``-D`` and no discount inside the shaping term, plus constants:

- ``PROGRESS_REWARD * (D(s) - D(s'))``: +1 per metre of progress along the field;
- ``-STEP_COST`` = -0.01 per step;
- ``+GOAL_BONUS`` = +10 on reaching the goal;
- ``-COLLISION_PENALTY`` = -10 on a collision (the robot does not move).

The field is computed for a disk of radius ``max(0, inscribed_radius - resolution sqrt(2))``
about the reference point at resolution 0.2 m (``env.potential``), so that the grid nodes
around a collision-free reference point are free nodes; a reference point that the field
cannot reach gives no progress term. Walls thinner than the resolution may leak the field
(not the robot).

## Starting State
A random collision-free start and goal pose, at least 3 m apart, both with clearance for
the footprint's circumscribed disk and connected by a path of that disk
(``envs.worlds.connected``, conservative), so the goal is reachable (the unicycle can turn
in place). ``reset(options=...)`` takes any of ``"start": (x, y, theta)``,
``"goal": (x, y, theta)`` (``(x, y)`` when the heading tolerance is None) and ``"world"``
(a name, ``World`` or dict; it replaces the env's world from this reset on). A given start
or goal must be in bounds, finite and collision-free (else ``ValueError``); a missing one
is drawn as above (connected to the given one). With ``world="random"`` every reset
without a ``"world"`` option draws new obstacles from ``np_random``.

## Episode End
Terminated when the reference point is within ``goal_tolerance[0]`` metres of the goal and
the heading within ``goal_tolerance[1]`` radians (unless None), or on a collision: the
footprint would touch an obstacle or leave the bounds somewhere along the step; the robot
then stays where it was. Truncated by the ``TimeLimit`` of 500 steps (registration).

## Arguments
``gym.make("NHUnicycle-v0", world="maze", footprint=None, action_type="discrete",
speed=2.0, turn_rate=pi/2, dt=0.1, n_rays=32, max_range=4.0,
goal_tolerance=(0.2, radians(15)), render_mode=None)``

- ``world``: a name in ``envs.worlds.WORLDS`` ("empty", "corridor", "maze", "bugtrap",
  "forest", "random"), a ``World``, or a ``World.to_dict()`` dict.
- ``footprint``: a float (disk radius, m) or a polygon in the body frame (origin at the axle
  centre, x forward); default a 0.4 m x 0.3 m rectangle centred on the origin.

## info keys
``"pose"`` (x, y, theta), ``"goal"`` (x, y, theta), ``"is_success"``, ``"collision"``,
``"path_length"`` (m travelled by the reference point this episode), ``"switches"``
(action changes: for continuous actions, changes of the motion mode ``(sign v, sign omega)``),
``"elapsed"`` (s of simulated time).

## Version History
- v0: initial version.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .checks import check_goal_tolerance
from .checks import check_positive as _positive
from .potential import DistanceField, distance_field
from .rendering import PygameWindow, surface_to_rgb
from .unicycle import (HAVE_NUMBA, CollisionChecker, Footprint, _lidar_cache_nb, _lidar_kernel, _njit,
                       action_velocities, integrate_pose, lidar, wrap_angle)
from .worlds import World, connected, make_world

__all__ = ["NHUnicycleEnv"]

# The shaping field's grid: 0.2 m keeps a reset's Dijkstra run near a millisecond on a
# 10 m x 10 m world (0.1 m costs four times that, for no visible change in the shaping).
_FIELD_RES = 0.2
_CONNECT_RES = 0.1
_MIN_GOAL_DISTANCE = 3.0


@_njit
def _observation_kernel(x, y, th, seg, rays, max_range, starts, gx, gy, gth, diag):
    """The whole observation in one compiled call (the numpy path in ``_obs`` is the reference)."""
    ranges = _lidar_kernel(x, y, th, seg, rays, max_range, starts)
    n = ranges.shape[0]
    out = np.empty(n + 5, dtype=np.float32)
    for k in range(n):
        out[k] = ranges[k] / max_range
    dx, dy = gx - x, gy - y
    d = math.hypot(dx, dy)
    b = math.atan2(dy, dx) - th if d > 0 else 0.0
    out[n] = min(d / diag, 1.0)
    out[n + 1] = math.cos(b)
    out[n + 2] = math.sin(b)
    out[n + 3] = math.cos(gth - th)
    out[n + 4] = math.sin(gth - th)
    return out


class NHUnicycleEnv(PygameWindow, gym.Env):
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    PROGRESS_REWARD = 1.0
    STEP_COST = 0.01
    GOAL_BONUS = 10.0
    COLLISION_PENALTY = 10.0

    def __init__(self, world: Any = "maze", footprint: Any = None, action_type: str = "discrete",
                 speed: float = 2.0, turn_rate: float = math.pi / 2, dt: float = 0.1, n_rays: int = 32,
                 max_range: float = 4.0, goal_tolerance: Any = (0.2, math.radians(15)),
                 render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if action_type not in ("discrete", "continuous"):
            raise ValueError(f"action_type: must be 'discrete' or 'continuous', got {action_type!r}")
        self.render_mode = render_mode
        self.action_type = action_type
        self.speed = _positive(speed, "speed")
        self.turn_rate = _positive(turn_rate, "turn_rate")
        self.dt = _positive(dt, "dt")
        if isinstance(n_rays, bool) or not isinstance(n_rays, (int, np.integer)) or n_rays < 1:
            raise ValueError(f"n_rays: must be a positive integer, got {n_rays!r}")
        self.n_rays = int(n_rays)
        self.max_range = _positive(max_range, "max_range")
        self.goal_tolerance = check_goal_tolerance(goal_tolerance)
        self.footprint = Footprint.from_spec(footprint)
        # a name is kept as the spec, so that "random" draws a new world at every reset
        initial = make_world(world, np.random.default_rng(0))
        self._world_spec = world if isinstance(world, str) else initial
        self._set_world(initial)

        self._discrete_controls = [action_velocities(a, self.speed, self.turn_rate) for a in range(4)]
        if action_type == "discrete":
            self.action_space = spaces.Discrete(4)
        else:
            self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        low = np.concatenate([np.zeros(self.n_rays + 1), -np.ones(4)]).astype(np.float32)
        high = np.ones(self.n_rays + 5, dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

        self.pose = np.zeros(3)
        self.goal = np.zeros(3)
        self.potential: DistanceField | None = None
        self._last_mode = None
        self._path_length = 0.0
        self._switches = 0
        self._steps = 0
        self._trail: list[tuple[float, float]] = []
        self._last_success = False
        self._last_collision = False

    # ------------------------------------------------------------------ setup helpers
    def _set_world(self, world: World) -> None:
        self.world = world
        self.collision_checker = CollisionChecker(world, self.footprint)
        self._diag = math.hypot(world.width, world.height)
        self._field_radius = max(0.0, self.footprint.inscribed_radius - _FIELD_RES * math.sqrt(2) - 1e-9)

    def _check_pose(self, value: Any, name: str, need_heading: bool = True) -> np.ndarray:
        try:
            p = np.asarray(value, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ValueError(f"options[{name!r}]: expected (x, y, theta), got {value!r}") from None
        if p.shape == (2,) and not need_heading:
            p = np.array([p[0], p[1], 0.0])
        if p.shape != (3,):
            raise ValueError(f"options[{name!r}]: expected (x, y, theta), got {value!r}")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"options[{name!r}]: must be finite, got {p.tolist()}")
        if not self.world.in_bounds(p[0], p[1]):
            raise ValueError(f"options[{name!r}]: {p[:2].tolist()} is outside the bounds {self.world.bounds}")
        p[2] = wrap_angle(p[2])
        if not self.collision_checker.pose_free(p):
            raise ValueError(f"options[{name!r}]: pose {p.tolist()} is in collision")
        return p

    def _open_pose(self) -> np.ndarray | None:
        """A random free pose whose reference point has room for the circumscribed disk."""
        xmin, ymin, xmax, ymax = self.world.bounds
        # what envs.worlds.connected asks of an end point: its nearest grid node free for the
        # disk grown by half a cell, and the segment to that node free for the disk
        need = self.footprint.circumscribed_radius + _CONNECT_RES / 2
        low, high = (xmin, ymin, -math.pi), (xmax, ymax, math.pi)
        for _ in range(200):
            p = self.np_random.uniform(low, high)
            if self.collision_checker.clearance_bound(p[0], p[1]) > need and self.collision_checker.pose_free(p):
                return p
        return None

    def _draw_partner(self, fixed: np.ndarray) -> np.ndarray | None:
        R = self.footprint.circumscribed_radius
        for _ in range(100):
            p = self._open_pose()
            if p is None:
                return None
            if math.hypot(*(p[:2] - fixed[:2])) >= _MIN_GOAL_DISTANCE and connected(
                    self.world, R, fixed[:2], p[:2], _CONNECT_RES):
                return p
        return None

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = {} if options is None else options
        if not isinstance(options, dict):
            raise ValueError(f"options: expected a dict, got {type(options).__name__}")
        unknown = set(options) - {"start", "goal", "world"}
        if unknown:
            raise ValueError(f"options: unknown keys {sorted(unknown)}; allowed: 'start', 'goal', 'world'")
        if "world" in options:
            spec = options["world"]
            world = make_world(spec, self.np_random)
            self._world_spec = spec if isinstance(spec, str) else world
            self._set_world(world)
        elif self._world_spec == "random":
            self._set_world(make_world("random", self.np_random))
        head_needed = self.goal_tolerance[1] is not None
        given_start = self._check_pose(options["start"], "start") if "start" in options else None
        given_goal = self._check_pose(options["goal"], "goal", head_needed) if "goal" in options else None
        redraw_world = self._world_spec == "random" and "world" not in options and given_start is None \
            and given_goal is None
        start, goal = given_start, given_goal
        for _ in range(20 if redraw_world else 3):
            start, goal = given_start, given_goal
            if start is None and goal is None:
                start = self._open_pose()
            if start is not None and goal is None:
                goal = self._draw_partner(start)
            elif goal is not None and start is None:
                start = self._draw_partner(goal)
            if start is not None and goal is not None:
                break
            if redraw_world:  # no room for a connected pair in this random world: draw another
                self._set_world(make_world("random", self.np_random))
        if start is None or goal is None:
            raise ValueError(f"world: found no connected start and goal {_MIN_GOAL_DISTANCE} m apart "
                             f"for this footprint in {self.world!r}")
        self.pose = start.copy()
        self.goal = goal.copy()
        self.potential = distance_field(self.world, self.goal[:2], self._field_radius, _FIELD_RES)
        self._phi = self.potential.at(self.pose[0], self.pose[1])
        self._last_mode = None
        self._path_length = 0.0
        self._switches = 0
        self._steps = 0
        self._last_collision = False
        self._last_success = self._at_goal(*self.pose.tolist(), *self.goal.tolist())
        self._trail = [(float(self.pose[0]), float(self.pose[1]))]
        if self.render_mode == "human":
            self.render()
        return self._obs(*self.pose.tolist(), *self.goal.tolist()), self._info()

    def _controls(self, action: Any) -> tuple[float, float, Any]:
        if self.action_type == "discrete":
            if isinstance(action, (bool, np.bool_)):
                raise ValueError(f"action: must be an integer in 0..3, got {action!r}")
            try:
                a = int(action)
            except (TypeError, ValueError):
                raise ValueError(f"action: must be an integer in 0..3, got {action!r}") from None
            if a != action or not 0 <= a <= 3:
                raise ValueError(f"action: must be an integer in 0..3 (0 fwd, 1 rev, 2 ccw, 3 cw), got {action!r}")
            v, om = self._discrete_controls[a]
            return v, om, a
        try:
            arr = action if isinstance(action, np.ndarray) else np.asarray(action, dtype=np.float64)
            if arr.shape != (2,):
                raise ValueError
            a0, a1 = float(arr[0]), float(arr[1])
        except (TypeError, ValueError):
            raise ValueError(f"action: expected 2 numbers in [-1, 1], got {action!r}") from None
        if not (-1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0):  # also refuses NaN
            raise ValueError(f"action: expected 2 finite numbers in [-1, 1], got {action!r}")
        v, om = a0 * self.speed, a1 * self.turn_rate
        # the motion mode for the switch count: signs of v and omega, with a small dead band
        mode = ((a0 > 1e-3) - (a0 < -1e-3), (a1 > 1e-3) - (a1 < -1e-3))
        return v, om, mode

    def step(self, action: Any):
        v, om, mode = self._controls(action)
        if self._last_mode is not None and mode != self._last_mode:
            self._switches += 1
        self._last_mode = mode
        self._steps += 1
        reward = -self.STEP_COST
        x, y, th = self.pose.tolist()  # plain floats: numpy scalars are slow on this path
        collision = not self.collision_checker.motion_free((x, y, th), v, om, self.dt)
        if collision:
            reward -= self.COLLISION_PENALTY
        else:
            x, y, th = integrate_pose(x, y, th, v, om, self.dt)
            self.pose = np.array((x, y, th))
            self._path_length += abs(v) * self.dt
            phi = self.potential.at(x, y)
            if phi < math.inf and self._phi < math.inf:
                reward += self.PROGRESS_REWARD * (self._phi - phi)
            self._phi = phi
            if self.render_mode is not None:
                self._trail.append((x, y))
        gx, gy, gth = self.goal.tolist()
        success = (not collision) and self._at_goal(x, y, th, gx, gy, gth)
        if success:
            reward += self.GOAL_BONUS
        self._last_success, self._last_collision = success, collision
        if self.render_mode == "human":
            self.render()
        return self._obs(x, y, th, gx, gy, gth), float(reward), bool(success or collision), False, self._info()

    def _at_goal(self, x: float, y: float, th: float, gx: float, gy: float, gth: float) -> bool:
        dx, dy = gx - x, gy - y
        if dx * dx + dy * dy > self.goal_tolerance[0] ** 2:
            return False
        tol = self.goal_tolerance[1]
        return tol is None or abs(wrap_angle(gth - th)) <= tol

    def _obs(self, x: float, y: float, th: float, gx: float, gy: float, gth: float) -> np.ndarray:
        if HAVE_NUMBA:
            seg, rays, starts = _lidar_cache_nb(self.world, self.n_rays)
            return _observation_kernel(x, y, th, seg, rays, self.max_range, starts, gx, gy, gth, self._diag)
        out = np.empty(self.n_rays + 5, dtype=np.float32)
        out[: self.n_rays] = lidar(self.world, (x, y, th), self.n_rays, self.max_range) / self.max_range
        dx, dy = gx - x, gy - y
        d = math.hypot(dx, dy)
        b = math.atan2(dy, dx) - th if d > 0 else 0.0
        he = gth - th
        out[self.n_rays:] = (min(d / self._diag, 1.0), math.cos(b), math.sin(b), math.cos(he), math.sin(he))
        return out  # every entry is in its bounds by construction (ranges are capped, cos/sin in [-1, 1])

    def _info(self) -> dict:
        return {
            "pose": self.pose.copy(),
            "goal": self.goal.copy(),
            "is_success": bool(self._last_success),
            "collision": bool(self._last_collision),
            "path_length": float(self._path_length),
            "switches": int(self._switches),
            "elapsed": float(self._steps * self.dt),
        }

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; set render_mode at construction")
            return None
        import pygame  # lazily: an env that never renders never needs a display

        size = 600
        surf = pygame.Surface((size, size))
        xmin, ymin, xmax, ymax = self.world.bounds
        scale = (size - 20) / max(self.world.width, self.world.height)

        def px(x, y):
            return (10 + (x - xmin) * scale, size - 10 - (y - ymin) * scale)

        surf.fill((255, 255, 255))
        pygame.draw.rect(surf, (40, 40, 40), pygame.Rect(*px(xmin, ymax), self.world.width * scale,
                                                          self.world.height * scale), 2)
        for o in self.world.obstacles:
            pygame.draw.polygon(surf, (120, 120, 120), [px(*v) for v in o])
        if len(self._trail) > 1:
            pygame.draw.lines(surf, (250, 150, 50), False, [px(*p) for p in self._trail], 2)
        ranges = lidar(self.world, self.pose, self.n_rays, self.max_range)
        x, y, th = self.pose
        for k, r in enumerate(ranges):
            a = th + 2 * math.pi * k / self.n_rays
            pygame.draw.line(surf, (255, 170, 170), px(x, y), px(x + r * math.cos(a), y + r * math.sin(a)), 1)
        gx, gy, gth = self.goal
        pygame.draw.circle(surf, (60, 180, 60), px(gx, gy), max(2, int(self.goal_tolerance[0] * scale)), 2)
        self._draw_robot(surf, px, scale, self.goal, (60, 180, 60), 2)
        self._draw_robot(surf, px, scale, self.pose, (40, 90, 220), 0)
        if self.render_mode == "human":
            self._show(surf, "NHUnicycle-v0")
            return None
        return surface_to_rgb(surf)

    def _draw_robot(self, surf, px, scale, pose, colour, width):
        import pygame

        x, y, th = (float(p) for p in pose)
        if self.footprint.is_disk:
            pygame.draw.circle(surf, colour, px(x, y), max(2, int(self.footprint.radius * scale)), width)
        else:
            c, s = math.cos(th), math.sin(th)
            pts = [px(x + c * vx - s * vy, y + s * vx + c * vy) for vx, vy in self.footprint.vertices]
            pygame.draw.polygon(surf, colour, pts, width)
        tip = 1.2 * max(self.footprint.circumscribed_radius, 0.1)
        pygame.draw.line(surf, (0, 0, 0), px(x, y), px(x + tip * math.cos(th), y + tip * math.sin(th)), 2)
