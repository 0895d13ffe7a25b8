"""FenceOrient-v0: orienting parts with a sequence of fences across a conveyor belt.

The environment's manual is the docstring of ``FenceOrientEnv``. It is PushOrient-v0
(``envs.orienting.push_orient``) with constrained pushes: each action places the next fence, whose
push direction follows from its angle and its side, and the sides alternate. Parts, the
part's model and the belief come from ``envs.orienting.part_model``; the shortest design on the
discrete actions' grid from ``envs.orienting.fence_grid_design``; the exact one (free angles) from
``baselines.fences`` (Berretty, Goldberg, Overmars and van der Stappen 1998).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from envs.common.angles import wrap_2pi_float, wrap_pi_float
from envs.common.checks import check_choice
from envs.common.rendering import surface_to_rgb
from envs.orienting import costs
from envs.orienting.costs import MAX_PUSHES
from envs.orienting.fence_design import allowed_range, fence_transfers, plan_for
from envs.orienting.fence_grid_design import SIDES, grid_angles, other_side, push_direction, shortest_grid_design
from envs.orienting.part_model import PartModel, belief_info, belief_observation
from envs.orienting.push_orient import PushOrientEnv

__all__ = ["FenceOrientEnv", "FIRST_SIDES"]

#: ``first_side`` choices: a fixed side, the side of the shortest design, or drawn at reset.
FIRST_SIDES = ("best", "left", "right", "random")


def _sliding_range(min_angle, max_angle, mu_fence) -> tuple[float, float]:
    return allowed_range(min_angle, max_angle, mu_fence)


def _fence_simulator_keywords() -> tuple:
    from envs.orienting.fence_physics import simulator_keywords

    return simulator_keywords()


class FenceOrientEnv(PushOrientEnv):
    """Sensorless orienting of a planar part by fences across a conveyor belt.

    ## Description

    A part rides a conveyor belt along world direction ``-y`` at an unknown orientation and
    meets fences fixed across the belt (Peshkin and Sanderson 1988; Berretty, Goldberg,
    Overmars and van der Stappen, "Computing fence designs for orienting parts", 1998). Each
    action places the next fence: its angle ``f`` with the belt's direction. A fence on the
    **left** border (``x = 0``, left looking upstream) pushes along world direction ``a = f``,
    one on the **right** along ``a = pi - f``, and the sides **alternate** by themselves. Each
    fence pushes along ``a`` with its side's push function ``F_side``: the part leaves it at
    ``theta' = a + pi - F_side(a + pi - theta)``, aligned with the fence. Without friction
    (``mu_fence = 0``) both sides push square (the push function ``F`` of ``envs.orienting``);
    with it the part slides along the fence and the contact force is turned by
    ``beta = atan(mu_fence)`` from the fence's normal, towards the belt's motion relative to
    the fence: ``F_left = F_{+beta}``, ``F_right = F_{-beta}``
    (``envs.orienting.fence_design.fence_transfers``; the angled push of
    ``envs.orienting.transfer.push_function``). A part that keeps turning against some
    side's fences (no edge stable) has no design: a fixed one is refused (``ValueError``
    naming ``mu_fence``), a random one drawn again. The
    agent acts on the possibilistic belief, as in PushOrient-v0, and succeeds when one
    orientation (up to symmetry) is left. The oracle is the exact fence design of
    ``baselines.fences`` (``FencePolicy`` plays it).

    Fence angles lie in ``[min_angle, max_angle]`` and below the sliding limit
    ``pi/2 - atan(mu_fence)``: relative to the fence the part moves along the belt, not
    along the fence's normal, and it slides along the fence only when that motion lies
    outside the friction cone about the normal (Peshkin and Sanderson; Brost 1988); a
    steeper fence jams the part. The allowed range ``[lo, hi]`` is that intersection
    (``baselines.fences.allowed_range``; ``hi`` kept ``1e-7`` below the limit).

    With ``physics="pymunk"`` each fence is simulated (``envs.orienting.fence_physics``): the belt
    drags the part by friction onto a fence segment, the part slides along it and off its
    end; the true orientation follows the physics while the belief stays analytic. Against
    the fence physics agrees with the model (single fences on random parts: 99% at
    ``mu_fence`` 0, 98% at 0.3, 99% at 0.5, 94% at 0.8); past the fence's tip the belt turns
    the part (the rectangle by 11 degrees at f = 20 degrees, 25 at 40, 52 at 70: the model
    assumes none), which can change what the next fence does: only about a third of whole
    oracle designs end where the model says (``benchmarks/bench_fence_orient.py``; why no
    layout of alternating fences avoids it: ``envs.orienting.fence_physics``).

    ## Action Space

    - ``action_type="continuous"`` (default): ``Box(-1, 1, (1,), float32)``,
      ``f = lo + (a + 1) / 2 * (hi - lo)``.
    - ``action_type="discrete"``: ``Discrete(n_angles)``, ``f = lo + k * (hi - lo) / (n_angles - 1)``.

    The fence goes on ``info["side"]``. An action outside the space raises ``ValueError``.

    ## Observation Space

    ``Box(0, 1, (2 * n_bins + 1,), float32)``: PushOrient-v0's belief observation (the belief
    mask over world orientations, then the radius function divided by its maximum), then the
    next fence's side (0 left, 1 right).

    ## Rewards

    ``-1`` per fence (so the return is minus the design's length).

    ## Starting State

    The part (``part``, or a fresh random polygon each reset when ``part="random"``) at an
    orientation uniform in ``[0, 2*pi)``; the belief is the whole circle. The first fence's
    side: ``first_side`` (``"best"``: the side the shortest design allowed by the action space
    starts on, left on ties; ``"random"``: drawn at reset). A random part that no design of at
    most 20 fences orients is drawn again (from the same ``np_random``).

    ## Episode End

    1. Termination: every possible orientation is equal modulo the symmetry period.
    2. Truncation: 20 fences (``max_episode_steps`` of the registration).

    ## Info

    | key                   | value                                                          |
    |-----------------------|----------------------------------------------------------------|
    | ``"orientation"``     | true orientation theta in ``[0, 2*pi)``                        |
    | ``"belief"``          | None for the whole circle, else a tuple of the possible orientations |
    | ``"period"``          | the part's symmetry period                                     |
    | ``"fences"``          | fences so far                                                  |
    | ``"side"``            | the side of the next fence (``"left"``/``"right"``)            |
    | ``"is_success"``      | the part is oriented                                           |
    | ``"optimal_fences"``  | the shortest design the action space allows from this episode's first side: the exact oracle's length (continuous), the grid optimum (discrete); -1: none of at most 20 |
    | ``"oracle_fences"``   | the exact oracle's length (free angles, either first side)     |
    | ``"pushes"``, ``"optimal_pushes"``, ``"goldberg_pushes"`` | as in PushOrient-v0 (``pushes`` = ``fences``; Goldberg's plan: push directions free) |
    | ``"alpha"``, ``"fence_angle"``, ``"fence_side"`` | after a fence: its push direction, angle and side |
    | ``"settled"``, ``"physics_agrees"``, ``"aligned_orientation"`` | physics mode: the part got past the fence; its orientation against the fence within 1 degree of the model; that orientation (``"orientation"`` is where it came to rest past the fence's tip) |

    ## Arguments

    >>> import gymnasium as gym, envs
    >>> env = gym.make("FenceOrient-v0", part="rectangle", action_type="discrete")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["side"], info["optimal_fences"], info["oracle_fences"]
    ((145,), 'left', 2, 2)
    >>> obs, reward, terminated, truncated, info = env.step(0)
    >>> reward, terminated, info["fence_side"], info["side"]
    (-1.0, False, 'left', 'right')

    | kwarg              | default          | meaning                                                  |
    |--------------------|------------------|----------------------------------------------------------|
    | ``part``, ``com``  | ``"pentagon"``, ``None`` | as in PushOrient-v0 (a name, vertices, ``"random"``) |
    | ``action_type``    | ``"continuous"`` | ``"continuous"`` or ``"discrete"``                       |
    | ``n_angles``       | ``36``           | discrete fence angles over ``[lo, hi]`` (>= 2)           |
    | ``n_bins``         | ``72``           | resolution of the observation (>= 2)                     |
    | ``min_angle``, ``max_angle`` | 5, 85 degrees | the fence angles allowed, in ``(0, pi/2)`` (radians) |
    | ``mu_fence``       | ``0.0``          | part-fence friction (>= 0; sets the sliding limit)       |
    | ``first_side``     | ``"best"``       | ``"best"``, ``"left"``, ``"right"`` or ``"random"``      |
    | ``physics``        | ``"analytic"``   | ``"analytic"`` or ``"pymunk"``                           |
    | ``physics_kwargs`` | ``None``         | ``envs.orienting.fence_physics.FenceSimulator`` arguments (pymunk only) |
    | ``render_mode``    | ``None``         | ``"human"`` or ``"rgb_array"`` (the belt, the fences so far, the part) |

    ``reset(options={"orientation": theta0, "part": spec, "com": com})`` as in PushOrient-v0.

    For planners: ``env.unwrapped.transfers`` (``{"left": F_left, "right": F_right}``),
    ``transfer`` (the next fence's, ``transfers[side]``), ``model`` (the part's ``PartModel``:
    its ``transfer`` is the square push function ``F``), ``fence_angle(action)``,
    ``push_direction(action)`` (for the next fence), ``actions()`` (the discrete actions),
    ``side``, ``first_side_of_episode``, ``angle_range``.

    ## Version History

    - v0: initial version. With ``mu_fence > 0`` each fence is an angled push (the push
      function of ``beta = +-atan(mu_fence)``), not a square one; at the default
      ``mu_fence = 0`` (every shipped agent and published table) the dynamics are the first
      release's exactly.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}
    _simulator_keywords = staticmethod(_fence_simulator_keywords)

    def __init__(
        self,
        part: Any = "pentagon",
        com=None,
        action_type: str = "continuous",
        n_angles: int = 36,
        n_bins: int = 72,
        min_angle: float = math.radians(5.0),
        max_angle: float = math.radians(85.0),
        mu_fence: float = 0.0,
        first_side: str = "best",
        physics: str = "analytic",
        physics_kwargs: dict | None = None,
        render_mode: str | None = None,
    ):
        self.angle_range = _sliding_range(min_angle, max_angle, mu_fence)
        self.min_angle, self.max_angle, self.mu_fence = float(min_angle), float(max_angle), float(mu_fence)
        self.first_side = check_choice(first_side, "first_side", FIRST_SIDES)
        self._lengths: dict = {}  # PartModel -> {side (None: the oracle's): design length, "best": side}
        self._transfers: dict = {}  # PartModel -> {side: its push function}
        self._drawing = False  # a random part is being drawn: one that keeps turning is drawn again
        self._episode_side = self._next_side = self._episode_info = None
        self._x = None  # physics: the part's position across the belt
        self.fences: list = []
        self.grid = grid_angles(*self.angle_range, n_angles)  # before the models are built
        self._grid_list = self.grid.tolist()
        super().__init__(
            part=part,
            com=com,
            mode="push",
            action_type=action_type,
            n_angles=n_angles,
            n_bins=n_bins,
            physics=physics,
            physics_kwargs=physics_kwargs,
            render_mode=render_mode,
        )
        self.observation_space = gym.spaces.Box(0.0, 1.0, shape=(2 * self.n_bins + 1,), dtype=np.float32)

    # ------------------------------------------------------------------ the part's designs

    def _side_length(self, F, side: str) -> int:
        """The shortest design the action space allows from ``side`` (-1: none of at most 20);
        ``F``: the sides' push functions."""
        if self.action_type == "discrete":
            design = shortest_grid_design(F, self.grid, side, MAX_PUSHES)
            return -1 if design is None else len(design)
        p = plan_for(F, *self.angle_range, MAX_PUSHES, side)
        return len(p) if p.success else -1

    def _build(self, vertices, com, checked: bool = False) -> PartModel:
        # PartModel.optimal_pushes: from the first side when it is fixed; from the better
        # side ("best"); from the worse one ("random": solvable means from either side)
        lengths = {}
        turning = None
        if self.mu_fence > 0.0:
            try:
                Fs = fence_transfers(vertices, com, self.mu_fence)
            except ValueError as exc:  # it keeps turning against a fence
                if not self._drawing:
                    raise
                Fs, turning = None, exc

        def optimum(F):
            if turning is not None:
                return None
            sides = {"left": F, "right": F} if self.mu_fence == 0.0 else Fs
            transfers[0] = sides
            for side in (self.first_side,) if self.first_side in SIDES else SIDES:
                lengths[side] = self._side_length(sides, side)
            if self.first_side == "best":
                best = min((n for n in lengths.values() if n > 0), default=None)
            else:
                best = None if min(lengths.values()) < 0 else max(lengths.values())
            return best

        transfers = [None]
        model = PartModel.build(vertices, com, "push", self.n_bins, optimum, checked=checked)
        # the lengths of the fixed part and of the last one built (the current or next model)
        self._lengths = {m: v for m, v in self._lengths.items() if m is self._fixed or m is self.model}
        self._lengths[model] = lengths
        self._transfers = {m: v for m, v in self._transfers.items() if m is self._fixed or m is self.model}
        if transfers[0] is not None:
            self._transfers[model] = transfers[0]
        return model

    def _draw_random(self) -> PartModel:
        self._drawing = True
        try:
            return super()._draw_random()
        finally:
            self._drawing = False

    @property
    def transfers(self) -> dict | None:
        """``{"left": F_left, "right": F_right}``: the push function of each side's fences for
        the current part (one object at ``mu_fence = 0``: the square push function)."""
        return None if self.model is None else self._transfers[self.model]

    @property
    def transfer(self):
        """The push function of the next fence (``transfers[side]``; the part's square push
        function at ``mu_fence = 0``)."""
        if self.model is None:
            return None
        if self.mu_fence == 0.0:
            return self.model.transfer
        return self._transfers[self.model][self.side]

    def design_length(self, side: str | None) -> int:
        """The shortest design the action space allows for the current part from ``side``;
        ``None``: the exact oracle's (free angles, either side). -1: none of at most 20."""
        lengths = self._lengths.setdefault(self.model, {})
        if side not in lengths:
            if side is None and self.action_type == "continuous":
                per_side = [self.design_length(s) for s in SIDES]
                lengths[None] = min((n for n in per_side if n > 0), default=-1)
            elif side is None:
                p = plan_for(self.transfers, *self.angle_range, MAX_PUSHES)
                lengths[None] = len(p) if p.success else -1
            else:
                lengths[side] = self._side_length(self.transfers, side)
        return lengths[side]

    @property
    def side(self) -> str:
        """The side of the next fence."""
        if self._next_side is None:
            first = self.first_side_of_episode
            self._next_side = first if len(self.fences) % 2 == 0 else other_side(first)
        return self._next_side

    @property
    def first_side_of_episode(self) -> str:
        """The side of this episode's first fence."""
        if self._episode_side is None:
            if self.first_side in SIDES:
                self._episode_side = self.first_side
            elif self.first_side == "random":
                self._episode_side = SIDES[int(self.np_random.integers(2))]
            else:  # best: the side a shortest design starts on
                lengths = self._lengths.setdefault(self.model, {})
                if "best" not in lengths:
                    n = [MAX_PUSHES + 1 if k < 0 else k for k in map(self.design_length, SIDES)]
                    lengths["best"] = SIDES[int(n[1] < n[0])]
                self._episode_side = lengths["best"]
        return self._episode_side

    @property
    def optimal_fences(self) -> int:
        """The shortest design the action space allows from this episode's first side (-1: none)."""
        return self.design_length(self.first_side_of_episode)

    @property
    def oracle_fences(self) -> int:
        """The exact oracle's design length (free angles, either first side; -1: none)."""
        return self.design_length(None)

    # ------------------------------------------------------------------ actions

    def actions(self) -> range:
        """The discrete actions (``range(n_angles)``); ValueError for continuous ones."""
        if self.action_type != "discrete":
            raise ValueError("actions: only a discrete action space has a finite set of actions")
        return range(self.n_angles)

    def action_masks(self) -> np.ndarray:
        """Discrete actions only: ``(n_angles,)`` bools, all ``True``. Unlike a free push, a fence
        that leaves the set of stable orientations as it is is not useless: it moves the next
        fence to the other side of the belt, which a shortest design may need."""
        self._check_maskable()
        return np.ones(self.n_angles, dtype=bool)

    def fence_angle(self, action) -> float:
        """The angle of the fence an action places (``ValueError`` outside the action space)."""
        value = self.action_value(action)
        if self.action_type == "discrete":
            return self._grid_list[value]
        lo, hi = self.angle_range
        return lo + (value + 1.0) / 2.0 * (hi - lo)

    def push_direction(self, action) -> float:
        """The world push direction of the next fence if it were placed by ``action``."""
        return push_direction(self.fence_angle(action), self.side)

    def action_for_angle(self, f: float):
        """The action whose fence angle is ``f`` (continuous; float32) or nearest to it (discrete)."""
        lo, hi = self.angle_range
        if self.action_type == "discrete":
            return int(np.argmin(np.abs(self.grid - f)))
        a = 0.0 if hi == lo else 2.0 * (f - lo) / (hi - lo) - 1.0
        return np.array([min(max(a, -1.0), 1.0)], dtype=np.float32)

    # ------------------------------------------------------------------ gym API

    def _make_simulator(self, vertices, com):
        from envs.orienting.fence_physics import FenceSimulator

        try:
            return FenceSimulator(vertices, com, mu_fence=self.mu_fence, **self.physics_kwargs)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"physics_kwargs: {exc}") from None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._episode_side = self._next_side = None
        self.fences = []
        self._x = None
        return super().reset(seed=seed, options=options)

    def step(self, action):
        if self.belief is None:
            raise RuntimeError("call reset() before step()")
        f, side = self.fence_angle(action), self.side
        alpha = push_direction(f, side)
        F = self.transfer  # the push function of this fence's side
        predicted = F.apply(self.orientation, alpha)
        extra = {}
        if self._simulator is not None:
            outcome = self._simulator.fence(self.orientation, f, side, self._x)
            self._last_outcome = outcome
            # the model predicts the part as it rests against the fence; past the fence's tip
            # the belt turns it (envs.orienting.fence_physics), which the next fence then meets
            err = abs(wrap_pi_float(outcome.aligned - predicted))
            extra = {
                "settled": bool(outcome.settled),
                "physics_agrees": bool(err < math.radians(1.0)),
                "aligned_orientation": float(outcome.aligned),
            }
            self.orientation = wrap_2pi_float(outcome.orientation)
            self._x = outcome.x
        else:
            self.orientation = predicted
        self.belief = self.belief.push(F, alpha)
        self.fences.append((f, side))
        self._next_side = other_side(side)
        self.pushes += 1
        self.last_alpha = alpha
        terminated = bool(self.belief.is_oriented())
        info = self._info(terminated)
        info["alpha"], info["fence_angle"], info["fence_side"] = alpha, f, side
        if extra:
            info.update(extra)
        if self.render_mode == "human":
            self.render()
        return self._obs(), costs.PUSH_REWARD, terminated, False, info

    def _obs(self) -> np.ndarray:
        obs = belief_observation(self.belief, self.model, extra=1)
        obs[-1] = self.side == "right"
        return obs

    def _info(self, success: bool = False) -> dict:
        if (
            self._episode_info is None
            or self._episode_info[0] is not self.model
            or self._episode_info[1] != self.first_side_of_episode
        ):  # found once per part and side
            self._episode_info = (
                self.model,
                self.first_side_of_episode,
                {
                    "period": float(self.transfer.period),
                    "optimal_fences": self.optimal_fences,
                    "oracle_fences": self.oracle_fences,
                    "optimal_pushes": int(self.model.optimal_pushes),
                    "goldberg_pushes": int(self.model.goldberg_pushes),
                },
            )
        n = len(self.fences)
        return {
            "orientation": float(self.orientation),
            "belief": belief_info(self.belief),
            "fences": n,
            "pushes": n,
            "side": self.side,
            "is_success": bool(success),
            **self._episode_info[2],
        }

    # ------------------------------------------------------------------ rendering

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode at construction")
            return None
        import pygame

        surf = self._draw(pygame, 400)
        if self.render_mode == "rgb_array":
            return surface_to_rgb(surf)
        self._show(surf, "FenceOrient-v0")
        return None

    def _draw(self, pygame, size: int):
        """The belt (grey, moving down), the fences so far from the top, the part below the
        last one at its orientation, and the orientations still possible as outlines."""
        surf = pygame.Surface((size, size))
        surf.fill((250, 250, 245))
        margin, width = 40, size - 80
        pygame.draw.rect(surf, (225, 225, 220), (margin, 0, width, size))
        pygame.draw.line(surf, (60, 60, 60), (margin, 0), (margin, size), 3)
        pygame.draw.line(surf, (60, 60, 60), (margin + width, 0), (margin + width, size), 3)
        shown = self.fences[-4:]  # the last few fences, top to bottom
        slot = size / (len(shown) + 1.6)
        for i, (f, side) in enumerate(shown):
            y0 = 30 + i * slot
            reach = 0.7 * width
            length = min(reach / math.sin(f), 0.8 * slot / math.cos(f))
            x0, dx = (margin, math.sin(f)) if side == "left" else (margin + width, -math.sin(f))
            pygame.draw.line(surf, (200, 60, 40), (x0, y0), (x0 + dx * length, y0 + math.cos(f) * length), 5)
        v = self.part - self.com
        scale = 0.22 * min(slot, width) / max(np.max(np.hypot(v[:, 0], v[:, 1])), 1e-9)
        centre = np.array([margin + width / 2, size - 0.6 * slot])

        def posed(theta):
            c, s = math.cos(theta), math.sin(theta)
            pts = v @ np.array([[c, s], [-s, c]])
            return [(float(centre[0] + scale * x), float(centre[1] - scale * y)) for x, y in pts]

        if self.belief is not None and self.belief.orientations is not None:
            for th in self.belief.orientations:
                pygame.draw.polygon(surf, (150, 160, 200), posed(th), width=1)
        pygame.draw.polygon(surf, (90, 110, 160), posed(self.orientation))
        try:
            if not pygame.font.get_init():
                pygame.font.init()
            font = pygame.font.Font(None, 22)
            n = "all" if self.belief is None or self.belief.is_full else len(self.belief.classes())
            text = f"fences: {len(self.fences)}  possible: {n}  optimal: {self.optimal_fences}  next: {self.side}"
            surf.blit(font.render(text, True, (20, 20, 20)), (8, 8))
        except Exception:  # pragma: no cover - a pygame build without fonts still renders
            pass
        return surf
