"""Shared test helpers: the env checkers, with any warning an error."""

import warnings

from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env


def assert_checkers_pass(env, sb3: bool = True) -> None:
    """Gymnasium's ``check_env`` (and SB3's, stricter on types) pass on ``env`` without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        if sb3:
            sb3_check_env(env.unwrapped)


def assert_step_accepts_exactly_the_space(env, x, action_type: str) -> None:
    """An orienting env (reset, unwrapped) steps ``x`` (an int or float drawn by a test) as a
    discrete index or a ``(1,)`` float32 action exactly when its action space contains it, and
    refuses anything else with a ValueError naming the action."""
    import numpy as np

    if action_type == "discrete":
        action = x if isinstance(x, int) else np.float32(x)
        inside = isinstance(x, int) and env.action_space.contains(x)
    else:
        action = np.array([x], dtype=np.float32)
        inside = env.action_space.contains(action)
    try:
        env.step(action)
        accepted = True
    except ValueError as exc:
        assert "action" in str(exc)
        accepted = False
    assert accepted == inside


def assert_threads_change_nothing(make, steps: int = 40, seed: int = 3) -> None:
    """A native vector env built by ``make(num_threads)`` gives the same observations, rewards,
    flags and infos with one thread as with three (its blocks of envs on threads), and its copy
    by pickle (after the threads started) steps on as it does; ``num_threads=0`` is refused."""
    import pickle

    import numpy as np
    import pytest

    def flat(x, prefix=""):
        items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, tuple) else None
        if items is None:
            return {prefix: x}
        out = {}
        for k, v in items:
            out.update(flat(v, f"{prefix}{k}/"))
        return out

    def rollout(vec, n):
        vec.action_space.seed(seed)
        out = [flat(vec.reset(seed=seed))]
        for _ in range(n):
            out.append(flat(vec.step(vec.action_space.sample())))
        return out

    def same(a, b):
        assert a.keys() == b.keys()
        for k in a:
            if isinstance(a[k], np.ndarray) and a[k].dtype == object:
                assert [repr(v) for v in a[k]] == [repr(v) for v in b[k]], k
            else:
                np.testing.assert_array_equal(a[k], b[k], err_msg=k)

    one, three = make(1), make(3)
    assert (one.unwrapped.num_threads, three.unwrapped.num_threads) == (1, 3)
    for a, b in zip(rollout(one, steps), rollout(three, steps)):
        same(a, b)
    clone = pickle.loads(pickle.dumps(three.unwrapped))
    actions = three.action_space.sample()
    same(flat(three.step(actions)), flat(clone.step(actions)))
    one.close(), three.close(), clone.close()
    with pytest.raises(ValueError, match="num_threads"):
        make(0)
