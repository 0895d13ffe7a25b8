"""The native PushOrient-v0 vector env against the single env, step by step."""

from __future__ import annotations

import pickle
import time

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import envs  # noqa: F401
from envs.vector.push_orient import PushOrientVectorEnv

_MODES = [
    dict(mode=m, action_type=a, part=p)
    for m in ("push", "squeeze")
    for a in ("continuous", "discrete")
    for p in ("pentagon", "random")
] + [dict(mode="push", action_type="discrete", part=p, obs_type="candidates") for p in ("pentagon", "random")]
_INFO_KEYS = ("orientation", "period", "pushes", "is_success", "optimal_pushes", "goldberg_pushes")
N = 5


def _belief(row):
    vals = tuple(float(x) for x in row if not np.isnan(x))
    return vals or None


def _compare_info(info, single_infos, live):
    for i in np.flatnonzero(live):
        ref = single_infos[i]
        for key in _INFO_KEYS:
            assert info[key][i] == ref[key], (key, i)
        assert _belief(info["belief"][i]) == ref["belief"]
        assert info["_alpha"][i] == ("alpha" in ref)
        if "alpha" in ref:
            assert info["alpha"][i] == ref["alpha"]


@pytest.mark.parametrize("autoreset_mode", ["next_step", "same_step"])
@pytest.mark.parametrize("kwargs", _MODES, ids=lambda k: "-".join(k.values()))
def test_same_dynamics_as_the_single_env(kwargs, autoreset_mode):
    """From the single envs' parts and start orientations (through options) and the same
    actions, every observation, reward, flag and info is equal, until each first episode ends."""
    singles = [gym.make("PushOrient-v0", **kwargs) for _ in range(N)]
    firsts = [env.reset(seed=100 + i) for i, env in enumerate(singles)]
    options = {"orientation": [info["orientation"] for _, info in firsts]}
    if kwargs["part"] == "random":
        options["part"] = [env.unwrapped.part for env in singles]
        options["com"] = [env.unwrapped.com for env in singles]
    vec = gym.make_vec("PushOrient-v0", num_envs=N, autoreset_mode=autoreset_mode, **kwargs)
    assert isinstance(vec, PushOrientVectorEnv)
    obs, info = vec.reset(seed=0, options=options)
    np.testing.assert_array_equal(obs, np.stack([o for o, _ in firsts]))
    _compare_info(info, [i for _, i in firsts], np.ones(N, dtype=bool))
    live = np.ones(N, dtype=bool)
    vec.action_space.seed(3)
    for _ in range(25):
        actions = vec.action_space.sample()
        if kwargs["action_type"] == "discrete":  # the action masks agree before every step
            masks = vec.action_masks()
            for i in np.flatnonzero(live):
                np.testing.assert_array_equal(masks[i], singles[i].unwrapped.action_masks())
        obs, rew, term, trunc, info = vec.step(actions)
        steps = [env.step(a) if alive else None for env, a, alive in zip(singles, actions, live)]
        for i in np.flatnonzero(live):
            s_obs, s_rew, s_term, s_trunc, s_info = steps[i]
            assert (rew[i], term[i], trunc[i]) == (s_rew, s_term, s_trunc)
            if autoreset_mode == "same_step" and (s_term or s_trunc):
                last = info["final_obs"][i]
                _compare_info(info["final_info"], {i: s_info}, _only(i))
            else:
                last = obs[i]
                _compare_info(info, {i: s_info}, _only(i))
            np.testing.assert_array_equal(last, s_obs)
        live &= ~(term | trunc)
        if not live.any():
            break
    assert not live.any()  # every first episode ended within the time limit


def _only(i):
    m = np.zeros(N, dtype=bool)
    m[i] = True
    return m


def test_next_step_autoreset_and_time_limit():
    """Pushing along one direction again never orients a pentagon: truncation at the
    registered 20 pushes, then one reset step (reward 0, flags False, action ignored)."""
    vec = gym.make_vec("PushOrient-v0", num_envs=3)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP and vec.max_episode_steps == 20
    vec.reset(seed=1)
    a = np.zeros((3, 1), dtype=np.float32)
    for t in range(1, 21):
        obs, rew, term, trunc, info = vec.step(a)
        assert not term.any() and trunc.all() == (t == 20) and (info["pushes"] == t).all()
    obs, rew, term, trunc, info = vec.step(a)
    assert (rew == 0).all() and not (term | trunc).any() and (info["pushes"] == 0).all()
    assert (obs[:, :72] == 1).all() and not info["_alpha"].any()  # the whole circle again


