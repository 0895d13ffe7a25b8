"""NHUnicycleVectorEnv: the single env's dynamics exactly, batched; autoreset modes; options; seeding."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import envs  # noqa: F401
from envs.vector.nh_unicycle import NHUnicycleVectorEnv

N = 6


def _lockstep(steps: int, seed: int, **kw):
    """Vector env vs N single envs (gym.make, TimeLimit) from the same starts and goals and actions."""
    vec = NHUnicycleVectorEnv(num_envs=N, max_episode_steps=40, **kw)
    _, info = vec.reset(seed=seed)
    starts, goals = info["pose"].copy(), info["goal"].copy()
    # both through options (which wrap theta into (-pi, pi], as the single env's check does)
    worlds = [vec.env_world(i) for i in range(N)]  # a random world stays the drawn one
    obs, info = vec.reset(options={"start": starts, "goal": goals, "world": worlds})
    singles = [gym.make("NHUnicycle-v0", max_episode_steps=40, **kw) for _ in range(N)]
    outs = [
        e.reset(seed=seed, options={"start": s, "goal": g, "world": w})
        for e, s, g, w in zip(singles, starts, goals, worlds)
    ]
    for i, (o, inf) in enumerate(outs):
        _same(obs, info, i, o, inf)
    rng = np.random.default_rng(seed)
    vec.action_space.seed(seed)
    alive = np.ones(N, bool)
    for _ in range(steps):
        acts = vec.action_space.sample()
        if rng.random() < 0.5 and kw.get("action_type") != "continuous":  # drive forward more: collisions
            acts[:] = rng.choice([0, 0, 0, 2], size=N)
        if kw.get("action_type") != "continuous":  # the action masks agree before every step
            masks = vec.action_masks()
            for i in np.flatnonzero(alive):
                np.testing.assert_array_equal(masks[i], singles[i].unwrapped.action_masks())
        obs, rew, term, trunc, info = vec.step(acts)
        for i, e in enumerate(singles):
            if not alive[i]:
                continue
            o, r, te, tr, inf = e.step(acts[i])
            _same(obs, info, i, o, inf)
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
            alive[i] = not (te or tr)  # the next step resets with a new start and goal
    return vec


def _same(obs, info, i, o, inf):
    if isinstance(o, dict):
        for k in o:
            np.testing.assert_array_equal(obs[k][i], o[k])
    else:
        np.testing.assert_array_equal(obs[i], o)
    for k, v in inf.items():
        if isinstance(v, dict):
            assert {t: info[k][t][i] for t in v} == v
        else:
            np.testing.assert_array_equal(info[k][i], v)


@pytest.mark.parametrize(
    "kw",
    [
        dict(world="maze"),
        dict(world="maze", footprint=0.2),
        dict(world="forest", action_type="continuous"),
        dict(world="corridor", footprint=[[-0.3, -0.1], [0.3, -0.1], [0.0, 0.25]], action_type="continuous"),
        dict(world="bugtrap", goal_tolerance=(0.5, None)),
        dict(world="empty", footprint=0.3, speed=3.0),
        dict(world="random"),
    ],
)
def test_matches_single_env_step_by_step(kw):
    _lockstep(60, seed=3, **kw)


def test_dict_observation_matches_single_env():
    _lockstep(15, seed=1, world="maze", obs_type="dict", grid_size=6)


def test_make_vec_builds_native_env_with_time_limit():
    vec = gym.make_vec("envs:NHUnicycle-v0", num_envs=4, world="maze", footprint=0.2)
    assert isinstance(vec.unwrapped, NHUnicycleVectorEnv)
    assert vec.unwrapped.max_episode_steps == 500 and vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = vec.reset(seed=0)
    obs2, rew, term, trunc, info = vec.step(vec.action_space.sample())
    assert vec.observation_space.contains(obs) and vec.observation_space.contains(obs2)
    assert rew.shape == term.shape == trunc.shape == (4,) and term.dtype == trunc.dtype == bool
    vec = NHUnicycleVectorEnv(num_envs=3, max_episode_steps=5, world="empty")
    vec.reset(seed=0)
    for _ in range(5):
        _, _, term, trunc, _ = vec.step(np.full(3, 2))  # turning in place never ends an episode
    assert trunc.all() and not term.any()
    obs, rew, term, trunc, info = vec.step(np.full(3, 2))  # next step: the reset
    assert (rew == 0).all() and not (term | trunc).any() and (info["elapsed"] == 0).all()


def test_same_step_autoreset_reports_final_obs_and_info():
    vec = NHUnicycleVectorEnv(num_envs=3, max_episode_steps=4, world="empty", autoreset_mode="same_step")
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, info = vec.reset(seed=0)
    for _ in range(4):
        obs, rew, term, trunc, info = vec.step(np.full(3, 3))
    assert trunc.all() and info["_final_obs"].all()
    assert np.allclose(info["final_info"]["elapsed"], 0.4) and (info["elapsed"] == 0).all()
    assert not np.array_equal(info["final_obs"][0], obs[0])


def test_options_per_env_and_errors():
    vec = NHUnicycleVectorEnv(num_envs=2, world="empty")
    starts = np.array([[2.0, 2.0, 0.0], [8.0, 8.0, 1.0]])
    _, info = vec.reset(seed=0, options={"start": starts, "goal": (5.0, 5.0, 0.0)})
    np.testing.assert_array_equal(info["pose"], starts)
    assert (info["goal"] == [5.0, 5.0, 0.0]).all()
    _, info = vec.reset(options={"world": ["maze", "forest"]})
    assert [vec.env_world(i).name for i in range(2)] == ["maze", "forest"]
    with pytest.raises(ValueError, match="options"):
        vec.reset(options={"colour": 1})
    with pytest.raises(ValueError, match="start"):
        vec.reset(options={"start": [[0.0, 0.0, 0.0]] * 2})
    with pytest.raises(ValueError, match="autoreset_mode"):
        NHUnicycleVectorEnv(num_envs=2, autoreset_mode="later")
    with pytest.raises(ValueError, match="actions"):
        vec.step(np.array([0, 7]))


def test_seeded_determinism_and_pickle():
    def run(v):
        v.action_space.seed(5)
        out = [v.reset(seed=11)[0]]
        for _ in range(30):
            out.append(v.step(v.action_space.sample())[0])
        return np.stack(out)

    a = NHUnicycleVectorEnv(num_envs=5, world="random", world_pool=3)
    np.testing.assert_array_equal(run(a), run(NHUnicycleVectorEnv(num_envs=5, world="random", world_pool=3)))
    b = pickle.loads(pickle.dumps(a))
    acts = a.action_space.sample()
    np.testing.assert_array_equal(a.step(acts)[0], b.step(acts)[0])


def test_render_one_frame_per_env():
    vec = NHUnicycleVectorEnv(num_envs=2, world="maze", render_mode="rgb_array")
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == (600, 600, 3) and frames[0].dtype == np.uint8
    vec.close()


@pytest.mark.parametrize("world", ["maze", "random"])
def test_threads_change_nothing(world):
    from tests.env_checks import assert_threads_change_nothing

    assert_threads_change_nothing(
        lambda k: NHUnicycleVectorEnv(num_envs=7, world=world, world_pool=2, max_episode_steps=15, num_threads=k)
    )


def test_threads_change_nothing_with_cell_tables_and_overlapped_resets():
    # from 128 envs the lidar reads cell tables; with several threads the resets of ended envs run
    # on the last block's thread beside the other blocks (short episodes: resets at most steps)
    from tests.env_checks import assert_threads_change_nothing

    assert_threads_change_nothing(
        lambda k: NHUnicycleVectorEnv(num_envs=130, world="maze", max_episode_steps=6, num_threads=k), steps=20
    )


def test_fields_from_kept_rows_pickle_and_match_written_fields():
    # a named layout's goals read their fields from its kept rows (no field table); a copy computes
    # the rows again and steps as the original; the potential agrees with the written field
    vec = NHUnicycleVectorEnv(num_envs=4, world="maze", max_episode_steps=30)
    vec.reset(seed=2)
    assert vec._row_field.all() and vec._field.shape == (4, 1, 1)
    copy = pickle.loads(pickle.dumps(vec))
    vec.action_space.seed(0)
    for _ in range(40):
        acts = vec.action_space.sample()
        a, b = vec.step(acts), copy.step(acts)
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
    from envs.navigation.distance_field import distance_fields, field_at_kernel
    from envs.navigation.nh_unicycle import FIELD_RES

    for i in range(4):  # the potential held is the written field's value at the pose
        f = distance_fields(vec.env_world(i), vec._goal[i : i + 1, :2], vec._field_radius, FIELD_RES)[0]
        assert vec._phi[i] == field_at_kernel(f, vec._fpar[i], *vec._pose[i, :2])
