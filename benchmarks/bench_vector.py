"""Benchmark: the native vector envs beside Gymnasium's CartPoleVectorEnv, and PPO's throughput.

Prints, in one run (``python -m benchmarks.bench_vector``):

1. steps/s of each native vector env (``gym.make_vec(..., vectorization_mode=
   "vector_entry_point")``: PushOrient-v0 with a fixed part and with random parts,
   NHUnicycle-v0 on the maze) at 1, 64 and 1024 envs beside ``CartPoleVectorEnv`` at the same
   size, and the ratio (targets at 1024 envs: PushOrient fixed >= 1.0x, random >= 0.3x,
   NHUnicycle maze >= 0.2x); at 1024 envs both run on the machine's cores (``num_threads``'
   default), so each env also gets a row with ``num_threads=1`` and, where it differs, one
   with the cores;
2. the same with ``vectorization_mode="sync"`` (Python loops over single envs) beside
   CartPole-v1's ``SyncVectorEnv``;
3. PPO training throughput (timesteps/s of ``model.learn``) with ``--vec native`` against
   ``subproc``, for both envs, as ``training.train`` builds them.

Random actions, sampled beforehand; resets included (autoreset). Each figure is the best of
``--repeats`` timings, the one least disturbed by other load on the machine. Then, at 1024
envs, the steady-state ratio: the median over ``--blocks`` blocks alternating with
``CartPoleVectorEnv`` in one process, without resets between blocks (``steady_ratios``).
Beside them, ``cores``: two threads' compute time over one's (``benchmarks.common.core_scaling``),
1.0 while both cores are free, up to 2.0 where the host time-slices them: the two-thread rows
read at that.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import envs  # noqa: F401
from benchmarks.common import core_scaling

SIZES = (1, 64, 1024)
#: (label, env id, kwargs, target ratio at 1024 envs)
ENVS = [
    ("PushOrient fixed (pentagon)", "PushOrient-v0", {}, 1.0),
    ("PushOrient random parts", "PushOrient-v0", {"part": "random"}, 0.3),
    ("NHUnicycle maze", "NHUnicycle-v0", {"world": "maze"}, 0.2),
]


def vector_steps_per_second(
    env_id: str, num_envs: int, mode: str, kwargs: dict, budget_s: float, repeats: int
) -> float:
    """Env steps/s (``num_envs`` per call) of ``make_vec`` in ``mode``, best of ``repeats``."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode=mode, **kwargs)
    vec.action_space.seed(0)
    vec.reset(seed=0)
    actions = [vec.action_space.sample() for _ in range(64)]
    for a in actions[:4]:  # compile and warm up
        vec.step(a)
    best = 0.0
    for _ in range(repeats):
        calls, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < budget_s:
            vec.step(actions[calls % len(actions)])
            calls += 1
        best = max(best, calls * num_envs / (time.perf_counter() - t0))
    vec.close()
    return best


def steady_ratios(env_id: str, kwargs: dict, num_envs: int, blocks: int, block_s: float) -> list[float]:
    """Ratios of env steps/s to ``CartPoleVectorEnv`` over ``blocks`` alternating blocks of about
    ``block_s`` seconds each, both envs stepping on without resets between blocks (the first two
    blocks, while the episodes still end in lockstep, are dropped): steadier under shared load than
    a best-of timing, since each block is compared with the CartPole block beside it."""
    pair = [gym.make_vec(env_id, num_envs=num_envs, **kwargs), gym.make_vec("CartPole-v1", num_envs=num_envs)]
    actions = []
    for vec in pair:
        vec.action_space.seed(0)
        vec.reset(seed=0)
        actions.append([vec.action_space.sample() for _ in range(64)])
        vec.step(actions[-1][0])
    out = []
    for b in range(blocks + 2):
        rates = []
        for vec, acts in zip(pair, actions):
            calls, t0 = 0, time.perf_counter()
            while time.perf_counter() - t0 < block_s:
                vec.step(acts[calls % len(acts)])
                calls += 1
            rates.append(calls / (time.perf_counter() - t0))
        if b >= 2:
            out.append(rates[0] / rates[1])
    for vec in pair:
        vec.close()
    return out


def ppo_steps_per_second(env_id: str, kwargs: dict, vec: str, n_envs: int, timesteps: int) -> float:
    from stable_baselines3 import PPO

    from training.vec import make_vec

    venv = make_vec(env_id, kwargs, n_envs, 0, vec)
    policy = "MultiInputPolicy" if isinstance(venv.observation_space, gym.spaces.Dict) else "MlpPolicy"
    model = PPO(policy, venv, n_steps=128, batch_size=256, n_epochs=1, device="cpu", seed=0)
    model.learn(n_envs * 128)  # warm-up: workers started, kernels compiled
    t0 = time.perf_counter()
    model.learn(timesteps, reset_num_timesteps=False)
    rate = timesteps / (time.perf_counter() - t0)
    venv.close()
    return rate