@pytest.mark.parametrize("num_threads", [1, 2])
def test_info_masks_are_true_read_only_and_alpha_masked_by_the_pushes(num_threads):
    """Every info key has its ``_key`` mask, as ``SyncVectorEnv`` gives them: all True but
    ``_alpha`` (False before an env's first push); the all-True one is read-only, so writing
    through one key cannot change another's; each step hands out a fresh one."""
    n = 300
    vec = PushOrientVectorEnv(num_envs=n, num_threads=num_threads)
    _, info = vec.reset(seed=0)
    keys = [k for k in info if not k.startswith("_")]
    assert all(f"_{k}" in info for k in keys) and not info["_alpha"].any()
    masks = []
    for _ in range(3):
        _, _, _, _, info = vec.step(np.zeros((n, 1), dtype=np.float32))
        true = [info[f"_{k}"] for k in keys if k != "alpha"]
        assert all(m.dtype == bool and m.shape == (n,) and m.all() and not m.flags.writeable for m in true)
        with pytest.raises(ValueError):
            true[0][0] = False
        assert (info["_alpha"] == (info["pushes"] > 0)).all() and info["_alpha"].flags.writeable
        masks.append(true[0])
    assert not np.shares_memory(masks[0], masks[1])
    vec.close()


def test_same_step_autoreset_reports_the_last_observation():
    vec = gym.make_vec(
        "PushOrient-v0",
        num_envs=2,
        part="rectangle",
        action_type="discrete",
        autoreset_mode="same_step",
        max_episode_steps=5,
    )
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    vec.reset(seed=0)
    vec.step(np.array([0, 0]))
    obs, rew, term, trunc, info = vec.step(np.array([9, 9]))  # 0 deg then 45 deg orients a rectangle
    assert term.all() and info["_final_obs"].all() and info["final_info"]["is_success"].all()
    assert (obs[:, :72] == 1).all() and (info["pushes"] == 0).all()
    assert info["final_obs"][0][:72].sum() == 2  # two orientations modulo 2*pi, one modulo pi


@pytest.mark.parametrize("part", ["pentagon", "random"])
def test_seeded_determinism(part):
    def rollout():
        vec = gym.make_vec("PushOrient-v0", num_envs=6, part=part, part_pool_size=4)
        vec.action_space.seed(0)
        out = [vec.reset(seed=7)[0]]
        for _ in range(30):
            out.append(vec.step(vec.action_space.sample())[0])
        return np.stack(out)

    a, b = rollout(), rollout()
    np.testing.assert_array_equal(a, b)
    assert len({row[72:].tobytes() for row in a.reshape(-1, 144)}) > (1 if part == "random" else 0)


def test_random_part_pool_is_reused_and_refreshed():
    vec = PushOrientVectorEnv(num_envs=4, part="random", part_pool_size=3, part_reuse=2)
    vec.reset(seed=0)
    first = {m.goldberg_pushes: m for m in [vec.unwrapped._tables.models[r] for r in vec._pool]}
    pool0 = [vec._tables.models[r] for r in vec._pool]
    for _ in range(60):
        vec.step(vec.action_space.sample())
    pool1 = [vec._tables.models[r] for r in vec._pool]
    assert first and not any(a is b for a in pool0 for b in pool1)  # every entry replaced
    # every env plays a pool part or one a refresh replaced while it played
    assert all(vec._tables.models[r] is not None for r in vec._rows)


def test_options_one_value_or_one_per_env_and_errors():
    vec = gym.make_vec("PushOrient-v0", num_envs=3, part="square")
    _, info = vec.reset(options={"orientation": 1.0})
    assert (info["orientation"] == 1.0).all()
    _, info = vec.reset(options={"orientation": [0.5, 1.5, 7.0], "part": ["rectangle", "square", "rectangle"]})
    np.testing.assert_allclose(info["orientation"], [0.5, 1.5, 7.0 - 2 * np.pi])
    assert info["period"].round(6).tolist() == [3.141593, 1.570796, 3.141593]
    with pytest.raises(ValueError, match="orientation"):
        vec.reset(options={"orientation": [0.0, np.nan, 1.0]})
    with pytest.raises(ValueError, match="unknown keys"):
        vec.reset(options={"goal": 1})
    with pytest.raises(ValueError, match="3 values"):
        vec.reset(options={"orientation": [0.0, 1.0]})
    with pytest.raises(ValueError, match="pymunk"):
        gym.make_vec("PushOrient-v0", num_envs=2, physics="pymunk")
    with pytest.raises(ValueError, match="mode"):
        gym.make_vec("PushOrient-v0", num_envs=2, mode="shove")
    with pytest.raises(ValueError, match="actions"):
        vec.step(np.full((3, 1), 2.0, dtype=np.float32))


