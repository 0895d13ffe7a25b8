"""Policy adapters with one interface, so that the comparison can play any of them.

Every policy here has the oracle-policy interface of the package (``baselines.goldberg``,
``baselines.nhp``): ``reset(obs, info)`` at each episode start, ``act(obs, info) -> action``
(an element of the env's action space) and ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, None)`` for SB3-style callers.

- ``PPOPolicy.load(path)``: a PPO agent saved by ``training.train``; ``path`` is its run
  folder (``model.zip``, ``config.json``, optionally ``vecnormalize.pkl``) or the
  ``model.zip`` itself. The observation is normalised with the saved statistics, frozen.
  It plays its most probable action unless ``config.json`` says ``"deterministic": false``
  (then it samples, reseeded each episode).
- ``RandomPolicy(env, seed)``: uniform actions, reseeded at each reset so runs repeat.
- ``oracle_for(env)``: the env's oracle planner by env id (``ORACLES``).
- ``make_policy(spec, env)``: ``"oracle"``, ``"random"`` or ``"ppo=PATH"``.
"""

from __future__ import annotations

import importlib
import json
import pickle
from pathlib import Path

import numpy as np

__all__ = ["ORACLES", "PPOPolicy", "RandomPolicy", "oracle_for", "make_policy", "load_run_config", "env_id_of"]

# env id -> "module:Class" of its oracle planner policy.
ORACLES = {
    "PushOrient-v0": "baselines.goldberg:GoldbergPolicy",
    "NHUnicycle-v0": "baselines.nhp:NHPPolicy",
}


def env_id_of(env) -> str:
    """The registered id of a ``gym.make`` env (``envs:`` prefix dropped)."""
    spec = getattr(env, "spec", None) or getattr(env.unwrapped, "spec", None)
    if spec is None:
        raise ValueError("env: has no spec; build it with gymnasium.make")
    return spec.id.split(":", 1)[-1]


def _run_dir(path) -> tuple[Path, Path]:
    p = Path(path)
    if p.is_dir():
        model = p / "model.zip"
    elif p.suffix == ".zip":
        model, p = p, p.parent
    else:
        model = Path(str(p) + ".zip")
        p = model.parent
    if not model.is_file():
        raise FileNotFoundError(f"ppo: no model at {model} (expected a run folder with model.zip and config.json)")
    return p, model


def load_run_config(path) -> dict:
    """The ``config.json`` of a run folder (or of the folder of a ``model.zip``)."""
    folder, _ = _run_dir(path)
    cfg = folder / "config.json"
    if not cfg.is_file():
        raise FileNotFoundError(f"ppo: no config.json beside the model in {folder}")
    return json.loads(cfg.read_text())


class PPOPolicy:
    """A PPO agent from ``training.train``'s output, deterministic by default."""

    def __init__(self, model, config: dict, obs_normalizer=None, name: str = "ppo", deterministic: bool = True,
                 seed: int = 0):
        self.model = model
        self.config = config
        self.obs_normalizer = obs_normalizer
        self.name = name
        self.deterministic = deterministic
        self.seed = int(seed)
        self._episode = 0

    @classmethod
    def load(cls, path, deterministic: bool | None = None, seed: int = 0) -> "PPOPolicy":
        """Load a run folder; ``deterministic=None`` takes ``config.json``'s
        ``"deterministic"`` (default True: the most probable action)."""
        from stable_baselines3 import PPO

        folder, model_path = _run_dir(path)
        config = load_run_config(folder)
        model = PPO.load(str(model_path), device="cpu")
        norm = None
        vn = folder / "vecnormalize.pkl"
        if vn.is_file():
            # A VecNormalize pickles without its venv; normalize_obs needs only the stats.
            with open(vn, "rb") as f:
                norm = pickle.load(f)
            norm.training = False
        if deterministic is None:
            deterministic = bool(config.get("deterministic", True))
        return cls(model, config, norm, name=folder.name, deterministic=deterministic, seed=seed)

    @property
    def env_id(self) -> str:
        return self.config["env_id"]

    @property
    def env_kwargs(self) -> dict:
        return dict(self.config.get("env_kwargs") or {})

    def make_env(self, **overrides):
        """The env this agent was trained on (``overrides`` replace config kwargs)."""
        import gymnasium as gym

        import envs  # noqa: F401

        return gym.make(self.env_id, **{**self.env_kwargs, **overrides})

    def check_env(self, env) -> None:
        """Raise ValueError if ``env``'s spaces differ from the ones the agent was trained on."""
        if env.observation_space != self.model.observation_space:
            raise ValueError(f"ppo {self.name}: trained on observations {self.model.observation_space}, "
                             f"env gives {env.observation_space} (check --env-kwargs)")
        if env.action_space != self.model.action_space:
            raise ValueError(f"ppo {self.name}: trained on actions {self.model.action_space}, "
                             f"env has {env.action_space} (check --env-kwargs)")

    def reset(self, obs=None, info=None) -> None:
        # MLP policies keep no state between steps; a sampling policy is reseeded per
        # episode so that comparisons repeat exactly
        if not self.deterministic:
            import torch

            torch.manual_seed(self.seed + self._episode)
        self._episode += 1

    def act(self, obs, info=None):
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        if np.ndim(action) == 0:
            return int(action)
        return np.asarray(action, dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.act(obs), None


class RandomPolicy:
    """Uniform random actions; ``reset`` reseeds from ``seed`` and the episode count."""

    def __init__(self, env, seed: int = 0):
        import copy

        self.space = copy.deepcopy(env.action_space)
        self.seed = int(seed)
        self._episode = 0
        self.space.seed(self.seed)

    def reset(self, obs=None, info=None) -> None:
        self.space.seed(self.seed + self._episode)
        self._episode += 1

    def act(self, obs=None, info=None):
        a = self.space.sample()
        return int(a) if np.ndim(a) == 0 else a

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.act(obs), None


def oracle_for(env):
    """The oracle planner policy of ``env`` (by its env id); ValueError if it has none."""
    env_id = env_id_of(env)
    if env_id not in ORACLES:
        raise ValueError(f"oracle: no oracle for {env_id!r}; known: {sorted(ORACLES)}")
    module, cls = ORACLES[env_id].split(":")
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"oracle: the {env_id} oracle ({ORACLES[env_id]}) cannot be imported: {exc}") from exc
    return getattr(mod, cls)(env)


def make_policy(spec: str, env, seed: int = 0):
    """Build a policy from a ``--policies`` item: ``oracle``, ``random`` or ``ppo=PATH``."""
    spec = spec.strip()
    if spec == "oracle":
        return oracle_for(env)
    if spec == "random":
        return RandomPolicy(env, seed)
    if spec.startswith("ppo="):
        policy = PPOPolicy.load(spec[4:], seed=seed)
        policy.check_env(env)
        return policy
    raise ValueError(f"--policies: unknown policy {spec!r}; use oracle, random or ppo=PATH")
