"""NHP planning time, expansions and cost per heuristic on the named worlds (and BFP beside it).

For every named world, one hard query (corner to corner, out of the bug trap; "random":
the env's seed-0 world and query) plus ``--queries N`` env-sampled ones, planned with
``heuristic="none"`` (the lecture's uniform-cost order: the reference, measured in the same
run), ``"euclidean"`` and the default ``"potential"``. Prints time, expansions, cost, the
speed-up over "none" (goal >= 5x) and the cost ratio to it (goal <= 1.05), the
visibility-graph lower bound on the path length, and the potential heuristic's time on the
maze (goal <= 0.2 s; "cold" includes building the per-world collision/clearance tables,
"warm" reuses them as re-planning in one world does). Then a trade-off sweep of
``POTENTIAL_WEIGHT`` on the same queries and the BFP baseline.

Run: ``python -m benchmarks.bench_nhp [--queries N] [--worlds maze,forest] [--no-sweep]``.
"""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np

import envs  # noqa: F401
from baselines import bfp, nhp
from baselines.visibility import shortest_path
from benchmarks.common import best_of, cartpole_steps_per_second
from envs.footprint import Footprint
from envs.worlds import WORLDS

HARD = {
    "empty": ((1.0, 1.0, 0.0), (9.0, 9.0, math.pi / 2)),
    "corridor": ((1.0, 1.0, 0.0), (9.0, 9.0, 0.0)),
    "maze": ((1.0, 1.0, 0.0), (9.0, 9.0, 0.0)),
    "bugtrap": ((5.0, 5.0, math.pi / 2), (5.0, 1.0, 0.0)),
    "forest": ((0.4, 0.4, 0.0), (9.6, 9.6, 0.0)),
}
NAMES = ["empty", "corridor", "maze", "bugtrap", "forest", "random"]


def queries(name: str, n_extra: int):
    """(label, world, start, goal) for a world name: the hard query and env-sampled ones."""
    env = gym.make("NHUnicycle-v0", world=name)
    out = []
    if name in HARD:
        out.append(("hard", WORLDS[name](None), *HARD[name]))
    seeds = ([0] if name == "random" else []) + list(range(1, n_extra + 1))
    for s in seeds:
        _, info = env.reset(seed=s)
        out.append((f"seed{s}", env.unwrapped.world, tuple(info["pose"]), tuple(info["goal"])))
    env.close()
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=0, help="env-sampled queries per world besides the hard one")
    ap.add_argument("--worlds", default=",".join(NAMES))
    ap.add_argument("--no-sweep", action="store_true", help="skip the POTENTIAL_WEIGHT trade-off sweep")
    args = ap.parse_args(argv)
    cart = best_of(cartpole_steps_per_second)
    print(f"CartPole-v1 {cart:.0f} steps/s (machine yardstick); NHP defaults: POTENTIAL_WEIGHT="
          f"{nhp.POTENTIAL_WEIGHT}, COARSE_DRIFT_COST={nhp.COARSE_DRIFT_COST}")
    r_in = Footprint.from_spec(None).inscribed_radius
    hdr = f"{'world':9s} {'query':6s} {'heuristic':9s} {'ok':>2s} {'time s':>8s} {'expans':>8s} {'cost s':>7s} " \
          f"{'speedup':>7s} {'cost/none':>9s} {'len m':>6s} {'bound m':>7s}"
    print(hdr)
    results, all_q = {}, []
    for name in args.worlds.split(","):
        for label, world, start, goal in queries(name, args.queries):
            all_q.append((name, label, world, start, goal))
            bound, _ = shortest_path(world, start[:2], goal[:2], radius=r_in)
            cold = nhp.plan(world, start, goal)  # first plan in this world object: builds its tables
            rows = {h: nhp.plan(world, start, goal, heuristic=h) for h in ("potential", "euclidean", "none")}
            ref = rows["none"]
            for h, r in rows.items():
                speed_up = ref.time_s / r.time_s if r.success else float("nan")
                cost_ratio = r.cost / ref.cost if r.success and ref.success else float("nan")
                print(f"{name:9s} {label:6s} {h:9s} {'y' if r.success else 'n':>2s} {r.time_s:8.3f} "
                      f"{r.expansions:8d} {r.cost:7.2f} {speed_up:7.1f} {cost_ratio:9.3f} "
                      f"{r.path_length:6.2f} {bound:7.2f}" + ("" if r.success else f"  ({r.reason})"))
                results[(name, label, h)] = (r.time_s, r.expansions, r.cost)
            print(f"{name:9s} {label:6s} potential cold {cold.time_s:.3f} s")
            results[(name, label, "cold")] = cold.time_s
    if "maze" in args.worlds:
        t = results[("maze", "hard", "potential")][0]
        print(f"maze hard query, potential: {t:.3f} s warm, {results[('maze', 'hard', 'cold')]:.3f} s cold "
              f"(goal <= 0.2 s); = {t * cart:.0f} CartPole steps")

    if not args.no_sweep:
        print("\nPOTENTIAL_WEIGHT trade-off (same queries; cost and time relative to heuristic='none')")
        default = nhp.POTENTIAL_WEIGHT
        for w in (1.0, 1.1, 1.2, 1.35, 1.5, 2.0):
            nhp.POTENTIAL_WEIGHT = w
            worst_cost, worst_speed, exps = 0.0, math.inf, []
            for name, label, world, start, goal in all_q:
                r = nhp.plan(world, start, goal)
                t_ref, _, c_ref = results[(name, label, "none")]
                worst_cost = max(worst_cost, r.cost / c_ref)
                worst_speed = min(worst_speed, t_ref / r.time_s)
                exps.append(r.expansions)
            print(f"  weight {w:4.2f}: worst cost/none {worst_cost:6.3f}, worst speed-up {worst_speed:7.1f}, "
                  f"median expansions {int(np.median(exps))}")
        nhp.POTENTIAL_WEIGHT = default

    print("\nBFP (Cspace grid best-first, holonomic moves; actions by rotate-translate conversion)")
    for name, label, world, start, goal in all_q:
        r = bfp.plan(world, start, goal)
        print(f"  {name:9s} {label:6s} ok={r.success} time {r.time_s:6.3f} s expansions {r.expansions:6d} "
              f"cost {r.cost:7.2f} actions {len(r.actions)} {r.info.get('actions_reason', '')}")
        results[(name, label, "bfp")] = (r.time_s, r.expansions, r.cost)
    return results


if __name__ == "__main__":
    main()