def test_spaces_render_and_pickle():
    vec = gym.make_vec("PushOrient-v0", num_envs=3, action_type="discrete", render_mode="rgb_array")
    obs, _ = vec.reset(seed=0)
    assert vec.observation_space.contains(obs) and vec.single_action_space == gym.spaces.Discrete(72)
    obs, *_ = vec.step(vec.action_space.sample())
    assert vec.observation_space.contains(obs)
    frames = vec.render()
    assert len(frames) == 3 and all(f.shape == (400, 400, 3) and f.dtype == np.uint8 for f in frames)
    clone = pickle.loads(pickle.dumps(vec.unwrapped))
    a = np.array([3, 5, 7])
    np.testing.assert_array_equal(clone.step(a)[0], vec.step(a)[0])
    vec.close()
    vec.close()


@pytest.mark.parametrize("part", ["pentagon", "random"])
def test_threads_change_nothing(part):
    from tests.env_checks import assert_threads_change_nothing

    assert_threads_change_nothing(
        lambda k: PushOrientVectorEnv(num_envs=7, part=part, action_type="discrete", num_threads=k)
    )


def _assert_same_outputs(a, b):
    assert type(a) is type(b)
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _assert_same_outputs(a[k], b[k])
    elif isinstance(a, tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _assert_same_outputs(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


@pytest.mark.parametrize("num_threads", [1, 2])
@pytest.mark.parametrize("max_episode_steps", [3, None])
@pytest.mark.parametrize(
    "kwargs",
    [dict(part="pentagon"), dict(part="random", action_type="discrete"), dict(part="random", mode="squeeze")],
    ids=lambda k: "-".join(k.values()),
)
def test_fused_step_equals_the_generic_step(kwargs, max_episode_steps, num_threads):
    """The one-pass ``"next_step"`` step against ArrayVectorEnv's generic step (the same hooks
    the ``"same_step"`` mode uses): every output, masks and dtypes included, over episodes that
    end by orientation and by the time limit, and after a reset that gives parts per env."""
    pair = [
        PushOrientVectorEnv(num_envs=6, max_episode_steps=max_episode_steps, num_threads=num_threads, **kwargs)
        for _ in range(2)
    ]
    pair[1]._fused = False
    outs = [vec.reset(seed=5) for vec in pair]
    _assert_same_outputs(*outs)
    pair[0].action_space.seed(6)
    for t in range(40):
        actions = pair[0].action_space.sample()
        if t == 20:  # parts and orientations per env, then their autoresets
            options = {"part": ["triangle", "rectangle", "pentagon"] * 2, "orientation": np.linspace(0, 6, 6)}
            outs = [vec.reset(options=options) for vec in pair]
        else:
            outs = [vec.step(actions) for vec in pair]
            assert not np.shares_memory(outs[0][2], pair[0]._autoreset)
            assert not np.shares_memory(outs[0][3], pair[0]._autoreset)
        _assert_same_outputs(*outs)
    kept = outs[0]
    copies = pickle.loads(pickle.dumps(kept))
    pair[0].step(actions)  # nothing handed out before is written afterwards
    _assert_same_outputs(kept, copies)


def test_a_refreshed_wider_part_widens_the_belief_rows():
    """A pool part with more stable points than any before widens the belief rows (they were
    written past their end), and that env still matches the single env given the part."""
    vec = PushOrientVectorEnv(num_envs=3, part="random", part_pool_size=2, part_reuse=1, max_episode_steps=2)
    vec.reset(seed=0)
    width = vec._tables.width
    n = width + 4
    wide = np.column_stack([np.cos(2 * np.pi * np.arange(n) / n), np.sin(2 * np.pi * np.arange(n) / n)])
    vec._draw = lambda: vec._build(wide, None)  # every refresh from now on: an (n)-gon
    for _ in range(8):
        obs, _, _, _, info = vec.step(np.zeros((3, 1), dtype=np.float32))
    assert vec._tables.width > width
    assert vec._tables.width == info["belief"].shape[1]
    assert vec._bel.shape[1] == vec._tables.belief_columns >= vec._tables.width  # whole uint64 words
    assert vec._bel.shape[1] % 8 == 0
    single = gym.make("PushOrient-v0", part=wide)
    e = int(np.flatnonzero(vec._tables.Ms[vec._rows] >= n)[0])
    single.reset(seed=0, options={"orientation": float(vec._theta[e])})
    obs, _, _, _, info = vec.step(np.full((3, 1), 0.25, dtype=np.float32))
    ref_obs, _, _, _, ref_info = single.step(np.array([0.25], dtype=np.float32))
    if info["pushes"][e] == 1:  # not reset in this step
        np.testing.assert_array_equal(obs[e], ref_obs)
        assert _belief(info["belief"][e]) == ref_info["belief"]


def test_default_threads_from_256_envs():
    from envs.vector.base import MAX_THREADS, THREAD_MIN_ENVS, default_threads

    assert default_threads(THREAD_MIN_ENVS - 1) == 1
    assert 1 <= default_threads(THREAD_MIN_ENVS) <= MAX_THREADS
    assert PushOrientVectorEnv(num_envs=8).num_threads == 1
    assert PushOrientVectorEnv(num_envs=THREAD_MIN_ENVS).num_threads == default_threads(THREAD_MIN_ENVS)
    from envs.vector.nh_unicycle import NHUnicycleVectorEnv

    assert NHUnicycleVectorEnv.threads_by_default


def _rollout(vec, actions, seed=4):
    out = [vec.reset(seed=seed)]
    out += [vec.step(a) for a in actions]
    return out


def _actions(n, steps=30, seed=9):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, size=(n, 1)).astype(np.float32) for _ in range(steps)]


