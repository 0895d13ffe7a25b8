"""PushOrient-v0: sensorless parts orienting by square pushes, on a possibilistic belief.

The environment's manual is the docstring of ``PushOrientEnv``. It is built on the shared
pieces of orienting environments (``envs.orienting.part_model``): the part argument, the part's
model, the belief observation and ``info["belief"]``.
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import gymnasium as gym
import numpy as np

from envs.common.angles import TWO_PI, wrap_2pi_float, wrap_pi_float
from envs.common.checks import check_choice, check_int
from envs.common.rendering import PygameWindow, surface_to_rgb
from envs.orienting import costs
from envs.orienting.belief import Belief
from envs.orienting.candidate_observations import candidate_observation, candidate_observation_space, check_obs_type
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.drawing import draw_part_scene
from envs.orienting.part_model import (
    PartModel,
    belief_info,
    belief_observation,
    belief_observation_space,
    check_reset_options,
    draw_part_model,
    grid_optimum,
    is_random_part,
    resolve_part,
)
from envs.orienting.parts import PARTS, part_centroid

__all__ = ["PushOrientEnv"]

_MODES = ("push", "squeeze")
_ACTION_TYPES = ("continuous", "discrete")
_PHYSICS = ("analytic", "pymunk")


def _simulator_keywords() -> tuple:
    from envs.orienting.push_physics import PushSimulator

    params = inspect.signature(PushSimulator).parameters
    return tuple(k for k in params if k not in ("vertices", "com", "mode"))


class PushOrientEnv(PygameWindow, gym.Env):
    """Sensorless orienting of a planar part by square pushes (or squeezes).

    ## Description

    A rigid planar polygon lies on a table at an unknown orientation. Each action is the world
    direction ``alpha`` of a *square push*: a flat pusher translates along ``alpha`` until the
    part rests with an edge flush against it (Mason, *Mechanics of Manipulation*). The part's
    radius function acts as a potential and the push function ``F`` (``envs.orienting.transfer``) maps
    the part-frame contact normal to the stable edge it rotates to, so the part ends at
    ``theta' = alpha + pi - F(alpha + pi - theta)``. The agent never sees ``theta``: it acts on
    the *belief*, the set of orientations still possible, and succeeds when a sequence of
    pushes leaves one orientation up to the part's symmetry. With ``mode="squeeze"`` each
    action closes parallel jaws along ``alpha`` and the squeeze function (from the diameter
    function) applies. The oracle is Goldberg's planner (``baselines.goldberg``).

    With ``physics="pymunk"`` each push is simulated (``envs.orienting.push_physics``): the true
    orientation follows the physics while the belief stays analytic (what the agent can
    know). Square pushes agree with the push function on 99.6% of random pushes
    (``benchmarks/bench_push_physics.py``). Squeezes close a gripper with one frictionless
    jaw (the squeeze function's model at any jaw friction) and agree with the squeeze function
    on 99.4-99.5% of random squeezes away from the width's flat stretches
    (``python -m benchmarks.bench_push_physics --squeeze``); with ``physics_kwargs={"smooth_jaw":
    False}`` friction on both jaws can hold the part short of the width minimum, as a two-finger
    grasp does.

    ## Action Space

    - ``action_type="continuous"`` (default): ``Box(-1, 1, (1,), float32)``, ``alpha = pi * a``.
    - ``action_type="discrete"``: ``Discrete(n_angles)``, ``alpha = 2 * pi * k / n_angles``.

    An action outside the space (after conversion to its dtype) raises ``ValueError``.

    ## Action Masks

    ``action_masks()`` (discrete actions; sb3-contrib's ``MaskablePPO`` convention) is
    ``False`` for the pushes that leave the set of possible stable orientations as it is (they
    only turn the belief rigidly) and, with ``mask_revisits=True``, for those whose outcome is
    a stable set met earlier in the episode; no shortest plan takes either kind.

    ## Observation Space

    ``Box(0, 1, (2 * n_bins,), float32)``:

    | index                   | observation                                                     |
    |-------------------------|-----------------------------------------------------------------|
    | ``0 .. n_bins-1``       | belief mask: 1 where a world orientation in ``[2*pi*b/n_bins, 2*pi*(b+1)/n_bins)`` is possible |
    | ``n_bins .. 2n_bins-1`` | the part's radius (push) or diameter (squeeze) function at part-frame angles ``2*pi*b/n_bins``, divided by its maximum |

    The second half describes the part, so one policy can serve many parts. With
    ``obs_type="candidates"`` (discrete actions) it is ``Box(0, 1, (n_angles * 3 * n_bins,))``,
    ``n_angles`` rows flattened: row ``k`` describes the push along ``alpha_k`` in the part
    frame (contact normals, their outcomes, the potential; ``envs.orienting.candidate_observations``), so
    rotating the world by a grid step shifts the rows circularly.

    ## Rewards

    ``-1`` per push (so the return is minus the plan length).

    ## Starting State

    The part (``part``, or a fresh random polygon each reset when ``part="random"``) at an
    orientation uniform in ``[0, 2*pi)``; the belief is the whole circle. With
    ``part="random"`` and ``action_type="discrete"``, a drawn part that no plan of at most 20
    grid pushes orients is put back and another drawn, from the same ``np_random``: every
    episode can be won, and ``reset(seed=s)`` still gives the same part.

    ## Episode End

    1. Termination: every possible orientation is equal modulo the symmetry period (within
       1e-6).
    2. Truncation: 20 pushes (``max_episode_steps`` of the registration).

    ## Info

    | key                   | value                                                          |
    |-----------------------|----------------------------------------------------------------|
    | ``"orientation"``     | true orientation theta in ``[0, 2*pi)`` (float)                |
    | ``"belief"``          | ``None`` while the whole circle is possible, else a tuple of the sorted possible orientations (a tuple, not an array, so that vector envs batch it as objects) |
    | ``"period"``          | the part's symmetry period                                     |
    | ``"pushes"``          | pushes so far                                                  |
    | ``"is_success"``      | the part is oriented                                           |
    | ``"optimal_pushes"``  | the shortest plan the action space allows: Goldberg's length for continuous actions, the grid optimum for discrete ones (-1: none of at most 20 pushes) |
    | ``"goldberg_pushes"`` | Goldberg's plan length (push directions free)                  |
    | ``"alpha"``           | after a push: its direction (radians)                          |
    | ``"settled"``, ``"physics_agrees"`` | physics mode: the push came to rest; physics within 1 degree of the push function |
    | ``"push_frames"``     | physics mode with ``record_frames``: the push's frames         |

    ## Arguments

    >>> import gymnasium as gym, envs
    >>> env = gym.make("PushOrient-v0", part="rectangle", action_type="discrete")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["belief"], info["optimal_pushes"], info["goldberg_pushes"]
    ((144,), None, 2, 2)
    >>> obs, reward, terminated, truncated, info = env.step(0)
    >>> reward, terminated, len(info["belief"])
    (-1.0, False, 4)

    | kwarg              | default          | meaning                                                  |
    |--------------------|------------------|----------------------------------------------------------|
    | ``part``           | ``"pentagon"``   | a name in ``envs.orienting.parts.PARTS``, a vertex sequence, or ``"random"`` (3..10 vertices each reset) |
    | ``com``            | ``None``         | centre of mass (part frame); default the area centroid; not with ``"random"`` |
    | ``mode``           | ``"push"``       | ``"push"`` or ``"squeeze"``                              |
    | ``action_type``    | ``"continuous"`` | ``"continuous"`` or ``"discrete"``                       |
    | ``n_angles``       | ``72``           | number of discrete push directions (>= 2)                |
    | ``n_bins``         | ``72``           | resolution of both halves of the observation (>= 2)      |
    | ``obs_type``       | ``"belief"``     | ``"belief"`` or ``"candidates"`` (discrete actions only)  |
    | ``mask_revisits``  | ``False``        | ``action_masks()`` also rules out pushes back to a stable set of this episode |
    | ``physics``        | ``"analytic"``   | ``"analytic"`` or ``"pymunk"``                           |
    | ``physics_kwargs`` | ``None``         | a dict of ``envs.orienting.push_physics.PushSimulator`` arguments; only with ``physics="pymunk"`` |
    | ``render_mode``    | ``None``         | ``"human"`` or ``"rgb_array"``                           |

    ``reset(options={"orientation": theta0, "part": spec, "com": com})`` fixes the start
    orientation and/or the part for that episode.

    A discrete fixed part that no grid plan of at most 20 pushes orients is kept (with a
    warning and ``optimal_pushes = -1``): ``baselines.goldberg.GoldbergPolicy`` then reports
    ``result.success = False``.

    ## Vectorized environment

    ``gym.make_vec("envs:PushOrient-v0", num_envs=n, vectorization_mode="sync" | "async")``:
    every info value batches (scalars as arrays, ``"belief"`` and ``"push_frames"`` as object
    arrays).

    ## Version History

    - v0: initial version. Later, within v0: discrete random parts are always solvable,
      ``info["optimal_pushes"]`` is the grid optimum in discrete mode (Goldberg's length moved
      to ``info["goldberg_pushes"]``), and ``info["belief"]`` is a tuple. With
      ``physics="pymunk"`` and ``mode="squeeze"`` the simulated gripper has one frictionless
      jaw by default (``smooth_jaw``), so the physics ends where the squeeze function says; the
      analytic dynamics, the observations and the rewards are the first release's.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}
    _simulator_keywords = staticmethod(_simulator_keywords)  # what physics_kwargs may set

    def __init__(
        self,
        part: Any = "pentagon",
        com=None,
        mode: str = "push",
        action_type: str = "continuous",
        n_angles: int = 72,
        n_bins: int = 72,
        physics: str = "analytic",
        physics_kwargs: dict | None = None,
        render_mode: str | None = None,
        obs_type: str = "belief",
        mask_revisits: bool = False,
    ):
        self.mode = check_choice(mode, "mode", _MODES)
        self.action_type = check_choice(action_type, "action_type", _ACTION_TYPES)
        self.physics = check_choice(physics, "physics", _PHYSICS)
        self.n_angles = check_int(n_angles, "n_angles", minimum=2)
        self.n_bins = check_int(n_bins, "n_bins", minimum=2)
        if render_mode is not None:
            check_choice(render_mode, "render_mode", self.metadata["render_modes"])
        self.render_mode = render_mode
        if not isinstance(mask_revisits, (bool, np.bool_)):
            raise ValueError(f"mask_revisits must be True or False, got {mask_revisits!r}")
        self.mask_revisits = bool(mask_revisits)
        self._seen = None  # the stable sets of this episode, with mask_revisits
        self.physics_kwargs = self._check_physics_kwargs(physics_kwargs)
        if is_random_part(part) and com is not None:
            raise ValueError(f"com must be None with part='random' (a random part's com is its centroid), got {com!r}")
        self._part_spec = part
        if action_type == "continuous":
            self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
            self._action_low, self._action_high = float(self.action_space.low[0]), float(self.action_space.high[0])
        else:
            self.action_space = gym.spaces.Discrete(self.n_angles)
            self._action_low, self._action_high = 0, self.n_angles - 1
        self.obs_type = check_obs_type(obs_type, self.action_type)
        self.observation_space = (
            candidate_observation_space(self.n_angles, self.n_bins)
            if obs_type == "candidates"
            else belief_observation_space(self.n_bins)
        )

        self.model: PartModel | None = None
        self.belief = None
        self.orientation = None
        self.pushes = 0
        self.last_alpha = None
        self._simulator = None
        self._last_outcome = None
        # a fixed part is validated (and its model and simulator built) once, here
        self._fixed = None
        if not is_random_part(part):
            self._fixed = self._build(*resolve_part(part, com), checked=True)
            if not self._fixed.solvable:
                gym.logger.warn(
                    f"part: no plan of at most {MAX_PUSHES} pushes on {self.n_angles} directions "
                    "orients it; no episode can succeed"
                )
            self._set_model(self._fixed)
        elif self.physics == "pymunk":
            self._make_simulator(PARTS["square"], None)  # the kwargs fail here, not at reset

    # ------------------------------------------------------------------ model set-up

    def _check_physics_kwargs(self, kwargs) -> dict:
        if kwargs is None:
            return {}
        if not isinstance(kwargs, dict):
            raise TypeError(f"physics_kwargs must be a dict or None, got {type(kwargs).__name__}")
        if kwargs and self.physics != "pymunk":
            raise ValueError(f"physics_kwargs is only used with physics='pymunk', got physics={self.physics!r}")
        allowed = self._simulator_keywords() if kwargs else ()
        unknown = [k for k in kwargs if k not in allowed]
        if unknown:
            raise ValueError(f"physics_kwargs has unknown keys {sorted(map(repr, unknown))}; allowed: {allowed}")
        return dict(kwargs)

    def _build(self, vertices, com, checked: bool = False) -> PartModel:
        # checked: (vertices, com) are validate_part's outputs (PartModel.build)
        optimum = grid_optimum(self.n_angles) if self.action_type == "discrete" else None
        return PartModel.build(vertices, com, self.mode, self.n_bins, optimum, checked=checked)

    def _make_simulator(self, vertices, com):
        from envs.orienting.push_physics import PushSimulator

        try:
            return PushSimulator(vertices, com, mode=self.mode, **self.physics_kwargs)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"physics_kwargs: {exc}") from None

    def _set_model(self, model: PartModel) -> None:
        if model is self.model:
            return
        self.model = model
        if self.physics == "pymunk":
            self._simulator = self._make_simulator(model.vertices, model.com)

    # public views of the current part's model
    part = property(lambda self: None if self.model is None else self.model.vertices, doc="the part's vertices")
    com = property(lambda self: None if self.model is None else self.model.com, doc="its centre of mass")
    transfer = property(
        lambda self: None if self.model is None else self.model.transfer, doc="its push (squeeze) function"
    )
    optimal_pushes = property(
        lambda self: None if self.model is None else self.model.optimal_pushes,
        doc="the shortest plan the action space allows (-1: none)",
    )
    goldberg_pushes = property(
        lambda self: None if self.model is None else self.model.goldberg_pushes, doc="Goldberg's plan length"
    )

    def _draw_random(self) -> PartModel:
        # drawn again while unsolvable: only discrete action spaces have such parts
        # random_part's polygons are valid by construction: their model is built unchecked
        return draw_part_model(self.np_random, lambda v: self._build(v, part_centroid(v), checked=True))

    # ------------------------------------------------------------------ gym API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = check_reset_options(options)
        if "part" in options or "com" in options:
            spec = options.get("part", self._part_spec)
            com = options.get("com", None)
            if is_random_part(spec):
                if com is not None:
                    raise ValueError(f"options['com'] cannot be given for a random part, got {com!r}")
                model = self._draw_random()
            else:
                model = self._build(*resolve_part(spec, com), checked=True)
        elif self._fixed is not None:
            model = self._fixed
        else:
            model = self._draw_random()
        self._set_model(model)
        if "orientation" in options:
            self.orientation = options["orientation"]
        else:
            self.orientation = float(self.np_random.uniform(0.0, TWO_PI))
        self.belief = Belief.full(self.transfer)
        self._seen = set() if self.mask_revisits else None
        self.pushes = 0
        self.last_alpha = None
        self._last_outcome = None
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info()

    def action_value(self, action):
        """Grid index or number in [-1, 1] of an action the space contains, else ``ValueError``
        (bounds read once: ``Box.contains`` costs a third of a step; fast paths for int, Box sample)."""
        kind, low, high = type(action), self._action_low, self._action_high
        if self.action_type == "discrete":
            if (kind is int or kind is np.int64) and low <= action <= high:
                return int(action)
        elif kind is np.ndarray and action.dtype == np.float32 and action.shape == (1,) and low <= action[0] <= high:
            return action.item()
        try:
            a = np.asarray(action)
        except (TypeError, ValueError):  # ragged sequences
            a = None
        if self.action_type == "discrete":
            if a is not None and a.size == 1 and a.dtype.kind in "iu":
                k = int(a.reshape(-1)[0])
                if low <= k <= high:
                    return k
            raise ValueError(f"action must be an integer in [0, {self.n_angles}), got {action!r}")
        if a is not None and a.size == 1 and a.dtype.kind in "iuf":
            value = float(a.reshape(-1)[0])
            if low <= value <= high:  # NaN fails too
                return value
        raise ValueError(f"action must be one finite number in [-1, 1], got {action!r}")

    def action_masks(self) -> np.ndarray:
        """Discrete actions only: ``(n_angles,)`` bools, ``False`` for a push that leaves the set of
        possible stable orientations as it is (``envs.orienting.belief.Belief.useful_pushes``): it only turns
        the belief rigidly, so no shortest plan takes it. sb3-contrib's ``MaskablePPO`` reads
        this method; nothing is masked before the first push. With ``mask_revisits=True`` so is a
        push back to a stable set met earlier in the episode, unless every changing push is one."""
        self._check_maskable()
        masks = self.belief.useful_pushes(self.n_angles).copy()
        if self._seen:
            b, F, n = self.belief, self.transfer, self.n_angles
            fresh = masks.copy()
            for k in np.flatnonzero(masks):
                if b.push(F, TWO_PI * k / n).indices in self._seen:
                    fresh[k] = False
            if fresh.any():
                masks = fresh
        return masks

    def _check_maskable(self) -> None:
        if self.action_type != "discrete":
            raise ValueError(f"action_masks: only discrete actions have masks, action_type={self.action_type!r}")
        if self.belief is None:
            raise RuntimeError("call reset() before action_masks()")

    def _alpha(self, action) -> float:
        value = self.action_value(action)
        return TWO_PI * value / self.n_angles if self.action_type == "discrete" else math.pi * value

    def step(self, action):
        if self.belief is None:
            raise RuntimeError("call reset() before step()")
        alpha = self._alpha(action)
        predicted = self.transfer.apply(self.orientation, alpha)
        extra = {}
        if self._simulator is not None:
            outcome = self._simulator.push(self.orientation, alpha)
            self._last_outcome = outcome
            err = abs(wrap_pi_float(outcome.orientation - predicted))
            extra = {"settled": bool(outcome.settled), "physics_agrees": bool(err < math.radians(1.0))}
            if outcome.frames is not None:
                extra["push_frames"] = outcome.frames
            self.orientation = wrap_2pi_float(outcome.orientation)
        else:
            self.orientation = predicted
        self.belief = self.belief.push(self.transfer, alpha)
        if self._seen is not None:
            self._seen.add(self.belief.indices)
        self.pushes += 1
        self.last_alpha = alpha
        terminated = bool(self.belief.is_oriented())
        info = self._info(terminated)
        info["alpha"] = alpha
        info.update(extra)
        if self.render_mode == "human":
            self.render()
        return self._obs(), costs.PUSH_REWARD, terminated, False, info

    def _obs(self) -> np.ndarray:
        if self.obs_type == "candidates":
            return candidate_observation(self.belief, self.model, self.n_angles)
        return belief_observation(self.belief, self.model)

    def _info(self, success: bool = False) -> dict:
        m = self.model
        return {
            "orientation": float(self.orientation),
            "belief": belief_info(self.belief),
            "period": m.transfer.period,
            "pushes": self.pushes,
            "is_success": success,
            "optimal_pushes": m.optimal_pushes,
            "goldberg_pushes": m.goldberg_pushes,
        }

    # ------------------------------------------------------------------ rendering

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode at construction")
            return None
        import pygame

        size = 400
        surf = self._draw(pygame, size)
        if self.render_mode == "rgb_array":
            return surface_to_rgb(surf)
        self._show(surf, "PushOrient-v0")
        return None

    def _draw(self, pygame, size: int):
        physics = (
            None if self._simulator is None or self._last_outcome is None else (self._simulator, self._last_outcome)
        )
        return draw_part_scene(self, pygame, size, physics)

    def push_frames_rgb(self, size: int = 300) -> list:
        """RGB frames (uint8 H x W x 3) of the last simulated push, for GIFs.

        Needs ``physics="pymunk"`` and ``physics_kwargs={"record_frames": True}``."""
        if self._simulator is None or self._last_outcome is None or not self._last_outcome.frames:
            raise ValueError(
                "push_frames_rgb needs physics='pymunk', physics_kwargs={'record_frames': True} and a push"
            )
        import pygame

        frames = []
        first = self._last_outcome.frames[0]["part"]
        for fr in self._last_outcome.frames:
            surf = pygame.Surface((size, size))
            surf.fill((250, 250, 245))
            self._simulator.draw(surf, fr, origin=first[:2], part_color=(90, 110, 160), pusher_color=(40, 140, 60))
            frames.append(surface_to_rgb(surf))
        return frames
