"""PushOrient-v0: sensorless parts orienting by square pushes, on a possibilistic belief.

## Description

A rigid planar polygon lies on a table at an unknown orientation. Each action is the world
direction ``alpha`` of a *square push*: a flat pusher translates along ``alpha`` until the
part rests with an edge flush against it (Mason, *Mechanics of Manipulation*). The part's
radius function acts as a potential and the push function ``F`` (``envs.orienting``) maps the
part-frame contact normal to the stable edge it rotates to, so the part ends at
``theta' = alpha + pi - F(alpha + pi - theta)``. The agent never sees ``theta``: it acts on the
*belief*, the set of orientations still possible, and succeeds when a sequence of pushes
leaves one orientation up to the part's symmetry. With ``mode="squeeze"`` each action closes
parallel jaws along ``alpha`` and the squeeze function (from the diameter function) applies.
The oracle is Goldberg's planner (``baselines.goldberg``), which finds the shortest plan.

With ``physics="pymunk"`` each push is simulated (``envs.push_physics``): the true orientation
follows the physics while the belief stays analytic (what the agent can know), and
``info["physics_agrees"]`` says whether physics matched the push function within 1 degree.
Square pushes agree on 99.6% of random pushes (``benchmarks/bench_push_physics.py``);
simulated squeezes are approximate (about 85%: the jaws can stall a few degrees short of
flush near a width minimum).

## Action Space

- ``action_type="continuous"`` (default): ``Box(-1, 1, (1,), float32)``, ``alpha = pi * a``.
- ``action_type="discrete"``: ``Discrete(n_angles)``, ``alpha = 2 * pi * k / n_angles``.

## Observation Space

``Box(0, 1, (2 * n_bins,), float32)``:

| index                  | observation                                                         |
|------------------------|---------------------------------------------------------------------|
| ``0 .. n_bins-1``      | belief mask: 1 where a world orientation in ``[2*pi*b/n_bins, 2*pi*(b+1)/n_bins)`` is possible |
| ``n_bins .. 2n_bins-1``| the part's radius (push) or diameter (squeeze) function at part-frame angles ``2*pi*b/n_bins``, divided by its maximum |

The second half describes the part, so one policy can serve many parts.

## Rewards

``-1`` per push (so the return is minus the plan length).

## Starting State

The part (``part`` kwarg, or a fresh random polygon when ``part="random"``) at an orientation
uniform in ``[0, 2*pi)``; the belief is the whole circle.

## Episode End

1. Termination: every possible orientation is equal modulo the symmetry period (within 1e-6).
2. Truncation: 20 pushes (``max_episode_steps`` of the registration).

## Arguments

>>> import gymnasium as gym, envs
>>> env = gym.make("PushOrient-v0", part="rectangle", action_type="discrete")
>>> obs, info = env.reset(seed=0)
>>> obs.shape, info["optimal_pushes"]
((144,), 2)

| kwarg          | default         | meaning                                                        |
|----------------|-----------------|----------------------------------------------------------------|
| ``part``       | ``"pentagon"``  | a name in ``envs.parts.PARTS``, a vertex sequence, or ``"random"`` (3..10 vertices each reset) |
| ``com``        | ``None``        | centre of mass (part frame); default the area centroid        |
| ``mode``       | ``"push"``      | ``"push"`` or ``"squeeze"``                                    |
| ``action_type``| ``"continuous"``| ``"continuous"`` or ``"discrete"``                             |
| ``n_angles``   | ``72``          | number of discrete push directions                             |
| ``n_bins``     | ``72``          | resolution of both halves of the observation                   |
| ``physics``    | ``"analytic"``  | ``"analytic"`` or ``"pymunk"``                                 |
| ``physics_kwargs`` | ``None``    | passed to ``envs.push_physics.PushSimulator``                 |
| ``render_mode``| ``None``        | ``"human"`` or ``"rgb_array"``                                 |

``reset(options={"orientation": theta0, "part": spec, "com": com})`` fixes the start
orientation and/or the part for that episode.

## Info

``"orientation"`` (true theta in ``[0, 2*pi)``), ``"belief"`` (sorted array of possible
orientations, or ``None`` while it is the whole circle), ``"period"``, ``"pushes"``,
``"is_success"``, ``"optimal_pushes"`` (Goldberg's plan length for this part); after a push
also ``"alpha"``; in physics mode ``"settled"`` and ``"physics_agrees"`` (physics within 1
degree of the analytic prediction).

## Version History

- v0: initial version.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs.orienting import (
    TWO_PI,
    Belief,
    goldberg_widths,
    transfer_function,
    validate_part,
    wrap_angle,
)
from envs.parts import PARTS, random_part
from envs.rendering import PygameWindow, surface_to_rgb

__all__ = ["PushOrientEnv"]

_MODES = ("push", "squeeze")
_ACTION_TYPES = ("continuous", "discrete")
_PHYSICS = ("analytic", "pymunk")


class PushOrientEnv(PygameWindow, gym.Env):
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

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
    ):
        if mode not in _MODES:
            raise ValueError(f"mode must be one of {_MODES}, got {mode!r}")
        if action_type not in _ACTION_TYPES:
            raise ValueError(f"action_type must be one of {_ACTION_TYPES}, got {action_type!r}")
        if physics not in _PHYSICS:
            raise ValueError(f"physics must be one of {_PHYSICS}, got {physics!r}")
        for name, val in (("n_angles", n_angles), ("n_bins", n_bins)):
            if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < 2:
                raise ValueError(f"{name} must be an integer >= 2, got {val!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.mode = mode
        self.action_type = action_type
        self.n_angles = int(n_angles)
        self.n_bins = int(n_bins)
        self.physics = physics
        self.physics_kwargs = dict(physics_kwargs or {})
        self.render_mode = render_mode
        self._part_spec = part
        self._com_spec = com
        # a fixed part is validated (and its model built) once, here
        self._fixed = None if (isinstance(part, str) and part == "random") else self._build_part(part, com)

        if action_type == "continuous":
            self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        else:
            self.action_space = spaces.Discrete(self.n_angles)
        self.observation_space = spaces.Box(0.0, 1.0, shape=(2 * self.n_bins,), dtype=np.float32)

        self.part = None
        self.com = None
        self.transfer = None
        self.optimal_pushes = None
        self.belief = None
        self.orientation = None
        self.pushes = 0
        self.last_alpha = None
        self._simulator = None
        self._last_outcome = None

    # ------------------------------------------------------------------ model set-up

    def _build_part(self, spec, com):
        """(vertices, com, transfer, optimal_pushes, potential samples) for a part spec."""
        if isinstance(spec, str):
            if spec not in PARTS:
                raise ValueError(f"part must be one of {sorted(PARTS)}, 'random' or a vertex sequence, got {spec!r}")
            vertices = PARTS[spec]
        else:
            vertices = spec
        v, c = validate_part(vertices, com, name="part")
        F = transfer_function(v, c, self.mode)
        samples = F.potential(TWO_PI * np.arange(self.n_bins) / self.n_bins)
        return v, c, F, len(goldberg_widths(F)), (samples / samples.max()).astype(np.float32)

    def _set_part(self, built) -> None:
        self.part, self.com, self.transfer, self.optimal_pushes, self._potential_obs = built
        if self.physics == "pymunk":
            from envs.push_physics import PushSimulator

            self._simulator = PushSimulator(self.part, self.com, mode=self.mode, **self.physics_kwargs)

    # ------------------------------------------------------------------ gym API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
        options = dict(options or {})
        unknown = set(options) - {"orientation", "part", "com"}
        if unknown:
            raise ValueError(f"options has unknown keys {sorted(unknown)}; allowed: orientation, part, com")
        if "part" in options or "com" in options:
            spec = options.get("part", self._part_spec)
            com = options.get("com", None)
            if isinstance(spec, str) and spec == "random":
                spec = random_part(self.np_random)
            built = self._build_part(spec, com)
        elif self._fixed is not None:
            built = self._fixed
        else:
            built = self._build_part(random_part(self.np_random), None)
        if self.part is not built[0]:
            self._set_part(built)
        if "orientation" in options:
            theta0 = options["orientation"]
            try:
                theta0 = float(theta0)
            except (TypeError, ValueError):
                raise ValueError(f"options['orientation'] must be a finite angle in radians, got {theta0!r}") from None
            if not np.isfinite(theta0):
                raise ValueError(f"options['orientation'] must be finite, got {theta0!r}")
            self.orientation = float(wrap_angle(theta0))
        else:
            self.orientation = float(self.np_random.uniform(0.0, TWO_PI))
        self.belief = Belief.full(self.transfer)
        self.pushes = 0
        self.last_alpha = None
        self._last_outcome = None
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info()

    def _alpha(self, action) -> float:
        if self.action_type == "discrete":
            a = np.asarray(action)
            if a.size != 1 or a.dtype.kind not in "iu":
                raise ValueError(f"action must be an integer in [0, {self.n_angles}), got {action!r}")
            k = int(a.reshape(-1)[0])
            if not 0 <= k < self.n_angles:
                raise ValueError(f"action must be an integer in [0, {self.n_angles}), got {action!r}")
            return TWO_PI * k / self.n_angles
        try:
            a = np.asarray(action, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"action must be a number in [-1, 1], got {action!r}") from None
        if a.size != 1 or not np.isfinite(a[0]) or not -1.0 <= a[0] <= 1.0:
            raise ValueError(f"action must be one finite number in [-1, 1], got {action!r}")
        return float(np.pi * a[0])

    def step(self, action):
        if self.belief is None:
            raise RuntimeError("call reset() before step()")
        alpha = self._alpha(action)
        predicted = self.transfer.apply(self.orientation, alpha)
        extra = {}
        if self._simulator is not None:
            outcome = self._simulator.push(self.orientation, alpha)
            self._last_outcome = outcome
            err = abs((outcome.orientation - predicted + np.pi) % TWO_PI - np.pi)
            extra = {"settled": bool(outcome.settled), "physics_agrees": bool(err < np.radians(1.0))}
            if outcome.frames is not None:
                extra["push_frames"] = outcome.frames
            self.orientation = float(wrap_angle(outcome.orientation))
        else:
            self.orientation = predicted
        self.belief = self.belief.push(self.transfer, alpha)
        self.pushes += 1
        self.last_alpha = alpha
        terminated = bool(self.belief.is_oriented())
        info = self._info(terminated)
        info["alpha"] = alpha
        info.update(extra)
        if self.render_mode == "human":
            self.render()
        return self._obs(), -1.0, terminated, False, info

    def _obs(self) -> np.ndarray:
        obs = np.empty(2 * self.n_bins, dtype=np.float32)
        obs[self.n_bins:] = self._potential_obs
        self.belief.mask(self.n_bins, out=obs)
        return obs

    def _info(self, success: bool = False) -> dict:
        return {
            "orientation": float(self.orientation),
            "belief": self.belief.orientations,
            "period": float(self.transfer.period),
            "pushes": int(self.pushes),
            "is_success": bool(success),
            "optimal_pushes": int(self.optimal_pushes),
        }

    # ------------------------------------------------------------------ rendering

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode at construction")
            return None
        import os

        if self.render_mode == "rgb_array":
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        import pygame

        size = 400
        surf = self._draw(pygame, size)
        if self.render_mode == "rgb_array":
            return surface_to_rgb(surf)
        self._show(surf, "PushOrient-v0")
        return None

    def _draw(self, pygame, size: int):
        surf = pygame.Surface((size, size))
        surf.fill((250, 250, 245))
        v = self.part - self.com
        scale = 0.32 * size / max(np.max(np.hypot(v[:, 0], v[:, 1])), 1e-9)
        centre = np.array([size / 2, size / 2])

        def to_px(pts):
            return [(float(centre[0] + scale * x), float(centre[1] - scale * y)) for x, y in pts]

        def posed(theta):
            c, s = np.cos(theta), np.sin(theta)
            return v @ np.array([[c, s], [-s, c]])

        if self.belief is not None and self.belief.orientations is not None:
            for th in self.belief.orientations:
                pygame.draw.polygon(surf, (200, 210, 235), to_px(posed(th)), width=1)
        if self._simulator is not None and self._last_outcome is not None:
            # physics mode: the pymunk bodies (convex pieces) where the simulation left them
            self._simulator.draw(surf, self._last_outcome, scale=scale, part_color=(90, 110, 160))
        else:
            pygame.draw.polygon(surf, (90, 110, 160), to_px(posed(self.orientation)))
        pygame.draw.polygon(surf, (30, 40, 70), to_px(posed(self.orientation)), width=2)
        pygame.draw.circle(surf, (220, 60, 40), to_px([[0.0, 0.0]])[0], 3)
        if self.last_alpha is not None:
            # the pusher rests against the support line facing -alpha (it pushed along alpha)
            a = self.last_alpha
            back = np.array([np.cos(a + np.pi), np.sin(a + np.pi)])
            along = np.array([-back[1], back[0]])
            pts = posed(self.orientation)
            d = float(np.max(pts @ back))
            half = 1.2 * float(np.max(np.abs(pts @ along)))
            p0, p1 = back * d + along * half, back * d - along * half
            pygame.draw.line(surf, (40, 140, 60), *to_px([p0, p1]), width=5)
            tail = back * (d + 0.35 * np.max(np.hypot(v[:, 0], v[:, 1])))
            pygame.draw.line(surf, (40, 140, 60), *to_px([tail, back * d]), width=2)
        try:
            if not pygame.font.get_init():
                pygame.font.init()
            font = pygame.font.Font(None, 22)
            n_possible = "all" if self.belief is None or self.belief.orientations is None else len(self.belief.classes())
            text = f"{self.mode}es: {self.pushes}   possible: {n_possible}   optimal: {self.optimal_pushes}"
            surf.blit(font.render(text, True, (20, 20, 20)), (8, 8))
        except Exception:  # pragma: no cover - a pygame build without fonts still renders
            pass
        return surf

    def push_frames_rgb(self, size: int = 300) -> list:
        """RGB frames (uint8 H x W x 3) of the last simulated push, for GIFs.

        Needs ``physics="pymunk"`` and ``physics_kwargs={"record_frames": True}``."""
        if self._simulator is None or self._last_outcome is None or not self._last_outcome.frames:
            raise ValueError("push_frames_rgb needs physics='pymunk', physics_kwargs={'record_frames': True} and a push")
        import os

        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        import pygame

        frames = []
        first = self._last_outcome.frames[0]["part"]
        for fr in self._last_outcome.frames:
            surf = pygame.Surface((size, size))
            surf.fill((250, 250, 245))
            self._simulator.draw(surf, fr, origin=first[:2], part_color=(90, 110, 160), pusher_color=(40, 140, 60))
            frames.append(surface_to_rgb(surf))
        return frames
