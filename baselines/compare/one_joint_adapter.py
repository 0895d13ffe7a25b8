"""The comparison's adapter for OneJointConveyor-v0: joint motions, the oracle's plan length.

OneJointConveyor-v0's ``info`` counts joint motions (``motions``) and carries the oracle's plan
length for the episode (``oracle_motions``, -1 where the oracle found none). So:

- episode fields: ``motions``, ``oracle_motions``, ``event`` (how the episode ended) and
  ``length`` = motions;
- strata: the oracle's plan length, so a bootstrap resample keeps the mix of starts;
- policy metrics: ``mean_motions``, ``ratio_to_plan`` (motions / the oracle's motions over the
  policy's successes where the oracle has a plan) and ``fumbles`` (the share of episodes that
  ended with a motion the model cannot follow).

>>> a = OneJointAdapter()
>>> a.outcome({"motions": 5, "oracle_motions": 5, "event": "free"}, steps=5)["length"]
5.0
"""

from __future__ import annotations

import numpy as np

from baselines.compare.adapters import EnvAdapter
from baselines.compare.stats import ratio_of_sums

__all__ = ["OneJointAdapter"]


class OneJointAdapter(EnvAdapter):
    """OneJointConveyor-v0: lengths in joint motions."""

    length_unit = "motions"
    columns = (
        ("mean motions", "mean_motions"),
        ("ratio to oracle", "ratio_to_oracle"),
        ("ratio to the episode's plan", "ratio_to_plan"),
        ("fumbles", "fumbles"),
    )

    def snapshot(self, info: dict) -> dict:
        return {"pose": tuple(info["pose"]), "fence_angle": float(info["fence_angle"]), "event": info["event"]}

    def outcome(self, info: dict, steps: int) -> dict:
        motions = int(info["motions"])
        return {
            "motions": motions,
            "oracle_motions": int(info["oracle_motions"]),
            "event": str(info["event"]),
            "length": float(motions),
        }

    def strata(self, episodes: list[dict]) -> np.ndarray:
        return np.array([e["oracle_motions"] for e in episodes])

    def policy_metrics(self, episodes: list[dict], row: dict) -> dict:
        ok = [e for e in episodes if e["success"] and e["oracle_motions"] > 0]
        return {
            "mean_motions": row["mean_length"],
            "ratio_to_plan": ratio_of_sums((e["motions"], e["oracle_motions"]) for e in ok),
            "fumbles": float(np.mean([e["event"] == "fumble" for e in episodes])) if episodes else float("nan"),
        }