def test_spin_workers_share_the_step_and_park_when_idle():
    """With two threads the fused step's chunks go to the spinning worker too (it takes some),
    it parks after ``spin_s`` without work, a step wakes it, and none of that changes an answer."""
    from envs.common.jit import HAVE_NUMBA
    from envs.vector import spin

    n = 300
    acts = _actions(n)
    ref = _rollout(PushOrientVectorEnv(num_envs=n, num_threads=1), acts)
    vec = PushOrientVectorEnv(num_envs=n, num_threads=2)
    pool = vec._spin_pool()
    assert pool.workers == (1 if HAVE_NUMBA else 0) and (pool.ctrl[spin.COUNT] > 1) == HAVE_NUMBA
    out = _rollout(vec, acts[:10])
    if HAVE_NUMBA:
        deadline = time.monotonic() + 5.0
        while pool.ctrl[spin._STATE] != spin.PARKED and time.monotonic() < deadline:
            time.sleep(0.01)
        assert pool.ctrl[spin._STATE] == spin.PARKED  # idle: not burning a core
    out += [vec.step(a) for a in acts[10:]]
    _assert_same_outputs(tuple(ref), tuple(out))
    vec.close()
    assert not any(t.name.startswith("SpinPool") and t.is_alive() for t in pool.threads)
    vec.close()  # idempotent


