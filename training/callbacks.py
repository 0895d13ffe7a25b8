"""Callbacks of ``training.train`` (stable-baselines3 ``BaseCallback`` subclasses).

- ``StopAtTimesteps(n)``: ends training once ``n`` timesteps are done while the schedules
  still span the run's ``--timesteps``, so a shipped mid-run checkpoint can be reproduced
  exactly (``--stop-at``).
- ``SaveNormalizationOnBest(venv, folder)``: given to ``EvalCallback`` as
  ``callback_on_new_best``, saves the ``VecNormalize`` statistics beside the best model, so
  that ``best/`` is a complete agent.
"""

from __future__ import annotations

from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

__all__ = ["StopAtTimesteps", "SaveNormalizationOnBest"]


class StopAtTimesteps(BaseCallback):
    """Stop training (``_on_step`` returns False) once ``n`` timesteps are done."""

    def __init__(self, n: int, verbose: int = 0):
        super().__init__(verbose)
        self.n = int(n)

    def _on_step(self) -> bool:
        return self.num_timesteps < self.n


class SaveNormalizationOnBest(BaseCallback):
    """Save ``venv``'s statistics as ``folder/vecnormalize.pkl`` (when it normalises) at each call."""

    def __init__(self, venv, folder, verbose: int = 0):
        super().__init__(verbose)
        self.venv = venv
        self.folder = Path(folder)

    def _on_step(self) -> bool:
        if isinstance(self.venv, VecNormalize):
            self.folder.mkdir(parents=True, exist_ok=True)
            self.venv.save(str(self.folder / "vecnormalize.pkl"))
        return True
