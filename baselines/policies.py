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
- ``make_policy(spec, env)``: a ``--policies`` item, ``KIND`` or ``KIND=ARG``, built by the
  kind's entry of ``POLICY_KINDS`` (``oracle``, ``random``, ``random_masked``, ``greedy``, ``ppo=PATH``).

A new kind of policy is one entry of ``POLICY_KINDS``: a ``PolicyKind`` whose ``build``
is a callable ``build(env, seed, arg) -> policy`` or its ``"module:function"`` path
(imported when first used)::

    POLICY_KINDS["greedy"] = PolicyKind(build="baselines.greedy:greedy_policy")  # as registered below

Example::

    >>> parse_policy_spec("ppo=training/pretrained/push_orient_pentagon")
    ('ppo', 'training/pretrained/push_orient_pentagon')
    >>> policy_label("ppo=training/pretrained/push_orient_pentagon/")
    'ppo:push_orient_pentagon'
    >>> parse_policy_spec("greedy=3")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: --policies: unknown policy 'greedy=3'; use oracle, random, random_masked, greedy, ppo=PATH...
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["ORACLES", "POLICY_KINDS", "PolicyKind", "Policy", "PPOPolicy", "RandomPolicy", "MaskedRandomPolicy",
           "oracle_for", "make_policy",
           "parse_policy_spec", "policy_label", "policy_names", "load_run_config", "load_attr", "env_id_of"]

# env id -> "module:Class" of its oracle planner policy.
ORACLES = {
    "PushOrient-v0": "baselines.goldberg:GoldbergPolicy",
    "NHUnicycle-v0": "baselines.nhp:NHPPolicy",
    "FenceOrient-v0": "baselines.fences:FencePolicy",
}


class Policy:
    """The interface every policy here has: ``reset(obs, info)`` at an episode start,
    ``act(obs, info)``, and SB3's ``predict`` built on the two (a new episode resets).
    ``bind(env)``: the env the next episodes play on, for a policy that reads more of it than
    observations (``PPOPolicy`` of a masked agent: its ``action_masks()``)."""

    def bind(self, env) -> None:
        pass

    def reset(self, obs=None, info=None) -> None:
        pass

    def act(self, obs=None, info=None):
        raise NotImplementedError

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        if episode_start is not None and np.any(episode_start):
            self.reset(obs)
        return self.act(obs), None


def load_attr(path: str, what: str):
    """``"module:attr"`` -> the attribute; ImportError naming ``what`` if it cannot be imported."""
    module, attr = path.split(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except ImportError as exc:
        raise ImportError(f"{what} ({path}) cannot be imported: {exc}") from exc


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
        from training.algorithms import uses_masks

        self._masked, self._masks = uses_masks(model), None

    @property
    def masked(self) -> bool:
        """Whether the agent plays only the actions the env's ``action_masks()`` allows (MaskablePPO)."""
        return self._masked

    @classmethod
    def load(cls, path, deterministic: bool | None = None, seed: int = 0) -> "PPOPolicy":
        """Load a run folder; ``deterministic=None`` takes ``config.json``'s
        ``"deterministic"`` (default True: the most probable action)."""
        from training.algorithms import load_model

        folder, model_path = _run_dir(path)
        config = load_run_config(folder)
        model = load_model(model_path, config)
        if deterministic is None:
            deterministic = bool(config.get("deterministic", True))
        policy = cls(model, config, None, name=folder.name, deterministic=deterministic, seed=seed)
        if (folder / "vecnormalize.pkl").is_file():
            policy.obs_normalizer = policy._load_normalizer(folder / "vecnormalize.pkl")
        return policy

    def _load_normalizer(self, path: Path):
        """The saved VecNormalize statistics, frozen, on a vector env of the agent's own env
        (``VecNormalize.load`` checks the statistics' shapes against it)."""
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        venv = DummyVecEnv([self.make_env])
        norm = VecNormalize.load(str(path), venv)
        norm.training = False
        norm.norm_reward = False
        venv.close()  # normalize_obs needs only the statistics
        return norm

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

    def bind(self, env) -> None:
        """The env the next episodes play on: a masked agent (``MaskablePPO``) reads its
        ``action_masks()`` before every action (``baselines.episodes.run_episode`` binds it)."""
        self._masks = env.unwrapped.action_masks if self._masked else None

    def act(self, obs, info=None):
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs)
        if self._masked:
            if self._masks is None:
                raise RuntimeError(f"ppo {self.name}: a masked agent needs bind(env) before act()")
            action, _ = self.model.predict(obs, deterministic=self.deterministic, action_masks=self._masks())
        else:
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


class MaskedRandomPolicy(RandomPolicy):
    """Uniform random actions among those the env's ``action_masks()`` allows: what the masks
    alone achieve, the reference a masked agent (``MaskablePPO``) is to be read against.
    Discrete actions only; ``bind(env)`` (``run_episode`` calls it) names the env."""

    def __init__(self, env, seed: int = 0):
        from gymnasium import spaces

        if not isinstance(env.action_space, spaces.Discrete):
            raise ValueError(f"random_masked: needs a Discrete action space, got {env.action_space}")
        super().__init__(env, seed)
        self._masks = None
        self.masked = True

    def bind(self, env) -> None:
        self._masks = env.unwrapped.action_masks

    def act(self, obs=None, info=None):
        if self._masks is None:
            raise RuntimeError("random_masked: bind(env) before act()")
        return int(self.space.sample(mask=self._masks().astype(np.int8)))


