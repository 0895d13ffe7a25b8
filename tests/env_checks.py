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
