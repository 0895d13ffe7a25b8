"""Compare agents with the oracle planners on the same seeded episodes, with statistics.

Usage::

    python -m baselines.compare --env PushOrient-v0 --env-kwargs part=random action_type=discrete \
        n_angles=36 --policies oracle,ppo=training/pretrained/push_orient_random,random \
        --episodes 100 --seed 0 --out results/push_orient

Episode ``i`` is ``env.reset(seed=seed + i)`` for every policy, each in its own env built
with the same kwargs, so all policies meet the same parts (worlds), starts and goals; the
first observation of each episode is checked to be identical across policies. Without
``--env-kwargs`` the kwargs of the first PPO agent's ``config.json`` are used (a PPO agent
needs the observation and action spaces it was trained on; a mismatch is an error).

Metrics per policy (``results.json`` ``policies[NAME]``):

- ``success_rate`` and ``success_ci``: 95% stratified bootstrap interval
  (``scipy.stats.bootstrap``, percentile method). Strata: the Goldberg plan length of the
  episode's part (PushOrient) or the 4 m band of the visibility lower bound (NHUnicycle),
  so a resample keeps the mix of easy and hard episodes.
- ``mean_return`` (``return_ci``); ``mean_length``: pushes (PushOrient) or seconds to the
  goal (NHUnicycle), over the policy's successful episodes.
- ``ratio_to_oracle``: sum of the policy's lengths / sum of the oracle's, over the
  episodes both solve (``n_both``); ``null`` without an oracle or a common success.
- PushOrient: ``mean_pushes``, ``ratio_to_goldberg`` (pushes / Goldberg's optimal length
  for the part, i.e. the continuous-angle optimum, over the policy's successes).
- NHUnicycle: ``mean_time``, ``mean_path_length``, ``mean_switches``, ``collision_rate``,
  ``ratio_to_nhp`` (= ``ratio_to_oracle``) and ``ratio_to_lower_bound`` (path length /
  ``baselines.visibility.shortest_path`` with the footprint's inscribed radius less the
  goal's position tolerance, a lower bound on any successful path, over successes).

With two or more PPO agents (e.g. training seeds), ``ppo_iqm`` gives the interquartile
mean across agents and episodes of success and return, with a stratified bootstrap (each
episode a stratum, agents resampled within it: rliable's scheme) via ``scipy.stats.bootstrap``.

Files under ``--out``: ``results.json``, ``table.md``, ``success.png`` (bar chart with the
intervals, and the length ratio), ``pushes.png`` (PushOrient: each policy's pushes on the
first episode with the belief after each) or ``paths.png`` (NHUnicycle: oracle and PPO
paths on the first episodes, on the map), and ``rollout_<NAME>.gif`` per policy.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from baselines.policies import env_id_of, load_run_config, make_policy

__all__ = ["run_episode", "run_comparison", "summarize", "markdown_table", "stratified_ci", "iqm_ci",
           "write_outputs", "main"]

PUSH_ORIENT = "PushOrient-v0"
NH_UNICYCLE = "NHUnicycle-v0"
# A GIF keeps at most 2 * GIF_FRAMES frames: rendering (tens of ms a frame) costs more
# than the steps, so long episodes are rendered at a stride that doubles as they go on.
GIF_FRAMES = 25


# --------------------------------------------------------------------------- statistics


def _strata_groups(values: np.ndarray, strata: np.ndarray) -> list[np.ndarray]:
    """Split values by stratum; strata of one episode join the smallest other (bootstrap needs >= 2)."""
    groups = {}
    for v, s in zip(values, strata):
        groups.setdefault(s, []).append(v)
    big = [np.asarray(g, float) for g in groups.values() if len(g) >= 2]
    small = [x for g in groups.values() if len(g) < 2 for x in g]
    if small:
        if len(small) >= 2 or not big:
            big.append(np.asarray(small, float))
        else:
            i = int(np.argmin([len(g) for g in big]))
            big[i] = np.append(big[i], small)
    return big


def _mean_of(*samples, axis=-1):
    return np.mean(np.concatenate(samples, axis=axis), axis=axis)


def stratified_ci(values, strata=None, confidence: float = 0.95, seed: int = 0) -> list[float]:
    """95% stratified bootstrap interval of the mean of ``values`` (each stratum resampled alone)."""
    from scipy import stats

    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return [float("nan"), float("nan")]
    if values.size == 1 or np.all(values == values[0]):
        return [float(values[0])] * 2
    strata = np.zeros(values.size) if strata is None else np.asarray(strata)
    groups = _strata_groups(values, strata)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = stats.bootstrap(groups, _mean_of, confidence_level=confidence, n_resamples=2000,
                              method="percentile", random_state=np.random.default_rng(seed))
    lo, hi = res.confidence_interval
    return [float(lo), float(hi)]


def _iqm_of(*samples, axis=-1):
    from scipy import stats

    return stats.trim_mean(np.concatenate(samples, axis=axis), 0.25, axis=axis)


def iqm_ci(scores, confidence: float = 0.95, seed: int = 0) -> tuple[float, list[float]]:
    """Interquartile mean of a (runs, episodes) score matrix and its stratified bootstrap interval.

    As in rliable: each episode (task) is a stratum whose runs are resampled with replacement.
    """
    from scipy import stats

    scores = np.asarray(scores, dtype=float)
    point = float(stats.trim_mean(scores.ravel(), 0.25))
    if scores.shape[0] < 2 or np.all(scores == scores.flat[0]):
        return point, [point, point]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = stats.bootstrap([scores[:, j] for j in range(scores.shape[1])], _iqm_of,
                              confidence_level=confidence, n_resamples=1000, method="percentile",
                              random_state=np.random.default_rng(seed))
    lo, hi = res.confidence_interval
    return point, [float(lo), float(hi)]


# --------------------------------------------------------------------------- episodes


def _obs_key(obs) -> str:
    return hashlib.sha1(np.ascontiguousarray(obs, dtype=np.float32).tobytes()).hexdigest()


def _snapshot(env_id: str, info: dict, action=None) -> dict:
    """What the pictures need from one step."""
    if env_id == PUSH_ORIENT:
        b = info.get("belief")
        return {"orientation": float(info["orientation"]), "belief": None if b is None else np.asarray(b).tolist(),
                "alpha": None if info.get("alpha") is None else float(info["alpha"])}
    return {"pose": np.asarray(info["pose"], float).tolist()}


def run_episode(env, policy, seed: int, record: bool = False, frames: bool = False) -> dict:
    """Play one episode from ``env.reset(seed=seed)``; return its metrics (and trace/frames)."""
    env_id = env_id_of(env)
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info)
    ep = {"seed": int(seed), "obs_key": _obs_key(obs), "return": 0.0, "steps": 0}
    trace = [_snapshot(env_id, info)] if record else None
    pics = [env.render()] if frames else None
    stride = 1
    if env_id == NH_UNICYCLE:
        ep["start"] = np.asarray(info["pose"], float).tolist()
        ep["goal"] = np.asarray(info["goal"], float).tolist()
    terminated = truncated = False
    while not (terminated or truncated):
        action = policy.act(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        ep["return"] += float(reward)
        ep["steps"] += 1
        if record:
            trace.append(_snapshot(env_id, info))
        if frames and (ep["steps"] % stride == 0 or terminated or truncated):
            pics.append(env.render())
            if len(pics) >= 2 * GIF_FRAMES and not (terminated or truncated):
                pics = pics[::2]  # the kept frames are those at multiples of the new stride
                stride *= 2
    if frames:
        ep["gif_stride"] = stride
    ep["success"] = bool(info.get("is_success", False))
    if env_id == PUSH_ORIENT:
        ep["pushes"] = int(info["pushes"])
        ep["optimal_pushes"] = int(info["optimal_pushes"])
        ep["length"] = float(ep["pushes"])
    elif env_id == NH_UNICYCLE:
        ep["elapsed"] = float(info["elapsed"])
        ep["path_length"] = float(info["path_length"])
        ep["switches"] = int(info["switches"])
        ep["collision"] = bool(info.get("collision", False))
        ep["length"] = ep["elapsed"]
    else:
        ep["length"] = float(ep["steps"])
    if record:
        ep["trace"] = trace
    if frames:
        ep["frames"] = pics
    return ep


def _lower_bound(env, start, goal) -> float:
    """Lower bound on the path length of any successful episode.

    The visibility-graph shortest path (``baselines.visibility``) for a disk of the
    footprint's inscribed radius, minus the goal's position tolerance: an episode ends as
    soon as the reference point is within that tolerance, and by the triangle inequality
    its path is at most that much shorter than a path to the goal itself.
    """
    from baselines.visibility import shortest_path

    u = env.unwrapped
    try:
        length, _ = shortest_path(u.world, start[:2], goal[:2], radius=float(u.footprint.inscribed_radius))
    except ValueError:
        return float("nan")
    tol = u.goal_tolerance[0] if isinstance(u.goal_tolerance, (tuple, list)) else float(u.goal_tolerance)
    return max(float(length) - float(tol), 0.0)


def _policy_names(specs: list[str]) -> list[str]:
    names, seen = [], {}
    for s in specs:
        base = f"ppo:{Path(s[4:].rstrip('/')).name}" if s.startswith("ppo=") else s
        seen[base] = seen.get(base, 0) + 1
        names.append(base if seen[base] == 1 else f"{base}#{seen[base]}")
    return names


def run_comparison(env_id: str, env_kwargs: dict, specs: list[str], episodes: int, seed: int,
                   progress: bool = True, n_traces: int = 3, gif: bool = True) -> tuple[dict, dict]:
    """Play ``episodes`` seeded episodes with every policy; return (results, per-policy episodes)."""
    import gymnasium as gym

    import envs  # noqa: F401

    if episodes <= 0:
        raise ValueError(f"--episodes must be positive, got {episodes}")
    names = _policy_names(specs)
    policies, envs_ = {}, {}
    for name, spec in zip(names, specs):
        env = gym.make(env_id, render_mode="rgb_array" if gif else None, **env_kwargs)
        envs_[name] = env
        policies[name] = make_policy(spec, env, seed=seed)

    from tqdm.auto import tqdm

    bar = tqdm(total=episodes * len(names), desc=f"{env_id} episodes", disable=not progress, unit="ep")
    records: dict[str, list[dict]] = {n: [] for n in names}
    for name in names:
        bar.set_postfix_str(name)
        for i in range(episodes):
            ep = run_episode(envs_[name], policies[name], seed + i, record=i < n_traces, frames=gif and i == 0)
            records[name].append(ep)
            bar.update(1)
    bar.close()
    # Same episodes for everyone: the first observations must agree.
    ref = [e["obs_key"] for e in records[names[0]]]
    for name in names[1:]:
        if [e["obs_key"] for e in records[name]] != ref:
            raise RuntimeError(f"policy {name} did not see the same episodes as {names[0]} (env not seeded?)")

    if env_id == NH_UNICYCLE:
        env = envs_[names[0]]
        for i, e in enumerate(records[names[0]]):
            lb = _lower_bound(env, e["start"], e["goal"])
            for name in names:
                records[name][i]["lower_bound"] = lb
    meta = {n: {"deterministic": p.deterministic} for n, p in policies.items() if hasattr(p, "deterministic")}
    results = summarize(env_id, env_kwargs, episodes, seed, names, specs, records, meta)
    for env in envs_.values():
        env.close()
    return results, records


def _mean(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return float(np.mean(xs)) if xs else None


def summarize(env_id, env_kwargs, episodes, seed, names, specs, records, policies_meta=None) -> dict:
    """The ``results.json`` dictionary (see the module docstring)."""
    oracle = next((n for n, s in zip(names, specs) if s == "oracle"), None)
    strata_src = records[names[0]]
    if env_id == PUSH_ORIENT:
        strata = np.array([e["optimal_pushes"] for e in strata_src])
    elif env_id == NH_UNICYCLE:
        strata = np.array([-1 if not np.isfinite(e["lower_bound"]) else int(e["lower_bound"] // 4)
                           for e in strata_src])
    else:
        strata = np.zeros(len(strata_src))
    out = {"env_id": env_id, "env_kwargs": env_kwargs, "episodes": episodes, "seed": seed,
           "oracle": oracle, "policies": {}}
    for name, spec in zip(names, specs):
        eps = records[name]
        succ = np.array([e["success"] for e in eps], float)
        rets = np.array([e["return"] for e in eps], float)
        pol = policies_meta.get(name, {}) if policies_meta else {}
        row = {"spec": spec, **pol, "success_rate": float(succ.mean()), "success_ci": stratified_ci(succ, strata, seed=seed),
               "mean_return": float(rets.mean()), "return_ci": stratified_ci(rets, strata, seed=seed),
               "mean_length": _mean([e["length"] for e in eps if e["success"]]),
               "ratio_to_oracle": None, "n_both": 0}
        if oracle is not None:
            both = [(e["length"], o["length"]) for e, o in zip(eps, records[oracle]) if e["success"] and o["success"]]
            row["n_both"] = len(both)
            if both and sum(b for _, b in both) > 0:
                row["ratio_to_oracle"] = float(sum(a for a, _ in both) / sum(b for _, b in both))
        if env_id == PUSH_ORIENT:
            ok = [e for e in eps if e["success"]]
            row["mean_pushes"] = row["mean_length"]
            row["ratio_to_goldberg"] = (float(sum(e["pushes"] for e in ok) / sum(e["optimal_pushes"] for e in ok))
                                        if ok else None)
        elif env_id == NH_UNICYCLE:
            ok = [e for e in eps if e["success"]]
            row["mean_time"] = row["mean_length"]
            row["mean_path_length"] = _mean([e["path_length"] for e in ok])
            row["mean_switches"] = _mean([e["switches"] for e in ok])
            row["collision_rate"] = float(np.mean([e["collision"] for e in eps]))
            row["ratio_to_nhp"] = row["ratio_to_oracle"]
            lb = [(e["path_length"], e["lower_bound"]) for e in ok if np.isfinite(e["lower_bound"])]
            row["ratio_to_lower_bound"] = (float(sum(a for a, _ in lb) / sum(b for _, b in lb))
                                           if lb and sum(b for _, b in lb) > 0 else None)
        out["policies"][name] = row
    ppo = [n for n, s in zip(names, specs) if s.startswith("ppo=")]
    if len(ppo) >= 2:
        succ = np.array([[e["success"] for e in records[n]] for n in ppo], float)
        rets = np.array([[e["return"] for e in records[n]] for n in ppo], float)
        s_iqm, s_ci = iqm_ci(succ, seed=seed)
        r_iqm, r_ci = iqm_ci(rets, seed=seed)
        out["ppo_iqm"] = {"models": ppo, "success_iqm": s_iqm, "success_iqm_ci": s_ci,
                          "return_iqm": r_iqm, "return_iqm_ci": r_ci}
    return out


# --------------------------------------------------------------------------- outputs


def _fmt(x, digits=2):
    if x is None:
        return "-"
    if isinstance(x, float) and math.isnan(x):
        return "-"
    return f"{x:.{digits}f}"


def markdown_table(results: dict) -> str:
    env_id = results["env_id"]
    if env_id == PUSH_ORIENT:
        cols = [("mean pushes", "mean_pushes"), ("ratio to oracle", "ratio_to_oracle"),
                ("ratio to Goldberg", "ratio_to_goldberg")]
    elif env_id == NH_UNICYCLE:
        cols = [("time to goal (s)", "mean_time"), ("path (m)", "mean_path_length"),
                ("switches", "mean_switches"), ("collisions", "collision_rate"),
                ("ratio to NHP", "ratio_to_nhp"), ("ratio to lower bound", "ratio_to_lower_bound")]
    else:
        cols = [("mean length", "mean_length"), ("ratio to oracle", "ratio_to_oracle")]
    head = ["policy", "success", "95% CI", "mean return"] + [c for c, _ in cols]
    lines = [f"**{env_id}** {json.dumps(results['env_kwargs'])}: {results['episodes']} episodes, seeds "
             f"{results['seed']}..{results['seed'] + results['episodes'] - 1}", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, r in results["policies"].items():
        label = name + (" (sampled actions)" if r.get("deterministic") is False else "")
        cells = [label, _fmt(r["success_rate"]), f"[{_fmt(r['success_ci'][0])}, {_fmt(r['success_ci'][1])}]",
                 _fmt(r["mean_return"])] + [_fmt(r.get(k)) for _, k in cols]
        lines.append("| " + " | ".join(cells) + " |")
    if "ppo_iqm" in results:
        q = results["ppo_iqm"]
        lines += ["", f"PPO across {len(q['models'])} agents: success IQM {_fmt(q['success_iqm'])} "
                      f"[{_fmt(q['success_iqm_ci'][0])}, {_fmt(q['success_iqm_ci'][1])}], return IQM "
                      f"{_fmt(q['return_iqm'])} [{_fmt(q['return_iqm_ci'][0])}, {_fmt(q['return_iqm_ci'][1])}]"]
    lines += ["", "Ratios are over the episodes both the policy and the oracle solve; lengths are pushes "
                  "(PushOrient) or seconds to the goal (NHUnicycle) over successful episodes."]
    return "\n".join(lines) + "\n"


def plot_bars(results: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(results["policies"])
    rows = [results["policies"][n] for n in names]
    if "ppo_iqm" in results:  # the interquartile mean across the PPO agents, as one more bar
        q = results["ppo_iqm"]
        names.append(f"PPO IQM ({len(q['models'])} agents)")
        rows.append({"spec": "iqm", "success_rate": q["success_iqm"], "success_ci": q["success_iqm_ci"],
                     "ratio_to_oracle": None, "n_both": 0})
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    x = np.arange(len(names))
    sr = np.array([r["success_rate"] for r in rows])
    lo = np.array([r["success_ci"][0] for r in rows])
    hi = np.array([r["success_ci"][1] for r in rows])
    axes[0].bar(x, sr, yerr=[np.clip(sr - lo, 0, None), np.clip(hi - sr, 0, None)], capsize=4,
                color=["tab:green" if r["spec"] == "oracle" else "tab:gray" if r["spec"] == "random"
                       else "tab:blue" for r in rows])
    axes[0].set_ylim(0, 1.05)
    axes[0].set_ylabel("success rate (95% CI)")
    ratio = [r["ratio_to_oracle"] if r["ratio_to_oracle"] is not None else 0.0 for r in rows]
    axes[1].bar(x, ratio, color="tab:orange")
    for xi, r in zip(x, rows):
        if r["ratio_to_oracle"] is not None:
            axes[1].text(xi, r["ratio_to_oracle"], f"n={r['n_both']}", ha="center", va="bottom", fontsize=7)
    axes[1].axhline(1.0, color="k", ls="--", lw=0.8)
    axes[1].set_ylabel("length / oracle (common successes)")
    for ax in axes:
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=20, ha="right", fontsize=8)
    fig.suptitle(f"{results['env_id']}: {results['episodes']} episodes")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_push_strip(records: dict, env, path) -> None:
    """Each policy's pushes on episode 0: per push the part, the push direction and the belief."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    u = env.unwrapped
    names = [n for n in records if records[n] and records[n][0].get("trace")]
    # the first episode's part: replay its reset (same seed) to get the vertices
    env.reset(seed=records[names[0]][0]["seed"])
    verts = np.asarray(u.part, float) - np.asarray(u.com, float)
    ncol = min(max(len(records[n][0]["trace"]) for n in names), 9)
    fig, axes = plt.subplots(len(names), ncol, figsize=(1.7 * ncol, 1.9 * len(names)), squeeze=False)
    scale = 1.0 / np.max(np.linalg.norm(verts, axis=1))
    for r, name in enumerate(names):
        trace = records[name][0]["trace"]
        for c in range(ncol):
            ax = axes[r, c]
            ax.set_xlim(-1.6, 1.6)
            ax.set_ylim(-1.6, 1.6)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            if c >= len(trace):
                ax.axis("off")
                continue
            s = trace[c]
            circ = np.linspace(0, 2 * np.pi, 100)
            ax.plot(1.4 * np.cos(circ), 1.4 * np.sin(circ), color="0.85", lw=0.8)
            if s["belief"] is None:
                ax.plot(1.4 * np.cos(circ), 1.4 * np.sin(circ), color="tab:red", lw=2.5, alpha=0.5)
            else:
                for th in s["belief"]:
                    ax.plot([1.25 * np.cos(th), 1.55 * np.cos(th)], [1.25 * np.sin(th), 1.55 * np.sin(th)],
                            color="tab:red", lw=2)
            th = s["orientation"]
            R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
            pts = (verts * scale) @ R.T
            ax.fill(pts[:, 0], pts[:, 1], color="0.55")
            if s["alpha"] is not None:
                a = s["alpha"]
                ax.annotate("", xy=(0.3 * np.cos(a), 0.3 * np.sin(a)), xytext=(-1.1 * np.cos(a), -1.1 * np.sin(a)),
                            arrowprops=dict(arrowstyle="->", color="tab:blue", lw=1.5))
            n_b = "all" if s["belief"] is None else len(s["belief"])
            ax.set_title("start" if c == 0 else f"push {c}", fontsize=7)
            ax.text(0, -1.55, f"belief: {n_b}", ha="center", fontsize=6)
            if c == 0:
                ax.set_ylabel(name, fontsize=7)
    fig.suptitle("pushes on episode 0 (red: possible orientations; blue: push direction)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_paths(records: dict, env, path, n: int = 3) -> None:
    """Oracle's and PPO's paths (and random's) on the first episodes, drawn on the map."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    u = env.unwrapped
    names = list(records)
    n = min(n, sum(1 for e in records[names[0]] if e.get("trace")))
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 4.2), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(n):
        ax = axes[0, i]
        ep0 = records[names[0]][i]
        env.reset(seed=ep0["seed"])  # the episode's world (random worlds change per reset)
        world = u.world
        x0, y0, x1, y1 = world.bounds
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "k-", lw=1.5)
        for obst in world.obstacles:
            o = np.asarray(obst)
            ax.fill(o[:, 0], o[:, 1], color="0.6")
        for k, name in enumerate(names):
            tr = records[name][i].get("trace") or []
            if not tr:
                continue
            xy = np.array([s["pose"][:2] for s in tr])
            ok = records[name][i]["success"]
            ax.plot(xy[:, 0], xy[:, 1], "-", color=colors[k % len(colors)], lw=1.4,
                    label=f"{name} ({'ok' if ok else 'fail'})")
        s, g = ep0["start"], ep0["goal"]
        ax.plot(s[0], s[1], "go", ms=7)
        ax.plot(g[0], g[1], "r*", ms=11)
        for pose, c in ((s, "g"), (g, "r")):  # headings
            ax.annotate("", xy=(pose[0] + 0.6 * np.cos(pose[2]), pose[1] + 0.6 * np.sin(pose[2])),
                        xytext=(pose[0], pose[1]), arrowprops=dict(arrowstyle="->", color=c, lw=1.2))
        ax.set_aspect("equal")
        ax.set_title(f"episode {i} (seed {ep0['seed']})", fontsize=9)
        ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_gif(frames, path, fps: int = 8) -> None:
    import imageio.v3 as iio

    frames = [f for f in frames if f is not None]
    # GIF encoding (palette quantisation) dominates the cost: halve large frames first
    frames = [f[::2, ::2] if f.shape[0] > 320 else f for f in frames]
    if frames:
        iio.imwrite(path, np.stack(frames), duration=int(1000 / fps), loop=0)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def write_outputs(out, results: dict, records: dict, env_kwargs: dict, gif: bool = True) -> list[Path]:
    """Write results.json, table.md and the pictures under ``out``; return the paths."""
    import gymnasium as gym

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "results.json", out / "table.md", out / "success.png"]
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    (out / "table.md").write_text(markdown_table(results))
    plot_bars(results, out / "success.png")
    env_id = results["env_id"]
    env = gym.make(env_id, **env_kwargs)
    if env_id == PUSH_ORIENT:
        plot_push_strip(records, env, out / "pushes.png")
        written.append(out / "pushes.png")
    elif env_id == NH_UNICYCLE:
        plot_paths(records, env, out / "paths.png")
        written.append(out / "paths.png")
    env.close()
    if gif:
        for name, eps in records.items():
            if eps and eps[0].get("frames"):
                p = out / f"rollout_{_safe(name)}.gif"
                fps = 4 if env_id == PUSH_ORIENT else max(2, 10 // eps[0].get("gif_stride", 1))
                write_gif(eps[0]["frames"], p, fps=fps)
                written.append(p)
    return written


# --------------------------------------------------------------------------- CLI


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.compare", description=__doc__.split("\n\n")[0])
    p.add_argument("--env", required=True, help="PushOrient-v0 or NHUnicycle-v0")
    p.add_argument("--env-kwargs", nargs="*", default=None, metavar="KEY=VALUE",
                   help="env kwargs (default: the first PPO agent's config.json env_kwargs)")
    p.add_argument("--policies", default="oracle,random",
                   help="comma-separated: oracle, random, ppo=PATH (a training.train run folder)")
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/compare")
    p.add_argument("--no-gif", action="store_true", help="skip the rollout GIFs")
    p.add_argument("--no-progress", action="store_true")
    return p


def resolve(args) -> tuple[str, dict, list[str]]:
    """Validate the CLI (clear messages) and return (env_id, env_kwargs, policy specs)."""
    from training.train import check_env_id, parse_env_kwargs

    env_id = check_env_id(args.env)
    specs = [s.strip() for s in args.policies.split(",") if s.strip()]
    if not specs:
        raise ValueError("--policies: give at least one of oracle, random, ppo=PATH")
    for s in specs:
        if s not in ("oracle", "random") and not s.startswith("ppo="):
            raise ValueError(f"--policies: unknown policy {s!r}; use oracle, random or ppo=PATH")
        if s.startswith("ppo="):
            cfg = load_run_config(s[4:])  # FileNotFoundError for a missing model or config
            if cfg.get("env_id") != env_id:
                raise ValueError(f"--policies: {s} was trained on {cfg.get('env_id')!r}, not {env_id!r}")
    if args.env_kwargs is None:
        first = next((s for s in specs if s.startswith("ppo=")), None)
        env_kwargs = dict(load_run_config(first[4:]).get("env_kwargs") or {}) if first else {}
    else:
        env_kwargs = parse_env_kwargs(args.env_kwargs)
    if args.episodes <= 0:
        raise ValueError(f"--episodes must be positive, got {args.episodes}")
    return env_id, env_kwargs, specs


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        env_id, env_kwargs, specs = resolve(args)
        results, records = run_comparison(env_id, env_kwargs, specs, args.episodes, args.seed,
                                          progress=not args.no_progress, gif=not args.no_gif)
    except (ValueError, FileNotFoundError, ImportError) as exc:
        parser.error(str(exc))
    print(markdown_table(results))
    written = write_outputs(args.out, results, records, env_kwargs, gif=not args.no_gif)
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
