"""OneJointConveyor-v0: the 1JOC, one joint over a conveyor, taking a part to a goal pose.

The environment's manual is the docstring of ``OneJointConveyorEnv``. The model is
``envs.orienting.one_joint`` (primitives), ``envs.orienting.one_joint_belief`` (the belief
without sensing) and ``envs.orienting.one_joint_planner`` (the oracle's search, whose length
``info["oracle_motions"]`` reports; ``baselines.one_joint`` is the oracle's policy).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from envs.common.angles import TWO_PI, wrap_2pi_float, wrap_pi_float
from envs.common.checks import check_choice, check_int, check_positive
from envs.common.rendering import PygameWindow, surface_to_rgb
from envs.orienting import costs
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.one_joint import (
    MODES,
    Event,
    OneJointDevice,
    PartGeometry,
    Rest,
    at_goal,
    catch,
    drift,
    hull_at,
    push,
    push_amount,
    rest_pose,
    settle,
)
from envs.orienting.one_joint_belief import OneJointBelief
from envs.orienting.one_joint_planner import DEFAULT_TOLERANCE, SENSING, hold_grid, plan, push_grid
from envs.orienting.part_model import is_random_part, resolve_part
from envs.orienting.parts import random_part
from envs.orienting.radius import radius_function

__all__ = ["OneJointConveyorEnv", "DEFAULT_GOAL", "ACTION_TYPES", "PHYSICS"]

ACTION_TYPES = ("continuous", "discrete")
PHYSICS = ("analytic", "pymunk")
#: The default goal pose ``(x, theta)``: left of the joint, the part turned half a turn.
DEFAULT_GOAL = (-1.5, math.pi)
#: The reset options.
RESET_OPTIONS = ("start", "part")
_POSE_FEATURES = 12
_BELIEF_FEATURES = 8
_MAX_DRAWS = 50


def _device_keywords() -> tuple:
    import inspect

    return tuple(inspect.signature(OneJointDevice).parameters)


def _simulator_keywords() -> tuple:
    from envs.orienting.one_joint_physics import simulator_keywords

    return simulator_keywords()


def _check_goal(goal, geom: PartGeometry | None, dev: OneJointDevice) -> tuple:
    """``goal`` as ``(x, theta)`` floats, ``theta`` in ``[0, 2*pi)``; ``ValueError`` naming ``goal``
    when it is not two finite numbers or ``x`` is out of reach."""
    try:
        gx, gth = goal
        gx, gth = float(gx), float(gth)
    except (TypeError, ValueError):
        raise ValueError(f"goal: expected (x, theta), two numbers, got {goal!r}") from None
    if isinstance(goal, str) or not (math.isfinite(gx) and math.isfinite(gth)):
        raise ValueError(f"goal: expected two finite numbers (x, theta), got {goal!r}")
    gth = wrap_2pi_float(gth)
    reach = dev.half_length - 0.5
    if not abs(gx - dev.joint_x) <= reach:
        raise ValueError(
            f"goal: x = {gx!r} is out of reach: the part leaves the fence turning about the joint, at most "
            f"{reach:g} from it (fence_length / 2 - 0.5), |x - joint_x| <= {reach:g}"
        )
    if geom is not None:
        w = hull_at(geom, (gx, 0.0, gth))
        half = dev.belt_width / 2
        if w[:, 0].min() < -half or w[:, 0].max() > half:
            raise ValueError(f"goal: the part at x = {gx!r}, theta = {gth!r} does not fit on the belt")
        if w[:, 0].min() <= dev.joint_x + dev.fence_radius and w[:, 0].max() >= dev.joint_x - dev.fence_radius:
            raise ValueError(
                f"goal: the part at x = {gx!r}, theta = {gth!r} straddles the joint's line x = {dev.joint_x!r}: "
                "released above the joint it would drift into the joint's hub"
            )
    return gx, gth


class OneJointConveyorEnv(PygameWindow, gym.Env):
    """Feeding a planar part to a goal pose with one joint over a conveyor (the 1JOC).

    ## Description

    The 1JOC (Akella, Huang, Lynch and Mason, "Parts feeding on a conveyor with a one joint
    robot", *Algorithmica* 26, 2000): a belt runs along world ``-y`` at constant speed and a
    fence (a bar, the joint at its middle) turns about one fixed vertical axis above it. A
    polygonal part enters upstream at an unknown orientation and at an ``x`` somewhere in the
    entry interval; the task is to make it cross the goal line downstream at the goal pose
    ``goal = (x, theta)`` (``theta`` up to the part's symmetry). By alternately pushing the part
    with the fence and letting it drift on the belt the one joint controls all three of the
    part's planar freedoms. Each action is one motion of the joint (``envs.orienting.one_joint``
    derives the primitives from quasi-static mechanics and says what the paper states and what
    is derived):

    - **hold** at a catch angle ``phi`` (within ``atan(mu_fence)`` of across the belt): the fence
      turns there, releasing a part it held, and the part drifts into it, pivots on its hull's
      vertices (each pivot sticking or slipping along the fence, the quasi-static pivot) and
      comes to rest on an edge stable against the belt's push (the angled push function
      ``F_beta`` of ``envs.orienting.transfer``), held there while the belt slides beneath it;
    - **push** to a fence angle ``phi``: the fence turns with the part against it, the part turning
      rigidly about the joint while the push is stable (the fence can supply the wrench the
      belt's friction asks for);
    - **drift**: the fence turns away and the part drifts across the goal line.

    A motion the model cannot follow (the fence would cut or sweep through the part, the part
    rolls off the fence's end, a push slips, the part drifts into the joint) *fumbles* the part
    and ends the episode, as does a part that a hold misses. With ``sensing="pose"`` the agent
    sees the part's pose (a camera upstream and above the fence); with ``sensing="none"`` it
    sees the belief, the set of poses still possible (``envs.orienting.one_joint_belief``): the
    sensorless variation. The oracle is ``baselines.one_joint`` (``envs.orienting.one_joint_planner``).

    With ``physics="pymunk"`` the part's pose follows ``envs.orienting.one_joint_physics`` (the belt
    dragging the part through support points, the fence a kinematic body turning about the
    joint) wherever the model says the part comes to rest; the model still decides misses and
    fumbles (from the simulated pose) and the belief stays the model's.

    ## Action Space

    - ``action_type="continuous"`` (default): ``Box(-1, 1, (2,), float32)``: ``a[0] < -1/3`` hold,
      ``a[0] < 1/3`` push, else drift; a hold's angle ``phi = catch_limit * a[1]``, a push's
      ``phi = pi * (a[1] + 1)``.
    - ``action_type="discrete"``: ``Discrete(n_hold + n_push + 1)``: ``k < n_hold`` a hold at the
      ``k``-th of ``n_hold`` catch angles over ``[-catch_limit, catch_limit]``, then a push to the
      fence angle ``2 pi j / n_push``, the last a drift.

    ``info["motion"]`` names each motion and its angle. An action outside the space raises
    ``ValueError``.

    ## Observation Space

    ``sensing="pose"``: ``Box(-1, 1, (12 + n_bins,), float32)``:

    | index | observation |
    |---|---|
    | 0, 1 | the part's com: ``x / (belt_width / 2)``, ``y / entry_y`` |
    | 2, 3 | ``cos``, ``sin`` of ``2 pi theta / T`` (``T`` the symmetry period) |
    | 4, 5 | ``cos``, ``sin`` of ``2 pi (theta - goal theta) / T`` |
    | 6, 7 | ``cos``, ``sin`` of the fence angle |
    | 8 | 1 while the part rests on the fence |
    | 9 | ``(x - goal x) / (belt_width / 2)`` |
    | 10 | ``goal x / (belt_width / 2)`` |
    | 11 | motions so far / 20 |
    | 12 .. | the part's radius function at part-frame angles ``2 pi b / n_bins``, over its maximum |

    ``sensing="none"``: ``Box(-1, 1, (2 n_bins + n_x + 8,), float32)``: the belief's mask over
    ``n_bins`` world orientations (1 where a class's orientation, or a symmetric copy, falls),
    its mask over ``n_x`` bins of the com's ``x`` across the belt (1 where a class's ``x`` interval
    reaches), then ``cos``, ``sin`` of the fence angle, 1 while the part rests on the fence, 1
    before the first hold (the prior: every bin set), ``goal x / (belt_width / 2)``, ``cos``,
    ``sin`` of ``2 pi goal theta / T``, motions / 20, and the radius function as above.

    ## Rewards

    ``-1`` per joint motion. An episode that ends without success (the part crosses the line off
    the goal, a hold misses it, a motion fumbles it) also takes ``-1`` for each motion left up to
    the limit of 20: no failure pays better than the time limit, so the return's optimum is minus
    the shortest plan. The time on the belt needs no term of its own: the belt carries the part
    on whatever the joint does, and each motion ends with the part at rest on the fence or past
    it, so the motions bound the time (``info["belt_seconds"]`` reports the model's).

    ## Starting State

    The part (``part``, or a fresh random polygon each reset when ``part="random"``) upstream at
    ``y = entry_y``, its ``x`` uniform in the device's ``entry`` interval and its orientation
    uniform in ``[0, 2*pi)``; the fence at ``phi = 3 pi / 2`` (along the belt). A random part for
    which the oracle (with ``oracle_info=True``) finds no plan is drawn again. The goal's ``x``
    must be reachable (else ``ValueError`` naming ``goal``): within ``fence_length / 2 - 0.5`` of
    the joint (the part leaves the fence turning about the joint), the part at the goal pose on
    the belt and off the joint's line (released above the joint it would drift into the hub).
    The oracle's plans take 0.1 to a few seconds; ``oracle_info=False`` skips them.

    ## Episode End

    1. Termination: the part crosses the goal line (a drift, or a hold that misses it), or a
       motion fumbles it; ``info["is_success"]`` says whether it crossed at the goal pose within
       ``goal_tolerance`` (5 mm and 3 degrees by default).
    2. Truncation: 20 motions (``max_episode_steps`` of the registration).

    ## Info

    | key | value |
    |---|---|
    | ``"pose"`` | the part's pose ``(x, y, theta)`` (com, world) |
    | ``"on_fence"`` | the part rests on the fence |
    | ``"fence_angle"`` | the fence angle (radians) |
    | ``"motions"`` | motions so far |
    | ``"event"``, ``"reason"`` | the last outcome (``rest``, ``free``, ``miss``, ``fumble``, ``start``), why |
    | ``"is_success"`` | the part crossed the line at the goal pose |
    | ``"oracle_motions"`` | the oracle's plan length: from this start (pose), for the part (none); -1 none |
    | ``"belt_seconds"`` | the model's time on the belt so far (from the motions' distances and speeds) |
    | ``"belief"`` | ``sensing="none"``: ``(theta, x_lo, x_hi)`` of each class, a tuple (None: the prior) |
    | ``"motion"`` | after a step: ``(mode, angle)`` |
    | ``"physics_agrees"`` | physics mode: the simulated pose within 1 mm and 1 degree of the model's |

    ## Arguments

    >>> import gymnasium as gym, envs
    >>> env = gym.make("OneJointConveyor-v0", part="square", sensing="pose")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["event"], info["oracle_motions"] > 0
    ((84,), 'start', True)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> reward <= -1.0, info["motion"][0] in ("hold", "push", "drift")
    (True, True)

    | kwarg | default | meaning |
    |---|---|---|
    | ``part``, ``com`` | ``"pentagon"``, ``None`` | a name in ``envs.orienting.parts.PARTS``, vertices, ``"random"`` |
    | ``goal`` | ``(-1.5, pi)`` | the goal pose ``(x, theta)`` (see Starting State) |
    | ``sensing`` | ``"pose"`` | ``"pose"`` (the sensed pose) or ``"none"`` (the belief) |
    | ``action_type`` | ``"continuous"`` | ``"continuous"`` or ``"discrete"`` |
    | ``n_hold``, ``n_push`` | 8, 72 | the discrete grids (and the oracle's holds) |
    | ``goal_tolerance`` | ``(0.005, 3 deg)`` | success: within this much ``x`` and orientation |
    | ``n_bins``, ``n_x`` | 72, 48 | observation resolutions |
    | ``device`` | ``None`` | ``envs.orienting.one_joint.OneJointDevice`` arguments (belt, fence, friction) |
    | ``physics`` | ``"analytic"`` | ``"analytic"`` or ``"pymunk"`` |
    | ``physics_kwargs`` | ``None`` | ``OneJointSimulator`` arguments (pymunk only) |
    | ``oracle_info`` | ``True`` | plan at each reset for ``info["oracle_motions"]`` (0 when False) |
    | ``render_mode`` | ``None`` | ``"human"`` or ``"rgb_array"`` |

    ``reset(options={"start": (x, theta), "part": spec})`` fixes the entry and/or the part.

    ## Vectorized environment

    ``gym.make_vec("envs:OneJointConveyor-v0", num_envs=n)`` builds
    ``envs.vector.one_joint.OneJointConveyorVectorEnv`` (the registration's
    ``vector_entry_point``): the single env's dynamics, one env after another (the per-env model
    is Python and planning dominates), with Gymnasium's next-step or same-step autoreset and the
    time limit; ``vectorization_mode="sync"``/``"async"`` work too.

    ## Version History

    - v0: initial version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}

    def __init__(
        self,
        part: Any = "pentagon",
        com=None,
        goal=DEFAULT_GOAL,
        sensing: str = "pose",
        action_type: str = "continuous",
        n_hold: int = 8,
        n_push: int = 72,
        goal_tolerance=DEFAULT_TOLERANCE,
        n_bins: int = 72,
        n_x: int = 48,
        device: dict | None = None,
        physics: str = "analytic",
        physics_kwargs: dict | None = None,
        oracle_info: bool = True,
        render_mode: str | None = None,
    ):
        self.sensing = check_choice(sensing, "sensing", SENSING)
        self.action_type = check_choice(action_type, "action_type", ACTION_TYPES)
        self.physics = check_choice(physics, "physics", PHYSICS)
        self.n_hold = check_int(n_hold, "n_hold", minimum=2)
        self.n_push = check_int(n_push, "n_push", minimum=4)
        self.n_bins = check_int(n_bins, "n_bins", minimum=2)
        self.n_x = check_int(n_x, "n_x", minimum=2)
        if render_mode is not None:
            check_choice(render_mode, "render_mode", self.metadata["render_modes"])
        self.render_mode = render_mode
        if not isinstance(oracle_info, (bool, np.bool_)):
            raise ValueError(f"oracle_info: must be True or False, got {oracle_info!r}")
        self.oracle_info = bool(oracle_info)
        try:
            tx, tth = goal_tolerance
        except (TypeError, ValueError):
            raise ValueError(f"goal_tolerance: expected (x, theta), got {goal_tolerance!r}") from None
        self.goal_tolerance = (check_positive(tx, "goal_tolerance"), check_positive(tth, "goal_tolerance"))
        if device is not None and not isinstance(device, dict):
            raise ValueError(f"device: expected a dict of OneJointDevice arguments or None, got {device!r}")
        unknown = sorted(set(device or {}) - set(_device_keywords()))
        if unknown:
            raise ValueError(f"device: unknown keys {unknown}; allowed: {_device_keywords()}")
        try:
            self.device = OneJointDevice(**(device or {}))
        except TypeError as exc:
            raise ValueError(f"device: {exc}") from None
        self.physics_kwargs = self._check_physics_kwargs(physics_kwargs)
        if is_random_part(part) and com is not None:
            raise ValueError(f"com must be None with part='random' (a random part's com is its centroid), got {com!r}")
        self._part_spec = part
        self._fixed = None if is_random_part(part) else PartGeometry(*resolve_part(part, com))
        self.goal = _check_goal(goal, self._fixed, self.device)
        self.holds, self.pushes = hold_grid(self.device, self.n_hold), push_grid(self.n_push)
        if self.action_type == "continuous":
            self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        else:
            self.action_space = gym.spaces.Discrete(self.n_hold + self.n_push + 1)
        n_obs = (
            _POSE_FEATURES + self.n_bins if self.sensing == "pose" else 2 * self.n_bins + self.n_x + _BELIEF_FEATURES
        )
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(n_obs,), dtype=np.float32)
        self.geom: PartGeometry | None = None
        self._potential: np.ndarray | None = None
        self._sim = None
        self._sim_state = None
        self._plans: dict = {}  # part -> sensorless plan length (sensing="none")
        self.rest: Rest | None = None
        self.pose = None
        self.phi = 1.5 * math.pi
        self.belief = None
        self.motions = 0
        self.oracle_motions = 0
        self.belt_seconds = 0.0
        self._event = ("start", "")
        self._done = False
        if self.physics == "pymunk":
            self._make_simulator(self._fixed.vertices if self._fixed else np.array([[0, 0], [1, 0], [0, 1]]), None)

    # ------------------------------------------------------------------ set-up

    def _check_physics_kwargs(self, kwargs) -> dict:
        if kwargs is None:
            return {}
        if not isinstance(kwargs, dict):
            raise ValueError(f"physics_kwargs: must be a dict or None, got {type(kwargs).__name__}")
        if kwargs and self.physics != "pymunk":
            raise ValueError(f"physics_kwargs: only used with physics='pymunk', got physics={self.physics!r}")
        unknown = [k for k in kwargs if k not in _simulator_keywords()]
        if unknown:
            raise ValueError(f"physics_kwargs: unknown keys {sorted(unknown)}; allowed: {_simulator_keywords()}")
        return dict(kwargs)

    def _make_simulator(self, vertices, com):
        from envs.orienting.one_joint_physics import OneJointSimulator

        try:
            return OneJointSimulator(vertices, com, device=self.device, **self.physics_kwargs)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"physics_kwargs: {exc}") from None

    def _set_part(self, geom: PartGeometry) -> None:
        if geom is self.geom:
            return
        self.geom = geom
        r = radius_function(geom.vertices, geom.com)(TWO_PI * np.arange(self.n_bins) / self.n_bins)
        self._potential = (r / r.max()).astype(np.float32)
        if self.physics == "pymunk":
            self._sim = self._make_simulator(geom.vertices, geom.com)

    def _oracle(self, start) -> int:
        if not self.oracle_info:
            return 0
        if self.sensing == "none":
            key = id(self.geom)
            if key not in self._plans or self._plans[key][0] is not self.geom:
                p = self.plan(start)
                self._plans = {key: (self.geom, len(p) if p.success else -1)}
            return self._plans[key][1]
        p = self.plan(start)
        return len(p) if p.success else -1

    def plan(self, start=None):
        """The oracle's plan (``envs.orienting.one_joint_planner.plan``) for the current part from
        ``start`` (the episode's entry pose by default), on this env's grids."""
        start = self.start if start is None else start
        return plan(
            self.geom,
            self.device,
            start,
            self.goal,
            self.goal_tolerance,
            self.sensing,
            n_hold=self.n_hold,
            n_push=self.n_push,
            discrete=self.action_type == "discrete",
        )

    # ------------------------------------------------------------------ actions

    def decode(self, action) -> tuple:
        """``(mode, angle)`` of an action (``ValueError`` naming ``action`` outside the space)."""
        if self.action_type == "discrete":
            if isinstance(action, (bool, np.bool_)):
                raise ValueError(f"action must be an integer in [0, {self.action_space.n}), got {action!r}")
            try:
                a = np.asarray(action)
            except (TypeError, ValueError):
                a = None
            if a is None or a.size != 1 or a.dtype.kind not in "iu":
                raise ValueError(f"action must be an integer in [0, {self.action_space.n}), got {action!r}")
            k = int(a.reshape(-1)[0])
            if not 0 <= k < self.action_space.n:
                raise ValueError(f"action must be an integer in [0, {self.action_space.n}), got {action!r}")
            if k < self.n_hold:
                return "hold", self.holds[k]
            if k < self.n_hold + self.n_push:
                return "push", self.pushes[k - self.n_hold]
            return "drift", None
        try:
            a = np.asarray(action, dtype=np.float32)
        except (TypeError, ValueError):
            a = None
        if a is None or a.shape != (2,) or not np.all(np.isfinite(a)) or np.any(np.abs(a) > 1.0):
            raise ValueError(f"action must be two finite numbers in [-1, 1], got {action!r}")
        m, t = float(a[0]), float(a[1])
        if m < -1.0 / 3.0:
            return "hold", self.device.catch_angle(t)
        if m < 1.0 / 3.0:
            return "push", wrap_2pi_float(math.pi * (t + 1.0))
        return "drift", None

    def encode(self, mode: str, angle: float | None):
        """The action for ``(mode, angle)``: continuous, float32; discrete, the nearest grid one."""
        check_choice(mode, "mode", MODES)
        if self.action_type == "discrete":
            if mode == "drift":
                return self.n_hold + self.n_push
            grid = self.holds if mode == "hold" else self.pushes
            d = [abs(wrap_pi_float(angle - g)) for g in grid]
            k = int(np.argmin(d))
            return k if mode == "hold" else self.n_hold + k
        if mode == "drift":
            return np.array([1.0, 0.0], dtype=np.float32)
        if mode == "hold":
            t = wrap_pi_float(angle) / self.device.catch_limit
            return np.array([-1.0, min(max(t, -1.0), 1.0)], dtype=np.float32)
        t = wrap_2pi_float(angle) / math.pi - 1.0
        return np.array([0.0, min(max(t, -1.0), 1.0)], dtype=np.float32)

    # ------------------------------------------------------------------ gym API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = self._check_options(options)
        spec = options.get("part", self._part_spec)
        fixed = (
            self._fixed
            if "part" not in options
            else (None if is_random_part(spec) else PartGeometry(*resolve_part(spec)))
        )
        for _ in range(_MAX_DRAWS):
            geom = fixed if fixed is not None else PartGeometry(random_part(self.np_random))
            if fixed is None:
                try:
                    _check_goal(self.goal, geom, self.device)
                except ValueError:
                    continue
            self._set_part(geom)
            if "start" in options:
                x0, th0 = options["start"]
            else:
                x0 = float(self.np_random.uniform(*self.device.entry))
                th0 = float(self.np_random.uniform(0.0, TWO_PI))
            self.start = (x0, self.device.entry_y, th0)
            self.oracle_motions = self._oracle(self.start)
            if fixed is not None or self.oracle_motions != -1:
                break
        self.pose, self.rest, self.phi = self.start, None, 1.5 * math.pi
        self.belief = OneJointBelief.prior(self.device) if self.sensing == "none" else None
        self.motions, self.belt_seconds, self._done = 0, 0.0, False
        self._event = ("start", "")
        if self._sim is not None:
            from envs.orienting.one_joint_physics import SimState

            self._sim_state = SimState(self.start)
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info()

    def _check_options(self, options) -> dict:
        if options is None:
            return {}
        if not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
        unknown = [k for k in options if k not in RESET_OPTIONS]
        if unknown:
            raise ValueError(f"options has unknown keys {sorted(map(repr, unknown))}; allowed: {RESET_OPTIONS}")
        out = dict(options)
        if "start" in out:
            try:
                x0, th0 = out["start"]
                x0, th0 = float(x0), float(th0)
            except (TypeError, ValueError):
                raise ValueError(f"options['start']: expected (x, theta), got {out['start']!r}") from None
            lo, hi = self.device.entry
            if not (lo <= x0 <= hi and math.isfinite(th0)):
                raise ValueError(f"options['start']: x must lie in the entry interval {self.device.entry}, got {x0!r}")
            out["start"] = (x0, wrap_2pi_float(th0))
        return out

    def step(self, action):
        if self.pose is None:
            raise RuntimeError("call reset() before step()")
        mode, angle = self.decode(action)
        if self._done:
            raise RuntimeError("the episode has ended: call reset()")
        geom, dev = self.geom, self.device
        before, amount = self.pose, 0.0
        if mode == "hold":
            if self.rest is not None and abs(wrap_pi_float(angle - self.rest.phi)) < 1e-9:
                ev = settle(geom, dev, self.rest)
            else:
                ev = catch(geom, dev, self.pose, angle, released=self.rest)
            self.phi = wrap_2pi_float(angle)
        elif mode == "push":
            amount = 0.0 if self.rest is None else push_amount(geom, self.rest, angle)
            ev = push(geom, dev, self.rest, angle)
            self.phi = wrap_2pi_float(angle) if ev.kind != "fumble" else self.phi
        else:
            ev = drift(geom, dev, self.pose)
        model_pose = None
        if ev.kind == "rest":
            model_pose = rest_pose(geom, dev, ev.rest)
        extra = self._physics(mode, angle, ev, model_pose)
        self.motions += 1
        if self.belief is not None:
            if mode == "hold":
                self.belief = self.belief.hold(geom, dev, angle)
            elif mode == "push":
                self.belief = self.belief.push(angle)
        self._event = (ev.kind, ev.reason)
        success = False
        if ev.kind == "rest":
            self.rest = ev.rest
            self.pose = model_pose if extra.get("pose") is None else extra["pose"]
            terminated = False
        elif ev.kind == "free" and mode == "push":
            terminated = False  # the joint turned with no part on the fence
        else:
            final = ev.pose if ev.kind in ("free", "miss") else None
            if extra.get("pose") is not None and final is not None:
                final = extra["pose"]
            if final is not None:
                self.pose = (final[0], dev.goal_line(), final[2])  # where it crosses the line
                success = at_goal(geom, final, self.goal, self.goal_tolerance)
            self.rest = None
            terminated = True
        self.belt_seconds += self._seconds(before, self.pose, mode, amount)
        reward = float(costs.PUSH_REWARD)
        if terminated and not success:
            reward += float(costs.PUSH_REWARD) * max(0, MAX_PUSHES - self.motions)
        self._done = terminated
        info = self._info(success)
        info["motion"] = (mode, None if angle is None else float(angle))
        info.update({k: v for k, v in extra.items() if k != "pose"})
        if self.render_mode == "human":
            self.render()
        return self._obs(), reward, bool(terminated), False, info

    def _seconds(self, before, after, mode, amount: float) -> float:
        """The model's time of a motion: a push turns at ``turn_rate``; a hold or a drift lasts
        while the belt carries the part down to where it ends (the joint's free turns are
        taken as quick)."""
        if mode == "push":
            return amount / self.device.turn_rate
        return max(0.0, float(before[1] - after[1])) / self.device.belt_speed

    def _physics(self, mode, angle, ev: Event, model_pose) -> dict:
        """Physics mode: the simulated motion where the model says the part comes to rest (and
        the drift's release); the simulated pose in ``"pose"``."""
        if self._sim is None:
            return {}
        st = self._sim_state
        if ev.kind == "rest" and mode == "hold":
            st = self._sim.catch(st, angle)
        elif ev.kind == "rest" and mode == "push":
            st = self._sim.push(st, angle)
        elif ev.kind == "free" and mode == "drift":
            st = self._sim.release(st)
        else:
            return {}
        self._sim_state = st
        out = {"pose": tuple(st.pose)}
        ref = model_pose if model_pose is not None else ev.pose
        if ref is not None:
            agree = math.hypot(st.pose[0] - ref[0], st.pose[1] - ref[1]) < 1e-3 and abs(
                wrap_pi_float(st.pose[2] - ref[2])
            ) < math.radians(1.0)
            out["physics_agrees"] = bool(agree)
        return out

    # ------------------------------------------------------------------ observations and infos

    def _obs(self) -> np.ndarray:
        half = self.device.belt_width / 2
        T = self.geom.period
        k = TWO_PI / T
        gx, gth = self.goal
        on = self.rest is not None
        if self.sensing == "pose":
            x, y, th = self.pose
            head = [
                x / half,
                y / self.device.entry_y,
                math.cos(k * th),
                math.sin(k * th),
                math.cos(k * (th - gth)),
                math.sin(k * (th - gth)),
                math.cos(self.phi),
                math.sin(self.phi),
                float(on),
                (x - gx) / half,
                gx / half,
                self.motions / MAX_PUSHES,
            ]
            obs = np.concatenate([np.clip(np.asarray(head, np.float32), -1.0, 1.0), self._potential])
            return obs.astype(np.float32)
        nb, nx = self.n_bins, self.n_x
        orient = np.zeros(nb, np.float32)
        xs = np.zeros(nx, np.float32)
        prior = self.belief.is_prior
        if prior:
            orient[:] = 1.0
            lo, hi = self.device.entry
            xs[self._xbins(lo, hi)] = 1.0
        else:
            m = int(round(TWO_PI / T))
            for th, lo, hi in self.belief.x_ranges(self.geom, self.device):
                for j in range(m):
                    orient[int(wrap_2pi_float(th + j * T) / TWO_PI * nb) % nb] = 1.0
                xs[self._xbins(lo, hi)] = 1.0
        tail = [
            math.cos(self.phi),
            math.sin(self.phi),
            float(on),
            float(prior),
            gx / half,
            math.cos(k * gth),
            math.sin(k * gth),
            self.motions / MAX_PUSHES,
        ]
        return np.concatenate([orient, xs, np.asarray(tail, np.float32), self._potential]).astype(np.float32)

    def _xbins(self, lo: float, hi: float) -> slice:
        half, nx = self.device.belt_width / 2, self.n_x
        a = int(np.clip((lo + half) / (2 * half) * nx, 0, nx - 1))
        b = int(np.clip((hi + half) / (2 * half) * nx, 0, nx - 1))
        return slice(a, b + 1)

    def _info(self, success: bool = False) -> dict:
        x, y, th = self.pose
        info = {
            "pose": (float(x), float(y), float(th)),
            "on_fence": self.rest is not None,
            "fence_angle": float(self.phi),
            "motions": int(self.motions),
            "event": self._event[0],
            "reason": self._event[1],
            "is_success": bool(success),
            "oracle_motions": int(self.oracle_motions),
            "belt_seconds": float(self.belt_seconds),
        }
        if self.sensing == "none":
            info["belief"] = (
                None
                if self.belief.is_prior
                else tuple((float(a), float(b), float(c)) for a, b, c in self.belief.x_ranges(self.geom, self.device))
            )
        return info

    # ------------------------------------------------------------------ rendering

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode at construction")
            return None
        import pygame

        surf = self._draw(pygame, 480)
        if self.render_mode == "rgb_array":
            return surface_to_rgb(surf)
        self._show(surf, "OneJointConveyor-v0")
        return None

    def _draw(self, pygame, size: int):
        """The belt (grey, moving down), the goal line and the goal pose (green outline), the
        fence (red) and its joint (black), the possible poses (outlines, sensorless) and the part."""
        dev = self.device
        surf = pygame.Surface((size, size))
        surf.fill((250, 250, 245))
        half = dev.belt_width / 2
        top, bottom = dev.entry_y + 1.5, dev.goal_line() - 1.0
        scale = min(size / (2 * half + 1.0), size / (top - bottom))
        ox = size / 2 - scale * dev.joint_x * 0.0

        def px(x, y):
            return (float(ox + scale * x), float(scale * (top - y)))

        pygame.draw.rect(surf, (225, 225, 220), (*px(-half, top), 2 * half * scale, (top - bottom) * scale))
        gy = dev.goal_line()
        pygame.draw.line(surf, (40, 140, 60), px(-half, gy), px(half, gy), 2)

        def outline(pose, colour, width=1):
            w = hull_at(self.geom, pose) if width else None
            pts = [px(*p) for p in (w if w is not None else hull_at(self.geom, pose))]
            pygame.draw.polygon(surf, colour, pts, width=width)

        outline((self.goal[0], gy, self.goal[1]), (40, 140, 60), 2)
        if self.belief is not None and not self.belief.is_prior:
            for p in self.belief.sets:
                for s in (p.lo, p.hi):
                    outline(
                        rest_pose(self.geom, dev, Rest(self.belief.phi, self.belief.side, p.edge, s)), (150, 160, 200)
                    )
        verts = self.geom.vertices - self.geom.com
        x, y, th = self.pose
        c, s_ = math.cos(th), math.sin(th)
        world = verts @ np.array([[c, s_], [-s_, c]]) + (x, y)
        pygame.draw.polygon(surf, (90, 110, 160), [px(*p) for p in world])
        hl = dev.half_length
        u = (math.cos(self.phi), math.sin(self.phi))
        a, b = (dev.joint_x - hl * u[0], -hl * u[1]), (dev.joint_x + hl * u[0], hl * u[1])
        pygame.draw.line(surf, (200, 60, 40), px(*a), px(*b), 4)
        pygame.draw.circle(surf, (20, 20, 20), px(dev.joint_x, 0.0), 5)
        try:
            if not pygame.font.get_init():
                pygame.font.init()
            font = pygame.font.Font(None, 20)
            text = f"motions: {self.motions}  oracle: {self.oracle_motions}  last: {self._event[0]}"
            surf.blit(font.render(text, True, (20, 20, 20)), (8, 8))
        except Exception:  # pragma: no cover - a pygame build without fonts still renders
            pass
        return surf
