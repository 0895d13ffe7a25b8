"""The native vector env of OneJointConveyor-v0: the single env's model, env after env.

``gym.make_vec("envs:OneJointConveyor-v0", num_envs=n)`` builds ``OneJointConveyorVectorEnv``
(the registration's ``vector_entry_point``). The 1JOC's model is Python (catches, quasi-static
pivots, the planner behind ``info["oracle_motions"]``), and a step costs milliseconds in it, so a
compiled kernel would not change the picture: this is a batched wrapper over
``envs.orienting.one_joint_conveyor.OneJointConveyorEnv`` on the shared base
``envs.vector.base.ArrayVectorEnv`` (next-step or same-step autoreset, the time limit, one
``np_random`` for all envs: each episode's seed is drawn from it, so a run is reproducible from
the vector env's seed). Its steps equal the single env's step by step (``tests/test_one_joint.py``).

>>> import gymnasium as gym, envs
>>> vec = gym.make_vec("envs:OneJointConveyor-v0", num_envs=2, part="square", oracle_info=False)
>>> obs, info = vec.reset(seed=0)
>>> obs.shape, info["motions"].tolist()
((2, 84), [0, 0])
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector.utils import batch_space

from envs.orienting.costs import MAX_PUSHES
from envs.orienting.one_joint_conveyor import OneJointConveyorEnv
from envs.vector.base import ArrayVectorEnv

__all__ = ["OneJointConveyorVectorEnv"]


class OneJointConveyorVectorEnv(ArrayVectorEnv):
    """``num_envs`` OneJointConveyor-v0 envs in one (see the module docstring); the keyword
    arguments are the single env's."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": OneJointConveyorEnv.metadata["render_fps"]}
    option_keys = ("start", "part")
    threads_by_default = False

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = MAX_PUSHES,
        autoreset_mode="next_step",
        render_mode: str | None = None,
        **kwargs,
    ):
        super().__init__(num_envs, max_episode_steps, autoreset_mode, num_threads=1)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: the vector env renders 'rgb_array' only, got {render_mode!r}")
        self.render_mode = render_mode
        self.envs = [OneJointConveyorEnv(render_mode=render_mode, **kwargs) for _ in range(self.num_envs)]
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs_rows = np.zeros(self.observation_space.shape, dtype=np.float32)
        self._info_rows: list = [{} for _ in range(self.num_envs)]

    @staticmethod
    def _single_start(value) -> bool:
        arr = np.asarray(value, dtype=object)
        return arr.ndim == 1

    @staticmethod
    def _single_part(value) -> bool:
        return isinstance(value, str) or np.asarray(value, dtype=object).ndim == 2

    def episode_seeds(self, n: int) -> np.ndarray:
        return self.np_random.integers(0, 2**31 - 1, size=n)

    def _reset_envs(self, idx, options) -> None:
        seeds = self.episode_seeds(len(idx))
        for j, i in enumerate(idx):
            opts = {k: v[j] for k, v in options.items()} or None
            obs, info = self.envs[i].reset(seed=int(seeds[j]), options=opts)
            self._obs_rows[i] = obs
            self._info_rows[i] = info

    def _step_envs(self, actions, mask):
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        for i in np.flatnonzero(mask):
            a = actions[i]
            if self.envs[i].action_type == "discrete":
                a = int(a)
            obs, r, term, _, info = self.envs[i].step(a)
            self._obs_rows[i] = obs
            self._info_rows[i] = info
            rewards[i], terminated[i] = r, term
        return rewards, terminated

    def _observe(self, idx) -> np.ndarray:
        return self._obs_rows.copy()

    def _infos(self) -> dict:
        out: dict = {}
        for i, info in enumerate(self._info_rows):
            out = self._add_info(out, info, i)
        return out

    def render(self):
        if self.render_mode is None:
            return None
        return tuple(e.render() for e in self.envs)

    def close_extras(self, **kwargs) -> None:
        for e in self.envs:
            e.close()
        super().close_extras(**kwargs)
