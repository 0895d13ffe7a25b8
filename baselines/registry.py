"""Each environment's entry in the baselines layer: its oracle, greedy baseline, DAgger expert
and comparison adapter, in one place.

An environment registered in ``envs/__init__.py`` has one ``EnvBaselines`` here, keyed by its
id; the comparison (``baselines.compare``: ``--policies oracle``, ``greedy``, the per-env
tables and pictures) and training (``training.imitation``'s experts) look it up and never
name an env id themselves. Every field is a ``"module:Class"`` string, imported when first
used (so that this table imports nothing heavy); ``tests/test_registry.py`` imports each one
and fails when a registered id lacks an entry.

- ``oracle``: the planner's policy, ``Class(env)`` meeting ``baselines.policy.Policy``;
- ``adapter``: the comparison's ``EnvAdapter`` (``baselines.compare.adapters``);
- ``greedy``: the one-step baseline's policy ``Class(env)``, or None;
- ``expert``: a closed-loop expert for DAgger (``act`` answers for any state the env is
  in, not only for the states of its own plan), or None; the oracle is the expert of
  behaviour cloning.

>>> entry_for("PushOrient-v0").oracle
'baselines.goldberg:GoldbergPolicy'
>>> entry_for("CartPole-v1")
Traceback (most recent call last):
...
ValueError: env: CartPole-v1 has no baselines entry; known: ['FenceOrient-v0', 'NHUnicycle-v0', ...]
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["EnvBaselines", "ENVIRONMENTS", "entry_for"]


@dataclass(frozen=True)
class EnvBaselines:
    """One environment's planners and comparison adapter, as ``"module:Class"`` strings."""

    oracle: str
    adapter: str
    greedy: str | None = None
    expert: str | None = None


ENVIRONMENTS: dict[str, EnvBaselines] = {
    "PushOrient-v0": EnvBaselines(
        oracle="baselines.goldberg:GoldbergPolicy",
        adapter="baselines.compare.push_orient_adapter:PushOrientAdapter",
        greedy="baselines.greedy:GreedyPolicy",
        expert="baselines.goldberg:PushOrientExpert",
    ),
    "FenceOrient-v0": EnvBaselines(
        oracle="baselines.fences:FencePolicy",
        adapter="baselines.compare.fence_orient_adapter:FenceOrientAdapter",
        greedy="baselines.greedy:GreedyPolicy",
    ),
    "OneJointConveyor-v0": EnvBaselines(
        oracle="baselines.one_joint:OneJointPolicy",
        adapter="baselines.compare.one_joint_adapter:OneJointAdapter",
        greedy="baselines.one_joint:OneJointGreedyPolicy",
    ),
    "NHUnicycle-v0": EnvBaselines(
        oracle="baselines.nhp:NHPPolicy",
        adapter="baselines.compare.nh_unicycle_adapter:NHUnicycleAdapter",
        greedy="baselines.reactive:GradientFollowerPolicy",
        expert="baselines.nhp:NHPPolicy",
    ),
}


def entry_for(env_id: str) -> EnvBaselines:
    """The entry of ``env_id`` (an ``envs:`` prefix is dropped); ValueError naming the id if none."""
    env_id = env_id.split(":", 1)[-1]
    if env_id not in ENVIRONMENTS:
        raise ValueError(f"env: {env_id} has no baselines entry; known: {sorted(ENVIRONMENTS)}")
    return ENVIRONMENTS[env_id]
