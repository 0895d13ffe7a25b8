"""Benchmark: NHUnicycle-v0's native vector env against Gymnasium's CartPoleVectorEnv, same run.

Env steps per second (num_envs x vector steps / s, autoresets included) under uniformly
random actions drawn beforehand, at 1, 64 and 1024 envs, for:

- ``gym.make_vec("envs:NHUnicycle-v0", n, world=...)``: the native vector env
  (``envs.vector.nh_unicycle``, the registration's vector entry point);
- ``gym.make_vec("CartPole-v1", n)``: Gymnasium's native ``CartPoleVectorEnv``;
- ``make_vec(..., vectorization_mode="sync")``: a Python loop over single envs, for comparison
  (at 1 and 64 envs; 1024 single NH envs take minutes just to build).

Rounds alternate between the envs so that a load change on a shared machine affects all;
the best round is reported, and at 1024 envs also steps per CPU-second (all threads), which
load inflates far less than wall time, with the load average. The goal: NHUnicycle (maze, 32 rays) at 1024 envs
>= 0.2x ``CartPoleVectorEnv``.

Run: ``python -m benchmarks.bench_vector_nh [--steps N] [--rounds R] [--world maze]``.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym

import envs  # noqa: F401  (registers NHUnicycle-v0)

GOAL_RATIO = 0.2
SIZES = (1, 64, 1024)


def vec_steps_per_second(env, steps: int, seed: int = 0, clock=time.perf_counter) -> float:
    """Env steps per second of ``clock`` (wall time; ``time.process_time``: CPU time of all threads)."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    env.step(actions[0])  # compiled kernels and first allocations: not timed
    t = clock()
    for a in actions:
        env.step(a)
    return env.num_envs * steps / (clock() - t)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="vector steps per round (x 10 at 1 env)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--world", default="maze")
    args = ap.parse_args(argv)
    nh_kw = dict(world=args.world, n_rays=32)
    rows: dict[tuple[str, int], float] = {}
    envs_ = {}
    for n in SIZES:
        envs_[("NHUnicycle native", n)] = gym.make_vec("envs:NHUnicycle-v0", num_envs=n, **nh_kw)
        envs_[("CartPoleVectorEnv", n)] = gym.make_vec("CartPole-v1", num_envs=n)
        if n <= 64:
            envs_[("NHUnicycle sync", n)] = gym.make_vec(
                "envs:NHUnicycle-v0", num_envs=n, vectorization_mode="sync", **nh_kw
            )
            envs_[("CartPole-v1 sync", n)] = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="sync")
    cpu: dict[str, float] = {}
    for r in range(args.rounds):
        for key, env in envs_.items():
            steps = args.steps * (10 if key[1] == 1 else 1)
            rows[key] = max(rows.get(key, 0.0), vec_steps_per_second(env, steps, seed=r))
        for name in ("NHUnicycle native", "CartPoleVectorEnv"):  # CPU time: what load cannot inflate
            cpu[name] = max(
                cpu.get(name, 0.0), vec_steps_per_second(envs_[(name, 1024)], args.steps, r, time.process_time)
            )
    print(f"{'vector env':22s} {'envs':>5s} {'steps/s':>11s} {'CartPole steps/s':>17s} {'ratio':>7s}")
    summary = {}
    for (name, n), sps in rows.items():
        if name.startswith("CartPole"):
            continue
        ref = rows[("CartPoleVectorEnv" if "native" in name else "CartPole-v1 sync", n)]
        summary[(name, n)] = sps / ref
        print(f"{name:22s} {n:5d} {sps:11.0f} {ref:17.0f} {sps / ref:7.3f}")
    ratio = summary[("NHUnicycle native", 1024)]
    print(
        f"\nNHUnicycle native vector env ({args.world}, 32 rays) at 1024 envs / CartPoleVectorEnv = {ratio:.3f} "
        f"(goal >= {GOAL_RATIO}: {'met' if ratio >= GOAL_RATIO else 'NOT met'}); sync rows compare with "
        f"CartPole-v1 under sync; best of {args.rounds} alternating rounds"
    )
    cpu_ratio = cpu["NHUnicycle native"] / cpu["CartPoleVectorEnv"]
    print(
        f"the same in CPU time (all threads): {cpu['NHUnicycle native']:.0f} / {cpu['CartPoleVectorEnv']:.0f} "
        f"steps per CPU-second = {cpu_ratio:.3f}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    summary["cpu_ratio_1024"] = cpu_ratio
    for env in envs_.values():
        env.close()
    return summary


if __name__ == "__main__":
    main()
