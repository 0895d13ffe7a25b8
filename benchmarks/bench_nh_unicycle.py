"""Benchmark: NHUnicycle-v0 environment steps per second, against CartPole-v1 in the same run.

Both environments come from ``gym.make`` (so both pay the same wrapper stack: TimeLimit,
OrderEnforcing, PassiveEnvChecker) and are driven by uniformly random actions, resetting
on episode end, which is what a rollout collector sees early in training, after the
process's first ``--warmup`` resets (timed and printed apart, "cold", with the very first
reset of each: on a named layout it computes the layout's distance rows once per process,
after which a cold reset costs what a warm one does; a random world is drawn at each
reset, cold or warm). Rounds
alternate between the two so that a load change on a shared machine affects both; the
median over rounds is reported. The goals: NHUnicycle-v0 with 32 rays at >= 0.5x
CartPole-v1's steps/s, and a reset that draws a new random world at <= 1.5 ms, cold or warm
(printed also in CartPole-v1 steps of the same run, which follow the machine's load).

Run: ``python -m benchmarks.bench_nh_unicycle [--steps N] [--rounds R]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium as gym

import envs  # noqa: F401  (registers NHUnicycle-v0)
from envs.common.jit import HAVE_NUMBA

GOAL_RATIO = 0.5
#: A reset that draws a new random world, at most (ms), cold or warm.
RESET_GOAL_MS = 1.5


def run(env_id: str, steps: int, seed: int = 0, **kwargs) -> dict:
    """Random-action rollout; returns steps/s overall, and the time split into steps and resets."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    t_step = t_reset = 0.0
    episodes = 0
    clock = time.perf_counter
    for a in actions:
        t0 = clock()
        _, _, term, trunc, _ = env.step(a)
        t1 = clock()
        t_step += t1 - t0
        if term or trunc:
            env.reset()
            t_reset += clock() - t1
            episodes += 1
    env.close()
    total = t_step + t_reset
    return {
        "steps_per_s": steps / total,
        "step_us": 1e6 * t_step / steps,
        "reset_ms": 1e3 * t_reset / max(episodes, 1),
        "steps_per_episode": steps / max(episodes, 1),
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="steps per round and environment")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=300, help="resets per NHUnicycle config before the rounds")
    args = ap.parse_args(argv)

    configs = {
        "NHUnicycle-v0 maze, discrete": dict(world="maze"),
        "NHUnicycle-v0 forest, continuous": dict(world="forest", action_type="continuous"),
        "NHUnicycle-v0 random world, discrete": dict(world="random"),
    }
    # a process's first resets, timed apart from the steady state below (the very first on a
    # named layout computes its distance rows, envs.navigation.distance_field.precompute_distance_rows)
    cold, first = {}, {}
    for name, kw in configs.items():
        env = gym.make("NHUnicycle-v0", n_rays=32, **kw)
        t = time.perf_counter()
        env.reset(seed=0)
        first[name] = 1e3 * (time.perf_counter() - t)
        t = time.perf_counter()
        for _ in range(args.warmup):
            env.reset()
        cold[name] = 1e3 * (time.perf_counter() - t) / max(args.warmup, 1)
        env.close()
    results: dict[str, list[dict]] = {"CartPole-v1": [], **{k: [] for k in configs}}
    for r in range(args.rounds):
        results["CartPole-v1"].append(run("CartPole-v1", args.steps, seed=r))
        for name, kw in configs.items():
            results[name].append(run("NHUnicycle-v0", args.steps, seed=r, n_rays=32, **kw))

    def med(name, key):
        return statistics.median(x[key] for x in results[name])

    cart = med("CartPole-v1", "steps_per_s")
    print(f"{'environment':40s} {'steps/s':>10s} {'ratio':>7s} {'step us':>8s} {'reset ms':>9s} {'steps/ep':>9s}")
    summary = {}
    for name in results:
        sps = med(name, "steps_per_s")
        summary[name] = sps / cart
        print(
            f"{name:40s} {sps:10.0f} {sps / cart:7.3f} {med(name, 'step_us'):8.1f} "
            f"{med(name, 'reset_ms'):9.2f} {med(name, 'steps_per_episode'):9.1f}"
        )
    ratio = summary["NHUnicycle-v0 maze, discrete"]
    step_ratio = med("CartPole-v1", "step_us") / med("NHUnicycle-v0 maze, discrete", "step_us")
    print(
        f"\nNHUnicycle-v0 (maze, 32 rays) / CartPole-v1 steps/s = {ratio:.3f} with resets, "
        f"{step_ratio:.3f} for step() alone (goal >= {GOAL_RATIO}: {'met' if ratio >= GOAL_RATIO else 'NOT met'}); "
        f"median of {args.rounds} alternating rounds of {args.steps} steps; compiled kernels: {HAVE_NUMBA}; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    summary["step_only"] = step_ratio
    print(
        "first resets of a process (cold), ms each: "
        + "; ".join(f"{k}: {ms:.2f} over {args.warmup} (the very first {first[k]:.0f})" for k, ms in cold.items())
    )
    # the reset goals, also in CartPole-v1 steps of this run: a figure that follows the load less
    # than milliseconds do (1.5 ms is 180 steps of an idle machine's 8.4 us)
    cart_us = med("CartPole-v1", "step_us")
    rnd = "NHUnicycle-v0 random world, discrete"
    warm_ms = med(rnd, "reset_ms")
    ok = max(warm_ms, cold[rnd]) <= RESET_GOAL_MS
    maze = "NHUnicycle-v0 maze, discrete"
    print(
        f"a new random world's reset: {warm_ms:.2f} ms warm, {cold[rnd]:.2f} ms cold "
        f"({1e3 * warm_ms / cart_us:.0f} / {1e3 * cold[rnd] / cart_us:.0f} CartPole-v1 steps; "
        f"goal <= {RESET_GOAL_MS} ms: {'met' if ok else 'NOT met'}); the maze's first resets "
        f"{cold[maze]:.2f} ms against {med(maze, 'reset_ms'):.2f} ms later"
    )
    summary["random_reset_ms"], summary["random_reset_cold_ms"] = warm_ms, cold[rnd]
    return summary


if __name__ == "__main__":
    main()