def oracle_for(env):
    """The oracle planner policy of ``env`` (by its env id); ValueError if it has none."""
    env_id = env_id_of(env)
    if env_id not in ORACLES:
        raise ValueError(f"oracle: no oracle for {env_id!r}; known: {sorted(ORACLES)}")
    return load_attr(ORACLES[env_id], f"oracle: the {env_id} oracle")(env)


def _build_ppo(env, seed: int, path: str) -> PPOPolicy:
    policy = PPOPolicy.load(path, seed=seed)
    policy.check_env(env)
    return policy


@dataclass(frozen=True)
class PolicyKind:
    """One kind of ``--policies`` item, ``KIND`` or ``KIND=ARG``.

    - ``build``: ``build(env, seed, arg) -> policy`` (``arg`` None for a kind without one),
      or its ``"module:function"`` path.
    - ``arg``: the metavar of ``=ARG`` (``"PATH"``), or None for a kind that takes none.
    - ``label``: ``label(arg) -> str``, the policy's name in the results (default the kind).
    - ``run_config``: ``run_config(arg) -> dict`` with the ``env_id`` and ``env_kwargs`` the
      policy was made for (a learned agent's ``config.json``): the comparison checks the
      env id and, without ``--env-kwargs``, takes the first such policy's kwargs.
    - ``colour``: its bar's colour in ``success.png``.
    """

    build: Callable | str
    arg: str | None = None
    label: Callable[[str], str] | None = None
    run_config: Callable[[str], dict] | None = None
    colour: str = "tab:blue"

    def usage(self, kind: str) -> str:
        return kind if self.arg is None else f"{kind}={self.arg}"


POLICY_KINDS: dict[str, PolicyKind] = {
    "oracle": PolicyKind(build=lambda env, seed, arg: oracle_for(env), colour="tab:green"),
    "random": PolicyKind(build=lambda env, seed, arg: RandomPolicy(env, seed), colour="tab:gray"),
    # random among the actions the env's action_masks() allows (what the masks alone give)
    "random_masked": PolicyKind(build=lambda env, seed, arg: MaskedRandomPolicy(env, seed), colour="silver"),
    # one-step lookahead on the exact model (baselines.greedy): orienting envs, NHUnicycle's reactive one
    "greedy": PolicyKind(build="baselines.greedy:greedy_policy", colour="tab:orange"),
    "ppo": PolicyKind(build=_build_ppo, arg="PATH", label=lambda path: f"ppo:{Path(path.rstrip('/')).name}",
                      run_config=load_run_config),
    # OMPL's kinodynamic RRT on NHUnicycle-v0, 1 s per plan (needs the plan extra)
    "rrt": PolicyKind(build="baselines.rrt:rrt_policy", colour="tab:brown"),
    # an RLlib agent of training.rllib_train (needs the scale extra)
    "rllib": PolicyKind(build="baselines.rllib_policy:build", arg="DIR",
                        label=lambda path: f"rllib:{Path(path.rstrip('/')).name}",
                        run_config=lambda path: load_attr("baselines.rllib_policy:load_config", "rllib")(path),
                        colour="tab:purple"),
}


def _usage() -> str:
    items = [k.usage(name) for name, k in POLICY_KINDS.items()]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1]


def parse_policy_spec(spec: str) -> tuple[str, str | None]:
    """``"KIND"`` or ``"KIND=ARG"`` -> ``(kind, arg)``; ValueError naming ``--policies`` if bad."""
    spec = spec.strip()
    kind, sep, arg = spec.partition("=")
    entry = POLICY_KINDS.get(kind)
    if entry is None or (entry.arg is None) != (not sep):
        raise ValueError(f"--policies: unknown policy {spec!r}; use {_usage()}")
    return kind, (arg if sep else None)


def policy_label(spec: str) -> str:
    """The name of a ``--policies`` item in the results (``ppo:FOLDER`` for ``ppo=PATH``)."""
    kind, arg = parse_policy_spec(spec)
    entry = POLICY_KINDS[kind]
    return entry.label(arg) if entry.label is not None else kind


def policy_names(specs: list[str]) -> list[str]:
    """Labels of ``specs``, a repeated one numbered (``ppo:tiny``, ``ppo:tiny#2``)."""
    names, seen = [], {}
    for s in specs:
        base = policy_label(s)
        seen[base] = seen.get(base, 0) + 1
        names.append(base if seen[base] == 1 else f"{base}#{seen[base]}")
    return names


def make_policy(spec: str, env, seed: int = 0):
    """Build a policy from a ``--policies`` item (``oracle``, ``random``, ``ppo=PATH``, ...)."""
    kind, arg = parse_policy_spec(spec)
    build = POLICY_KINDS[kind].build
    if isinstance(build, str):
        build = load_attr(build, f"--policies: {kind}")
    return build(env, seed, arg)
