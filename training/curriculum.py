"""Curricula over task difficulty: training-time wrappers that change which episodes a run sees.

``HardParts`` (PushOrient-v0 or FenceOrient-v0 with ``part="random"``): at a reset, with
probability ``p``, the random part is drawn again (from the env's own ``np_random``, as every
reset draws it) until its shortest plan with the env's actions, ``info["optimal_pushes"]``,
is at least ``min_pushes`` (at most ``tries`` draws; then the last one is kept). The
training generator stays the same family of polygons; only long plans, rare in it (about 4%
of random parts need 7 or more of 36 grid pushes), come up more often. Evaluation envs are
never wrapped (``training.evaluation`` builds its own), so the selection and held-out
episodes keep the env's own distribution.

In a hyperparameter entry (rl-zoo3's ``env_wrapper`` key, single envs only)::

    env_wrapper:
      - training.curriculum.HardParts: {min_pushes: 7, p: 0.5}

>>> import gymnasium as gym, envs
>>> env = HardParts(gym.make("PushOrient-v0", part="random", action_type="discrete", n_angles=36), min_pushes=6, p=1.0)
>>> [env.reset(seed=s)[1]["optimal_pushes"] >= 6 for s in range(3)]
[True, True, True]
"""

from __future__ import annotations

import gymnasium as gym

from envs.checks import check_int

__all__ = ["HardParts"]


class HardParts(gym.Wrapper):
    """Random parts whose shortest plan has at least ``min_pushes`` pushes, at a fraction ``p``
    of resets (see the module docstring). A reset given a ``"part"`` option is left alone."""

    def __init__(self, env: gym.Env, min_pushes: int = 7, p: float = 0.5, tries: int = 200):
        super().__init__(env)
        self.min_pushes = check_int(min_pushes, "min_pushes", minimum=1)
        self.tries = check_int(tries, "tries", minimum=1)
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0.0 <= p <= 1.0:
            raise ValueError(f"p: must be a probability in [0, 1], got {p!r}")
        self.p = float(p)
        from envs.orienting_task import is_random_part

        if env.spec is None or not is_random_part(env.spec.kwargs.get("part")):
            raise ValueError(f"env: HardParts needs an orienting env with part='random', got {env.unwrapped!r}")

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        if (options or {}).get("part") is not None or self.env.unwrapped.np_random.random() >= self.p:
            return obs, info
        for _ in range(self.tries - 1):
            if info["optimal_pushes"] >= self.min_pushes:
                break
            obs, info = self.env.reset(options=options)  # the next random part of the same stream
        return obs, info
