"""NHUnicycle-v0: drive a nonholonomic unicycle to a goal pose among polygon obstacles.

The manual is :class:`NHUnicycleEnv`'s docstring. The models it stands on: ``envs.navigation.worlds``
(worlds), ``envs.navigation.footprint``, ``envs.navigation.kinematics`` (actions, exact arcs),
``envs.navigation.collision`` (continuous collision checks), ``envs.navigation.lidar`` and ``envs.navigation.distance_field``
(the shaping field); its oracle is ``baselines.nhp``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs.common.angles import wrap_pi_float
from envs.common.checks import check_goal_tolerance, check_int, check_positive
from envs.common.rendering import PygameWindow, surface_to_rgb
from envs.navigation.clearance import connected
from envs.navigation.collision import check_pose, collision_checker
from envs.navigation.distance_field import DistanceField, distance_field, precompute_distance_rows
from envs.navigation.drawing import draw_world_scene
from envs.navigation.footprint import Footprint
from envs.navigation.kinematics import (
    REVISIT_CELL,
    Action,
    action_velocities,
    integrate_pose,
    pose_cell,
    unicycle_masks,
)
from envs.navigation.lidar import lidar_tables
from envs.navigation.observations import (
    OBS_TYPES,
    DictObservation,
    action_features,
    vector_observation_kernel,
    vector_observation_space,
)
from envs.navigation.worlds import World, is_shared_layout, make_world

__all__ = ["NHUnicycleEnv", "MAX_RAYS"]

# The shaping field's grid: 0.2 m keeps a reset's Dijkstra run near a millisecond on a
# 10 m x 10 m world (0.1 m costs four times that, for no visible change in the shaping).
FIELD_RES = 0.2
CONNECT_RES = 0.1
MIN_GOAL_DISTANCE = 3.0
#: Most lidar rays an env accepts (the observation grows with them).
MAX_RAYS = 4096
REWARD_TERMS = ("progress", "step", "goal", "collision")


class NHUnicycleEnv(PygameWindow, gym.Env):
    """Drive a nonholonomic unicycle to a goal pose among polygon obstacles.

    ## Description
    A planar robot with state ``(x, y, theta)`` (reference point = axle centre, heading
    ``theta``) moves like a unicycle: it can drive forward or backward along its heading
    and turn, but never slide sideways. The world is a rectangle whose bounds are walls,
    with simple polygon obstacles (``envs.navigation.worlds``). The robot has a polygon or disk
    footprint; collisions are checked continuously along each motion
    (``envs.navigation.collision.CollisionChecker``, built on the Cspace transform of ``envs.navigation.cspace``),
    so a step that would pass through a thin wall is a collision. This is the setting of
    the nonholonomic path planner (NHP) of the Cspace lecture; its oracle is ``baselines.nhp``.

    ## Action Space
    ``action_type="discrete"`` (default): ``Discrete(4)``, numbered as ``envs.navigation.kinematics.Action``

    | Num | Action     | Control                   |
    |-----|------------|---------------------------|
    | 0   | Action.FWD | v = +speed, omega = 0     |
    | 1   | Action.REV | v = -speed, omega = 0     |
    | 2   | Action.CCW | v = 0, omega = +turn_rate |
    | 3   | Action.CW  | v = 0, omega = -turn_rate |

    ``action_type="continuous"``: ``Box(-1, 1, (2,), float32)``, ``(v, omega) = (a[0] *
    speed, a[1] * turn_rate)``. Either control is held for ``dt`` and integrated exactly
    along the arc. An action outside the action space raises ``ValueError`` naming it.

    ## Action Masks
    ``action_masks()`` (discrete actions; sb3-contrib's ``MaskablePPO`` convention) is ``False``
    for the action that undoes the last one (fwd after rev, ccw after cw: back to the pose of a
    step ago) and, with ``mask_revisits=True``, for each action whose next pose lies in a cell
    the robot has visited this episode (``envs.navigation.kinematics.pose_cell``, NHP's 10 cm x 10 cm x
    5 deg grid, after NHP's rule of never expanding a visited cell); with
    ``mask_collisions=True``, for each action whose motion would collide (NHP's other pruning
    rule; the undoing action is allowed again when it is the only free one). A rule that would
    leave no action is dropped (collisions last). The masks rule out the loops a deterministic
    policy can fall into (a shortest path never undoes its last action); without
    ``mask_collisions`` the undo rule can leave only colliding moves in a dead end, where the
    undoing move (it retraces a free motion) is the free one.

    ## Observation Space
    ``Box(float32)`` of shape ``(n_rays + 5,)``, all entries bounded:

    | Index           | Observation                                                   | Min | Max |
    |-----------------|---------------------------------------------------------------|-----|-----|
    | 0 .. n_rays-1   | lidar range / max_range, ray k at theta + 2 pi k / n_rays (``envs.navigation.lidar``) | 0 | 1 |
    | n_rays          | Euclidean distance to the goal / the world's diagonal         | 0   | 1   |
    | n_rays + 1, + 2 | cos, sin of the goal's bearing in the robot frame             | -1  | 1   |
    | n_rays + 3, + 4 | cos, sin of the heading error (goal theta - theta)            | -1  | 1   |

    The heading-error entries are present even when ``goal_tolerance[1]`` is None.
    ``obs_type="dict"``: a ``Dict`` of float32 Boxes (``envs.navigation.observations``; robot frame x forward,
    y left; ``S = grid_size`` cells of ``c = grid_resolution`` m); ``"lidar"`` (n_rays,) as above, and:

    | Key         | Shape    | Observation                                                  | Min | Max |
    |-------------|----------|--------------------------------------------------------------|-----|-----|
    | grid        | (2,S,S)  | cell (i, j) at body ((i - (S-1)/2) c, (j - (S-1)/2) c): [0] obstacle proximity 1 - min(clearance / 1 m, 1); [1] (D(cell) - D(robot)) / (S c / sqrt 2), clipped, 1 where unreachable | -1 | 1 |
    | goal        | (7,)     | goal x, y in the robot frame / diagonal, then / 1 m (clipped); cos, sin heading error; distance / diagonal | -1 | 1 |
    | odometry    | (4,)     | the pose in the start pose's frame: x, y / diagonal; cos, sin of theta - theta_start | -1 | 1 |
    | prev_action | (4,)/(2,)| the last action, one-hot (discrete) or (a0, a1); zeros after reset | -1 | 1 |
    | field       | (3,)     | cos, sin (robot frame) of the field's steepest descent on a 0.3 m ring (0, 0 if none); D / (2 diagonal) | -1 | 1 |

    ## Rewards
    Potential-based shaping (Ng, Harada and Russell 1999) on the obstacle-aware distance
    to the goal ``D`` of ``envs.navigation.distance_field.distance_field`` (the field the best-first
    planner uses), with potential ``-D`` and no discount inside the shaping term, plus
    constants; each term of the last reward is in ``info["reward_terms"]`` (same keys
    every step, 0 when a term did not apply; their sum is the reward):

    - ``"progress"``: ``progress_reward * (D(s) - D(s'))`` (+1 per metre along the field);
    - ``"step"``: ``-step_cost`` (-0.01) every step;
    - ``"goal"``: ``+goal_bonus`` (+10) on reaching the goal;
    - ``"collision"``: ``-collision_penalty`` (-10) on a collision (the robot does not move).

    The field is computed for a disk of radius ``max(0, inscribed_radius - resolution
    sqrt(2))`` about the reference point at resolution 0.2 m (``env.potential``), so that
    the grid nodes around a collision-free reference point are free nodes; a reference
    point that the field cannot reach gives no progress term. Walls thinner than the
    resolution may leak the field (not the robot).

    ## Starting State
    A random collision-free start and goal pose, at least 3 m apart, both with clearance
    for the footprint's circumscribed disk and connected by a path of that disk
    (``envs.navigation.clearance.connected``, conservative), so the goal is reachable (the unicycle can
    turn in place). ``reset(options=...)`` takes any of ``"start": (x, y, theta)``,
    ``"goal": (x, y, theta)`` (``(x, y)`` when the heading tolerance is None) and
    ``"world"`` (a name, ``World`` or dict; it replaces the env's world from this reset
    on). A given start or goal must be in bounds, finite and collision-free (else
    ``ValueError``); a missing one is drawn as above (connected to the given one). With
    ``world="random"`` every reset without a ``"world"`` option draws new obstacles from
    ``np_random``.

    ## Episode End
    1. Termination: the reference point is within ``goal_tolerance[0]`` metres of the
       goal and the heading within ``goal_tolerance[1]`` radians (unless None).
    2. Termination: a collision: the footprint would touch an obstacle or leave the
       bounds somewhere along the step; the robot then stays where it was.
    3. Truncation: the ``TimeLimit`` of 500 steps (registration).

    ## info
    ``"pose"`` and ``"goal"`` ((3,) float arrays), ``"is_success"``, ``"collision"``,
    ``"path_length"`` (m travelled by the reference point this episode), ``"switches"``
    (action changes; for continuous actions, changes of the motion mode ``(sign v, sign
    omega)``), ``"elapsed"`` (s of simulated time), ``"reward_terms"`` (a dict of floats,
    see Rewards). Every value has a fixed shape, so the info batches in Gymnasium's
    vector envs.

    ## Arguments
    >>> import gymnasium as gym
    >>> import envs
    >>> env = gym.make("NHUnicycle-v0", world="maze", footprint=0.2)
    >>> env
    <TimeLimit<OrderEnforcing<PassiveEnvChecker<NHUnicycleEnv<NHUnicycle-v0>>>>>
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, sorted(info["reward_terms"])
    ((37,), ['collision', 'goal', 'progress', 'step'])

    | Argument          | Default             | Meaning                                          |
    |-------------------|---------------------|--------------------------------------------------|
    | world             | "maze"              | a name in ``envs.navigation.worlds.WORLDS`` ("empty", "corridor", "maze", "bugtrap", "forest", "random"), a ``World`` or a ``World.to_dict()`` dict |
    | footprint         | None                | a float (disk radius, m) or a body-frame polygon (origin at the axle, x forward); None: a 0.4 m x 0.3 m rectangle centred on the axle |
    | action_type       | "discrete"          | "discrete" or "continuous"                       |
    | speed, turn_rate, dt | 2.0, pi / 2, 0.1 | m/s of a translation (``a[0] = 1``), rad/s of a turn, s a control is held; ``turn_rate * dt <= pi`` |
    | n_rays, max_range | 32, 4.0             | lidar rays (1 .. ``MAX_RAYS``) and their range (m) |
    | goal_tolerance    | (0.2, radians(15))  | (position m, heading rad or None)                |
    | progress_reward, step_cost, goal_bonus, collision_penalty | 1.0, 0.01, 10.0, 10.0 | reward weights (>= 0), see Rewards |
    | obs_type, grid_size, grid_resolution | "vector", 16, 0.25 | "vector" or "dict" (see Observation Space) |
    | mask_revisits, mask_collisions | False, False | ``action_masks()`` also rules out moves into visited cells, colliding moves (see Action Masks) |
    | render_mode       | None                | None, "human" or "rgb_array"                     |

    ## Version History
    - v0: initial version (later: ``info["reward_terms"]``, the reward weights, ``obs_type``).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        world: Any = "maze",
        footprint: Any = None,
        action_type: str = "discrete",
        speed: float = 2.0,
        turn_rate: float = math.pi / 2,
        dt: float = 0.1,
        n_rays: int = 32,
        max_range: float = 4.0,
        goal_tolerance: Any = (0.2, math.radians(15)),
        progress_reward: float = 1.0,
        step_cost: float = 0.01,
        goal_bonus: float = 10.0,
        collision_penalty: float = 10.0,
        obs_type: str = "vector",
        grid_size: int = 16,
        grid_resolution: float = 0.25,
        mask_revisits: bool = False,
        mask_collisions: bool = False,
        render_mode: str | None = None,
    ):
        if render_mode is not None and (
            not isinstance(render_mode, str) or render_mode not in self.metadata["render_modes"]
        ):
            raise ValueError(
                f"render_mode: must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        if not isinstance(action_type, str) or action_type not in ("discrete", "continuous"):
            raise ValueError(f"action_type: must be 'discrete' or 'continuous', got {action_type!r}")
        if not isinstance(obs_type, str) or obs_type not in OBS_TYPES:
            raise ValueError(f"obs_type: must be one of {OBS_TYPES}, got {obs_type!r}")
        for name, flag in (("mask_revisits", mask_revisits), ("mask_collisions", mask_collisions)):
            if not isinstance(flag, (bool, np.bool_)):
                raise ValueError(f"{name}: must be True or False, got {flag!r}")
        self.render_mode = render_mode
        self.action_type = action_type
        self.obs_type = obs_type
        self.mask_revisits, self.mask_collisions = bool(mask_revisits), bool(mask_collisions)
        self.speed = check_positive(speed, "speed")
        self.turn_rate = check_positive(turn_rate, "turn_rate")
        self.dt = check_positive(dt, "dt")
        if self.turn_rate * self.dt > math.pi:
            raise ValueError(
                f"turn_rate: turn_rate * dt must be at most pi (half a turn a step), got {self.turn_rate} * {self.dt}"
            )
        step, turn = self.speed * self.dt, self.turn_rate * self.dt
        if self.mask_revisits and not (step / math.sqrt(2) > REVISIT_CELL[0] and turn > REVISIT_CELL[1]):
            raise ValueError(
                f"mask_revisits: every step must leave its cell {REVISIT_CELL} (m, rad): speed * dt "
                f"/ sqrt(2) and turn_rate * dt must exceed them, got {step:.3g} m, {turn:.3g} rad"
            )
        self.n_rays = check_int(n_rays, "n_rays", minimum=1)
        if self.n_rays > MAX_RAYS:
            raise ValueError(f"n_rays: must be at most {MAX_RAYS}, got {n_rays!r}")
        self.max_range = check_positive(max_range, "max_range")
        self.goal_tolerance = check_goal_tolerance(goal_tolerance)
        for name, value in (
            ("progress_reward", progress_reward),
            ("step_cost", step_cost),
            ("goal_bonus", goal_bonus),
            ("collision_penalty", collision_penalty),
        ):
            setattr(self, name, check_positive(value, name, allow_zero=True))
        self.footprint = Footprint.from_spec(footprint)
        # a name is kept as the spec, so that "random" draws a new world at every reset
        initial = make_world(world, np.random.default_rng(0))
        self._world_spec = world if isinstance(world, str) else initial
        self._set_world(initial)

        self._discrete_controls = [action_velocities(a, self.speed, self.turn_rate) for a in Action]
        if action_type == "discrete":
            self.action_space = spaces.Discrete(len(Action))
        else:
            self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._dict_obs = (
            DictObservation(self.n_rays, self.max_range, grid_size, grid_resolution, action_type)
            if obs_type == "dict"
            else None
        )
        self.observation_space = self._dict_obs.space() if self._dict_obs else vector_observation_space(self.n_rays)

        self.pose, self.goal = np.zeros(3), np.zeros(3)
        self.potential: DistanceField | None = None
        self._start_episode()

    def _start_episode(self) -> None:
        self._last_mode = None
        self._start, self._prev_action = self.pose.copy(), action_features(None, self.action_type)
        self._path_length = 0.0
        self._switches = 0
        self._steps = 0
        self._last_success = self._last_collision = False
        self._terms = dict.fromkeys(REWARD_TERMS, 0.0)
        self._trail: list[tuple[float, float]] = [(float(self.pose[0]), float(self.pose[1]))]
        self._visited = {pose_cell(*self._trail[0], float(self.pose[2]))} if self.mask_revisits else None

    # ------------------------------------------------------------------ setup helpers
    def _set_world(self, world: World) -> None:
        self.world = world
        self.collision_checker = collision_checker(world, self.footprint)
        xmin, ymin, xmax, ymax = world.bounds
        # the pose draw's bounds as arrays once: numpy converts tuples at every draw
        self._pose_low = np.array((xmin, ymin, -math.pi))
        self._pose_span = np.array((xmax, ymax, math.pi)) - self._pose_low
        self._diag = math.hypot(world.width, world.height)
        self._field_radius = max(0.0, self.footprint.inscribed_radius - FIELD_RES * math.sqrt(2) - 1e-9)

    def _open_pose(self) -> np.ndarray | None:
        """A random free pose whose reference point has room for the circumscribed disk."""
        # what envs.navigation.clearance.connected asks of an end point: its nearest grid node free for the
        # disk grown by half a cell, and the segment to that node free for the disk
        need = self.footprint.circumscribed_radius + CONNECT_RES / 2
        checker = self.collision_checker
        for _ in range(200):
            # np_random.uniform(low, high)'s numbers (numpy computes low + (high - low) * u), where
            # uniform with array bounds took 20 us a call (benchmarks/bench_nh_unicycle.py)
            p = self._pose_low + self._pose_span * self.np_random.random(3)
            if checker.clearance_exceeds(p[0], p[1], need) and checker.pose_free(p):
                return p
        return None

    def _draw_partner(self, fixed: np.ndarray) -> np.ndarray | None:
        R = self.footprint.circumscribed_radius
        for _ in range(100):
            p = self._open_pose()
            if p is None:
                return None
            if math.hypot(*(p[:2] - fixed[:2])) >= MIN_GOAL_DISTANCE and connected(
                self.world, R, fixed[:2], p[:2], CONNECT_RES
            ):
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
            raise ValueError(f"options: unknown keys {sorted(map(repr, unknown))}; allowed: 'start', 'goal', 'world'")
        if "world" in options:
            spec = options["world"]
            world = make_world(spec, self.np_random)
            self._world_spec = spec if isinstance(spec, str) else world
            self._set_world(world)
        elif self._world_spec == "random":
            self._set_world(make_world("random", self.np_random))
        head_needed = self.goal_tolerance[1] is not None
        given_start = self._option_pose(options, "start", True)
        given_goal = self._option_pose(options, "goal", head_needed)
        redraw_world = (
            self._world_spec == "random" and "world" not in options and given_start is None and given_goal is None
        )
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
            raise ValueError(
                f"world: found no connected start and goal {MIN_GOAL_DISTANCE} m apart "
                f"for this footprint in {self.world!r}"
            )
        self.pose = start.copy()
        self.goal = goal.copy()
        if is_shared_layout(self.world):
            # a named layout's every goal cell comes up in the end: its rows, computed once per
            # process at the first reset (0.2-0.6 s), make each field a minimum over four rows;
            # computed per goal instead, they cost 3 ms a reset for the first ~10k steps
            # (benchmarks/bench_nh_unicycle.py's first resets)
            precompute_distance_rows(self.world, self._field_radius, FIELD_RES)
        self.potential = distance_field(self.world, self.goal[:2], self._field_radius, FIELD_RES)
        self._phi = self.potential.at(self.pose[0], self.pose[1])
        self._start_episode()
        self._last_success = self._at_goal(*self.pose.tolist(), *self.goal.tolist())
        if self.render_mode == "human":
            self.render()
        return self._obs(*self.pose.tolist(), *self.goal.tolist()), self._info()

    def _option_pose(self, options: dict, key: str, need_heading: bool) -> np.ndarray | None:
        return (
            check_pose(options[key], f"options[{key!r}]", self.collision_checker, need_heading)
            if key in options
            else None
        )

    def _controls(self, action: Any) -> tuple[float, float, Any]:
        # action_space.contains decides; the usual types take a fast path with the same answer
        # (contains costs several microseconds, a sizeable part of a step)
        space = self.action_space
        if self.action_type == "discrete":
            if type(action) in (int, np.int64):
                ok = 0 <= action < 4
            else:
                try:  # bools are ints to Discrete.contains, but no actions
                    ok = not isinstance(action, (bool, np.bool_)) and space.contains(action)
                except (TypeError, ValueError, OverflowError):
                    ok = False
            if not ok:
                raise ValueError(f"action: must be an integer in 0..3 (0 fwd, 1 rev, 2 ccw, 3 cw), got {action!r}")
            a = int(action)
            v, om = self._discrete_controls[a]
            return v, om, a
        if type(action) is np.ndarray and action.dtype == np.float32 and action.shape == (2,):
            a0, a1 = action.tolist()
            ok = -1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0  # Box.contains's test; refuses NaN
        else:
            try:
                arr = np.asarray(action, dtype=np.float64)
                with np.errstate(over="ignore"):  # a huge number becomes inf, outside the space
                    ok = arr.shape == (2,) and space.contains(arr.astype(np.float32))
                a0, a1 = arr.tolist() if ok else (0.0, 0.0)
            except (TypeError, ValueError, OverflowError):
                ok = False
        if not ok:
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
        if self._dict_obs is not None:
            self._prev_action = (
                action_features(mode, "discrete")
                if self.action_type == "discrete"
                else np.array([v / self.speed, om / self.turn_rate], dtype=np.float32)
            )
        self._steps += 1
        terms = self._terms = {"progress": 0.0, "step": -self.step_cost, "goal": 0.0, "collision": 0.0}
        x, y, th = self.pose.tolist()  # plain floats: numpy scalars are slow on this path
        collision = not self.collision_checker.motion_free((x, y, th), v, om, self.dt)
        if collision:
            terms["collision"] = -self.collision_penalty
        else:
            x, y, th = integrate_pose(x, y, th, v, om, self.dt)
            self.pose = np.array((x, y, th))
            self._path_length += abs(v) * self.dt
            phi = self.potential.at(x, y)
            if phi < math.inf and self._phi < math.inf:
                terms["progress"] = self.progress_reward * (self._phi - phi)
            self._phi = phi
            if self.render_mode is not None:
                self._trail.append((x, y))
            if self._visited is not None:
                self._visited.add(pose_cell(x, y, th))
        gx, gy, gth = self.goal.tolist()
        success = (not collision) and self._at_goal(x, y, th, gx, gy, gth)
        if success:
            terms["goal"] = self.goal_bonus
        # the same order of additions as the sum of the terms, so the terms add up exactly
        reward = terms["step"] + terms["collision"] + terms["progress"] + terms["goal"]
        self._last_success, self._last_collision = success, collision
        if self.render_mode == "human":
            self.render()
        return self._obs(x, y, th, gx, gy, gth), float(reward), bool(success or collision), False, self._info()

    def action_masks(self) -> np.ndarray:
        """Discrete actions only: ``(4,)`` bools (sb3-contrib's ``MaskablePPO`` reads them), see
        Action Masks."""
        if self.action_type != "discrete":
            raise ValueError(f"action_masks: only discrete actions have masks, action_type={self.action_type!r}")
        return unicycle_masks(
            self._last_mode,
            self.pose,
            self._discrete_controls,
            self.dt,
            self.collision_checker.motion_free if self.mask_collisions else None,
            self._visited,
        )

    def _at_goal(self, x: float, y: float, th: float, gx: float, gy: float, gth: float) -> bool:
        dx, dy = gx - x, gy - y
        if dx * dx + dy * dy > self.goal_tolerance[0] ** 2:
            return False
        tol = self.goal_tolerance[1]
        return tol is None or abs(wrap_pi_float(gth - th)) <= tol

    def _obs(self, x: float, y: float, th: float, gx: float, gy: float, gth: float):
        # every entry is in its bounds by construction (ranges are capped, cos/sin in [-1, 1])
        if self._dict_obs is not None:  # a batch of one
            return {
                k: v[0]
                for k, v in self._dict_obs.batch(
                    self.world,
                    self.pose[None],
                    self.goal[None],
                    self._start[None],
                    self._prev_action[None],
                    [self.potential],
                ).items()
            }
        seg, rays, starts = lidar_tables(self.world, self.n_rays)
        return vector_observation_kernel(x, y, th, seg, rays, self.max_range, starts, gx, gy, gth, self._diag)

    def _info(self) -> dict:
        return {
            "pose": self.pose.copy(),
            "goal": self.goal.copy(),
            "is_success": bool(self._last_success),
            "collision": bool(self._last_collision),
            "path_length": float(self._path_length),
            "switches": int(self._switches),
            "elapsed": float(self._steps * self.dt),
            "reward_terms": self._terms,  # a new dict every step: never mutated after this
        }

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; set render_mode at construction")
            return None
        import pygame  # lazily: an env that never renders never needs a display

        surf = draw_world_scene(self, pygame, 600, self._trail)
        if self.render_mode == "human":
            self._show(surf, "NHUnicycle-v0")
            return None
        return surface_to_rgb(surf)