def _available(env_id: str) -> bool:
    spec = gym.spec(env_id)
    return spec.vector_entry_point is not None


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_vector", description=__doc__.split("\n\n")[0])
    p.add_argument("--budget", type=float, default=0.5, help="seconds per timing")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--ppo-timesteps", type=int, default=8192)
    p.add_argument("--ppo-envs", type=int, default=8)
    p.add_argument("--no-ppo", action="store_true")
    p.add_argument("--blocks", type=int, default=8, help="alternating blocks of the steady-state rows (0: none)")
    p.add_argument("--block-s", type=float, default=0.15, help="seconds per block")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)

    rows = [(label, env_id, kw, target) for label, env_id, kw, target in ENVS if _available(env_id)]
    print(
        f"cores: two threads' compute time over one thread's {core_scaling():.2f} "
        "(1.0: both cores free; up to 2.0 where the host time-slices them)"
    )
    for mode, title in (
        ("vector_entry_point", "native vector envs vs CartPoleVectorEnv"),
        ("sync", 'make_vec(..., vectorization_mode="sync") vs CartPole-v1 sync'),
    ):
        print(f"\n{title} (env steps/s; ratio to CartPole at the same size)")
        print(f"| env | {' | '.join(f'{n} envs' for n in SIZES)} |")
        print("|---|" + "---|" * len(SIZES))
        cart = {n: vector_steps_per_second("CartPole-v1", n, mode, {}, args.budget, args.repeats) for n in SIZES}
        print("| CartPole-v1 | " + " | ".join(f"{cart[n]:,.0f}" for n in SIZES) + " |")
        for label, env_id, kw, target in rows:
            cells = []
            for n in SIZES:
                if mode == "sync" and n == 1024:
                    n_eff = 256  # 1024 single envs in Python loops: the ratio is what matters
                else:
                    n_eff = n
                rate = vector_steps_per_second(env_id, n_eff, mode, kw, args.budget, args.repeats)
                ref = (
                    cart[n]
                    if n_eff == n
                    else vector_steps_per_second("CartPole-v1", n_eff, mode, {}, args.budget, args.repeats)
                )
                note = "" if n_eff == n else f" (at {n_eff})"
                cells.append(f"{rate:,.0f} ({rate / ref:.2f}x){note}")
            tgt = f" target at 1024: >= {target}x" if mode == "vector_entry_point" else ""
            print(f"| {label} | " + " | ".join(cells) + f" |{tgt}")
            if mode == "vector_entry_point":  # 1024 envs with one thread and with the cores
                n = SIZES[-1]
                from envs.vector.base import default_threads

                for k in sorted({1, default_threads(n)}):
                    rate = vector_steps_per_second(env_id, n, mode, {**kw, "num_threads": k}, args.budget, args.repeats)
                    print(
                        f"| {label}, num_threads={k} | "
                        + " | ".join("-" for _ in SIZES[:-1])
                        + f" | {rate:,.0f} ({rate / cart[n]:.2f}x) |"
                    )

    n = SIZES[-1]
    if args.blocks > 0:
        _steady(rows, n, args.blocks, args.block_s)
    if args.no_ppo:
        return
    _ppo_rows(args.ppo_envs, args.ppo_timesteps)


def _steady(rows: list, n: int, blocks: int, block_s: float) -> None:
    print(
        f"\nsteady state at {n} envs: ratio to CartPoleVectorEnv over {blocks} alternating blocks "
        f"of {block_s} s (median, min-max)"
    )
    for label, env_id, kw, target in rows:
        r = steady_ratios(env_id, kw, n, blocks, block_s)
        print(
            f"| {label} | {np.median(r):.2f}x ({min(r):.2f}-{max(r):.2f}) | target >= {target}x | "
            f"cores {core_scaling():.2f} |"
        )
    print(
        "(cores: two threads' compute time over one thread's, measured after each row: 1.0 while both "
        "cores are free, up to 2.0 where the host time-slices them; the rows on two threads read at that)"
    )


def _ppo_rows(n_envs: int, timesteps: int) -> None:
    print(f"\nPPO training throughput (timesteps/s, {n_envs} envs, n_steps=128, 1 epoch, CPU)")
    print("| env | --vec native | --vec subproc | native / subproc |")
    print("|---|---|---|---|")
    for label, env_id, kw in (
        ("PushOrient-v0 fixed", "PushOrient-v0", {}),
        ("NHUnicycle-v0 maze", "NHUnicycle-v0", {"world": "maze"}),
    ):
        if not _available(env_id):
            print(f"| {label} | (no native vector env) | | |")
            continue
        native = ppo_steps_per_second(env_id, kw, "native", n_envs, timesteps)
        sub = ppo_steps_per_second(env_id, kw, "subproc", n_envs, timesteps)
        print(f"| {label} | {native:,.0f} | {sub:,.0f} | {native / sub:.2f}x |")


if __name__ == "__main__":
    main()
