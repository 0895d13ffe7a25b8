"""The PPO-family algorithms of ``training.train``, by rl-zoo3's ``--algo`` names.

- ``ppo``: stable-baselines3's ``PPO`` (every agent up to the masked ones).
- ``ppo_mask``: sb3-contrib's ``MaskablePPO``, PPO whose action distribution puts no mass on
  the actions the env's ``action_masks()`` rules out (PushOrient-v0: pushes that leave the
  belief as it is; NHUnicycle-v0: the action that undoes the last one). It reads the masks
  from the vector env (``env_method("action_masks")``) while collecting rollouts; an agent's
  ``config.json`` records its ``algo`` so that ``load_model`` and ``baselines.policies.PPOPolicy``
  load it with the right class and play it with the env's masks.

>>> algo_class("ppo").__name__, algo_class("ppo_mask").__name__
('PPO', 'MaskablePPO')
>>> algo_of({}), algo_of({"algo": "ppo_mask"})
('ppo', 'ppo_mask')
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["ALGOS", "algo_class", "algo_of", "hyperparams_file", "load_model", "uses_masks"]

#: ``--algo`` names: SB3's PPO and sb3-contrib's MaskablePPO.
ALGOS = ("ppo", "ppo_mask")


def algo_class(name: str):
    """The algorithm class of an ``--algo`` name (ValueError for any other)."""
    if name == "ppo":
        from stable_baselines3 import PPO

        return PPO
    if name == "ppo_mask":
        from sb3_contrib import MaskablePPO

        return MaskablePPO
    raise ValueError(f"algo must be one of {ALGOS}, got {name!r}")


def algo_of(config: dict | None) -> str:
    """The ``algo`` a run's ``config.json`` records (``"ppo"`` for runs from before the field)."""
    return str((config or {}).get("algo", "ppo"))


def hyperparams_file(name: str) -> Path:
    """rl-zoo3's layout: ``training/hyperparams/<algo>.yml``."""
    algo_class(name)  # checks the name
    return Path(__file__).resolve().parent / "hyperparams" / f"{name}.yml"


def load_model(path, config: dict | None = None, **kwargs):
    """A saved model of a run, loaded on the CPU with the class its ``config`` names."""
    return algo_class(algo_of(config)).load(str(path), device="cpu", **kwargs)


def uses_masks(model) -> bool:
    """Whether ``model`` takes ``action_masks`` in ``predict`` (a ``MaskablePPO``)."""
    try:
        from sb3_contrib import MaskablePPO
    except ImportError:  # pragma: no cover - sb3-contrib is a dependency
        return False
    return isinstance(model, MaskablePPO)