def test_spin_pool_stops_with_its_env_and_restarts_in_a_forked_child():
    """An env dropped without close() stops its worker; a child forked after the worker started
    steps on (its own worker, or the caller alone) to the same answers as the parent."""
    import gc
    import multiprocessing as mp

    n = 300
    acts = _actions(n, steps=6)
    vec = PushOrientVectorEnv(num_envs=n, num_threads=2)
    _rollout(vec, acts[:3])
    pool = vec._spin
    threads = pool.threads
    if "fork" in mp.get_all_start_methods():
        ctx = mp.get_context("fork")
        queue = ctx.Queue()
        child = ctx.Process(target=lambda: queue.put([vec.step(a)[:4] for a in acts[3:]]))  # noqa: F821
        child.start()
        got = queue.get(timeout=60)
        child.join(timeout=60)
        assert child.exitcode == 0
        want = [vec.step(a)[:4] for a in acts[3:]]
        _assert_same_outputs(tuple(map(tuple, want)), tuple(map(tuple, got)))
    del vec, pool
    gc.collect()
    for t in threads:
        t.join(timeout=5)
        assert not t.is_alive()


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_fused_step_refuses_bad_actions_and_changes_nothing(action_type):
    """An action outside the space raises ValueError naming ``actions`` before anything moves:
    the next valid step equals that of an env that never saw the bad one."""
    n = 300
    pair = [PushOrientVectorEnv(num_envs=n, num_threads=2, action_type=action_type) for _ in range(2)]
    pair[0].action_space.seed(1)
    acts = [pair[0].action_space.sample() for _ in range(12)]
    bad = acts[0].copy()
    bad[n // 2] = np.nan if action_type == "continuous" else 72
    outs = [vec.reset(seed=2) for vec in pair]
    for t, a in enumerate(acts):
        if t % 4 == 3:
            with pytest.raises(ValueError, match="actions"):
                pair[0].step(bad)
        outs = [vec.step(a) for vec in pair]
        _assert_same_outputs(*outs)


def test_spin_pool_shares_only_where_it_is_faster(monkeypatch):
    """``SpinPool.begin``/``end``: a period's last ``PROBE`` steps run the other way, and the
    faster way (by the medians) holds for the next period, in both directions."""
    from envs.common.jit import HAVE_NUMBA
    from envs.vector import spin

    if not HAVE_NUMBA:
        pytest.skip("no workers without numba")
    vec = PushOrientVectorEnv(num_envs=300, num_threads=2)
    vec.reset(seed=0)
    pool = vec._spin
    clock = [0.0]
    monkeypatch.setattr(spin, "_clock", lambda: clock[0])

    def period(shared_s, alone_s):
        ways = []
        for _ in range(pool.PERIOD):
            pool.begin()
            ways.append(bool(pool.ctrl[spin.SHARE]))
            clock[0] += shared_s if ways[-1] else alone_s
            pool.end()
        return ways

    ways = period(2.0, 1.0)  # sharing is slower: its probe (solo) wins
    assert all(ways[: -pool.PROBE]) and not any(ways[-pool.PROBE :])
    assert not pool._share
    ways = period(2.0, 1.0)  # alone now, probing sharing at the end, which stays slower
    assert not any(ways[: -pool.PROBE]) and all(ways[-pool.PROBE :]) and not pool._share
    period(1.0, 2.0)  # the machine frees a core: the probe wins, sharing again
    assert pool._share
    vec.close()


def test_table_rows_are_their_models_and_free_rows_skip_the_used():
    """``PartTables.write``'s compiled row: every column its model's (``separated`` is
    ``classes_separated``, computed there); ``free_rows``: the lowest rows neither array names."""
    from envs.common.angles import TWO_PI
    from envs.vector.part_tables import PartTables

    vec = PushOrientVectorEnv(num_envs=16, part="random", part_pool_size=8, part_reuse=1, mode="squeeze")
    vec.reset(seed=4)
    for _ in range(30):
        vec.step(vec.action_space.sample())
    t = vec._tables
    rows = sorted({int(r) for r in np.concatenate([vec._pool, vec._rows])})
    for r in rows:
        m = t.models[r]
        F = m.transfer
        M, n = len(F.stable), F.n_per_period
        assert t.Ms[r] == M and t.ns[r] == n and t.periods[r] == F.period
        assert t.uf[r, : M + 1].tolist() == F._full_turn[0] and t.cs[r] == F._full_turn[2]
        assert t.stable[r, :M].tolist() == list(F.stable_angles)
        assert tuple(t.us[r, : n + 1].tolist()) == F.step_starts and tuple(t.svs[r, :n].tolist()) == F.step_values
        assert t.separated[r] == F.classes_separated
        assert np.array_equal(t.pot[r], m.potential_obs)
        assert t.optimal[r] == m.optimal_pushes and t.goldberg[r] == m.goldberg_pushes
    assert t.uf[rows[0], 0] + TWO_PI == t.uf[rows[0], t.Ms[rows[0]]]
    tables = PartTables(8, capacity=6)
    got = tables.free_rows(3, np.array([0, 2], dtype=np.int64), np.array([2, 3, 5], dtype=np.int64))
    assert got.tolist() == [1, 4, 6] and got.dtype == np.int64
    assert tables.free_rows(2, np.arange(6), np.zeros(0, dtype=np.int64)).tolist() == [6, 7]
