"""Gymnasium environments for manipulation planning under uncertainty.

Importing this package registers the environments, so both ``gym.make("PushOrient-v0")``
(after ``import envs``) and ``gym.make("envs:PushOrient-v0")`` (which imports it first, as
subprocess vector envs and rl-zoo3's ``--gym-packages envs`` need) work.

- ``PushOrient-v0``: sensorless parts orienting by square pushes (or squeezes) on a
  possibilistic belief; oracle: Goldberg's planner (``baselines.goldberg``).
- ``FenceOrient-v0``: sensorless parts orienting by alternating fences across a conveyor
  belt (constrained square pushes); oracle: the fence design of ``baselines.fences``.
- ``OneJointConveyor-v0``: the 1JOC, one joint over a conveyor, feeding a part to a goal pose
  by alternately pushing it with a turning fence and letting it drift (with or without
  sensing); oracle: the shortest plan under the model (``baselines.one_joint``).
- ``NHUnicycle-v0``: a nonholonomic unicycle among polygon obstacles; oracle: the NHP
  best-first planner (``baselines.nhp``).

The package's folders follow the domain: ``envs.orienting`` (the part models and the
orienting envs), ``envs.navigation`` (worlds, Cspace, collision, sensing and the unicycle
env), ``envs.vector`` (native vector envs), ``envs.common`` (what both domains share).

``ENVIRONMENTS`` is the envs layer's entry of each environment: its ``register`` keywords.
A new environment is one entry here (and one in ``baselines.registry`` and in
``training/hyperparams/ppo.yml``; ``docs/contributing.md``).
"""

from gymnasium.envs.registration import register, registry

from envs.orienting.costs import MAX_PUSHES

__all__ = ["ENVIRONMENTS", "register_envs"]

#: env id -> its ``gymnasium.register`` keywords
ENVIRONMENTS = {
    "PushOrient-v0": dict(
        entry_point="envs.orienting.push_orient:PushOrientEnv",
        vector_entry_point="envs.vector.push_orient:PushOrientVectorEnv",
        max_episode_steps=MAX_PUSHES,
    ),
    "FenceOrient-v0": dict(
        entry_point="envs.orienting.fence_orient:FenceOrientEnv",
        max_episode_steps=MAX_PUSHES,
    ),
    "OneJointConveyor-v0": dict(
        entry_point="envs.orienting.one_joint_conveyor:OneJointConveyorEnv",
        vector_entry_point="envs.vector.one_joint:OneJointConveyorVectorEnv",
        max_episode_steps=MAX_PUSHES,
    ),
    "NHUnicycle-v0": dict(
        entry_point="envs.navigation.nh_unicycle:NHUnicycleEnv",
        vector_entry_point="envs.vector.nh_unicycle:NHUnicycleVectorEnv",
        max_episode_steps=500,
    ),
}


def register_envs() -> None:
    """Register the package's environments (idempotent)."""
    for env_id, kwargs in ENVIRONMENTS.items():
        if env_id not in registry:
            register(id=env_id, **kwargs)


register_envs()
